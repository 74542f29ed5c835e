"""Reading a dataset folder back as one polars frame."""

from __future__ import annotations

import os

import polars as pl

from needlers.dataset.manifest import dataset_root, load_manifest, shard_records
from needlers.dataset.schema import empty_frame
from needlers.dataset.shards import shard_problem
from needlers.errors import DatasetError


def read_dataset(folder: str | os.PathLike[str], *, verify: bool = True) -> pl.DataFrame:
    """All rows of the shards listed in the folder's manifest, ordered by ``trajectory_id``, ``step``.

    With ``verify`` (the default) every shard's checksum and row count is checked against the manifest
    first; a missing, altered or truncated shard raises ``DatasetError`` naming it (``verify=False`` only
    checks that the files exist). The manifest may list only shard files of the folder itself.
    """
    root = dataset_root(folder)
    records = shard_records(load_manifest(root))
    if verify:
        problems = [p for p in (shard_problem(root, r) for r in records) if p is not None]
        if problems:
            shown = "; ".join(problems[:3]) + (f"; and {len(problems) - 3} more" if len(problems) > 3 else "")
            raise DatasetError(
                f"{str(root)!r} does not match its manifest: {shown} (regenerate the shards, or run "
                "`needlers dataset validate` for the full list)"
            )
    paths = [root / r.file for r in records]
    missing = [p.name for p in paths if not p.is_file()]
    if missing:
        raise DatasetError(f"shards listed in the manifest are missing from {str(root)!r}: {missing}")
    if not paths:
        return empty_frame()
    return pl.read_parquet(paths).sort(["trajectory_id", "step"])


__all__ = ["read_dataset"]
