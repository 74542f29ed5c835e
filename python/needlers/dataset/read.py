"""Reading a dataset folder back as one polars frame."""

from __future__ import annotations

import os
from pathlib import Path

import polars as pl

from needlers.dataset.manifest import load_manifest, shard_records
from needlers.dataset.schema import empty_frame
from needlers.errors import DatasetError


def read_dataset(folder: str | os.PathLike[str]) -> pl.DataFrame:
    """All rows of the shards listed in the folder's manifest, ordered by ``trajectory_id``, ``step``.

    Shards are not re-checksummed here (see :func:`needlers.dataset.validate`); a listed shard that is
    missing raises ``DatasetError``.
    """
    root = Path(folder)
    records = shard_records(load_manifest(root))
    paths = [root / r.file for r in records]
    missing = [p.name for p in paths if not p.is_file()]
    if missing:
        raise DatasetError(f"shards listed in the manifest are missing from {str(root)!r}: {missing}")
    if not paths:
        return empty_frame()
    return pl.read_parquet(paths).sort(["trajectory_id", "step"])


__all__ = ["read_dataset"]
