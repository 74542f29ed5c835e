"""``needlers reproduce``: dataset, ELM training and evaluation in one resumable command."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from needlers.cli._backend import ADDRESS_HELP, BACKEND_HELP, WORKERS_HELP, BackendName, chosen_backend
from needlers.cli._errors import exit_on_error
from needlers.cli._options import CURVED_COUNT_HELP, SCENE_HELP, STRAIGHT_GRID_HELP, parse_grid
from needlers.cli._progress import generation_bar, run_bar
from needlers.cli.evaluate import print_results
from needlers.pipeline import reproduce as run_reproduce
from needlers.simulation import read_scene_file
from needlers.training import PAPER_TEST_RMSE_MM


def reproduce(
    ctx: typer.Context,
    out: Annotated[Path, typer.Option(help="Results folder (model, runs, tables and plots).")] = Path(
        "results"
    ),
    workers: Annotated[int, typer.Option(help=WORKERS_HELP)] = 2,
    backend: Annotated[BackendName, typer.Option(help=BACKEND_HELP)] = "local",
    address: Annotated[str | None, typer.Option(metavar="ADDRESS", help=ADDRESS_HELP)] = None,
    quick: Annotated[
        bool,
        typer.Option("--quick", help="Coarse mesh, 3x2 shallow trajectories and 4 curves: a smoke test."),
    ] = False,
    dataset: Annotated[
        Path | None,
        typer.Option(
            help="Dataset folder (default datasets/straight, or datasets/straight-quick with --quick)."
        ),
    ] = None,
    scene: Annotated[
        Path | None,
        typer.Option(help=SCENE_HELP),
    ] = None,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Regenerate a dataset folder made with another configuration.")
    ] = False,
    straight_grid: Annotated[str | None, typer.Option(metavar="NXxNY", help=STRAIGHT_GRID_HELP)] = None,
    curved_count: Annotated[int | None, typer.Option(help=CURVED_COUNT_HELP)] = None,
) -> None:
    """Generate the training dataset, train the default recipe's ELM and the paper's configuration, evaluate
    both against the inverse controller and write the paper's table (reproduction.md).

    Each stage keeps what a previous call finished (dataset shards, the models, evaluation runs).
    """
    console = Console()
    generation, on_trajectory = generation_bar(console)
    progress, on_run = run_bar(console)

    def on_stage(message: str) -> None:
        if not message.startswith("stage 1/4"):  # the generation is done
            generation.stop()
        console.print(f"[bold]{message}[/bold]", highlight=False)
        if message.startswith("stage 1/4"):
            generation.start()
        if message.startswith("stage 3/4"):
            progress.start()

    def stop_bars() -> None:
        generation.stop()
        progress.stop()

    counts = parse_grid(straight_grid, "--straight-grid")
    with exit_on_error(cleanup=stop_bars, aliases={"curved_count": "--curved-count"}):
        summary = run_reproduce(
            out,
            workers=chosen_backend(ctx, backend, address, workers),
            quick=quick,
            dataset=dataset,
            scene_toml=read_scene_file(scene) if scene is not None else None,
            overwrite=overwrite,
            on_stage=on_stage,
            on_run=on_run,
            on_trajectory=on_trajectory,
            straight_grid=counts,
            curved_count=curved_count,
        )
    stop_bars()
    for label, trained in (("default recipe", summary.model), ("paper configuration", summary.paper_model)):
        rmse = "n/a" if trained.test_rmse_mm is None else f"{trained.test_rmse_mm:.3f} mm"
        console.print(
            f"{label}: model {trained.path} ({'trained' if trained.trained else 'kept'}), test RMSE {rmse} "
            f"(paper {PAPER_TEST_RMSE_MM} mm)",
            highlight=False,
            soft_wrap=True,
        )
    print_results(console, summary.evaluation)
    console.print(summary.report.read_text(encoding="utf-8"), highlight=False, markup=False, soft_wrap=True)
    console.print(f"total {summary.wall_time_s:.1f} s; the table is in {summary.report}", highlight=False)
    if summary.evaluation.failures or summary.paper_evaluation.failures:
        raise typer.Exit(code=1)
