"""``needlers generate``: simulate the training insertions and write a dataset folder."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from needlers.cli._errors import exit_on_error
from needlers.cli._options import SCENE_HELP, parse_grid
from needlers.dataset.generate import dataset_folder, default_trajectories, resolve_scene_toml
from needlers.dataset.generate import generate as run_generate
from needlers.simulation import read_scene_file


def generate(
    name: Annotated[
        str, typer.Argument(metavar="NAME", help="Dataset name; the folder is datasets/<name> unless --out.")
    ] = "training",
    noise_mm: Annotated[
        float, typer.Option(help="Half-width of the uniform target noise per axis, in mm.")
    ] = 0.25,
    seed: Annotated[int, typer.Option(help="Base seed; each trajectory's noise seed derives from it.")] = 0,
    scene: Annotated[
        Path | None,
        typer.Option(help=SCENE_HELP),
    ] = None,
    workers: Annotated[int, typer.Option(help="Worker processes (1 = run inline).")] = 2,
    out: Annotated[Path | None, typer.Option(help="Output folder (default datasets/<name>).")] = None,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Replace a folder made with another configuration.")
    ] = False,
    grid: Annotated[
        str | None,
        typer.Option(metavar="NXxNY", help="Endpoint grid counts (default: the scene's, 15x7)."),
    ] = None,
    depth_mm: Annotated[
        float | None, typer.Option(help="Endpoint depth in mm (default: the scene's, 110).")
    ] = None,
) -> None:
    """Simulate straight insertions to a grid of endpoints and store one row per control step."""
    counts = parse_grid(grid, "--grid")
    with exit_on_error():
        scene_text = read_scene_file(scene) if scene is not None else None
        trajectories = None
        if counts is not None or depth_mm is not None:
            trajectories = default_trajectories(
                resolve_scene_toml(scene_text),
                depth_m=None if depth_mm is None else depth_mm * 1e-3,
                counts=counts,
            )
        summary = run_generate(
            out if out is not None else dataset_folder(name),
            trajectories=trajectories,
            noise_m=noise_mm * 1e-3,
            seed=seed,
            scene_toml=scene_text,
            workers=workers,
            overwrite=overwrite,
        )
    if summary.failures:
        raise typer.Exit(code=1)
