"""The paths an environment samples at reset.

A path source is one of these or a sequence of them, concatenated in order:

- ``"straight"``: the scene's straight training grid (``[trajectory] grid_counts`` endpoints at ``depth_m``);
- ``"curved"``: the scene's curved evaluation set (half a pitch off that grid, sine along x or y);
- a :class:`~pathlib.Path` to a user path file or a folder of them (:func:`needlers.paths.read_paths`:
  CSV or Parquet, x, y, z in mm);
- a :class:`~needlers.trajectories.Trajectory` of any kind (straight, curved or a user path,
  :func:`needlers.paths.path`).

The sets come from :func:`needlers.evaluate.evaluation_sets`, so the environment samples the very paths
``needlers evaluate`` scores; user paths are checked against the scene (:func:`needlers.paths.check_path`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from needlers.errors import InvalidParameterError
from needlers.evaluate import evaluation_sets
from needlers.paths import PathLimits, check_path, read_paths
from needlers.trajectories import Trajectory

__all__ = ["PATH_SETS", "PathSource", "resolve_paths"]

PATH_SETS: tuple[str, ...] = ("straight", "curved")
PathItem = str | Path | Trajectory
PathSource = PathItem | Sequence[PathItem]


def _expand(item: object, scene_toml: str, limits: PathLimits) -> list[Trajectory]:
    if isinstance(item, Trajectory):
        if item.kind == "path":
            check_path(item, limits, name="`paths` entry")
        return [item]
    if isinstance(item, Path):
        return read_paths(item, scene_toml=scene_toml)
    if isinstance(item, str):
        if item not in PATH_SETS:
            raise InvalidParameterError(
                f"`paths`: unknown path set {item!r}; expected one of {list(PATH_SETS)}, a pathlib.Path to "
                "path files or Trajectory objects"
            )
        return list(evaluation_sets(scene_toml)[item])
    raise InvalidParameterError(
        f"`paths` must hold set names {list(PATH_SETS)}, pathlib.Path objects or Trajectory objects, got "
        f"{item!r}"
    )


def resolve_paths(source: PathSource, scene_toml: str) -> tuple[Trajectory, ...]:
    """The paths of ``source`` (see the module notes) on the resolved scene ``scene_toml``, in order."""
    items: Sequence[object] = [source] if isinstance(source, (str, Path, Trajectory)) else source
    limits = PathLimits.from_scene(scene_toml)
    paths = [path for item in items for path in _expand(item, scene_toml, limits)]
    if not paths:
        raise InvalidParameterError(f"`paths` must name at least one path, got {source!r}")
    return tuple(paths)
