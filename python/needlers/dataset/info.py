"""Dataset summaries and integrity checks."""

from __future__ import annotations

import os
from typing import Any

import polars as pl

from needlers.dataset.manifest import (
    configuration_problems,
    dataset_root,
    failure_records,
    load_manifest,
    shard_records,
)
from needlers.dataset.read import read_dataset
from needlers.dataset.schema import COLUMNS, SCHEMA_VERSION, schema_problems
from needlers.dataset.shards import shard_files, shard_problem, temp_files
from needlers.errors import DatasetError


def column_summary(df: pl.DataFrame) -> pl.DataFrame:
    """Per documented column: dtype, unit, count, nulls, distinct values, min, max, mean and std."""
    rows: list[dict[str, Any]] = []
    for column in COLUMNS:
        if column.name not in df.columns:
            continue
        series = df[column.name]
        numeric = series.dtype.is_numeric()
        rows.append(
            {
                "column": column.name,
                "dtype": column.dtype_name,
                "unit": column.unit,
                "count": series.len() - series.null_count(),
                "nulls": series.null_count(),
                "distinct": series.n_unique(),
                "min": _float(series.min()) if numeric else None,
                "max": _float(series.max()) if numeric else None,
                "mean": _float(series.mean()) if numeric else None,
                "std": _float(series.std()) if numeric else None,
            }
        )
    return pl.DataFrame(rows, schema=_SUMMARY_SCHEMA)


_SUMMARY_SCHEMA = {
    "column": pl.Utf8,
    "dtype": pl.Utf8,
    "unit": pl.Utf8,
    "count": pl.Int64,
    "nulls": pl.Int64,
    "distinct": pl.Int64,
    "min": pl.Float64,
    "max": pl.Float64,
    "mean": pl.Float64,
    "std": pl.Float64,
}


def _float(value: Any) -> float | None:
    return None if value is None else float(value)


def info(folder: str | os.PathLike[str]) -> pl.DataFrame:
    """Per-column summary statistics of a dataset folder (see :func:`column_summary`)."""
    return column_summary(read_dataset(folder))


def validate(folder: str | os.PathLike[str]) -> list[str]:
    """Problems with a dataset folder: manifest, schema, checksums, row counts, missing or stray files.

    An empty list means every trajectory of the configuration has an intact shard with the documented
    schema. Failed or unfinished trajectories are reported too, since the dataset is then incomplete.
    """
    root = dataset_root(folder)
    try:
        manifest = load_manifest(root)
        records = shard_records(manifest)
        failed = failure_records(manifest)
    except DatasetError as error:
        return [str(error)]
    problems = configuration_problems(manifest)
    version = manifest["schema_version"]
    if not (isinstance(version, int) and not isinstance(version, bool) and version == SCHEMA_VERSION):
        problems.append(f"schema version {manifest['schema_version']}, this package reads {SCHEMA_VERSION}")
    for record in records:
        problem = shard_problem(root, record)
        if problem is not None:
            problems.append(problem)
            continue
        schema = pl.read_parquet_schema(root / record.file)
        problems.extend(f"{record.file}: {p}" for p in schema_problems(pl.Schema(schema)))
    listed = {r.file for r in records}
    problems.extend(
        f"{p.name}: shard not listed in the manifest" for p in shard_files(root) if p.name not in listed
    )
    problems.extend(f"{p.name}: leftover temporary file of an interrupted write" for p in temp_files(root))
    problems.extend(f"trajectory {i} failed: {error}" for i, error in sorted(failed.items()))
    done = {r.trajectory_id for r in records}
    configured = manifest["configuration"] if isinstance(manifest["configuration"], dict) else {}
    listed_trajectories = configured.get("trajectories")
    wanted = [
        t["trajectory_id"]
        for t in (listed_trajectories if isinstance(listed_trajectories, list) else [])
        if isinstance(t, dict) and isinstance(t.get("trajectory_id"), int)
    ]
    unfinished = [i for i in wanted if i not in done and i not in failed]
    if unfinished:
        problems.append(f"{len(unfinished)} trajectories not generated yet (ids {unfinished[:10]}...)")
    return problems


__all__ = ["column_summary", "info", "validate"]
