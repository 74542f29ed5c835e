"""Tissue-parameter randomisation: each trajectory of a dataset simulated on its own draw of scene values.

A :class:`Randomisation` holds ranges ``[low, high]`` for some of the scene parameters of
:data:`needlers.dataset.schema.SCENE_PARAMETER_COLUMNS` (foam Young's modulus and Poisson ratio, needle
Young's modulus). Trajectory ``i`` of a dataset with base seed ``s`` draws every ranged value uniformly from
a ``SeedSequence`` keyed by ``(s, i)`` (independent of its target-noise seed), so the same seed always gives
the same values whatever the worker count. The base scene itself is not changed: the drawn values are
per-trajectory overrides (:func:`scene_with`), recorded in the trajectory's shard (one column per parameter)
and in the dataset manifest (:meth:`Randomisation.record`).

A ranged parameter may be a model input (``needlers.recipes.Recipe.input_columns``); a scene that was not
randomised has constant values, read from the scene itself (:func:`scene_values`).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from needlers.dataset.schema import SCENE_PARAMETER_NAMES
from needlers.errors import InvalidParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "PARAMETER_LIMITS",
    "Randomisation",
    "draw_seed",
    "merge_scene",
    "scene_key",
    "scene_values",
    "scene_with",
    "toml_text",
    "with_scene_parameters",
]

# Open bounds (lowest, highest) of each parameter's values: the scene's own validation would refuse the
# rest too, but later and naming a trajectory's scene instead of the range.
PARAMETER_LIMITS: dict[str, tuple[float, float]] = {
    "tissue_young_pa": (0.0, math.inf),
    "tissue_poisson": (-1.0, 0.5),
    "needle_young_pa": (0.0, math.inf),
}
_DRAW_KEY = 3  # spawn-key tag of the parameter draws (noise seeds use (trajectory_id,))


def scene_key(name: str) -> tuple[str, str]:
    """The scene section and key of a parameter column: ``tissue_young_pa`` -> ``("tissue", "young_pa")``."""
    if name not in SCENE_PARAMETER_NAMES:
        raise InvalidParameterError(
            f"`{name}` is not a randomisable scene parameter; expected one of {list(SCENE_PARAMETER_NAMES)}"
        )
    section, _, key = name.partition("_")
    return section, key


def draw_seed(seed: int, trajectory_id: int) -> np.random.SeedSequence:
    """The seed sequence of one trajectory's parameter draw."""
    return np.random.SeedSequence(entropy=seed, spawn_key=(trajectory_id, _DRAW_KEY))


@dataclass(frozen=True)
class Randomisation:
    """Ranges ``(low, high)`` per scene parameter; ``low == high`` pins a value."""

    ranges: tuple[tuple[str, tuple[float, float]], ...]

    @classmethod
    def from_mapping(cls, ranges: Mapping[str, Any], *, where: str = "randomisation") -> Randomisation:
        """Ranges from ``{name: [low, high]}``; a bad name or range is refused naming ``where.name`` (the
        name alone when ``where`` is empty)."""
        if not isinstance(ranges, Mapping) or not ranges:
            raise InvalidParameterError(
                f"`{where}` = {ranges!r}: expected a table of ranges of {list(SCENE_PARAMETER_NAMES)}"
            )
        checked: dict[str, tuple[float, float]] = {}
        for name, value in ranges.items():
            key = f"{where}.{name}" if where else str(name)
            if name not in SCENE_PARAMETER_NAMES:
                raise InvalidParameterError(
                    f"`{key}` = {value!r}: expected a randomisable scene parameter among "
                    f"{list(SCENE_PARAMETER_NAMES)} (unknown key)"
                )
            if (
                not isinstance(value, (list, tuple))
                or len(value) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
            ):
                raise InvalidParameterError(
                    f"`{key}` = {value!r}: expected a range [low, high] of two numbers"
                )
            low, high = float(value[0]), float(value[1])
            lowest, highest = PARAMETER_LIMITS[name]
            if not (math.isfinite(low) and math.isfinite(high) and lowest < low <= high < highest):
                raise InvalidParameterError(
                    f"`{key}` = {value!r}: expected a finite range [low, high] with "
                    f"{lowest:g} < low <= high < {highest:g}"
                )
            checked[name] = (low, high)
        order = {name: i for i, name in enumerate(SCENE_PARAMETER_NAMES)}
        return cls(tuple(sorted(checked.items(), key=lambda item: order[item[0]])))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.ranges)

    def draw(self, seed: int, trajectory_id: int) -> dict[str, float]:
        """The values of trajectory ``trajectory_id`` for the dataset seed ``seed``."""
        rng = np.random.default_rng(draw_seed(seed, trajectory_id))
        return {name: float(rng.uniform(low, high)) for name, (low, high) in self.ranges}

    def to_dict(self) -> dict[str, list[float]]:
        return {name: [low, high] for name, (low, high) in self.ranges}

    def record(self, seed: int, trajectory_ids: list[int]) -> dict[str, Any]:
        """What a manifest records: the ranges and every trajectory's drawn values."""
        return {
            "ranges": self.to_dict(),
            "values": [{"trajectory_id": i, **self.draw(seed, i)} for i in trajectory_ids],
        }


