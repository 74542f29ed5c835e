"""The Python tissue API: mesh contract, static and dynamic solves, and typed errors on bad input."""

from __future__ import annotations

import numpy as np
import pytest

import needlers
from needlers.errors import InvalidMeshError, InvalidParameterError, NeedlersError, SolverError
from needlers.scenes import resolve_scene


def small_block() -> tuple[needlers.Mesh, needlers.Tissue]:
    mesh = needlers.box_mesh((0.02, 0.02, 0.03), (2, 2, 3))
    bottom = np.flatnonzero(np.isclose(mesh.nodes[:, 2], 0.03))
    tissue = needlers.Tissue(
        mesh.nodes, mesh.tets, young_pa=30e3, poisson=0.45, density_kg_m3=40.0, fixed=bottom
    )
    return mesh, tissue


def test_box_mesh_contract() -> None:
    mesh = needlers.box_mesh()
    assert mesh.nodes.dtype == np.float64 and mesh.nodes.shape == (9 * 9 * 13, 3)
    assert mesh.tets.dtype == np.int64 and mesh.tets.shape == (6 * 8 * 8 * 12, 4)
    assert np.allclose(mesh.nodes.min(axis=0), [-0.05, -0.05, 0.0])
    assert np.allclose(mesh.nodes.max(axis=0), [0.05, 0.05, 0.14])


GRADING = {
    "fine_spacing_m": 0.004,
    "fine_half_width_m": 0.012,
    "fine_depth_m": 0.12,
    "growth_ratio": 1.25,
    "coarse_spacing_m": 0.012,
}


def test_graded_box_mesh_contract() -> None:
    mesh = needlers.graded_box_mesh(**GRADING)
    assert mesh.nodes.shape == (17 * 17 * 35, 3) and mesh.tets.shape == (6 * 16 * 16 * 34, 4)
    assert mesh.nodes.min(axis=0).tolist() == [-0.05, -0.05, 0.0]
    assert mesh.nodes.max(axis=0).tolist() == [0.05, 0.05, 0.14]
    xs = np.unique(mesh.nodes[:, 0])
    assert np.allclose(np.diff(xs[np.abs(xs) <= 0.012]), 0.004)
    with pytest.raises(InvalidParameterError, match="growth_ratio"):
        needlers.graded_box_mesh(**{**GRADING, "growth_ratio": 2.0})


def test_static_solve_of_a_top_load_pushes_into_the_block() -> None:
    mesh, tissue = small_block()
    forces = np.zeros((mesh.node_count, 3))
    top = np.isclose(mesh.nodes[:, 2], 0.0)
    forces[top, 2] = 1e-3
    linear = tissue.solve_static(forces)
    assert linear.shape == (mesh.node_count, 3)
    assert linear[top, 2].min() > 0.0
    corotational = tissue.solve_static(forces, corotational=True)
    # At this small load the nonlinear solve agrees with the linear one.
    assert np.abs(corotational - linear).max() < 1e-3 * np.abs(linear).max()


@pytest.mark.parametrize("mode", ["unconfined", "confined"])
def test_press_matches_the_closed_form_stiffness(mode: needlers.press.PressMode) -> None:
    result = needlers.press.press(mode=mode, depth_m=1e-4, cells=(3, 3, 4))
    assert result.relative_error < 1e-8, result


def test_press_takes_the_scene_s_foam_and_its_graded_mesh() -> None:
    scene = (
        "[tissue]\nyoung_pa = 20000.0\npoisson = 0.25\n"
        "[tissue.grading]\nfine_spacing_m = 0.01\ncoarse_spacing_m = 0.02\n"
    )
    resolved = resolve_scene(scene)
    nodes, _ = resolved.foam_mesh()
    result = needlers.press.press(mode="confined", depth_m=1e-4, scene_toml=scene)
    assert result.node_count == nodes.shape[0]
    # The confined closed form with the scene's E and nu: M = E (1 - nu) / ((1 + nu)(1 - 2 nu)) = 24 kPa.
    area_m2, height_m = 0.1 * 0.1, 0.14
    assert result.analytic_stiffness_n_per_m == pytest.approx(24e3 * area_m2 / height_m, rel=1e-12)
    assert result.relative_error < 1e-8, result
    # The scene's material can be replaced by name.
    stiffer = needlers.press.press(mode="unconfined", depth_m=1e-4, scene_toml=scene, young_pa=40e3)
    assert stiffer.analytic_stiffness_n_per_m == pytest.approx(40e3 * area_m2 / height_m, rel=1e-12)


