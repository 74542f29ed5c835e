"""Help texts, flag names and option parsers shared by several commands."""

from __future__ import annotations

import re

import typer

from needlers.scenes import BUILTIN_SCENES

_GRID = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")

SCENE_HELP = (
    "Scene TOML merged over the built-in default scene, or a packaged scene's name "
    f"({', '.join(BUILTIN_SCENES)})."
)
ALLOW_SCENE_MISMATCH_HELP = (
    "Use an ELM trained on another scene than this run's (a warning instead of an error)."
)

# Library parameters of a run with a model named otherwise than their flags (errors name the flag).
MODEL_RUN_FLAGS = {"model_path": "--model", "scene_toml": "--scene"}


def parse_grid(text: str | None, option: str) -> tuple[int, int] | None:
    """An ``NXxNY`` option value as two counts >= 1 (``None`` stays ``None``); ``option`` names the flag."""
    if text is None:
        return None
    match = _GRID.match(text)
    if match is None or int(match[1]) < 1 or int(match[2]) < 1:
        raise typer.BadParameter(
            f"expected NXxNY with counts >= 1 (e.g. 15x7), got {text!r}", param_hint=option
        )
    return int(match[1]), int(match[2])


STRAIGHT_GRID_HELP = "Straight endpoint grid (default: the scene's, 15x7); curves keep the scene's pitch."
CURVED_COUNT_HELP = "Curved trajectories, even (default: the scene's, 200)."
