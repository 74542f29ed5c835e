"""The needle: co-rotational Timoshenko beams clamped to a robot-driven base (native ``needlers._core``).

Units are SI: positions in m, forces in N, moments in N m, moduli in Pa, time in s, world frame (``z`` points
into the tissue). Node 0 is the base, whose pose is prescribed; the tip is the last node. At rest the needle
is straight along its base's ``+z`` axis. Orientations are unit quaternions ``(w, x, y, z)`` taking the
material frame to the world frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from needlers import _core
from needlers._arrays import MAX_SOLVER_ITERATIONS, FloatArray, float_array, integer, positive, real, vector3
from needlers.errors import InvalidParameterError

#: Accepted deviation of a quaternion's norm from 1 and of ``R^T R`` from the identity (matches the core).
UNIT_TOLERANCE = 1e-9

_IDENTITY = (1.0, 0.0, 0.0, 0.0)


def rotation_wxyz(name: str, value: Any) -> tuple[float, float, float, float]:
    """Return a unit quaternion ``(w, x, y, z)`` from a quaternion (4,) or a rotation matrix (3, 3).

    ``None`` is the identity. A quaternion must have unit norm within 1e-9 (it is then renormalised); a
    matrix must be orthonormal within 1e-9 with determinant +1.
    """
    if value is None:
        return _IDENTITY
    try:
        shape: tuple[int, ...] | None = np.shape(value)
    except ValueError:  # ragged nested lists
        shape = None
    if shape == (4,):
        q = float_array(name, value, (4,))
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > UNIT_TOLERANCE:
            raise InvalidParameterError(
                f"`{name}` must be a unit quaternion (w, x, y, z) with norm within 1e-9 of 1, "
                f"got {q.tolist()} (norm {norm})"
            )
        w, x, y, z = _core.quaternion_from_wxyz(q.tolist())
    elif shape == (3, 3):
        r = float_array(name, value, (3, 3))
        orthogonality = float(np.abs(r.T @ r - np.eye(3)).max())
        det = float(np.linalg.det(r))
        if orthogonality > UNIT_TOLERANCE or det <= 0.0:
            raise InvalidParameterError(
                f"`{name}` must be a rotation matrix (orthonormal within 1e-9, determinant +1), "
                f"got max |R^T R - I| = {orthogonality:.3g} and det = {det:.6g}"
            )
        w, x, y, z = _core.quaternion_from_matrix(r.tolist())
    else:
        raise InvalidParameterError(
            f"`{name}` must be a unit quaternion (w, x, y, z) of shape (4,) or a rotation matrix of "
            f"shape (3, 3), got {shape if shape is not None else 'a ragged sequence'}"
        )
    return (w, x, y, z)


def rcm_orientation(base_position_m: npt.ArrayLike, rcm_point_m: npt.ArrayLike) -> FloatArray:
    """Base orientation ``(w, x, y, z)`` whose shaft (rest axis ``+z``) points from the base at the RCM point.

    The rotation is the minimal one (no roll about the shaft). The base must be at least 1e-12 m away from
    the RCM point.
    """
    q = _core.rcm_orientation(
        vector3("base_position_m", base_position_m), vector3("rcm_point_m", rcm_point_m)
    )
    return np.asarray(q, dtype=np.float64)


@dataclass(frozen=True)
class StaticStats:
    """Convergence of the last static solve: Newton iterations, load steps and residual norm."""

    iterations: int
    load_steps: int
    residual: float


class Needle:
    """A flexible needle of ``elements`` co-rotational Timoshenko beams, base clamped to the robot.

    Geometry and material: length [m], outer and inner radius [m] (``inner_radius_m = 0`` is a solid rod),
    Young's modulus [Pa], Poisson's ratio in (-1, 0.5), density [kg/m^3], 1 to 10 000 ``elements``
    (``needlers._core.MAX_NEEDLE_ELEMENTS``). Damping is
    ``C = rayleigh_mass M + rayleigh_stiffness K``. Invalid values raise
    :class:`~needlers.errors.InvalidParameterError` naming the parameter. Heavy calls release the GIL.
    """

    def __init__(
        self,
        *,
        length_m: float,
        radius_m: float,
        young_pa: float,
        poisson: float,
        elements: int,
        inner_radius_m: float = 0.0,
        density_kg_m3: float = 7850.0,
        rayleigh_mass: float = 0.0,
        rayleigh_stiffness: float = 0.0,
    ) -> None:
        self._elements = integer("elements", elements, minimum=1, maximum=_core.MAX_NEEDLE_ELEMENTS)
        # Ranges (length > 0, inner < outer radius, -1 < poisson < 0.5, ...) are checked by the core,
        # whose messages name the parameter, the value and the valid range.
        self._core = _core.Needle(
            length_m=real("length_m", length_m),
            radius_m=real("radius_m", radius_m),
            young_pa=real("young_pa", young_pa),
            poisson=real("poisson", poisson),
            elements=self._elements,
            inner_radius_m=real("inner_radius_m", inner_radius_m),
            density_kg_m3=real("density_kg_m3", density_kg_m3),
            rayleigh_mass=real("rayleigh_mass", rayleigh_mass),
            rayleigh_stiffness=real("rayleigh_stiffness", rayleigh_stiffness),
        )
        self._last_static: StaticStats | None = None

    @property
    def elements(self) -> int:
        return self._elements

    @property
    def node_count(self) -> int:
        """Number of nodes, ``elements + 1``."""
        return self._elements + 1

    def set_base_pose(self, position_m: npt.ArrayLike, rotation: Any) -> None:
        """Prescribe the base pose: position (3,) [m] and rotation (quaternion (4,) wxyz or matrix (3, 3)).

        The other nodes keep their state; the new pose acts at the next :meth:`step` or static solve.
        The rotation is required: ``None`` is refused (pass ``(1, 0, 0, 0)`` for the identity).
        """
        if rotation is None:
            raise InvalidParameterError(
                "`rotation` must be a unit quaternion (w, x, y, z) or a rotation matrix, got None"
            )
        self._core.set_base_pose(vector3("position_m", position_m), rotation_wxyz("rotation", rotation))

    def solve_static(
        self,
        tip_force_n: npt.ArrayLike,
        *,
        base_position_m: npt.ArrayLike = (0.0, 0.0, 0.0),
        base_rotation: Any = None,
        max_iter: int = 50,
        tol: float = 1e-10,
    ) -> FloatArray:
        """Static equilibrium under a fixed-direction tip force (3,) [N]; returns node positions (N, 3) [m].

        The base is placed at ``base_position_m`` with ``base_rotation`` (unit quaternion ``(w, x, y, z)``
        or 3x3 rotation matrix; ``None`` = identity) and the solve starts from the straight needle on that
        base, so the result does not depend on earlier calls. Newton iterations with load stepping, at most
        ``max_iter`` per load level, tolerance ``tol`` relative to ``max(|P|, E I / L^2)``. The needle keeps
        the solution as its state (velocities zero); :attr:`last_static` holds the convergence data.
        """
        force = vector3("tip_force_n", tip_force_n)
        self._core.set_base_pose(
            vector3("base_position_m", base_position_m), rotation_wxyz("base_rotation", base_rotation)
        )
        self._core.reset_to_base()
        positions, iterations, load_steps, residual = self._core.solve_static_tip(
            force,
            max_iter=integer("max_iter", max_iter, minimum=1, maximum=MAX_SOLVER_ITERATIONS),
            tol=positive("tol", tol),
        )
        self._last_static = StaticStats(iterations, load_steps, residual)
        return positions

    @property
    def last_static(self) -> StaticStats | None:
        """Convergence data of the last :meth:`solve_static`, ``None`` before the first."""
        return self._last_static

    def step(self, dt_s: float, tip_force_n: npt.ArrayLike | None = None) -> None:
        """Advance one backward-Euler step of ``dt_s`` [s] under a tip force (3,) [N] (default none).

        The base pose is the current one (see :meth:`set_base_pose`).
        """
        force = (0.0, 0.0, 0.0) if tip_force_n is None else vector3("tip_force_n", tip_force_n)
        self._core.step(positive("dt_s", dt_s), force)

    def internal_forces(self) -> FloatArray:
        """Internal elastic loads (N, 6) at the current state: force [N] then moment [N m] per node, world.

        The base row is minus the reaction of the clamp; at static equilibrium the free rows balance the
        external loads (``internal + external = 0``).
        """
        return self._core.internal_forces()

    @property
    def positions_m(self) -> FloatArray:
        """Node positions (N, 3) [m], base first, tip last."""
        return self._core.positions

    @property
    def orientations_wxyz(self) -> FloatArray:
        """Node orientations (N, 4) as unit quaternions ``(w, x, y, z)``, base first."""
        return self._core.orientations

    @property
    def tip_position_m(self) -> FloatArray:
        """Tip position (3,) [m]."""
        return np.asarray(self._core.tip_position, dtype=np.float64)

    @property
    def tip_direction(self) -> FloatArray:
        """Unit tip direction (3,): the tip node's rest axis ``+z`` in the world frame."""
        return np.asarray(self._core.tip_direction, dtype=np.float64)
