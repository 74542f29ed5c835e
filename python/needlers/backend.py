"""Where the tasks of a batch run: the process pool on this machine (the default) or a Ray cluster.

:func:`~needlers.generation.generate`, :func:`~needlers.evaluate.evaluate`,
:func:`~needlers.dagger.train_with_dagger`, :func:`~needlers.pipeline.reproduce` and
:func:`~needlers.study.run_study` take ``workers``: an integer is that many processes of the local pool
(``1`` runs inline), a :class:`Backend` chooses the engine::

    generate("demo", workers=4)                                  # 4 processes on this machine
    generate("demo", workers=Backend.ray(workers=4))             # a Ray instance of 4 CPUs started here
    generate("demo", workers=Backend.ray(address="auto"))        # the Ray cluster this machine is a node of

Both give the same rows for the same seed (the measured command times aside): a task's result depends on
the task alone, never on where or in which order it ran. Either way the workers return their results to
this process, which writes every file (shards, run files, manifests), so the output folder needs to be on
this machine only and a Ray cluster needs no shared filesystem. Ray is an optional dependency
(``pip install "needlers[ray]"``), imported only when a Ray backend is used; docs/cluster.md has the
multi-node setup.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from needlers._arrays import integer, shown
from needlers.errors import InvalidParameterError

__all__ = ["BACKENDS", "INSTALL_RAY", "Backend", "BackendName", "as_backend", "shutdown_ray"]

BackendName = Literal["local", "ray"]
BACKENDS: tuple[str, ...] = get_args(BackendName)
#: How to install the optional Ray dependency.
INSTALL_RAY = 'pip install "needlers[ray]"'


def _count(value: Any, *, optional: bool) -> None:
    if optional and value is None:
        return
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        expected = "an integer >= 1" + (" or None" if optional else "")
        raise InvalidParameterError(f"`workers` must be {expected}, got {shown(value)}")


@dataclass(frozen=True)
class Backend:
    """An engine and how much of it to use; make one with :meth:`local` or :meth:`ray`.

    ``workers``: with ``local``, the processes of the pool (``1`` runs inline); with ``ray`` and no
    ``address``, the CPUs of the Ray instance started in this process (``None``: every core of this
    machine); with an ``address``, the most tasks running at once (``None``: as many as the cluster has
    CPUs, one per task). ``address`` (``ray`` only): the cluster to join, as ``ray.init`` takes it
    (``"auto"`` for the cluster this machine is a node of, ``"HOST:6379"``, ``"ray://HOST:10001"``);
    ``None`` starts a private Ray instance on this machine, stopped when this process exits (or by
    :func:`shutdown_ray`).
    """

    name: BackendName = "local"
    workers: int | None = 2
    address: str | None = None

    def __post_init__(self) -> None:
        if self.name not in BACKENDS:
            raise InvalidParameterError(f"`backend` must be one of {list(BACKENDS)}, got {shown(self.name)}")
        _count(self.workers, optional=self.name == "ray")
        if self.name == "local" and self.address is not None:
            raise InvalidParameterError(
                f"`address` {self.address!r} applies to the ray backend only; the local pool runs on this "
                "machine (expected None)"
            )
        if self.address is not None and (not isinstance(self.address, str) or not self.address.strip()):
            raise InvalidParameterError(
                f"`address` must be a Ray cluster's address ('auto', 'HOST:PORT', 'ray://HOST:PORT') or "
                f"None, got {shown(self.address)}"
            )

    @classmethod
    def local(cls, workers: int = 2) -> Backend:
        """The process pool on this machine: ``workers`` processes (``1`` runs inline)."""
        return cls("local", workers)

    @classmethod
    def ray(cls, address: str | None = None, workers: int | None = None) -> Backend:
        """A Ray cluster at ``address``, or a Ray instance started here (``address=None``); see the class
        notes for ``workers``."""
        return cls("ray", workers, address)

    def describe(self) -> str:
        """One line: the engine and its size, for logs and messages."""
        if self.name == "local":
            return "inline" if self.workers == 1 else f"local pool of {self.workers} processes"
        if self.address is None:
            cpus = "every CPU of this machine" if self.workers is None else f"{self.workers} CPUs"
            return f"Ray instance on this machine ({cpus})"
        limit = "one task per CPU" if self.workers is None else f"at most {self.workers} tasks at once"
        return f"Ray cluster at {self.address} ({limit})"


def as_backend(workers: int | Backend) -> Backend:
    """``workers`` as a :class:`Backend`: an integer is the local pool of that many processes; anything
    else but a ``Backend`` is refused, naming ``workers``."""
    if isinstance(workers, Backend):
        return workers
    if isinstance(workers, (bool, np.bool_)) or not isinstance(workers, (int, np.integer)):
        raise InvalidParameterError(
            f"`workers` must be an integer >= 1 or a needlers.backend.Backend, got {shown(workers)}"
        )
    return Backend.local(integer("workers", workers, minimum=1))


def shutdown_ray() -> None:
    """Stop the Ray instance this process started, or leave the cluster it joined; nothing when it has
    neither (or when Ray is not installed). The next Ray batch starts or joins again."""
    from needlers import _ray

    _ray.shutdown()
