"""The dataset record: one row per control step. This table is the single source of truth for the columns.

Positions and displacements are in mm (the dataset edge), times in s. ELM inputs are
``effector_{x,y,z}_mm`` and ``error_{x,y,z}_mm``; outputs are ``command_{x,y,z}_mm``.

A dataset generated with tissue-parameter randomisation (:mod:`needlers.dataset.randomisation`) adds,
after these, the scene parameters its trajectory was simulated with (:data:`SCENE_PARAMETER_COLUMNS`,
constant within a shard); every shard of such a dataset has the same ones. A scene parameter column is named
``<section>_<key>`` after its scene key (``tissue_young_pa`` is ``[tissue] young_pa``).
"""

from __future__ import annotations

from dataclasses import dataclass

import polars as pl

from needlers.errors import DatasetError

SCHEMA_VERSION = 1
_ORDER_PROBLEM = "columns are not in the documented order"


@dataclass(frozen=True)
class Column:
    """One dataset column: its name, polars dtype, unit ("" if none) and meaning."""

    name: str
    dtype: type[pl.DataType]
    unit: str
    meaning: str

    @property
    def dtype_name(self) -> str:
        return _DTYPE_NAMES[self.dtype]


_DTYPE_NAMES: dict[type[pl.DataType], str] = {
    pl.Int32: "Int32",
    pl.Float64: "Float64",
    pl.Utf8: "Utf8",
    pl.Boolean: "Boolean",
}


def _xyz(prefix: str, meaning: str) -> list[Column]:
    return [Column(f"{prefix}_{axis}_mm", pl.Float64, "mm", f"{meaning} ({axis})") for axis in "xyz"]


COLUMNS: tuple[Column, ...] = (
    Column("trajectory_id", pl.Int32, "", "trajectory index in its set"),
    Column("trajectory_kind", pl.Utf8, "", '"straight", "curved" or "path"'),
    Column("step", pl.Int32, "", "control step index (0-based)"),
    Column("time_s", pl.Float64, "s", "simulated time at the start of the step"),
    *_xyz("effector", "robot base (effector) position before the command"),
    *_xyz("error", "noisy target minus tip position (ELM input)"),
    *_xyz("command", "commanded base displacement for this step (ELM output)"),
    *_xyz("target", "clean target"),
    *_xyz("noise", "noise sample added to the target"),
    *_xyz("tip", "tip position before the command"),
    Column("punctured", pl.Boolean, "", "tip inside the tissue"),
    Column("command_time_s", pl.Float64, "s", "time to compute the command"),
    Column("command_status", pl.Utf8, "", 'QP status ("solved", ...) or "elm"'),
)

# Optional, after COLUMNS: the scene parameters a randomised trajectory drew (one value per shard).
SCENE_PARAMETER_COLUMNS: tuple[Column, ...] = (
    Column("tissue_young_pa", pl.Float64, "Pa", "foam Young's modulus of this trajectory's scene"),
    Column("tissue_poisson", pl.Float64, "", "foam Poisson ratio of this trajectory's scene"),
    Column("needle_young_pa", pl.Float64, "Pa", "needle Young's modulus of this trajectory's scene"),
)

COLUMN_NAMES: tuple[str, ...] = tuple(column.name for column in COLUMNS)
SCENE_PARAMETER_NAMES: tuple[str, ...] = tuple(column.name for column in SCENE_PARAMETER_COLUMNS)
INPUT_COLUMNS: tuple[str, ...] = tuple(f"{p}_{a}_mm" for p in ("effector", "error") for a in "xyz")
OUTPUT_COLUMNS: tuple[str, ...] = tuple(f"command_{a}_mm" for a in "xyz")


def polars_schema() -> pl.Schema:
    """The exact polars schema of a shard, in column order."""
    return pl.Schema({column.name: column.dtype() for column in COLUMNS})


def empty_frame() -> pl.DataFrame:
    """A frame with no rows and the dataset schema."""
    return pl.DataFrame(schema=polars_schema())


def columns_json(scene_parameters: tuple[str, ...] = ()) -> list[dict[str, str]]:
    """The column table as JSON-able records (for manifests), with the named scene parameter columns."""
    chosen = (*COLUMNS, *(c for c in SCENE_PARAMETER_COLUMNS if c.name in scene_parameters))
    return [{"name": c.name, "dtype": c.dtype_name, "unit": c.unit, "meaning": c.meaning} for c in chosen]


def schema_problems(schema: pl.Schema) -> list[str]:
    """Differences between ``schema`` and the dataset schema (empty when they match exactly); scene
    parameter columns may follow the documented ones, in :data:`SCENE_PARAMETER_COLUMNS` order."""
    expected = polars_schema()
    for column in SCENE_PARAMETER_COLUMNS:
        if column.name in schema:
            expected[column.name] = column.dtype()
    problems: list[str] = []
    missing = [name for name in expected if name not in schema]
    extra = [name for name in schema if name not in expected]
    if missing:
        problems.append(f"missing columns {missing}")
    if extra:
        problems.append(f"unexpected columns {extra}")
    for name, dtype in expected.items():
        if name in schema and schema[name] != dtype:
            problems.append(f"column {name!r} has dtype {schema[name]}, expected {dtype}")
    if not missing and not extra and list(schema) != list(expected):
        problems.append(_ORDER_PROBLEM)
    return problems


def conform(frame: pl.DataFrame) -> pl.DataFrame:
    """Return ``frame`` in the documented column order; raise ``DatasetError`` if its schema differs."""
    problems = [p for p in schema_problems(frame.schema) if p != _ORDER_PROBLEM]
    if problems:
        raise DatasetError("rows do not match the dataset schema: " + "; ".join(problems))
    return frame.select(*COLUMN_NAMES, *(name for name in SCENE_PARAMETER_NAMES if name in frame.columns))


__all__ = [
    "COLUMNS",
    "COLUMN_NAMES",
    "INPUT_COLUMNS",
    "OUTPUT_COLUMNS",
    "SCENE_PARAMETER_COLUMNS",
    "SCENE_PARAMETER_NAMES",
    "SCHEMA_VERSION",
    "Column",
    "columns_json",
    "conform",
    "empty_frame",
    "polars_schema",
    "schema_problems",
]
