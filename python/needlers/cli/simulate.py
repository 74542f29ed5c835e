"""``needlers simulate``: one insertion (closed loop along a trajectory, or a scripted open-loop motion)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from needlers.cli._applies import refuse_unused
from needlers.cli._errors import exit_on_error
from needlers.cli._options import ALLOW_SCENE_MISMATCH_HELP, MODEL_RUN_FLAGS, SCENE_HELP
from needlers.paths import read_path
from needlers.runs import (
    ControllerName,
    LateralAxis,
    OpenLoopMode,
    RunSummary,
    TrajectoryKind,
    default_run_folder,
)
from needlers.runs import simulate as run_simulate
from needlers.simulation import read_scene_file


def _number(value: float | None, digits: int = 1) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def _print_summary(console: Console, summary: RunSummary) -> None:
    kind = summary.trajectory["kind"] if summary.trajectory else ""
    title = (
        f"{summary.controller} controller, {kind} trajectory"
        if summary.mode == "closed_loop"
        else f"open loop: {summary.settings.get('open_loop')}"
    )
    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    if summary.mode == "closed_loop":
        table.add_row("tip RMSE after puncture (um)", _number(summary.tip_rmse_um))
        table.add_row("final tip error (um)", _number(summary.final_error_um))
        table.add_row("max tip error after puncture (um)", _number(summary.max_error_um))
    table.add_row("steps (punctured)", f"{summary.steps} ({summary.punctured_steps})")
    table.add_row("final tip (mm)", ", ".join(f"{v:.3f}" for v in summary.final_tip_mm))
    table.add_row("median step time (ms)", _number(summary.median_step_ms, 3))
    if summary.mode == "closed_loop":
        table.add_row("median command time (ms)", _number(summary.median_command_ms, 3))
    else:
        for name, value in summary.max_forces_n.items():
            table.add_row(f"max |{name.removesuffix('_n')}| (N)", f"{value:.4f}")
    table.add_row("wall time (s)", f"{summary.wall_time_s:.1f}")
    console.print(table)
    extra = f", {summary.snapshots} snapshots" if summary.snapshots else ""
    console.print(f"run folder: {summary.out}{extra}", highlight=False)


def _unused_options(
    open_loop: OpenLoopMode | None, controller: str, trajectory: str, path: Path | None, noise_mm: float
) -> dict[str, str]:
    """The options the chosen run does not use -> why (naming the flag that decides)."""
    if open_loop is not None:
        scripted = f"to --open-loop {open_loop}: the base motion is scripted, no controller steers"
        unused = dict.fromkeys(
            ("controller", "model", "allow_scene_mismatch", "trajectory", "path", "end_mm", "amplitude_mm"),
            scripted,
        )
        unused.update(noise_mm=scripted, seed=scripted)
        if open_loop in ("push", "retract"):
            lateral = f"to --open-loop {open_loop}: it moves the base along its axis only"
            unused.update(axis=lateral, lateral_mm=lateral)
        return unused
    closed = "without --open-loop: a closed-loop run goes to the end of --end-mm"
    unused = {"depth_mm": closed, "lateral_mm": closed}
    if controller != "elm":
        unused.update(dict.fromkeys(("model", "allow_scene_mismatch"), f"to --controller {controller}"))
    if path is not None:
        whole = "with --path: the file gives the whole path"
        unused.update(dict.fromkeys(("trajectory", "end_mm", "amplitude_mm", "axis"), whole))
    elif trajectory != "curved":
        unused.update(dict.fromkeys(("amplitude_mm", "axis"), f"to --trajectory {trajectory} (no curve)"))
    if noise_mm == 0.0:
        unused["seed"] = "with --noise-mm 0 (no target noise to seed)"
    return unused


def simulate(
    ctx: typer.Context,
    controller: Annotated[
        ControllerName, typer.Option(help="inverse: the FE inverse controller; elm: a trained ELM.")
    ] = "inverse",
    model: Annotated[
        Path | None,
        typer.Option(
            help="Saved ELM (<path>.npz + <path>.json) for --controller elm "
            "(default: the package's pretrained model, trained on the default scene)."
        ),
    ] = None,
    trajectory: Annotated[
        TrajectoryKind, typer.Option(help="straight, or curved (a sine overlay).")
    ] = "straight",
    path: Annotated[
        Path | None,
        typer.Option(
            help="A user path instead of --trajectory/--end-mm/--amplitude-mm: a CSV or Parquet file of "
            "points x, y, z in mm from the entry point (0, 0, 0), joined by a cubic spline and checked "
            "against the scene's foam and needle."
        ),
    ] = None,
    end_mm: Annotated[
        tuple[float, float, float],
        typer.Option(metavar="X Y Z", help="Trajectory end point, three numbers in mm (z into the foam)."),
    ] = (0.0, 0.0, 110.0),
    amplitude_mm: Annotated[float, typer.Option(help="Sine amplitude of a curved trajectory [mm].")] = 10.0,
    axis: Annotated[
        LateralAxis, typer.Option(help="Lateral axis of the curve overlay or of the open-loop offset/pivot.")
    ] = "x",
    noise_mm: Annotated[
        float, typer.Option(help="Half-width of the uniform target noise per axis [mm].")
    ] = 0.0,
    seed: Annotated[int, typer.Option(help="Seed of the target noise.")] = 0,
    scene: Annotated[
        Path | None,
        typer.Option(help=SCENE_HELP),
    ] = None,
    out: Annotated[Path | None, typer.Option(help="Run folder (default runs/<timestamp>-<run>).")] = None,
    open_loop: Annotated[
        OpenLoopMode | None,
        typer.Option(help="Scripted base motion instead of a controller (see the README)."),
    ] = None,
    depth_mm: Annotated[float, typer.Option(help="Open loop: tip depth reached by the push [mm].")] = 30.0,
    lateral_mm: Annotated[
        float, typer.Option(help="Open loop: lateral base travel of offset (during) or pivot (after) [mm].")
    ] = 2.0,
    snapshots: Annotated[
        int,
        typer.Option(
            help="Write ParaView snapshots of step 0 and every N steps into <out>/snapshots (0: none)."
        ),
    ] = 0,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Write into a non-empty run folder.")
    ] = False,
    allow_scene_mismatch: Annotated[
        bool, typer.Option("--allow-scene-mismatch", help=ALLOW_SCENE_MISMATCH_HELP)
    ] = False,
) -> None:
    """Simulate one needle insertion and write log.parquet, scene.toml, summary.json and tip_path.png."""
    refuse_unused(ctx, _unused_options(open_loop, controller, trajectory, path, noise_mm))
    console = Console()
    kind = "path" if path is not None else trajectory
    label = f"open-{open_loop}" if open_loop is not None else f"{controller}-{kind}"
    folder = out if out is not None else default_run_folder(label)
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("steps"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )
    task = progress.add_task("simulating", total=None)

    def on_step(done: int, total: int) -> None:
        if not progress.live.is_started:  # shown once stepping starts, so input errors print alone
            progress.start()
        progress.update(task, completed=done, total=total)

    with exit_on_error(aliases=MODEL_RUN_FLAGS):
        scene_text = read_scene_file(scene) if scene is not None else None
        chosen = trajectory if path is None else read_path(path, scene_toml=scene_text)
        try:
            summary = run_simulate(
                folder,
                controller=controller,
                model_path=model,
                trajectory=chosen,
                end_mm=end_mm,
                amplitude_mm=amplitude_mm,
                axis=axis,
                noise_mm=noise_mm,
                seed=seed,
                scene_toml=scene_text,
                open_loop=open_loop,
                depth_mm=depth_mm,
                lateral_mm=lateral_mm,
                snapshots=snapshots,
                overwrite=overwrite,
                on_step=on_step,
                scene_label=None if scene is None else str(scene),
                allow_scene_mismatch=allow_scene_mismatch,
            )
        finally:
            if progress.live.is_started:  # a display never started would print an empty line
                progress.stop()
    _print_summary(console, summary)
