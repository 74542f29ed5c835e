"""Scene files shipped with the package, usable by name wherever a scene file is accepted.

``steerable``: a stiffer needle in a softer foam, in which the base steers the tip along curved
trajectories (docs/controller.md, "A scene that steers").
"""

from __future__ import annotations

from importlib import resources

BUILTIN_SCENES: tuple[str, ...] = ("steerable",)


def builtin_scene_text(name: str) -> str | None:
    """TOML text of the packaged scene ``name``, or ``None`` if there is no such scene."""
    if name not in BUILTIN_SCENES:
        return None
    return resources.files(__package__).joinpath(f"{name}.toml").read_text(encoding="utf-8")
