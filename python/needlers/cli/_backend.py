"""``--backend``, ``--address`` and ``--workers`` of the batch commands (generate, evaluate, train, reproduce,
study): where their simulations run."""

from __future__ import annotations

import typer

from needlers import _ray
from needlers.backend import INSTALL_RAY, Backend, BackendName
from needlers.cli._applies import given, refuse_unused
from needlers.cli._errors import usage_error

__all__ = ["ADDRESS_HELP", "BACKEND_HELP", "WORKERS_HELP", "BackendName", "chosen_backend"]

BACKEND_HELP = (
    "Where the simulations run: local (worker processes on this machine) or ray (a Ray cluster; needs "
    "needlers[ray], see docs/cluster.md). Results are written on this machine either way."
)
ADDRESS_HELP = (
    "With --backend ray: the Ray cluster to join (auto: the cluster this machine is a node of; HOST:6379; "
    "ray://HOST:10001). Default: start a Ray instance on this machine with --workers CPUs."
)
WORKERS_HELP = (
    "Worker processes (1 = run inline); with --backend ray, the CPUs of the Ray instance started here, or "
    "with --address the most simulations at once (default there: one per CPU of the cluster)."
)


def chosen_backend(
    ctx: typer.Context, backend: BackendName, address: str | None, workers: int
) -> int | Backend:
    """The library's ``workers`` for these options: ``workers`` itself for the local pool, else a Ray
    :class:`Backend`. ``--address`` without ``--backend ray`` is refused, so is ``--backend ray`` without
    Ray installed (exit code 2, naming the flag)."""
    if backend == "local":
        refuse_unused(ctx, {"address": "without --backend ray (the local pool runs on this machine)"})
        return workers
    if not _ray.available():
        usage_error(
            f"--backend {backend}: Ray is not installed in this Python environment; expected it "
            f"installed with the optional extra: {INSTALL_RAY}"
        )
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        usage_error(f"--workers must be an integer >= 1, got {workers!r}")
    cpus = workers if address is None or given(ctx, "workers") else None
    return Backend.ray(address=address, workers=cpus)
