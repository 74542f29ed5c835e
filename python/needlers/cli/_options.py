"""Help texts shared by several commands."""

from __future__ import annotations

SCENE_HELP = "Scene TOML merged over the built-in default scene, or a packaged scene's name (steerable)."