def _toml_value(value: Any, where: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidParameterError(f"`{where}` must be finite to be written as TOML, got {value!r}")
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, where) for v in value) + "]"
    raise InvalidParameterError(f"`{where}` cannot be written as TOML: {value!r}")


def toml_text(document: Mapping[str, Any], prefix: str = "") -> str:
    """A TOML document of tables of scalars and arrays (nested tables allowed), as TOML text."""
    lines: list[str] = []
    tables: list[tuple[str, Mapping[str, Any]]] = []
    for key, value in document.items():
        if isinstance(value, Mapping):
            tables.append((f"{prefix}{key}", value))
        else:
            lines.append(f"{key} = {_toml_value(value, prefix + key)}")
    for name, table in tables:
        lines += ["", f"[{name}]", toml_text(table, f"{name}.").strip("\n")]
    return "\n".join(lines).strip("\n") + "\n"


def merge_scene(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """``overrides`` merged key by key over ``base`` (tables merged, other values replaced)."""
    merged = dict(base)
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge_scene(merged[key], value)
        else:
            merged[key] = value
    return merged


def scene_with(scene_toml: str, values: Mapping[str, float]) -> str:
    """The scene ``scene_toml`` with the given parameter values set (TOML text)."""
    overrides: dict[str, dict[str, float]] = {}
    for name, value in values.items():
        section, key = scene_key(name)
        overrides.setdefault(section, {})[key] = float(value)
    return toml_text(merge_scene(tomllib.loads(scene_toml), overrides))


def scene_values(scene_toml: str, names: tuple[str, ...] = SCENE_PARAMETER_NAMES) -> dict[str, float]:
    """The named parameters' values in a resolved scene (every key present)."""
    document = tomllib.loads(scene_toml)
    values: dict[str, float] = {}
    for name in names:
        section, key = scene_key(name)
        values[name] = float(document[section][key])
    return values


def with_scene_parameters(
    frame: pl.DataFrame, scene_toml: str | None, names: tuple[str, ...]
) -> pl.DataFrame:
    """``frame`` with every scene parameter column of ``names`` it lacks, constant, from its scene (the
    rows of a dataset that was not randomised)."""
    wanted = tuple(n for n in names if n in SCENE_PARAMETER_NAMES and n not in frame.columns)
    if not wanted:
        return frame
    if scene_toml is None:
        raise InvalidParameterError(
            f"the rows lack the scene parameter columns {list(wanted)} and their scene is not recorded"
        )
    values = scene_values(scene_toml, wanted)
    return frame.with_columns(pl.lit(values[n], dtype=pl.Float64).alias(n) for n in wanted)
