"""Help texts and flag names shared by several commands."""

from __future__ import annotations

from needlers.scenes import BUILTIN_SCENES

SCENE_HELP = (
    "Scene TOML merged over the built-in default scene, or a packaged scene's name "
    f"({', '.join(BUILTIN_SCENES)})."
)
ALLOW_SCENE_MISMATCH_HELP = (
    "Use an ELM trained on another scene than this run's (a warning instead of an error)."
)

# Library parameters of a run with a model named otherwise than their flags (errors name the flag).
MODEL_RUN_FLAGS = {"model_path": "--model", "scene_toml": "--scene"}
