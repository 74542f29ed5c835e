"""``needlers generate``: simulate the training insertions and write a dataset folder."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from needlers.cli._applies import refuse_unused
from needlers.cli._backend import ADDRESS_HELP, BACKEND_HELP, WORKERS_HELP, BackendName, chosen_backend
from needlers.cli._errors import exit_on_error
from needlers.cli._options import SCENE_HELP, parse_grid
from needlers.cli._progress import generation_bar, print_generation
from needlers.dataset.randomisation import Randomisation
from needlers.dataset.schema import SCENE_PARAMETER_NAMES
from needlers.errors import InvalidParameterError
from needlers.generation import dataset_folder, default_trajectories, resolve_scene_toml
from needlers.generation import generate as run_generate
from needlers.simulation import read_scene_file

_RANGE = re.compile(r"^\s*([A-Za-z_]+)\s*=\s*([^:]+):([^:]+)$")


def _randomisation(ranges: list[str]) -> Randomisation | None:
    """``NAME=LOW:HIGH`` entries as a :class:`Randomisation` (none: ``None``)."""
    if not ranges:
        return None
    parsed: dict[str, list[float]] = {}
    for text in ranges:
        match = _RANGE.match(text)
        try:
            if match is None:
                raise ValueError
            low, high = float(match[2]), float(match[3])
        except ValueError:
            raise typer.BadParameter(
                f"expected NAME=LOW:HIGH with NAME among {list(SCENE_PARAMETER_NAMES)} "
                f"(e.g. tissue_young_pa=5000:40000), got {text!r}",
                param_hint="--randomise",
            ) from None
        if match[1] in parsed:
            raise typer.BadParameter(f"{match[1]} is given twice, in {text!r}", param_hint="--randomise")
        parsed[match[1]] = [low, high]
    try:
        return Randomisation.from_mapping(parsed, where="")
    except InvalidParameterError as error:
        raise typer.BadParameter(str(error), param_hint="--randomise") from None


def generate(
    ctx: typer.Context,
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
    workers: Annotated[int, typer.Option(help=WORKERS_HELP)] = 2,
    backend: Annotated[BackendName, typer.Option(help=BACKEND_HELP)] = "local",
    address: Annotated[str | None, typer.Option(metavar="ADDRESS", help=ADDRESS_HELP)] = None,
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
    randomise: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME=LOW:HIGH",
            help="Draw a scene parameter per trajectory from [LOW, HIGH] (repeatable; NAME among "
            f"{', '.join(SCENE_PARAMETER_NAMES)}); recorded in the shards and the manifest.",
        ),
    ] = None,
) -> None:
    """Simulate straight insertions to a grid of endpoints and store one row per control step."""
    if noise_mm == 0.0 and not randomise:
        refuse_unused(ctx, {"seed": "without target noise (--noise-mm 0) or --randomise: nothing is drawn"})
    counts = parse_grid(grid, "--grid")
    randomisation = _randomisation(randomise or [])
    with exit_on_error():
        chosen = chosen_backend(ctx, backend, address, workers)
        scene_text = read_scene_file(scene) if scene is not None else None
        trajectories = None
        if counts is not None or depth_mm is not None:
            trajectories = default_trajectories(
                resolve_scene_toml(scene_text),
                depth_m=None if depth_mm is None else depth_mm * 1e-3,
                counts=counts,
            )
        console = Console()
        progress, on_progress = generation_bar(console)
        with progress:
            summary = run_generate(
                out if out is not None else dataset_folder(name),
                trajectories=trajectories,
                noise_m=noise_mm * 1e-3,
                seed=seed,
                scene_toml=scene_text,
                workers=chosen,
                overwrite=overwrite,
                randomisation=randomisation,
                on_progress=on_progress,
            )
    print_generation(console, summary)
    if summary.failures:
        raise typer.Exit(code=1)
