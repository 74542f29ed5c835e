"""Shard files: one Parquet file per trajectory, written atomically, identified by SHA-256.

Only finished shards end in ``.parquet``; a shard being written has a hidden ``.tmp`` name, so a Parquet
glob over the folder (polars ``scan_parquet``, pandas/pyarrow datasets) never sees partial files.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import polars as pl
import pyarrow.parquet as pq

from needlers.batch import TEMP_SUFFIX, write_atomically
from needlers.dataset.schema import schema_problems

SHARD_PATTERN = re.compile(r"^shard-(\d{5,})\.parquet$")
_CHUNK_BYTES = 1 << 20


def shard_name(trajectory_id: int) -> str:
    """File name of a trajectory's shard, e.g. ``shard-00042.parquet``."""
    return f"shard-{trajectory_id:05d}.parquet"


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        while chunk := handle.read(_CHUNK_BYTES):
            digest.update(chunk)
    return digest.hexdigest()


def parquet_row_count(path: Path) -> int:
    """Row count from the Parquet footer (raises if the file is not valid Parquet)."""
    return int(pq.ParquetFile(path).metadata.num_rows)


@dataclass(frozen=True)
class ShardRecord:
    """A finished shard: trajectory id, file name (relative to the folder), row count and checksum."""

    trajectory_id: int
    file: str
    rows: int
    sha256: str

    def to_dict(self) -> dict[str, object]:
        return {
            "trajectory_id": self.trajectory_id,
            "file": self.file,
            "rows": self.rows,
            "sha256": self.sha256,
        }


def write_shard(folder: Path, trajectory_id: int, frame: pl.DataFrame) -> ShardRecord:
    """Write ``frame`` as the trajectory's shard: to a temporary name, flushed, then renamed into place."""
    final = folder / shard_name(trajectory_id)
    write_atomically(final, lambda path: frame.write_parquet(path, compression="zstd", statistics=True))
    return ShardRecord(
        trajectory_id=trajectory_id, file=final.name, rows=frame.height, sha256=sha256_file(final)
    )


def recover_shard(folder: Path, name: str, trajectory_id: int) -> ShardRecord | None:
    """The record of a finished shard the manifest does not list yet (its writer's parent was killed
    between the rename and the manifest update), or ``None`` when the file is not such a shard.

    A shard file only ever appears complete (written under a temporary name, then renamed), so it is
    adopted when it reads as Parquet with the dataset schema and holds rows of ``trajectory_id`` only.
    """
    path = folder / name
    try:
        frame = pl.read_parquet(path)
    except Exception:  # pyarrow and polars raise several types for damaged files
        return None
    ids = frame["trajectory_id"].unique().to_list() if "trajectory_id" in frame.columns else []
    if frame.height == 0 or schema_problems(frame.schema) or ids != [trajectory_id]:
        return None
    return ShardRecord(trajectory_id=trajectory_id, file=name, rows=frame.height, sha256=sha256_file(path))


def shard_problem(folder: Path, record: ShardRecord) -> str | None:
    """Why the shard on disk does not match ``record`` (``None`` when it is intact)."""
    path = folder / record.file
    if not path.is_file():
        return f"{record.file}: missing"
    checksum = sha256_file(path)
    if checksum != record.sha256:
        return (
            f"{record.file}: checksum {checksum[:12]}... differs from the manifest's {record.sha256[:12]}..."
        )
    try:
        rows = parquet_row_count(path)
    except Exception as error:  # pyarrow raises several types for unreadable footers
        return f"{record.file}: not readable as Parquet ({error})"
    if rows != record.rows:
        return f"{record.file}: {rows} rows, the manifest says {record.rows}"
    return None


def shard_files(folder: Path) -> list[Path]:
    """Finished shard files in ``folder``, sorted by name."""
    return sorted(p for p in folder.iterdir() if p.is_file() and SHARD_PATTERN.match(p.name))


def temp_files(folder: Path) -> list[Path]:
    """Leftover temporary files of interrupted writes."""
    return sorted(p for p in folder.iterdir() if p.name.startswith(".") and p.name.endswith(TEMP_SUFFIX))


__all__ = [
    "SHARD_PATTERN",
    "ShardRecord",
    "parquet_row_count",
    "sha256_file",
    "shard_files",
    "shard_name",
    "shard_problem",
    "temp_files",
    "write_shard",
]
