"""The foam's displacement at fixed material points, interpolated with the mesh's linear shape functions.

A node-wise maximum of the displacement does not converge: next to the tip's cutting row (a point load,
see docs/physics.md) the field is singular and the nearest node comes closer to the load on every finer
mesh. Material points at a fixed distance from the needle sample the same smooth field on every mesh.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["probe_points_m", "sampled_displacements_m"]

FloatArray = np.ndarray[Any, np.dtype[np.float64]]
IntArray = np.ndarray[Any, np.dtype[np.int64]]

# Probe offsets from the insertion axis (m): in the pivot's bending plane (x) and across it (y), all
# 10 mm or more from the needle, so every level's elements interpolate a smooth field there.
_OFFSETS_M: tuple[tuple[float, float], ...] = (
    (-0.02, 0.0),
    (-0.01, 0.0),
    (0.01, 0.0),
    (0.02, 0.0),
    (0.0, -0.01),
    (0.0, 0.01),
)
_DEPTH_STEP_M = 0.01


def probe_points_m(rest_m: FloatArray) -> FloatArray:
    """Material points (rest positions, m) at the offsets above, every 10 mm from 5 mm below the top
    face, kept where they lie strictly inside the bounding box of the rest nodes ``rest_m`` (N, 3)."""
    lo, hi = rest_m.min(axis=0), rest_m.max(axis=0)
    depths = np.arange(lo[2] + 0.5 * _DEPTH_STEP_M, hi[2], _DEPTH_STEP_M)
    points = np.array([(x, y, z) for z in depths for x, y in _OFFSETS_M], dtype=np.float64).reshape(-1, 3)
    inside = np.all((points > lo) & (points < hi), axis=1)
    return points[inside]


def sampled_displacements_m(
    rest_m: FloatArray, current_m: FloatArray, tets: IntArray, points_m: FloatArray
) -> FloatArray:
    """Displacement (P, 3) (m) at ``points_m`` (P, 3), rest positions inside the mesh of nodes ``rest_m``
    (N, 3) and tetrahedra ``tets`` (M, 4), the nodes now at ``current_m``. A point on a shared face is
    given to the first element that contains it; a point outside the mesh raises ``ValueError``."""
    corners = rest_m[tets]  # (M, 4, 3)
    edges = np.transpose(corners[:, 1:, :] - corners[:, :1, :], (0, 2, 1))  # columns: x1-x0, x2-x0, x3-x0
    inverse = np.linalg.inv(edges)  # (M, 3, 3)
    displacement = current_m - rest_m
    out = np.empty_like(points_m)
    for i, p in enumerate(points_m):
        local = np.einsum("mij,mj->mi", inverse, p - corners[:, 0, :])
        weights = np.column_stack([1.0 - local.sum(axis=1), local])
        inside = np.flatnonzero(weights.min(axis=1) >= -1e-9)
        if inside.size == 0:
            raise ValueError(f"probe point {p.tolist()} m is outside the mesh")
        e = inside[0]
        out[i] = weights[e] @ displacement[tets[e]]
    return out
