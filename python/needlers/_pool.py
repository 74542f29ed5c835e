"""The batch layer behind ``generate``, ``evaluate`` and DAgger: one function over many tasks.

By default a process pool on this machine: workers are started with the ``spawn`` method (safe with the
native core's threads); ``workers=1`` runs inline. On Linux each worker asks the kernel for SIGTERM when
its parent dies, so a killed ``generate`` or ``evaluate`` (even ``kill -9``) does not leave workers
running. A :class:`~needlers.backend.Backend` of ``ray`` runs the tasks on Ray instead
(:mod:`needlers._ray`).
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Generator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import TypeVar

from needlers.backend import Backend, as_backend
from needlers.errors import DatasetError

__all__ = ["as_finished"]

T = TypeVar("T")
R = TypeVar("R")

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with_parent(parent_pid: int) -> None:
    """Worker initializer: SIGTERM this process when its parent exits (Linux; elsewhere nothing)."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(1)


def as_finished(
    function: Callable[[T], R], tasks: Sequence[T], workers: int | Backend, *, on_loss: str
) -> Generator[R, None, None]:
    """``function(task)`` for every task, yielded as each finishes, from ``workers`` processes (or on the
    :class:`~needlers.backend.Backend` given).

    A worker that dies (killed, out of memory, unable to start; on Ray, a lost worker or node once Ray's
    retries are spent) raises :class:`DatasetError`, whose message ends with ``on_loss`` (what is kept,
    what a rerun does). An exception raised by ``function`` itself is raised here. Closing the iterator
    cancels what has not finished (the local pool lets the running tasks end).
    """
    backend = as_backend(workers)
    if backend.name == "ray":
        from needlers import _ray

        yield from _ray.as_finished(function, tasks, backend, on_loss=on_loss)
        return
    workers = int(backend.workers or 1)
    if workers == 1 or len(tasks) <= 1:
        for task in tasks:
            yield function(task)
        return
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(tasks)),
        mp_context=context,
        initializer=_die_with_parent,
        initargs=(os.getpid(),),
    )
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
