"""Scenes shipped with the package, usable by name wherever a scene file is accepted.

They live in the core crate (``needlers-core/src/scene/packaged``), as keys over the built-in default scene:

- ``thin-needle``: a 0.5 mm needle in a 30 kPa foam, in which the base barely steers the tip beyond 80 mm
  of depth (the default scene before the paper's regime replaced it);
- ``steerable``: the default scene under its former name (no key changes it);
- ``uniform-10mm``: the default scene on the uniform 10 mm grid it had before its foam was mesh-converged
  (1 815 nodes, coupling points every 3 mm; the needle's response within 1.2 % of the default's, the foam
  10-20 mm from the needle 19 % low: ``docs/convergence/uniform-10mm``).
"""

from __future__ import annotations

from needlers import _core

__all__ = [
    "BUILTIN_SCENES",
    "PACKAGED",
    "ResolvedScene",
    "TrajectorySection",
    "builtin_scene_text",
    "resolve_scene",
]

PACKAGED: dict[str, str] = dict(_core.packaged_scenes())

# A scene merged over the default scene and validated, read without building a simulator: ``scene_toml``
# (every key), ``foam_size_m`` (x, y, z extent [m]; x, y centred on the axis, z from the top face down),
# ``dt_s``, ``insertion_speed_m_s``, ``step_limit_m`` (largest base translation per step and axis [m]),
# ``lookahead_m``, ``needle_radius_m``, ``needle_length_m``, ``coupling_spacing_m`` and ``trajectory``
# (the ``[trajectory]`` section: ``depth_m``, ``grid_x_m``, ``grid_y_m``, ``grid_counts``,
# ``target_noise_m``, ``curve_amplitude_m``, ``curved_grid_counts``).
ResolvedScene = _core.ResolvedScene
TrajectorySection = _core.TrajectorySection
BUILTIN_SCENES: tuple[str, ...] = tuple(PACKAGED)


def builtin_scene_text(name: str) -> str | None:
    """TOML text of the packaged scene ``name``, or ``None`` if there is no such scene."""
    return PACKAGED.get(name)


def resolve_scene(scene_toml: str | None = None) -> ResolvedScene:
    """``scene_toml`` (``None``: the default scene) merged over the default scene and validated; a bad
    key or value is a :class:`~needlers.errors.ConfigError` naming it."""
    return _core.resolve_scene(scene_toml)
