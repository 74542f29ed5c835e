"""``needlers evaluate``: inverse controller vs ELM on the straight and curved sets, beside the paper."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from needlers.cli._backend import ADDRESS_HELP, BACKEND_HELP, WORKERS_HELP, BackendName, chosen_backend
from needlers.cli._errors import exit_on_error
from needlers.cli._options import (
    ALLOW_SCENE_MISMATCH_HELP,
    CURVED_COUNT_HELP,
    MODEL_RUN_FLAGS,
    SCENE_HELP,
    STRAIGHT_GRID_HELP,
    parse_grid,
)
from needlers.cli._progress import run_bar
from needlers.errors import InvalidParameterError
from needlers.evaluate import EvaluationSummary, check_controllers
from needlers.evaluate import evaluate as run_evaluate
from needlers.paths import read_paths
from needlers.simulation import read_scene_file


def print_results(console: Console, summary: EvaluationSummary) -> None:
    """The results table as written to results.md, and where the files are."""
    # soft_wrap: printed as written (rich would break the Markdown tables' rows at the terminal width)
    text = (summary.out / "results.md").read_text(encoding="utf-8")
    console.print(text, highlight=False, markup=False, soft_wrap=True)
    console.print(
        f"{summary.simulated} runs simulated, {summary.reused} reused, {len(summary.failures)} failed "
        f"in {summary.wall_time_s:.1f} s; results in {summary.out}",
        highlight=False,
        soft_wrap=True,
    )


def evaluate(
    ctx: typer.Context,
    model: Annotated[Path, typer.Option(help="Saved ELM (<path>.npz + <path>.json).")],
    scene: Annotated[
        Path | None,
        typer.Option(help=SCENE_HELP),
    ] = None,
    workers: Annotated[int, typer.Option(help=WORKERS_HELP)] = 2,
    backend: Annotated[BackendName, typer.Option(help=BACKEND_HELP)] = "local",
    address: Annotated[str | None, typer.Option(metavar="ADDRESS", help=ADDRESS_HELP)] = None,
    out: Annotated[Path, typer.Option(help="Results folder (runs/ inside it is kept for resuming).")] = Path(
        "results"
    ),
    straight_grid: Annotated[
        str | None,
        typer.Option(
            metavar="NXxNY",
            help=STRAIGHT_GRID_HELP,
        ),
    ] = None,
    curved_count: Annotated[int | None, typer.Option(help=CURVED_COUNT_HELP)] = None,
    limit: Annotated[
        int | None, typer.Option(help="Only the first N trajectories of each set (quick runs).")
    ] = None,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Replace runs made with another scene or model.")
    ] = False,
    allow_scene_mismatch: Annotated[
        bool, typer.Option("--allow-scene-mismatch", help=ALLOW_SCENE_MISMATCH_HELP)
    ] = False,
    controllers: Annotated[
        str,
        typer.Option(
            metavar="inverse,elm", help="Controllers to run, comma-separated: inverse, elm or both."
        ),
    ] = "inverse,elm",
    paths: Annotated[
        Path | None,
        typer.Option(
            help="User paths evaluated as a third set 'paths': a CSV or Parquet file of x, y, z in mm, or a "
            "folder of them (ids in file-name order)."
        ),
    ] = None,
) -> None:
    """Simulate both controllers on every trajectory and write results.md, results.parquet and plots."""
    counts = parse_grid(straight_grid, "--straight-grid")
    names = tuple(name.strip() for name in controllers.split(",") if name.strip())
    try:
        check_controllers(names)
    except InvalidParameterError as error:
        raise typer.BadParameter(str(error), param_hint="--controllers") from error
    console = Console()
    progress, on_run = run_bar(console)
    with exit_on_error(aliases={**MODEL_RUN_FLAGS, "path": "--paths"}):
        chosen = chosen_backend(ctx, backend, address, workers)
        scene_text = read_scene_file(scene) if scene is not None else None
        path_set = read_paths(paths, scene_toml=scene_text) if paths is not None else []
        with progress:
            summary = run_evaluate(
                model,
                scene_toml=scene_text,
                workers=chosen,
                out=out,
                straight_grid=counts,
                curved_count=curved_count,
                limit=limit,
                overwrite=overwrite,
                on_run=on_run,
                scene_label=None if scene is None else str(scene),
                allow_scene_mismatch=allow_scene_mismatch,
                controllers=names,
                paths=path_set,
            )
    print_results(console, summary)
    if summary.failures:
        raise typer.Exit(code=1)
