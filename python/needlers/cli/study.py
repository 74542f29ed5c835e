"""``needlers study``: the sensitivity study of the learned controller over a grid declared in TOML."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import Progress

from needlers.cli._applies import refuse_unused
from needlers.cli._backend import ADDRESS_HELP, BACKEND_HELP, WORKERS_HELP, BackendName, chosen_backend
from needlers.cli._errors import exit_on_error
from needlers.cli._progress import insertion_bar, run_bar
from needlers.study import DEFAULT_STUDY, QUICK_STUDY, CellOutcome, load_grid, run_study


def _cell_line(outcome: CellOutcome) -> str:
    results = outcome.results
    tips = ", ".join(
        f"{name} {results.get(f'{name}_tip_rmse_median_um', float('nan')):.0f} um "
        f"({results.get(f'{name}_runs_completed')}/{results.get(f'{name}_runs_planned')})"
        for name in ("straight", "curved")
    )
    state = "done" if outcome.computed else "kept"
    return (
        f"[{outcome.index}/{outcome.total}] {state}: {outcome.cell.label} [{', '.join(outcome.groups)}]: "
        f"command {results.get('command_rmse_mm', float('nan')):.4f} mm, tip median {tips}"
    )


def study(
    ctx: typer.Context,
    study_file: Annotated[
        Path | None,
        typer.Argument(
            metavar="STUDY_FILE",
            help="Study TOML file (default: the shipped default study, needlers/studies/default.toml).",
        ),
    ] = None,
    quick: Annotated[
        bool,
        typer.Option("--quick", help="The shipped quick study: small cells on the quick scene, minutes."),
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option(help="Output folder (default: studies/default, or studies/quick with --quick)."),
    ] = None,
    workers: Annotated[int, typer.Option(help=WORKERS_HELP)] = 2,
    backend: Annotated[BackendName, typer.Option(help=BACKEND_HELP)] = "local",
    address: Annotated[str | None, typer.Option(metavar="ADDRESS", help=ADDRESS_HELP)] = None,
) -> None:
    """Train, score and roll out every cell of a study grid (network size, activation, target noise, data
    size, DAgger rounds, tissue elasticity); writes study.parquet, study.md, sweeps.png and transfer.png.

    Resumable: a finished cell is never recomputed, datasets and runs are kept between calls.
    """
    refuse_unused(ctx, {"study_file": "with --quick (it runs the shipped quick study)"} if quick else {})
    console = Console()
    # The closed-loop runs of the cell being computed, under the lines of the finished ones; shown from the
    # first run (a study whose cells are all kept has none).
    progress, update_bar = run_bar(console)
    # One bar per dataset over its insertions (minutes to hours on the default scene), ended when it is.
    generating: dict[int, tuple[Progress, Callable[[int, int], None]]] = {}

    def on_insertion(dataset: int, done: int, total: int) -> None:
        if dataset not in generating:
            generating[dataset] = insertion_bar(console)
            generating[dataset][0].start()
        bar, update = generating[dataset]
        update(done, total)
        if done >= total:
            bar.stop()

    def stop_bars() -> None:
        progress.stop()
        for bar, _ in generating.values():
            bar.stop()

    def on_run(done: int, total: int) -> None:
        if not progress.live.is_started:
            progress.start()
        update_bar(done, total)

    with exit_on_error(cleanup=stop_bars, aliases={"study_file": "STUDY_FILE"}):
        chosen = chosen_backend(ctx, backend, address, workers)
        grid = load_grid(QUICK_STUDY if quick else (study_file or DEFAULT_STUDY))
        folder = out if out is not None else Path("studies") / ("quick" if quick else "default")
        summary = run_study(
            grid,
            folder,
            workers=chosen,
            on_stage=lambda message: console.print(message, highlight=False, markup=False),
            on_cell=lambda outcome: console.print(_cell_line(outcome), highlight=False, markup=False),
            on_run=on_run,
            on_insertion=on_insertion,
        )
    stop_bars()
    console.print(
        f"{summary.cells} cells ({summary.computed} computed, {summary.kept} kept) on {summary.datasets} "
        f"datasets in {summary.wall_time_s:.1f} s; report in {summary.out / 'study.md'}",
        highlight=False,
    )
    if summary.dataset_failures:
        console.print(f"{summary.dataset_failures} dataset insertions failed (see the datasets' manifests)")
        raise typer.Exit(code=1)
