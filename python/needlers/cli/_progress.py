"""The progress bars of the batch commands, driven by the library's callbacks (the library draws nothing)."""

from __future__ import annotations

import time
from collections.abc import Callable

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from needlers.generation import GenerateSummary, ProgressCallback


def _bar(console: Console, description: str, unit: str, *extra: TextColumn) -> Progress:
    return Progress(
        TextColumn(f"[bold]{description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn(unit),
        *extra,
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
    )


def generation_bar(console: Console) -> tuple[Progress, ProgressCallback]:
    """A bar over a dataset's trajectories (with the rate of rows written) and the ``on_progress`` that
    drives it."""
    progress = _bar(console, "generating", "trajectories", TextColumn("{task.fields[rate]}"))
    task = progress.add_task("generating", total=None, rate="")
    started = time.perf_counter()

    def on_progress(done: int, total: int, rows: int) -> None:
        rate = rows / max(time.perf_counter() - started, 1e-9)
        progress.update(task, completed=done, total=total, rate=f"{rate:,.0f} samples/s" if rows else "")

    return progress, on_progress


def _count_bar(console: Console, description: str, unit: str) -> tuple[Progress, Callable[[int, int], None]]:
    """A bar counting ``unit`` done of a total and the ``update(done, total)`` that drives it."""
    progress = _bar(console, description, unit)
    task = progress.add_task(description, total=None)

    def update(done: int, total: int) -> None:
        progress.update(task, completed=done, total=total)

    return progress, update


def run_bar(console: Console) -> tuple[Progress, Callable[[int, int], None]]:
    """A bar over evaluation runs and the ``on_run(done, total)`` that drives it."""
    return _count_bar(console, "evaluating", "runs")


def insertion_bar(console: Console) -> tuple[Progress, Callable[[int, int], None]]:
    """A bar over a dataset's insertions and the ``update(done, total)`` that drives it."""
    return _count_bar(console, "generating", "insertions")


def print_generation(console: Console, summary: GenerateSummary) -> None:
    """What a generation did: rows, trajectories simulated and kept, failures with their errors."""
    console.print(summary.describe(), highlight=False)
    for trajectory_id, error in summary.failures:
        console.print(
            f"  [red]trajectory {trajectory_id} failed:[/red] {error}", markup=True, highlight=False
        )
