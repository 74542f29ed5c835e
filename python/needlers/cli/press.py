"""``needlers press``: compress a scene's foam block and compare its stiffness with the closed form."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from needlers.cli._errors import exit_on_error
from needlers.cli._options import SCENE_HELP
from needlers.press import PressMode
from needlers.press import press as run_press
from needlers.simulation import read_scene_file


def press(
    depth_mm: Annotated[float, typer.Option(help="Platen displacement into the foam [mm].")] = 1.0,
    mode: Annotated[
        PressMode,
        typer.Option(help="unconfined: lubricated platens; confined: frictionless side walls."),
    ] = "unconfined",
    corotational: Annotated[
        bool, typer.Option("--corotational", help="Solve the co-rotational (nonlinear) equilibrium.")
    ] = False,
    scene: Annotated[Path | None, typer.Option(help=SCENE_HELP)] = None,
    young_pa: Annotated[
        float | None, typer.Option(help="Young's modulus of the foam [Pa] (default: the scene's).")
    ] = None,
    poisson: Annotated[
        float | None, typer.Option(help="Poisson's ratio of the foam (default: the scene's).")
    ] = None,
) -> None:
    """Press the top face of a scene's foam (the built-in default's unless --scene) on its own mesh and
    report the reaction force and stiffness."""
    with exit_on_error(aliases={"depth_m": "--depth-mm / 1000"}):
        scene_text = read_scene_file(scene) if scene is not None else None
        result = run_press(
            mode=mode,
            depth_m=depth_mm * 1e-3,
            scene_toml=scene_text,
            corotational=corotational,
            young_pa=young_pa,
            poisson=poisson,
        )
    table = Table(title=f"Foam press ({result.mode}, {result.node_count} nodes, {result.tet_count} tets)")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_row("platen depth", f"{depth_mm:.3f} mm")
    table.add_row("reaction force", f"{result.reaction_n:.6f} N")
    table.add_row("stiffness (FE)", f"{result.stiffness_n_per_m:.4f} N/m")
    table.add_row("stiffness (analytic)", f"{result.analytic_stiffness_n_per_m:.4f} N/m")
    table.add_row("relative difference", f"{result.relative_error:.2e}")
    Console().print(table)
