"""Reference trajectories for the needle tip: straight training lines and curved evaluation paths.

Units are SI (m, s) in the world frame: ``z`` points into the tissue, the foam's top face is ``z = 0`` and
the entry point (the remote centre of motion) is the origin.

- A straight trajectory is the segment from ``start_m`` to ``end_m``.
- A curved trajectory is a straight one plus a sine overlay along the world ``x`` or ``y`` axis,
  ``P(u) = start + u d + A sin(pi u / S) axis`` for the line parameter ``u`` in ``[0, S]`` (``d`` the unit
  direction, ``S`` the straight length), so it starts and ends on the straight line.
- A user path (kind ``"path"``) is the natural cubic spline through given points
  (:class:`needlers.splines.NaturalCubicSpline`, parameter ``u`` its chord length); :mod:`needlers.paths`
  reads them from arrays or files and checks them against a scene's foam and needle.

Positions along a trajectory are addressed by arc length ``s`` in ``[0, length_m]``; the target advances
along the path at the insertion speed and then stays at the end (:meth:`Trajectory.target_at`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import InitVar, dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from needlers import _core
from needlers._arrays import integer, real, shown, vector3
from needlers.errors import InvalidParameterError
from needlers.scenes import resolve_scene
from needlers.splines import NaturalCubicSpline

FloatArray = npt.NDArray[np.float64]
Kind = Literal["straight", "curved", "path"]
Axis = Literal["x", "y"]
Vector3 = tuple[float, float, float]

# Straight and curved trajectories are checked against a foam block when built: the one given
# (``foam_size_m``, a scene's :attr:`~needlers.scenes.ResolvedScene.foam_size_m`), else the default
# scene's; user paths against their scene (needlers.paths). run_insertion checks every trajectory
# against the scene it runs on.
DEFAULT_FOAM_SIZE_M: Vector3 = resolve_scene().foam_size_m

# Samples of the line parameter used to tabulate arc length (curved paths only); the trapezoid rule on a
# smooth integrand is accurate to ~1e-10 of the length at this resolution.
_ARC_SAMPLES = 4097
# Samples per spline segment of a user path's arc-length table (knots included): its trapezoid rule is
# accurate to ~1e-8 of a segment's length for the curvatures a needle allows (needlers.paths).
_SEGMENT_SAMPLES = 256
_MIN_LENGTH_M = 1e-9
_AXES: dict[str, int] = {"x": 0, "y": 1}
_DICT_KEYS = {"trajectory_id", "kind", "start_m", "end_m", "amplitude_m", "axis", "points_m"}
#: Most trajectories one grid (``counts``) or one call of :func:`exploration_curves` may make: 100 times
#: the 105 of the default training grid (the scene's ``trajectory.grid_counts`` has the same limit).
MAX_TRAJECTORIES: int = _core.MAX_GRID_TRAJECTORIES


def _positive(name: str, value: Any) -> float:
    number = real(name, value)
    if number <= 0.0:
        raise InvalidParameterError(f"`{name}` must be > 0, got {shown(value)}")
    return number


def _foam(foam_size_m: Sequence[float] | None) -> Vector3:
    """The foam block's extent (x, y, z) [m]: ``foam_size_m`` checked, or the default scene's."""
    if foam_size_m is None:
        return DEFAULT_FOAM_SIZE_M
    size = vector3("foam_size_m", foam_size_m)
    if min(size) <= 0.0:
        raise InvalidParameterError(f"`foam_size_m` must be three extents > 0 [m], got {size}")
    return size


def _check_inside(name: str, point: Sequence[float], foam: Vector3, *, allow_top: bool) -> None:
    x, y, z = point
    half_x, half_y, depth = 0.5 * foam[0], 0.5 * foam[1], foam[2]
    lateral_ok = abs(x) <= half_x and abs(y) <= half_y
    depth_ok = (z >= 0.0 if allow_top else z > 0.0) and z <= depth
    if not (lateral_ok and depth_ok):
        z_range = f"[0, {depth:g}]" if allow_top else f"(0, {depth:g}]"
        raise InvalidParameterError(
            f"`{name}` must lie inside the foam (x in [{-half_x:g}, {half_x:g}] m, y in [{-half_y:g}, "
            f"{half_y:g}] m, z in {z_range} m), got ({x:.6g}, {y:.6g}, {z:.6g}) m"
        )


def _trajectory_id(value: Any) -> int:
    return integer("trajectory_id", value, minimum=0)


@dataclass(frozen=True)
class Trajectory:
    """A reference path for the needle tip.

    ``start_m`` and ``end_m`` are the end points [m]; ``kind`` is ``"straight"``, ``"curved"`` or
    ``"path"``; curved paths add ``amplitude_m * sin(pi u / S)`` along ``axis`` (``"x"`` or ``"y"``); a
    user path is the spline through ``points_m`` (its first and last points are ``start_m`` and ``end_m``).
    Build them with :func:`straight`, :func:`curved` and :func:`needlers.paths.path`; the constructor
    validates every field.
    """

    start_m: Vector3
    end_m: Vector3
    kind: Kind = "straight"
    trajectory_id: int = 0
    amplitude_m: float = 0.0
    axis: Axis | None = None
    points_m: tuple[Vector3, ...] | None = None
    #: The foam block (x, y, z extent [m]) a straight or curved trajectory must stay in (``None``: the
    #: default scene's); checked when built, not stored.
    foam_size_m: InitVar[Sequence[float] | None] = None

    def __post_init__(self, foam_size_m: Sequence[float] | None) -> None:
        start = vector3("start_m", self.start_m)
        end = vector3("end_m", self.end_m)
        object.__setattr__(self, "start_m", start)
        object.__setattr__(self, "end_m", end)
        object.__setattr__(self, "trajectory_id", _trajectory_id(self.trajectory_id))
        if self.kind == "path":
            self._check_path_points()
            return
        if self.points_m is not None:
            raise InvalidParameterError(
                f"a {self.kind} trajectory takes no `points_m`, got {self.points_m!r}"
            )
        foam = _foam(foam_size_m)
        _check_inside("start_m", start, foam, allow_top=True)
        _check_inside("end_m", end, foam, allow_top=False)
        chord = math.dist(start, end)
        if chord < _MIN_LENGTH_M:
            raise InvalidParameterError(
                f"`end_m` must differ from `start_m` (a zero-length trajectory), got both {end} m"
            )
        if self.kind == "straight":
            if self.axis is not None or self.amplitude_m != 0.0:
                raise InvalidParameterError(
                    "a straight trajectory takes no `axis` or `amplitude_m`, got "
                    f"axis={self.axis!r}, amplitude_m={self.amplitude_m!r}"
                )
        elif self.kind == "curved":
            if self.axis not in _AXES:
                raise InvalidParameterError(f"`axis` must be 'x' or 'y', got {self.axis!r}")
            object.__setattr__(self, "amplitude_m", real("amplitude_m", self.amplitude_m))
            lateral = np.abs(self._line_points(np.linspace(0.0, chord, 257))[:, :2])
            half_x, half_y = 0.5 * foam[0], 0.5 * foam[1]
            if np.max(lateral[:, 0]) > half_x or np.max(lateral[:, 1]) > half_y:
                raise InvalidParameterError(
                    f"`amplitude_m` = {self.amplitude_m!r} takes the curve outside the foam "
                    f"(x in [{-half_x:g}, {half_x:g}] m, y in [{-half_y:g}, {half_y:g}] m)"
                )
        else:
            raise InvalidParameterError(f"`kind` must be 'straight', 'curved' or 'path', got {self.kind!r}")

    def check_inside_foam(self, foam_size_m: Sequence[float]) -> None:
        """Raises :class:`~needlers.errors.InvalidParameterError` when this straight or curved trajectory
        leaves the foam ``foam_size_m`` (x, y, z extent [m]); user paths are checked by
        :func:`needlers.paths.check_path`."""
        if self.kind != "path":
            Trajectory.from_dict(self.to_dict(), foam_size_m=foam_size_m)

    def _check_path_points(self) -> None:
        if self.axis is not None or self.amplitude_m != 0.0:
            raise InvalidParameterError(
                "a path takes no `axis` or `amplitude_m`, got "
                f"axis={self.axis!r}, amplitude_m={self.amplitude_m!r}"
            )
        if self.points_m is None:
            raise InvalidParameterError("a path needs its `points_m` (N >= 2 points, m)")
        try:
            points = np.asarray(self.points_m, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"`points_m` must be N >= 2 points of 3 real numbers [m], got {self.points_m!r}"
            ) from None
        if points.ndim != 2 or points.shape[0] < 2 or points.shape[1] != 3:
            raise InvalidParameterError(f"`points_m` must have shape (N >= 2, 3) [m], got {points.shape}")
        stored = tuple((float(x), float(y), float(z)) for x, y, z in points)
        object.__setattr__(self, "points_m", stored)
        if stored[0] != self.start_m or stored[-1] != self.end_m:
            raise InvalidParameterError(
                f"a path's `start_m` and `end_m` must be its first and last points, got {self.start_m} "
                f"and {self.end_m} for points from {stored[0]} to {stored[-1]}"
            )
        _ = self._spline  # validates the points (finite, consecutive ones distinct)

    @cached_property
    def _spline(self) -> NaturalCubicSpline:
        return NaturalCubicSpline(np.asarray(self.points_m, dtype=np.float64))

    @property
    def chord_length_m(self) -> float:
        """Straight-line distance from start to end [m] (``S`` of the sine overlay)."""
        return math.dist(self.start_m, self.end_m)

    @cached_property
    def _arc_table(self) -> tuple[FloatArray, FloatArray]:
        """Line parameter ``u`` samples and the arc length reached at each."""
        if self.kind == "path":
            knots = self._spline.knots
            fractions = np.linspace(0.0, 1.0, _SEGMENT_SAMPLES, endpoint=False)
            inner = (knots[:-1, None] + np.diff(knots)[:, None] * fractions[None, :]).ravel()
            u_path = np.concatenate((inner, knots[-1:]))
            speed_path = np.linalg.norm(self._spline.evaluate(u_path, 1), axis=1)
            steps = 0.5 * (speed_path[1:] + speed_path[:-1]) * np.diff(u_path)
            return u_path, np.concatenate(([0.0], np.cumsum(steps)))
        chord = self.chord_length_m
        u = np.linspace(0.0, chord, _ARC_SAMPLES if self.kind == "curved" else 2)
        if self.kind == "straight":
            return u, u.copy()
        direction = (np.asarray(self.end_m) - np.asarray(self.start_m)) / chord
        slope = self.amplitude_m * math.pi / chord * np.cos(math.pi * u / chord)
        tangent = np.tile(direction, (u.size, 1))
        tangent[:, _AXES[str(self.axis)]] += slope
        speed = np.linalg.norm(tangent, axis=1)
        arc = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))))
        return u, arc

    @property
    def point_arc_lengths_m(self) -> FloatArray:
        """Arc lengths [m] of a path's points (start and end for the other kinds)."""
        u_table, arc_table = self._arc_table
        knots = self._spline.knots if self.kind == "path" else u_table[[0, -1]]
        return np.asarray(np.interp(knots, u_table, arc_table), dtype=np.float64)

    @property
    def length_m(self) -> float:
        """Arc length of the path [m] (the chord length for a straight trajectory)."""
        return float(self._arc_table[1][-1])

    def _line_points(self, u: FloatArray) -> FloatArray:
        if self.kind == "path":
            return self._spline.evaluate(u)
        chord = self.chord_length_m
        start = np.asarray(self.start_m)
        direction = (np.asarray(self.end_m) - start) / chord
        points: FloatArray = start[None, :] + u[:, None] * direction[None, :]
        if self.kind == "curved":
            points[:, _AXES[str(self.axis)]] += self.amplitude_m * np.sin(math.pi * u / chord)
        return points

    def _parameters(self, s_m: npt.ArrayLike) -> FloatArray:
        """Line parameters ``u`` at arc lengths ``s_m``, clamped to ``[0, length_m]``."""
        s = np.atleast_1d(np.asarray(s_m, dtype=np.float64))
        if s.ndim != 1 or not np.all(np.isfinite(s)):
            raise InvalidParameterError("`s_m` must be a finite scalar or 1-D array of arc lengths [m]")
        u_table, arc_table = self._arc_table
        return np.asarray(np.interp(np.clip(s, 0.0, arc_table[-1]), arc_table, u_table), dtype=np.float64)

    def _derivatives(self, u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """First and second derivatives (N, 3) of the points with respect to the line parameter ``u``."""
        if self.kind == "path":
            return self._spline.evaluate(u, 1), self._spline.evaluate(u, 2)
        chord = self.chord_length_m
        direction = (np.asarray(self.end_m) - np.asarray(self.start_m)) / chord
        first = np.tile(direction, (u.size, 1))
        second = np.zeros((u.size, 3))
        if self.kind == "curved":
            axis, rate = _AXES[str(self.axis)], math.pi / chord
            first[:, axis] += self.amplitude_m * rate * np.cos(rate * u)
            second[:, axis] = -self.amplitude_m * rate**2 * np.sin(rate * u)
        return first, second

    def points(self, s_m: npt.ArrayLike) -> FloatArray:
        """Points (N, 3) [m] at arc lengths ``s_m`` (N,), clamped to ``[0, length_m]``."""
        return self._line_points(self._parameters(s_m))

    def directions(self, s_m: npt.ArrayLike) -> FloatArray:
        """Unit tangents (N, 3) at arc lengths ``s_m`` (N,), clamped to ``[0, length_m]``."""
        first, _ = self._derivatives(self._parameters(s_m))
        unit: FloatArray = first / np.linalg.norm(first, axis=1)[:, None]
        return unit

    def curvatures(self, s_m: npt.ArrayLike) -> FloatArray:
        """Curvature [1/m] (N,) at arc lengths ``s_m`` (N,), clamped to ``[0, length_m]``."""
        first, second = self._derivatives(self._parameters(s_m))
        speed = np.linalg.norm(first, axis=1)
        kappa: FloatArray = np.linalg.norm(np.cross(first, second), axis=1) / speed**3
        return kappa

    def point(self, s_m: float) -> FloatArray:
        """The point (3,) [m] at arc length ``s_m``, clamped to ``[0, length_m]``."""
        point: FloatArray = self.points(real("s_m", s_m))[0]
        return point

    def point_beyond(self, s_m: float) -> FloatArray:
        """The point (3,) [m] at arc length ``s_m``; past the end, straight on along the final tangent
        (the look-ahead target of the inverse controller near the end of an insertion)."""
        point: FloatArray = self.points_beyond(real("s_m", s_m))[0]
        return point

    def points_beyond(self, s_m: npt.ArrayLike) -> FloatArray:
        """Points (N, 3) [m] at arc lengths ``s_m`` (N,) >= 0 as :meth:`point_beyond`: on the path up to
        its end, straight on along the final tangent past it."""
        s = np.atleast_1d(np.asarray(s_m, dtype=np.float64))
        if s.ndim != 1 or not np.all(np.isfinite(s)):
            raise InvalidParameterError("`s_m` must be a finite scalar or 1-D array of arc lengths [m]")
        length = self.length_m
        past = s > length
        points = np.empty((s.size, 3))
        points[~past] = self.points(s[~past])
        if past.any():
            end = self.point(length)
            step = min(1e-6, 0.5 * length)
            tangent = end - self.point(length - step)
            points[past] = end + (s[past] - length)[:, None] * tangent / np.linalg.norm(tangent)
        return points

    def target_at(self, time_s: float, speed_m_s: float) -> FloatArray:
        """Target (3,) [m] at ``time_s`` >= 0 when advancing at ``speed_m_s`` > 0; stays at the end."""
        time = real("time_s", time_s)
        if time < 0.0:
            raise InvalidParameterError(f"`time_s` must be >= 0, got {time_s!r}")
        speed = _positive("speed_m_s", speed_m_s)
        return self.point(speed * time)

    def duration_s(self, speed_m_s: float) -> float:
        """Time [s] for the target to reach the end at ``speed_m_s``."""
        return self.length_m / _positive("speed_m_s", speed_m_s)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able description; :meth:`from_dict` rebuilds an equal trajectory."""
        data: dict[str, Any] = {
            "trajectory_id": self.trajectory_id,
            "kind": self.kind,
            "start_m": list(self.start_m),
            "end_m": list(self.end_m),
        }
        if self.kind == "curved":
            data["amplitude_m"] = self.amplitude_m
            data["axis"] = self.axis
        if self.points_m is not None:
            data["points_m"] = [list(point) for point in self.points_m]
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], foam_size_m: Sequence[float] | None = None) -> Trajectory:
        """Rebuild a trajectory from :meth:`to_dict` output (unknown or missing keys are refused), checked
        against the foam ``foam_size_m`` (default: the default scene's)."""
        if not isinstance(data, Mapping):
            raise InvalidParameterError(f"a trajectory description must be a mapping, got {data!r}")
        unknown = set(data) - _DICT_KEYS
        if unknown:
            raise InvalidParameterError(
                f"unknown trajectory keys {sorted(unknown)}; expected {sorted(_DICT_KEYS)}"
            )
        missing = {"trajectory_id", "kind", "start_m", "end_m"} - set(data)
        if missing:
            raise InvalidParameterError(f"trajectory description lacks keys {sorted(missing)}")
        return cls(
            start_m=data["start_m"],
            end_m=data["end_m"],
            kind=data["kind"],
            trajectory_id=data["trajectory_id"],
            amplitude_m=data.get("amplitude_m", 0.0),
            axis=data.get("axis"),
            points_m=data.get("points_m"),
            foam_size_m=foam_size_m,
        )


def straight(
    end_m: Sequence[float],
    start_m: Sequence[float] = (0.0, 0.0, 0.0),
    trajectory_id: int = 0,
    foam_size_m: Sequence[float] | None = None,
) -> Trajectory:
    """A straight trajectory from ``start_m`` (default: the entry point) to ``end_m`` [m], inside the foam
    ``foam_size_m`` (default: the default scene's)."""
    return Trajectory(
        start_m=vector3("start_m", start_m),
        end_m=vector3("end_m", end_m),
        trajectory_id=trajectory_id,
        foam_size_m=foam_size_m,
    )


def curved(
    end_m: Sequence[float],
    amplitude_m: float = 0.01,
    axis: Axis = "x",
    start_m: Sequence[float] = (0.0, 0.0, 0.0),
    trajectory_id: int = 0,
    foam_size_m: Sequence[float] | None = None,
) -> Trajectory:
    """The straight trajectory to ``end_m`` plus ``amplitude_m * sin(pi u / S)`` along ``axis``, inside the
    foam ``foam_size_m`` (default: the default scene's)."""
    return Trajectory(
        start_m=vector3("start_m", start_m),
        end_m=vector3("end_m", end_m),
        kind="curved",
        trajectory_id=trajectory_id,
        amplitude_m=amplitude_m,
        axis=axis,
        foam_size_m=foam_size_m,
    )


def _is_pair(value: Any) -> bool:
    """A tuple, list or array of two items (bytes, strings and mappings of length 2 are no pair)."""
    return isinstance(value, (tuple, list, np.ndarray)) and len(value) == 2


def _counts(name: str, value: Any) -> tuple[int, int]:
    expected = f"two integers >= 1 with a product of at most {MAX_TRAJECTORIES}"
    if not _is_pair(value):
        raise InvalidParameterError(f"`{name}` must be {expected}, got {shown(value)}")
    nx, ny = value
    for count in (nx, ny):
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise InvalidParameterError(f"`{name}` must be {expected}, got {shown(value)}")
    if int(nx) * int(ny) > MAX_TRAJECTORIES:
        raise InvalidParameterError(f"`{name}` must be {expected}, got {shown(value)}")
    return int(nx), int(ny)


def _range(name: str, value: Any) -> tuple[float, float]:
    if not _is_pair(value):
        raise InvalidParameterError(f"`{name}` must be (min, max) [m], got {shown(value)}")
    low, high = value
    low, high = real(name, low), real(name, high)
    if low > high:
        raise InvalidParameterError(f"`{name}` must have min <= max, got {value!r}")
    return low, high


def _axis_positions(low: float, high: float, count: int) -> FloatArray:
    if count == 1:
        return np.array([0.5 * (low + high)])
    return np.linspace(low, high, count)


def training_grid(
    depth_m: float = 0.11,
    x_range_m: tuple[float, float] = (-0.021, 0.021),
    y_range_m: tuple[float, float] = (-0.009, 0.009),
    counts: tuple[int, int] = (15, 7),
    foam_size_m: Sequence[float] | None = None,
) -> list[Trajectory]:
    """Straight trajectories from the entry point to a regular grid of endpoints at ``depth_m``.

    ``counts`` = (points along x, points along y); ids run 0..nx*ny-1 with x varying fastest. The default
    is the 15 x 7 grid at 3 mm pitch over x in [-21, 21] mm, y in [-9, 9] mm, 110 mm deep. Every endpoint
    must lie in the foam ``foam_size_m`` (default: the default scene's).
    """
    depth = _positive("depth_m", depth_m)
    nx, ny = _counts("counts", counts)
    xs = _axis_positions(*_range("x_range_m", x_range_m), nx)
    ys = _axis_positions(*_range("y_range_m", y_range_m), ny)
    return [
        straight((float(x), float(y), depth), trajectory_id=iy * nx + ix, foam_size_m=foam_size_m)
        for iy, y in enumerate(ys)
        for ix, x in enumerate(xs)
    ]


def _offset_positions(low: float, high: float, training_count: int, count: int) -> FloatArray:
    """``count`` positions at the training pitch, centred on the training grid, half a pitch off it."""
    if training_count < 2:
        raise InvalidParameterError(
            f"the training grid needs >= 2 points per axis to define a pitch, got {training_count}"
        )
    pitch = (high - low) / (training_count - 1)
    centre_index = 0.5 * (training_count - 1)
    first_index = math.floor(centre_index - 0.5 * (count - 1)) + 0.5
    return np.asarray(low + pitch * (first_index + np.arange(count)), dtype=np.float64)


def curved_set(
    depth_m: float = 0.11,
    x_range_m: tuple[float, float] = (-0.021, 0.021),
    y_range_m: tuple[float, float] = (-0.009, 0.009),
    training_counts: tuple[int, int] = (15, 7),
    counts: tuple[int, int] = (10, 10),
    amplitude_m: float = 0.01,
    foam_size_m: Sequence[float] | None = None,
) -> list[Trajectory]:
    """Curved evaluation trajectories with endpoints off the training grid, inside the foam ``foam_size_m``
    (default: the default scene's).

    Endpoints form a ``counts`` grid at the training pitch, centred on the training grid and offset from
    it by half a pitch along x and y (so none is a training endpoint). Ids 0..n-1 carry the sine along
    x, ids n..2n-1 the same endpoints with the sine along y (n = 100 by default).
    """
    depth = _positive("depth_m", depth_m)
    tx, ty = _counts("training_counts", training_counts)
    nx, ny = _counts("counts", counts)
    xs = _offset_positions(*_range("x_range_m", x_range_m), tx, nx)
    ys = _offset_positions(*_range("y_range_m", y_range_m), ty, ny)
    endpoints = [(float(x), float(y), depth) for y in ys for x in xs]
    axes: tuple[Axis, Axis] = ("x", "y")
    return [
        curved(
            end,
            amplitude_m=amplitude_m,
            axis=axis,
            trajectory_id=a * len(endpoints) + i,
            foam_size_m=foam_size_m,
        )
        for a, axis in enumerate(axes)
        for i, end in enumerate(endpoints)
    ]


# Ids of exploration curves start here, clear of every dataset's and evaluation set's ids.
EXPLORATION_ID_BASE = 1_000_000


def exploration_curves(
    count: int, seed: int, around: Sequence[Trajectory], foam_size_m: Sequence[float] | None = None
) -> list[Trajectory]:
    """``count`` random curved trajectories for data aggregation around the straight lines ``around``.

    Endpoints are uniform over the square that circumscribes the endpoints of ``around`` (same centre,
    side = their larger lateral extent), at their deepest endpoint's depth ``D``; the sine runs along x
    or y (equally likely) with an amplitude uniform in [0.036 D, 0.11 D] (4-12 mm at 110 mm) and a random
    sign. They differ from the evaluation curves (a fixed grid of endpoints, one sign, one amplitude) by
    construction. Ids run from :data:`EXPLORATION_ID_BASE`; ``seed`` fixes the set.
    """
    count = integer("count", count, minimum=0, maximum=MAX_TRAJECTORIES)
    seed = integer("seed", seed, minimum=0)
    if count and not around:
        raise InvalidParameterError("exploration curves need the straight trajectories they surround")
    curves: list[Trajectory] = []
    if not count:
        return curves
    ends = np.array([t.end_m for t in around])
    low, high = ends[:, :2].min(axis=0), ends[:, :2].max(axis=0)
    centre, half_width = 0.5 * (low + high), 0.5 * float(np.max(high - low))
    depth = float(ends[:, 2].max())
    rng = np.random.default_rng(seed)
    for i in range(int(count)):
        x, y = centre + rng.uniform(-half_width, half_width, size=2)
        sign = 1.0 if rng.random() < 0.5 else -1.0
        amplitude = sign * depth * float(rng.uniform(0.036, 0.11))
        axis: Axis = "x" if rng.random() < 0.5 else "y"
        end = (float(x), float(y), depth)
        curves.append(
            curved(
                end,
                amplitude_m=amplitude,
                axis=axis,
                trajectory_id=EXPLORATION_ID_BASE + i,
                foam_size_m=foam_size_m,
            )
        )
    return curves


__all__ = [
    "EXPLORATION_ID_BASE",
    "MAX_TRAJECTORIES",
    "Trajectory",
    "curved",
    "curved_set",
    "exploration_curves",
    "straight",
    "training_grid",
]
