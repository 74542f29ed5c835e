"""One writer per dataset folder: an advisory lock held while ``generate`` writes.

The lock is ``flock`` on a hidden file in the folder (``.needlers-lock``, which no Parquet glob or dataset
discovery sees). The kernel releases it when the holding process exits, however it exits, so a killed run
leaves no stale lock; a second ``generate`` into the folder meanwhile is refused with the holder's pid.
On platforms without ``fcntl`` the lock is not taken (said in the docstring of :func:`writer_lock`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from needlers.errors import DatasetError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None  # type: ignore[assignment]

LOCK_NAME = ".needlers-lock"


@contextmanager
def writer_lock(folder: Path) -> Iterator[None]:
    """Hold the folder's writer lock for the block; ``DatasetError`` naming the holder if another process
    has it. A no-op where ``fcntl`` is unavailable (Windows)."""
    if fcntl is None:  # pragma: no cover - not POSIX
        yield
        return
    path = folder / LOCK_NAME
    with path.open("a+", encoding="utf-8") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            raise DatasetError(
                f"{str(folder)!r} is being written by another process (pid {holder}); wait for it to finish "
                "or choose another folder"
            ) from None
        try:
            handle.seek(0)
            handle.truncate()
            handle.write(f"{os.getpid()}\n")
            handle.flush()
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


__all__ = ["LOCK_NAME", "writer_lock"]
