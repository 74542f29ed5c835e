"""Resumable batches of simulations, shared by dataset generation, evaluation and the study.

A batch is a list of independent tasks whose results are files: the caller works out which results are
already there and intact (that is what makes a batch resumable), hands the others to :func:`run_batch`, and
stores each result as it arrives with :func:`write_atomically`, so an interrupted batch leaves only complete
files and a rerun redoes only what is missing. The tasks run where ``workers`` says (the local pool or Ray,
:mod:`needlers.backend`); results always come back to this process, which writes every file. Progress is
reported through a callback, never drawn here: the CLI draws it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TypeVar

from needlers._pool import as_finished
from needlers.backend import Backend

__all__ = ["TEMP_SUFFIX", "run_batch", "temporary_path", "write_atomically"]

T = TypeVar("T")
R = TypeVar("R")

#: The suffix of a file being written (never ``.parquet`` or ``.json``, so readers never pick one up).
TEMP_SUFFIX = ".tmp"


def temporary_path(final: Path) -> Path:
    """The hidden name ``final`` is written under before it is renamed into place (unique per process)."""
    return final.with_name(f".{final.name}.{os.getpid()}{TEMP_SUFFIX}")


def write_atomically(final: Path, write: Callable[[Path], object], *, durable: bool = True) -> None:
    """``write(path)`` to a temporary name next to ``final``, then rename it into place: ``final`` is either
    complete or absent, whenever the process stops. ``durable`` flushes the file to disk before the rename,
    so a machine that loses power keeps either the old file or the whole new one."""
    temporary = temporary_path(final)
    try:
        write(temporary)
        if durable:
            with temporary.open("rb+") as handle:
                os.fsync(handle.fileno())
        os.replace(temporary, final)
    finally:
        temporary.unlink(missing_ok=True)


def run_batch(
    function: Callable[[T], R],
    tasks: Sequence[T],
    workers: int | Backend,
    *,
    store: Callable[[R], None],
    kept: int = 0,
    on_progress: Callable[[int, int], None] | None = None,
    on_loss: str,
) -> int:
    """Run ``function`` on every task (where ``workers`` says) and ``store`` each result in this process as
    it finishes; return how many finished.

    ``kept``: results already there from an earlier call, counted as done. ``on_progress(done, total)`` is
    called once before the first task and after every stored result. A worker that is lost raises
    :class:`~needlers.errors.DatasetError` ending with ``on_loss`` (what is kept, what a rerun does); what
    was stored before stays.
    """
    total = kept + len(tasks)
    done = kept
    if on_progress is not None:
        on_progress(done, total)
    for result in as_finished(function, tasks, workers, on_loss=on_loss):
        store(result)
        done += 1
        if on_progress is not None:
            on_progress(done, total)
    return done - kept