def test_damped_dynamics_settle_to_the_static_solution() -> None:
    mesh, _ = small_block()
    bottom = np.flatnonzero(np.isclose(mesh.nodes[:, 2], 0.03))
    tissue = needlers.Tissue(
        mesh.nodes,
        mesh.tets,
        young_pa=30e3,
        poisson=0.45,
        density_kg_m3=40.0,
        fixed=bottom,
        rayleigh_mass=5.0,
        rayleigh_stiffness=0.01,
    )
    forces = np.zeros((mesh.node_count, 3))
    forces[:, 0] = 1e-4
    static = tissue.solve_static(forces, corotational=True)
    for _ in range(400):
        tissue.step(0.01, forces)
    dynamic = tissue.positions - mesh.nodes
    assert np.abs(dynamic - static).max() < 1e-3 * np.abs(static).max()
    assert np.abs(tissue.velocities).max() < 1e-6


def test_errors_form_a_tree_under_needlers_error() -> None:
    assert issubclass(InvalidParameterError, NeedlersError) and issubclass(InvalidParameterError, ValueError)
    assert issubclass(SolverError, NeedlersError) and issubclass(SolverError, RuntimeError)


@pytest.mark.parametrize(
    ("change", "error", "fragment"),
    [
        ({"young_pa": 0.0}, InvalidParameterError, "young"),
        ({"poisson": 0.5}, InvalidParameterError, "poisson"),
        ({"poisson": -1.0}, InvalidParameterError, "poisson"),
        ({"density_kg_m3": -1.0}, InvalidParameterError, "density"),
        ({"fixed": []}, SolverError, "no fixed nodes"),
        ({"fixed": [10_000]}, InvalidParameterError, "10000"),
        ({"fixed": [0.5]}, InvalidParameterError, "fixed"),
    ],
)
def test_bad_material_and_boundary_conditions(change: dict[str, object], error: type, fragment: str) -> None:
    mesh = needlers.box_mesh((0.01, 0.01, 0.01), (1, 1, 1))
    arguments: dict[str, object] = {"young_pa": 1e4, "poisson": 0.3, "density_kg_m3": 40.0, "fixed": [0]}
    arguments.update(change)
    with pytest.raises(error, match=fragment):
        needlers.Tissue(mesh.nodes, mesh.tets, **arguments)  # type: ignore[arg-type]


def test_bad_meshes_name_the_element() -> None:
    mesh = needlers.box_mesh((0.01, 0.01, 0.01), (1, 1, 1))
    material = {"young_pa": 1e4, "poisson": 0.3, "density_kg_m3": 40.0, "fixed": [0]}
    inverted = mesh.tets.copy()
    inverted[3, [0, 1]] = inverted[3, [1, 0]]
    with pytest.raises(InvalidMeshError, match="tetrahedron 3 is inverted"):
        needlers.Tissue(mesh.nodes, inverted, **material)  # type: ignore[arg-type]
    out_of_range = mesh.tets.copy()
    out_of_range[2, 0] = 99
    with pytest.raises(InvalidMeshError, match="tetrahedron 2 refers to node 99"):
        needlers.Tissue(mesh.nodes, out_of_range, **material)  # type: ignore[arg-type]
    nan_nodes = mesh.nodes.copy()
    nan_nodes[1, 2] = np.nan
    with pytest.raises(InvalidParameterError, match="finite"):
        needlers.Tissue(nan_nodes, mesh.tets, **material)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match=r"shape \(N, 3\)"):
        needlers.Tissue(mesh.nodes[:, :2], mesh.tets, **material)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="int64"):
        needlers.Tissue(mesh.nodes, mesh.tets.astype(float), **material)  # type: ignore[arg-type]


def test_bad_forces_and_time_step() -> None:
    mesh, tissue = small_block()
    with pytest.raises(InvalidParameterError, match="forces_n"):
        tissue.solve_static(np.zeros((3, 3)))
    with pytest.raises(InvalidParameterError, match="dt_s"):
        tissue.step(-0.01)
    bad = np.zeros((mesh.node_count, 3))
    bad[0, 0] = np.inf
    with pytest.raises(InvalidParameterError, match="finite"):
        tissue.step(0.01, bad)
