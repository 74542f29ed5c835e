"""Compression of a scene's foam block between platens: a check of the tissue model against closed forms.

The foam (size, material, grid) is that of a scene, the built-in default one unless told. The top face
(``z = 0``) is pushed into the block by ``depth_m`` and the bottom face (``z = size_z``) is held.
Two set-ups have exact analytic stiffness on any mesh, because their solution is a homogeneous strain:

- ``unconfined``: lubricated platens, sides free. Uniaxial stress, ``k = E A / H``.
- ``confined``: sides held by frictionless walls (oedometer). Uniaxial strain,
  ``k = M A / H`` with the P-wave modulus ``M = E (1 - nu) / ((1 + nu)(1 - 2 nu))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from needlers.errors import InvalidParameterError
from needlers.scenes import resolve_scene
from needlers.tissue import Mesh, Tissue, box_mesh

PressMode = Literal["unconfined", "confined"]


@dataclass(frozen=True)
class PressResult:
    """Outcome of a press: reaction force [N], stiffness [N/m] and its closed form [N/m]."""

    mode: PressMode
    depth_m: float
    reaction_n: float
    stiffness_n_per_m: float
    analytic_stiffness_n_per_m: float
    corotational: bool
    node_count: int
    tet_count: int

    @property
    def relative_error(self) -> float:
        return abs(self.stiffness_n_per_m - self.analytic_stiffness_n_per_m) / self.analytic_stiffness_n_per_m


def analytic_stiffness(
    mode: PressMode, young_pa: float, poisson: float, area_m2: float, height_m: float
) -> float:
    """Closed-form stiffness [N/m] of the block in ``mode`` (see the module docs)."""
    if mode == "unconfined":
        modulus = young_pa
    else:
        modulus = young_pa * (1 - poisson) / ((1 + poisson) * (1 - 2 * poisson))
    return modulus * area_m2 / height_m


def press(
    *,
    mode: PressMode = "unconfined",
    depth_m: float = 1e-3,
    scene_toml: str | None = None,
    cells: tuple[int, int, int] | None = None,
    young_pa: float | None = None,
    poisson: float | None = None,
    corotational: bool = False,
) -> PressResult:
    """Press the top face of the foam of ``scene_toml`` (TOML over the default scene; ``None``: the default
    scene) by ``depth_m`` [m] and return the reaction and stiffness next to the closed form.

    ``cells`` meshes the scene's block on that uniform grid instead of the scene's own; ``young_pa`` and
    ``poisson`` replace the scene's material."""
    if mode not in ("unconfined", "confined"):
        raise InvalidParameterError(f"`mode` must be 'unconfined' or 'confined', got {mode!r}")
    scene = resolve_scene(scene_toml)
    size_m = scene.foam_size_m
    if not np.isfinite(depth_m) or depth_m <= 0 or depth_m >= size_m[2]:
        raise InvalidParameterError(f"`depth_m` must be in (0, {size_m[2]}) m, got {depth_m!r}")
    young_pa = scene.foam_young_pa if young_pa is None else young_pa
    poisson = scene.foam_poisson if poisson is None else poisson
    density_kg_m3 = scene.foam_density_kg_m3
    mesh = box_mesh(size_m, cells) if cells is not None else Mesh(*scene.foam_mesh())
    nodes, prescribed_axes, values, anchor = _boundary(mesh, mode, depth_m, size_m)
    tissue = Tissue(
        mesh.nodes, mesh.tets, young_pa=young_pa, poisson=poisson, density_kg_m3=density_kg_m3, fixed=[anchor]
    )
    displacement = tissue.solve_static(
        np.zeros((mesh.node_count, 3)),
        corotational=corotational,
        prescribed_nodes=nodes,
        prescribed_displacements_m=values,
        prescribed_axes=prescribed_axes,
    )
    tissue.positions = mesh.nodes + displacement
    internal = tissue.internal_forces(corotational=corotational)
    top = np.flatnonzero(np.isclose(mesh.nodes[:, 2], 0.0))
    # The platen pushes +z; the tissue's internal force on the top nodes balances it.
    reaction = float(-internal[top, 2].sum())
    area = size_m[0] * size_m[1]
    return PressResult(
        mode=mode,
        depth_m=depth_m,
        reaction_n=reaction,
        stiffness_n_per_m=reaction / depth_m,
        analytic_stiffness_n_per_m=analytic_stiffness(mode, young_pa, poisson, area, size_m[2]),
        corotational=corotational,
        node_count=mesh.node_count,
        tet_count=mesh.tet_count,
    )


def _boundary(
    mesh: Mesh, mode: PressMode, depth_m: float, size_m: tuple[float, float, float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Prescribed nodes, axes and values of each set-up, and one fully held anchor node on the bottom."""
    x = mesh.nodes
    tol = 1e-9 * max(size_m)
    top = np.isclose(x[:, 2], 0.0, atol=tol)
    bottom = np.isclose(x[:, 2], size_m[2], atol=tol)
    bottom_ids = np.flatnonzero(bottom)
    anchor = int(bottom_ids[np.argmin(np.hypot(x[bottom_ids, 0], x[bottom_ids, 1]))])
    axes = np.zeros((mesh.node_count, 3), dtype=bool)
    values = np.zeros((mesh.node_count, 3))
    axes[top, 2] = True
    values[top, 2] = depth_m
    axes[bottom, 2] = True
    if mode == "confined":
        for axis in (0, 1):
            wall = np.isclose(np.abs(x[:, axis]), size_m[axis] / 2, atol=tol)
            axes[wall, axis] = True
    else:
        # Lock the rotation about z: a bottom node on the anchor's x line keeps its y.
        line = bottom_ids[np.isclose(x[bottom_ids, 1], x[anchor, 1], atol=tol) & (bottom_ids != anchor)]
        axes[int(line[0]), 1] = True
    chosen = np.flatnonzero(axes.any(axis=1) & (np.arange(mesh.node_count) != anchor))
    return chosen, axes[chosen], values[chosen], anchor
