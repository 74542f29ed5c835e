"""User paths: trajectories through given points, read from arrays or files and checked against a scene.

A path is a :class:`~needlers.trajectories.Trajectory` of kind ``"path"``: the natural cubic spline through
its points (:mod:`needlers.splines`), addressed by arc length like every trajectory, so the closed loop,
``needlers simulate --path``, ``needlers evaluate --paths`` and the Gymnasium environment run it as they run
a straight or curved one.

- :func:`path` builds one from points in m (the API's units); it must start at the entry point, the origin
  (the remote centre of motion, where the needle enters the foam).
- :func:`read_path` reads points in mm from a CSV or Parquet file with columns ``x``, ``y``, ``z`` (or
  ``x_mm``, ``y_mm``, ``z_mm``), one row per point in path order, and checks the path against a scene.
- :func:`read_paths` reads a file or every ``*.csv`` / ``*.parquet`` file of a folder (sorted by name, ids
  0, 1, ...), a path set.
- :func:`check_path` checks a path against :class:`PathLimits` from a scene: it must stay inside the foam
  block (``[tissue] size_m``: ``|x| <= size_x / 2``, ``|y| <= size_y / 2``, ``0 <= z <= size_z``), go
  deeper all along (``dz/ds > 0``: the needle only advances into the foam), and bend no more sharply than
  the needle can follow elastically.

The curvature bound: the shaft lies in the channel the tip cuts, so the needle bends at least as sharply as
its path, and the bending strain at its outer wall is ``radius * curvature``. Keeping it below
``max_bending_strain`` (default 1 %, about the elastic limit of a hardened stainless-steel needle: a yield
stress near 2 GPa over a Young's modulus of 200 GPa) bounds the curvature by ``max_bending_strain /
[needle] radius_m``: 10 1/m (radius of curvature >= 100 mm) for the default 1 mm needle, 20 1/m for the
0.5 mm ``thin-needle``. The evaluation curves of the default scene peak at 8.2 1/m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import polars as pl

from needlers._arrays import FloatArray, holds_bools, shown
from needlers.errors import InvalidParameterError
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator
from needlers.trajectories import Trajectory

__all__ = [
    "DEFAULT_MAX_BENDING_STRAIN",
    "MAX_PATH_POINTS",
    "PATH_SUFFIXES",
    "PathLimits",
    "check_path",
    "path",
    "read_path",
    "read_path_points_mm",
    "read_paths",
]

DEFAULT_MAX_BENDING_STRAIN = 0.01
PATH_SUFFIXES: tuple[str, ...] = (".csv", ".parquet")
# Most points of a path: a point every 0.1 mm over 1 m; its arc-length table has 256 samples per segment.
MAX_PATH_POINTS = 10_000
# How far the first point may sit from the entry point (m): files written in mm round to 1 um at best.
ENTRY_TOLERANCE_M = 1e-6
# Spacing of the samples at which a path is checked (m), besides its points; a needle's curvature cannot
# change much over a quarter of a millimetre of path.
_CHECK_SPACING_M = 2.5e-4
_MM = 1e3
_COLUMN_SETS: tuple[tuple[str, str, str], ...] = (("x", "y", "z"), ("x_mm", "y_mm", "z_mm"))


@dataclass(frozen=True)
class PathLimits:
    """What a scene allows a path: the foam block's half-widths and depth [m], and the largest curvature
    [1/m] of the needle, ``max_bending_strain / needle_radius_m`` (see the module notes)."""

    half_width_x_m: float
    half_width_y_m: float
    depth_m: float
    needle_radius_m: float
    max_bending_strain: float = DEFAULT_MAX_BENDING_STRAIN

    @property
    def max_curvature_1_m(self) -> float:
        return self.max_bending_strain / self.needle_radius_m

    @classmethod
    def from_scene(
        cls, scene: str | Simulator | None = None, max_bending_strain: float = DEFAULT_MAX_BENDING_STRAIN
    ) -> PathLimits:
        """The limits of a scene: a TOML text over the default scene (``None``: the default scene) or a
        :class:`~needlers.simulation.Simulator` built from one."""
        strain = float(max_bending_strain)
        if not (math.isfinite(strain) and 0.0 < strain < 1.0):
            raise InvalidParameterError(
                f"`max_bending_strain` must be in (0, 1) (a strain, 0.01 = 1 %), got {max_bending_strain!r}"
            )
        resolved = scene.scene if isinstance(scene, Simulator) else resolve_scene(scene)
        size_x, size_y, size_z = resolved.foam_size_m
        return cls(0.5 * size_x, 0.5 * size_y, size_z, resolved.needle_radius_m, strain)


def path(points_m: npt.ArrayLike, *, trajectory_id: int = 0, name: str = "`points_m`") -> Trajectory:
    """The path through ``points_m`` (2 <= N <= :data:`MAX_PATH_POINTS`, 3) [m], from the entry point (the
    origin) on; consecutive points must differ. Not yet checked against a scene: :func:`check_path` does
    that. ``name`` is what error messages call the points."""
    try:
        raw = np.asarray(points_m)
    except (TypeError, ValueError):
        raw = np.asarray(None)
    if holds_bools(points_m) or raw.dtype.kind not in "iuf":  # strings, complex, bools are not coerced
        raise InvalidParameterError(
            f"{name} must be N >= 2 points of x, y, z [m] (real numbers), got {shown(points_m)}"
        )
    points = raw.astype(np.float64)
    if points.ndim != 2 or not 2 <= points.shape[0] <= MAX_PATH_POINTS or points.shape[1] != 3:
        raise InvalidParameterError(
            f"{name} must have shape (N, 3) [m] with 2 <= N <= {MAX_PATH_POINTS}, got {points.shape}"
        )
    bad = np.flatnonzero(~np.all(np.isfinite(points), axis=1))
    if bad.size:
        raise InvalidParameterError(
            f"{name} must be finite; point {int(bad[0])} is {tuple(float(v) for v in points[bad[0]])}"
        )
    if float(np.linalg.norm(points[0])) > ENTRY_TOLERANCE_M:
        first = tuple(round(float(v) * _MM, 6) for v in points[0])
        raise InvalidParameterError(
            f"{name} must start at the entry point (0, 0, 0) mm, where the needle enters the foam "
            f"(the remote centre of motion), got a first point at {first} mm"
        )
    points[0] = 0.0
    spacing = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if np.any(spacing <= 0.0):
        i = int(np.argmin(spacing))
        raise InvalidParameterError(
            f"{name}: points {i} and {i + 1} coincide at {tuple(float(v) for v in points[i])} m; "
            "consecutive points must differ"
        )
    rows = tuple((float(x), float(y), float(z)) for x, y, z in points)
    return Trajectory(
        start_m=rows[0], end_m=rows[-1], kind="path", trajectory_id=trajectory_id, points_m=rows
    )


def _check_samples(trajectory: Trajectory) -> FloatArray:
    """Arc lengths [m] at which a path is checked: a fine even spacing and the points themselves."""
    length = trajectory.length_m
    even = np.linspace(0.0, length, max(2, math.ceil(length / _CHECK_SPACING_M) + 1))
    return np.unique(np.concatenate((even, trajectory.point_arc_lengths_m)))


def _mm(point: FloatArray) -> str:
    return "(" + ", ".join(f"{v * _MM:.3f}" for v in point) + ") mm"


def check_path(trajectory: Trajectory, limits: PathLimits, *, name: str = "`path`") -> None:
    """Refuses (:class:`~needlers.errors.InvalidParameterError`, naming ``name``) a path that leaves the
    foam, turns back up or bends more sharply than ``limits`` allow (see the module notes)."""
    s = _check_samples(trajectory)
    points = trajectory.points(s)
    half = np.array([limits.half_width_x_m, limits.half_width_y_m])
    outside = np.flatnonzero(
        np.any(np.abs(points[:, :2]) > half + 1e-12, axis=1)
        | (points[:, 2] < -1e-12)
        | (points[:, 2] > limits.depth_m + 1e-12)
    )
    if outside.size:
        i = int(outside[0])
        raise InvalidParameterError(
            f"{name} leaves the foam at s = {s[i] * _MM:.2f} mm, point {_mm(points[i])}; the scene's foam is "
            f"x in [-{limits.half_width_x_m * _MM:g}, {limits.half_width_x_m * _MM:g}] mm, "
            f"y in [-{limits.half_width_y_m * _MM:g}, {limits.half_width_y_m * _MM:g}] mm, "
            f"z in [0, {limits.depth_m * _MM:g}] mm ([tissue] size_m)"
        )
    rising = np.flatnonzero(trajectory.directions(s)[:, 2] <= 0.0)
    if rising.size:
        i = int(rising[0])
        raise InvalidParameterError(
            f"{name} must go deeper all along (the needle only advances into the foam), but its depth "
            f"stops increasing at s = {s[i] * _MM:.2f} mm, point {_mm(points[i])}"
        )
    curvature = trajectory.curvatures(s)
    i = int(np.argmax(curvature))
    if curvature[i] > limits.max_curvature_1_m:
        raise InvalidParameterError(
            f"{name} bends too sharply for the needle: curvature {curvature[i]:.3g} 1/m (radius "
            f"{_MM / curvature[i]:.1f} mm) at s = {s[i] * _MM:.2f} mm, point {_mm(points[i])}; expected at "
            "most "
            f"{limits.max_curvature_1_m:.3g} 1/m (radius >= {_MM / limits.max_curvature_1_m:.1f} mm), "
            f"max_bending_strain {limits.max_bending_strain:g} / needle radius "
            f"{limits.needle_radius_m * _MM:g} mm; spread the points or smooth the bend"
        )


def read_path_points_mm(file: str | Path) -> FloatArray:
    """The points (N, 3) [mm] of a CSV or Parquet path file (see the module notes)."""
    source = Path(file)
    label = f"`path` file {str(source)!r}"
    if source.suffix.lower() not in PATH_SUFFIXES:
        raise InvalidParameterError(
            f"{label} must be a {' or '.join(PATH_SUFFIXES)} file of x, y, z in mm, "
            f"got suffix {source.suffix!r}"
        )
    if not source.is_file():
        raise InvalidParameterError(f"{label} does not exist or is not a file")
    try:
        frame = pl.read_csv(source) if source.suffix.lower() == ".csv" else pl.read_parquet(source)
    except Exception as error:  # polars' parse errors have no common base; the message says what failed
        raise InvalidParameterError(f"{label} cannot be read: {error}") from None
    columns = next((c for c in _COLUMN_SETS if set(c) <= set(frame.columns)), None)
    if columns is None:
        expected = " or ".join(", ".join(c) for c in _COLUMN_SETS)
        raise InvalidParameterError(f"{label} must have columns {expected} (mm), got {frame.columns}")
    kinds = {c: str(frame.schema[c]) for c in columns}
    # Booleans cast to 0/1 and text may parse: only integer and float columns are coordinates.
    if not all(frame.schema[c].is_numeric() for c in columns):
        raise InvalidParameterError(f"{label}: columns {list(columns)} must be numbers (mm), got {kinds}")
    points = frame.select(pl.col(c).cast(pl.Float64) for c in columns).to_numpy()
    bad = np.flatnonzero(~np.all(np.isfinite(points), axis=1))
    if bad.size:
        raise InvalidParameterError(
            f"{label}: row {int(bad[0])} is not a finite point: {tuple(float(v) for v in points[bad[0]])}"
        )
    result: FloatArray = np.ascontiguousarray(points, dtype=np.float64)
    return result


def read_path(
    file: str | Path,
    *,
    scene_toml: str | None = None,
    trajectory_id: int = 0,
    max_bending_strain: float = DEFAULT_MAX_BENDING_STRAIN,
) -> Trajectory:
    """The path of a CSV or Parquet file of points in mm, checked against the scene (``None``: default)."""
    return _read_checked(file, PathLimits.from_scene(scene_toml, max_bending_strain), trajectory_id)


def _read_checked(file: str | Path, limits: PathLimits, trajectory_id: int) -> Trajectory:
    label = f"`path` file {str(file)!r}"
    points_m = read_path_points_mm(file) / _MM
    trajectory = path(points_m, trajectory_id=trajectory_id, name=f"the points of {label}")
    check_path(trajectory, limits, name=label)
    return trajectory


def read_paths(
    source: str | Path,
    *,
    scene_toml: str | None = None,
    max_bending_strain: float = DEFAULT_MAX_BENDING_STRAIN,
) -> list[Trajectory]:
    """A path set: the path of a file, or of every CSV / Parquet file of a folder in name order (ids 0, 1,
    ...), each checked against the scene."""
    folder = Path(source)
    files: Sequence[Path] = (
        sorted(f for f in folder.iterdir() if f.is_file() and f.suffix.lower() in PATH_SUFFIXES)
        if folder.is_dir()
        else [folder]
    )
    if not files:
        raise InvalidParameterError(
            f"`paths` folder {str(folder)!r} holds no {' or '.join(PATH_SUFFIXES)} path files"
        )
    limits = PathLimits.from_scene(scene_toml, max_bending_strain)
    return [_read_checked(file, limits, i) for i, file in enumerate(files)]
