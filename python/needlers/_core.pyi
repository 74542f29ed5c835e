"""Type stubs of the native extension (``rust/needlers-py``). Use the wrappers in :mod:`needlers`."""

import numpy as np
import numpy.typing as npt

_F = npt.NDArray[np.float64]
_I = npt.NDArray[np.int64]
_B = npt.NDArray[np.bool_]
_V3 = tuple[float, float, float] | list[float]
_Q = tuple[float, float, float, float] | list[float]

VERSION: str

def box_mesh(size_m: tuple[float, float, float], cells: tuple[int, int, int]) -> tuple[_F, _I]: ...

class Tissue:
    def __init__(
        self,
        nodes: _F,
        tets: _I,
        *,
        young_pa: float,
        poisson: float,
        density_kg_m3: float,
        fixed: _I,
        rayleigh_mass: float = 0.0,
        rayleigh_stiffness: float = 0.0,
    ) -> None: ...
    def solve_static(
        self,
        forces_n: _F,
        *,
        corotational: bool = False,
        prescribed_nodes: _I | None = None,
        prescribed_displacements_m: _F | None = None,
        prescribed_axes: _B | None = None,
        tol: float = 1e-10,
        max_iter: int = 50,
    ) -> tuple[_F, int]: ...
    def step(self, dt_s: float, forces_n: _F) -> None: ...
    def quasi_static_step(self, forces_n: _F) -> None: ...
    def internal_forces(self, corotational: bool = True) -> _F: ...
    @property
    def positions(self) -> _F: ...
    @positions.setter
    def positions(self, positions: _F) -> None: ...
    @property
    def velocities(self) -> _F: ...
    @velocities.setter
    def velocities(self, velocities: _F) -> None: ...
    @property
    def masses(self) -> list[float]: ...
    @property
    def rest_positions(self) -> _F: ...
    @property
    def dof_count(self) -> int: ...

def quaternion_from_wxyz(wxyz: _Q) -> list[float]: ...
def quaternion_from_matrix(rows: list[list[float]]) -> list[float]: ...
def rcm_orientation(base_position_m: _V3, rcm_point_m: _V3) -> list[float]: ...

class Needle:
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
    ) -> None: ...
    def set_base_pose(self, position_m: _V3, rotation_wxyz: _Q) -> None: ...
    def reset_to_base(self) -> None: ...
    def solve_static_tip(
        self, tip_force_n: _V3, *, max_iter: int = 50, tol: float = 1e-10
    ) -> tuple[_F, int, int, float]: ...
    def step(self, dt_s: float, tip_force_n: _V3) -> None: ...
    def internal_forces(self) -> _F: ...
    @property
    def positions(self) -> _F: ...
    @property
    def orientations(self) -> _F: ...
    @property
    def tip_position(self) -> list[float]: ...
    @property
    def tip_direction(self) -> list[float]: ...
    @property
    def node_count(self) -> int: ...
