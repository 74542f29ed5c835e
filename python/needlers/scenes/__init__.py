"""Scenes shipped with the package, usable by name wherever a scene file is accepted.

They live in the core crate (``needlers-core/src/scene/packaged``), as keys over the built-in default scene:

- ``thin-needle``: a 0.5 mm needle in a 30 kPa foam, in which the base barely steers the tip beyond 80 mm
  of depth (the default scene before the paper's regime replaced it);
- ``steerable``: the default scene under its former name (no key changes it);
- ``converged``: the default scene on a graded 7 mm grid (3 549 nodes) on which every quantity of its mesh
  convergence study is within 2.9 % of a 10 108-node mesh (``docs/convergence/converged``).
"""

from __future__ import annotations

from needlers import _core

PACKAGED: dict[str, str] = dict(_core.packaged_scenes())
BUILTIN_SCENES: tuple[str, ...] = tuple(PACKAGED)


def builtin_scene_text(name: str) -> str | None:
    """TOML text of the packaged scene ``name``, or ``None`` if there is no such scene."""
    return PACKAGED.get(name)
