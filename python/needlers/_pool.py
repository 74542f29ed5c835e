"""The process pool behind ``generate``, ``evaluate`` and DAgger: one function over many tasks.

Workers are started with the ``spawn`` method (safe with the native core's threads); ``workers=1`` runs
inline.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import TypeVar

from needlers.errors import DatasetError

__all__ = ["as_finished"]

T = TypeVar("T")
R = TypeVar("R")


def as_finished(function: Callable[[T], R], tasks: Sequence[T], workers: int, *, on_loss: str) -> Iterator[R]:
    """``function(task)`` for every task, yielded as each finishes, from ``workers`` processes.

    A worker that dies (killed, out of memory, unable to start) raises :class:`DatasetError`, whose message
    ends with ``on_loss`` (what is kept, what a rerun does). Closing the iterator cancels what has not
    started.
    """
    if workers == 1 or len(tasks) <= 1:
        for task in tasks:
            yield function(task)
        return
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=context)
    try:
        futures: list[Future[R]] = [pool.submit(function, task) for task in tasks]
        for future in as_completed(futures):
            try:
                yield future.result()
            except BrokenProcessPool:
                raise DatasetError(
                    f"a worker process died (killed, out of memory, or unable to start); {on_loss}"
                ) from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
