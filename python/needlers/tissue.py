"""The tissue model: a block of co-rotational linear tetrahedra (native core, ``needlers._core``).

Units are SI: positions in m, forces in N, moduli in Pa, time in s. Arrays of nodal vectors have shape
(N, 3) in the world frame (``z`` points into the tissue; the foam's top face is ``z = 0``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from needlers import _core
from needlers._arrays import (
    MAX_SOLVER_ITERATIONS,
    FloatArray,
    IntArray,
    flag,
    float_array,
    index_array,
    integer,
    positive,
    real,
    shown,
)
from needlers.errors import DivergenceError, InvalidParameterError


@dataclass(frozen=True)
class Mesh:
    """A tetrahedral mesh: ``nodes`` (N, 3) float64 [m] and ``tets`` (M, 4) int64 (positively oriented)."""

    nodes: FloatArray
    tets: IntArray

    @property
    def node_count(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def tet_count(self) -> int:
        return int(self.tets.shape[0])


def box_mesh(
    size_m: tuple[float, float, float] = (0.1, 0.1, 0.14),
    cells: tuple[int, int, int] = (8, 8, 12),
) -> Mesh:
    """A structured box mesh: x, y in [-size/2, size/2], z in [0, size_z], six tetrahedra per cell.

    ``size_m`` is the box size [m]; ``cells`` the number of cells along x, y and z (each >= 1; at most
    200 000 nodes in all, ``needlers._core.MAX_BOX_NODES``).
    """
    size = float_array("size_m", size_m, (3,))
    counts = _cell_counts(cells)
    nodes, tets = _core.box_mesh((float(size[0]), float(size[1]), float(size[2])), counts)
    return Mesh(nodes=nodes, tets=tets)


def _cell_counts(cells: Any) -> tuple[int, int, int]:
    """Three integer cell counts; one above the node limit is refused here, before it reaches the core."""
    if not isinstance(cells, (tuple, list, np.ndarray)) or len(cells) != 3:
        raise InvalidParameterError(f"`cells` must be 3 integers >= 1 (x, y, z), got {shown(cells)}")
    nx, ny, nz = (integer("cells", c, minimum=1, maximum=_core.MAX_BOX_NODES) for c in cells)
    return (nx, ny, nz)


def graded_box_mesh(
    size_m: tuple[float, float, float] = (0.1, 0.1, 0.14),
    *,
    fine_spacing_m: float,
    fine_half_width_m: float,
    fine_depth_m: float,
    growth_ratio: float,
    coarse_spacing_m: float,
) -> Mesh:
    """A graded box mesh over the same box as :func:`box_mesh`, fine around the insertion axis.

    Cells are ``fine_spacing_m`` [m] wide within ``fine_half_width_m`` [m] of the z axis (in x and y)
    and down to ``fine_depth_m`` [m] below the top face (band edges round up to whole fine cells);
    outside, they widen by at most ``growth_ratio`` (in (1, 1.5]) per cell up to ``coarse_spacing_m``
    [m], the last cells adjusted so the grid ends exactly on the walls. Cells with an aspect ratio
    above 8 and meshes of more than 200 000 nodes are refused (``InvalidParameterError``).
    """
    size = float_array("size_m", size_m, (3,))
    nodes, tets = _core.graded_box_mesh(
        (float(size[0]), float(size[1]), float(size[2])),
        fine_spacing_m=real("fine_spacing_m", fine_spacing_m),
        fine_half_width_m=real("fine_half_width_m", fine_half_width_m),
        fine_depth_m=real("fine_depth_m", fine_depth_m),
        growth_ratio=real("growth_ratio", growth_ratio),
        coarse_spacing_m=real("coarse_spacing_m", coarse_spacing_m),
    )
    return Mesh(nodes=nodes, tets=tets)


class Tissue:
    """Co-rotational linear elastic tetrahedra with lumped mass, Rayleigh damping and fixed nodes.

    ``nodes`` (N, 3) [m] and ``tets`` (M, 4) define the mesh (validated: indices in range, no degenerate
    or inverted element); ``fixed`` lists the node indices held in place (at least one). Damping is
    ``C = rayleigh_mass M + rayleigh_stiffness K`` (defaults 0). Heavy calls release the GIL.
    """

    def __init__(
        self,
        nodes: Any,
        tets: Any,
        *,
        young_pa: float,
        poisson: float,
        density_kg_m3: float,
        fixed: Any,
        rayleigh_mass: float = 0.0,
        rayleigh_stiffness: float = 0.0,
    ) -> None:
        self._nodes = float_array("nodes", nodes, (None, 3))
        self._core = _core.Tissue(
            self._nodes,
            index_array("tets", tets, (None, 4)),
            young_pa=real("young_pa", young_pa),
            poisson=real("poisson", poisson),
            density_kg_m3=real("density_kg_m3", density_kg_m3),
            fixed=index_array("fixed", fixed, (None,)),
            rayleigh_mass=positive("rayleigh_mass", rayleigh_mass, allow_zero=True),
            rayleigh_stiffness=positive("rayleigh_stiffness", rayleigh_stiffness, allow_zero=True),
        )

    @property
    def node_count(self) -> int:
        return int(self._nodes.shape[0])

    def _nodal(self, name: str, value: Any) -> FloatArray:
        if value is None:
            return np.zeros((self.node_count, 3))
        return float_array(name, value, (self.node_count, 3))

    def solve_static(
        self,
        forces_n: Any,
        *,
        corotational: bool = False,
        prescribed_nodes: Any = None,
        prescribed_displacements_m: Any = None,
        prescribed_axes: Any = None,
        tol: float = 1e-10,
        max_iter: int = 50,
    ) -> FloatArray:
        """Static displacements (N, 3) [m] from the rest state under nodal ``forces_n`` (N, 3) [N].

        ``corotational=True`` solves the co-rotational equilibrium by Newton iterations (relative
        increment ``tol``); otherwise the linear one. Optional Dirichlet data: ``prescribed_nodes`` (K,),
        ``prescribed_displacements_m`` (K, 3) [m] and ``prescribed_axes`` (K, 3) bool (default: all); each
        node at most once. ``max_iter`` is at most 10 000 (``needlers._arrays.MAX_SOLVER_ITERATIONS``).
        A solution that is not finite (loads far beyond the linear range) raises
        :class:`~needlers.errors.DivergenceError`.
        """
        forces = self._nodal("forces_n", forces_n)
        nodes = values = axes = None
        if prescribed_nodes is not None or prescribed_displacements_m is not None:
            nodes = index_array("prescribed_nodes", prescribed_nodes, (None,))
            repeated = np.unique(nodes, return_counts=True)
            if np.any(repeated[1] > 1):
                twice = repeated[0][repeated[1] > 1].tolist()
                raise InvalidParameterError(
                    f"`prescribed_nodes` must list each node once, got {twice} more than once"
                )
            values = float_array("prescribed_displacements_m", prescribed_displacements_m, (len(nodes), 3))
            if prescribed_axes is not None:
                axes = _axes_mask(prescribed_axes, len(nodes))
        displacements, _iterations = self._core.solve_static(
            forces,
            corotational=flag("corotational", corotational),
            prescribed_nodes=nodes,
            prescribed_displacements_m=values,
            prescribed_axes=axes,
            tol=positive("tol", tol),
            max_iter=integer("max_iter", max_iter, minimum=1, maximum=MAX_SOLVER_ITERATIONS),
        )
        return _finite_result("the static displacements", displacements)

    def step(self, dt_s: float, forces_n: Any = None) -> None:
        """Advance one backward-Euler step of ``dt_s`` [s] under external nodal forces (N, 3) [N]."""
        self._core.step(positive("dt_s", dt_s), self._nodal("forces_n", forces_n))

    def quasi_static_step(self, forces_n: Any = None) -> None:
        """Advance one quasi-static step (``K dx = f``, one linearisation, no inertia)."""
        self._core.quasi_static_step(self._nodal("forces_n", forces_n))

    def internal_forces(self, corotational: bool = True) -> FloatArray:
        """Internal elastic forces (N, 3) [N] at the current positions (``DivergenceError`` if they
        overflow)."""
        forces = self._core.internal_forces(flag("corotational", corotational))
        return _finite_result("the internal forces at the current positions", forces)

    @property
    def positions(self) -> FloatArray:
        """Current node positions (N, 3) [m]."""
        return self._core.positions

    @positions.setter
    def positions(self, value: Any) -> None:
        self._core.positions = float_array("positions", value, (self.node_count, 3))

    @property
    def velocities(self) -> FloatArray:
        """Current node velocities (N, 3) [m/s]."""
        return self._core.velocities

    @velocities.setter
    def velocities(self, value: Any) -> None:
        self._core.velocities = float_array("velocities", value, (self.node_count, 3))

    @property
    def rest_positions(self) -> FloatArray:
        """Rest node positions (N, 3) [m]."""
        return self._nodes.copy()

    @property
    def masses(self) -> FloatArray:
        """Lumped nodal masses (N,) [kg]."""
        return np.asarray(self._core.masses, dtype=np.float64)


def _axes_mask(value: Any, rows: int) -> npt.NDArray[np.bool_]:
    """``prescribed_axes`` as a (rows, 3) bool array; numbers (0/1, NaN) are refused, not truth-tested."""
    axes = np.asarray(value)
    if axes.dtype != np.bool_:
        raise InvalidParameterError(
            f"`prescribed_axes` must hold bools, got dtype {axes.dtype}: {shown(value)}"
        )
    if axes.shape != (rows, 3):
        raise InvalidParameterError(f"`prescribed_axes` must have shape ({rows}, 3), got {axes.shape}")
    return np.ascontiguousarray(axes)


def _finite_result(what: str, values: FloatArray) -> FloatArray:
    if not np.all(np.isfinite(values)):
        row = int(np.argwhere(~np.isfinite(values))[0][0])
        raise DivergenceError(
            f"{what} are not finite (node {row}: {values[row].tolist()}); the loads or positions are "
            "far beyond what the model can represent"
        )
    return values
