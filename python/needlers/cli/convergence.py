"""``needlers convergence``: the fixed cases at several mesh resolutions of a scene."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from needlers.cli._errors import exit_on_error
from needlers.cli._options import SCENE_HELP
from needlers.convergence import DEFAULT_LEVELS, Level, LevelResult, run_convergence
from needlers.runs import default_run_folder
from needlers.simulation import read_scene_file

_DEFAULT_LEVELS = ",".join(f"{factor:g}" for factor in DEFAULT_LEVELS)


def _scene_name(scene: Path | None) -> str:
    return "default" if scene is None else (scene.stem if scene.suffix == ".toml" else str(scene))


def convergence(
    scene: Annotated[Path | None, typer.Option(help=SCENE_HELP)] = None,
    levels: Annotated[
        str,
        typer.Option(
            help="Resolution factors, comma-separated (1: the scene's mesh). A uniform grid multiplies "
            "tissue.cells (rounded to even counts), a graded one divides its fine and coarse spacings; "
            "both divide interaction.coupling_spacing_m."
        ),
    ] = _DEFAULT_LEVELS,
    out: Annotated[
        Path | None, typer.Option(help="Output folder (default runs/<timestamp>-convergence-<scene>).")
    ] = None,
    quick: Annotated[
        bool,
        typer.Option(
            "--quick", help="Cheap cases: 20 mm pivot, 25 mm insertions (a smoke test, not a study)."
        ),
    ] = False,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Write into a non-empty output folder.")
    ] = False,
) -> None:
    """Run the convergence cases (pivot, lateral Jacobians, curved insertion) at each resolution level
    and write table.md, convergence.png, convergence.parquet and scene.toml."""
    console = Console()
    name = _scene_name(scene)
    folder = out if out is not None else default_run_folder(f"convergence-{name}")
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("steps"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )
    task = progress.add_task("", total=None, visible=False)

    def on_case(level: Level, case: str) -> None:
        if not progress.live.is_started:  # shown once stepping starts, so input errors print alone
            progress.start()
        progress.reset(task, total=None, description=f"{level.label} {level.mesh}: {case}", visible=True)

    def on_step(done: int, total: int) -> None:
        progress.update(task, completed=done, total=total)

    def on_level(result: LevelResult) -> None:
        walls = ", ".join(f"{case} {s:.1f} s" for case, s in result.case_wall_s.items())
        progress.console.print(
            f"{result.level.label} {result.level.mesh} ({result.level.nodes} nodes): "
            f"{result.wall_s:.1f} s ({walls}); curve {result.curve_status}",
            highlight=False,
        )

    with exit_on_error(cleanup=progress.stop):
        scene_text = read_scene_file(scene) if scene is not None else None
        try:
            summary = run_convergence(
                folder,
                scene_toml=scene_text,
                scene=name,
                levels=levels,
                quick=quick,
                overwrite=overwrite,
                on_case=on_case,
                on_step=on_step,
                on_level=on_level,
            )
        finally:
            progress.stop()
    console.print(summary.table, markup=False, highlight=False)
    console.print(f"wall time {summary.wall_time_s:.1f} s; output folder: {summary.out}", highlight=False)
