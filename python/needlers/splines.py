"""A natural cubic spline through 3-D points, for user-defined needle paths.

The spline is parameterised by the cumulative chord length ``u`` of its points (``u_0 = 0``,
``u_{i+1} = u_i + |P_{i+1} - P_i|``), which is close to arc length and keeps unevenly spaced points from
overshooting as a uniform parameter would. Between the knots each coordinate is a cubic; the curve passes
through every point, is twice continuously differentiable, and has zero second derivative at both ends
("natural"), so it leaves its first point and reaches its last one without bending. Exact arc length and
arc-length parameterisation are built on top of it by :class:`needlers.trajectories.Trajectory`.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from needlers.errors import InvalidParameterError

__all__ = ["NaturalCubicSpline"]

FloatArray = npt.NDArray[np.float64]


def _second_derivatives(knots: FloatArray, points: FloatArray) -> FloatArray:
    """Second derivatives ``M`` (N, 3) at the knots: the tridiagonal continuity system of the natural
    spline, ``h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (slope_i - slope_{i-1})`` with
    ``M_0 = M_{N-1} = 0``, solved by forward elimination and back substitution (Thomas)."""
    count = len(points)
    moments = np.zeros_like(points)
    if count < 3:
        return moments
    h = np.diff(knots)
    slopes = np.diff(points, axis=0) / h[:, None]
    lower, upper = h[:-1], h[1:]
    diagonal = 2.0 * (lower + upper)
    rhs = 6.0 * np.diff(slopes, axis=0)
    inner = count - 2
    for i in range(1, inner):  # diagonally dominant: no pivoting needed
        factor = lower[i] / diagonal[i - 1]
        diagonal[i] -= factor * upper[i - 1]
        rhs[i] -= factor * rhs[i - 1]
    solution = np.empty_like(rhs)
    solution[-1] = rhs[-1] / diagonal[-1]
    for i in range(inner - 2, -1, -1):
        solution[i] = (rhs[i] - upper[i] * solution[i + 1]) / diagonal[i]
    moments[1:-1] = solution
    return moments


class NaturalCubicSpline:
    """The natural cubic spline through ``points`` (N >= 2, consecutive points distinct), in the units of the
    points; two points give their segment."""

    def __init__(self, points: npt.ArrayLike) -> None:
        array = np.asarray(points, dtype=np.float64)
        if array.ndim != 2 or array.shape[0] < 2 or array.shape[1] != 3:
            raise InvalidParameterError(f"`points` must have shape (N >= 2, 3), got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise InvalidParameterError("`points` must be finite")
        spacing = np.linalg.norm(np.diff(array, axis=0), axis=1)
        if np.any(spacing <= 0.0):
            i = int(np.argmin(spacing))
            raise InvalidParameterError(f"`points` {i} and {i + 1} coincide; consecutive points must differ")
        self.points: FloatArray = array
        self.knots: FloatArray = np.concatenate(([0.0], np.cumsum(spacing)))
        self.moments: FloatArray = _second_derivatives(self.knots, array)

    @property
    def parameter_length(self) -> float:
        """The last knot: the chord length of the polygon through the points."""
        return float(self.knots[-1])

    def evaluate(self, u: npt.ArrayLike, derivative: int = 0) -> FloatArray:
        """Position (``derivative`` 0), first or second derivative with respect to ``u`` (1, 2), shape
        (len(u), 3), at parameters ``u`` clamped to ``[0, parameter_length]``."""
        if derivative not in (0, 1, 2):
            raise InvalidParameterError(f"`derivative` must be 0, 1 or 2, got {derivative!r}")
        values = np.clip(np.atleast_1d(np.asarray(u, dtype=np.float64)), 0.0, self.knots[-1])
        segment = np.clip(np.searchsorted(self.knots, values, side="right") - 1, 0, len(self.knots) - 2)
        left, right = self.knots[segment], self.knots[segment + 1]
        h = (right - left)[:, None]
        a, b = (right[:, None] - values[:, None]), (values[:, None] - left[:, None])
        m0, m1 = self.moments[segment], self.moments[segment + 1]
        p0, p1 = self.points[segment], self.points[segment + 1]
        if derivative == 2:
            second: FloatArray = (m0 * a + m1 * b) / h
            return second
        c0, c1 = p0 / h - m0 * h / 6.0, p1 / h - m1 * h / 6.0
        if derivative == 1:
            first: FloatArray = (-m0 * a**2 + m1 * b**2) / (2.0 * h) - c0 + c1
            return first
        position: FloatArray = (m0 * a**3 + m1 * b**3) / (6.0 * h) + c0 * a + c1 * b
        return position
