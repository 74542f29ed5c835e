"""The Ray side of :func:`needlers._pool.as_finished`; Ray is imported here only, and only when used.

One connection per process: the first Ray batch starts a private instance (``address=None``) or joins the
cluster, later batches with the same backend reuse it, and a batch with another backend replaces it. A Ray
session this process opened itself (``ray.init`` called before) is used as it is and never shut down here.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import os
import socket
from collections.abc import Callable, Generator, Sequence
from contextlib import suppress
from itertools import islice
from typing import Any, TypeVar

from needlers.backend import INSTALL_RAY, Backend
from needlers.errors import BackendError, DatasetError

T = TypeVar("T")
R = TypeVar("R")

#: Times Ray runs a task again whose worker process or node was lost (an error in the task itself is not
#: retried: it would fail the same way).
RETRIES = 3
#: How long joining a cluster waits for its address to answer before giving up, in seconds.
CONNECT_TIMEOUT_S = 10.0

# What this process's own ``ray.init`` was called with (address, CPUs), or None.
_joined: tuple[str | None, int | None] | None = None
_remote_call: Any = None


def available() -> bool:
    """Whether Ray can be imported."""
    return importlib.util.find_spec("ray") is not None


def _import_ray() -> Any:
    try:
        return importlib.import_module("ray")
    except ImportError:
        raise BackendError(
            f"the ray backend needs Ray, which is not installed in this Python environment: {INSTALL_RAY}"
        ) from None


def _first_line(error: BaseException) -> str:
    lines = str(error).strip().splitlines()
    return f"{type(error).__name__}: {lines[0] if lines else ''}"


def _unreachable(address: str) -> str | None:
    """Why nothing answers at a ``HOST:PORT`` or ``ray://HOST:PORT`` address (``None``: something does, or
    the address is another form, such as ``auto``). Ray itself retries an unreachable address for minutes."""
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        return None
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S):
            return None
    except OSError as error:
        return f"nothing answers there within {CONNECT_TIMEOUT_S:g} s ({_first_line(error)})"


def _join_error(address: str, why: str) -> BackendError:
    return BackendError(
        f"could not join the Ray cluster at `address` {address!r}: {why}; expected the address of a running "
        "cluster: 'auto' on one of its nodes, HOST:6379 or ray://HOST:10001"
    )


def connect(backend: Backend) -> Any:
    """The ``ray`` module, connected as ``backend`` says (module notes)."""
    global _joined
    ray = _import_ray()
    wanted = (backend.address, backend.workers if backend.address is None else None)
    if backend.address is not None and _joined != wanted:
        problem = _unreachable(backend.address)
        if problem is not None:  # before leaving a working session for it
            raise _join_error(backend.address, problem)
    if ray.is_initialized():
        if _joined is None or _joined == wanted:
            return ray
        ray.shutdown()
    _joined = None
    # No usage reports to Ray's servers unless asked for in the environment.
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if backend.address is None:
        try:
            # "local": a new instance even when a cluster runs on this machine (that one is --address auto).
            ray.init(
                address="local",
                num_cpus=backend.workers,
                include_dashboard=False,
                logging_level=logging.WARNING,
            )
        except Exception as error:  # a failing start of Ray's own processes
            raise BackendError(
                f"could not start a Ray instance on this machine ({_first_line(error)})"
            ) from error
    else:
        try:
            ray.init(address=backend.address, logging_level=logging.WARNING)
        except Exception as error:  # no cluster found (ConnectionError), another Ray version ...
            raise _join_error(backend.address, _first_line(error)) from error
    _joined = wanted
    return ray


def shutdown() -> None:
    """Leave the Ray session this module opened (stopping the instance it started); nothing otherwise."""
    global _joined
    if _joined is None or not available():
        _joined = None
        return
    _joined = None
    _import_ray().shutdown()


def _call(function: Callable[[T], R], task: T, version: str) -> R:
    """A Ray task's body: ``function(task)``, on a worker running the driver's needlers version."""
    from needlers import __version__

    if __version__ != version:
        raise BackendError(
            f"a Ray worker on {socket.gethostname()} runs needlers {__version__}, this process {version}; "
            "install the same version on every node of the cluster"
        )
    return function(task)


def as_finished(
    function: Callable[[T], R], tasks: Sequence[T], backend: Backend, *, on_loss: str
) -> Generator[R, None, None]:
    """:func:`needlers._pool.as_finished` on Ray: one task per CPU, at most ``backend.workers`` in flight
    when set, results yielded as each finishes; closing the iterator cancels the tasks not yet returned."""
    global _remote_call
    from needlers import __version__

    ray = connect(backend)
    exceptions = importlib.import_module("ray.exceptions")
    if _remote_call is None:
        _remote_call = ray.remote(num_cpus=1)(_call)
    remote = _remote_call.options(max_retries=RETRIES)
    limit = backend.workers if backend.workers is not None else len(tasks)
    queue = iter(tasks)
    pending: list[Any] = []

    def submit() -> None:
        for task in islice(queue, max(limit - len(pending), 0)):
            pending.append(remote.remote(function, task, __version__))

    try:
        submit()
        while pending:
            ready, pending[:] = ray.wait(pending, num_returns=1)
            for ref in ready:
                try:
                    result = ray.get(ref)
                except exceptions.RayTaskError as error:  # the task itself raised: as the pool re-raises
                    cause = getattr(error, "cause", None)
                    if isinstance(cause, BaseException):
                        raise cause from error
                    raise
                except exceptions.RayError as error:
                    raise DatasetError(
                        f"a Ray worker or node was lost ({_first_line(error)}; after Ray retried the task "
                        f"{RETRIES} times); {on_loss}"
                    ) from None
                yield result
            submit()
    finally:
        for ref in pending:
            with suppress(Exception):  # already finished, or Ray already shut down
                ray.cancel(ref, force=True)
