"""Properties of ``Tissue``: material and mesh inputs, static solves, steps and state setters.

Every bad input is a typed refusal naming the parameter; a valid solve returns finite displacements; a
state that makes the forces overflow is an error, not an array of infinities."""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
import pytest
from hostile import (
    NON_FINITE,
    NOT_A_NUMBER,
    NOT_AN_INTEGER,
    all_finite,
    bad_positive_reals,
    positive_reals,
    refused,
)
from hypothesis import given
from hypothesis import strategies as st

import needlers
from needlers.errors import NeedlersError

MATERIAL = {"young_pa": 30e3, "poisson": 0.45, "density_kg_m3": 40.0}


@cache
def block() -> needlers.Mesh:
    return needlers.box_mesh((0.02, 0.02, 0.03), (1, 1, 2))


def bottom(mesh: needlers.Mesh) -> np.ndarray[Any, np.dtype[np.int64]]:
    return np.flatnonzero(np.isclose(mesh.nodes[:, 2], mesh.nodes[:, 2].max()))


def tissue(**overrides: Any) -> needlers.Tissue:
    mesh = block()
    arguments: dict[str, Any] = {**MATERIAL, "fixed": bottom(mesh), **overrides}
    return needlers.Tissue(mesh.nodes, mesh.tets, **arguments)


@given(st.sampled_from(["young_pa", "density_kg_m3"]), bad_positive_reals())
def test_a_bad_modulus_or_density_is_refused(name: str, bad: Any) -> None:
    refused(lambda: tissue(**{name: bad}), name, bad)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(0.5, 10.0), st.floats(-10.0, -1.0)))
def test_a_bad_poisson_ratio_is_refused(bad: Any) -> None:
    refused(lambda: tissue(poisson=bad), "poisson", bad)


@given(
    st.sampled_from(["rayleigh_mass", "rayleigh_stiffness"]),
    st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(max_value=-1e-300)),
)
def test_a_bad_damping_coefficient_is_refused(name: str, bad: Any) -> None:
    refused(lambda: tissue(**{name: bad}), name, bad)


@given(st.one_of(st.lists(st.integers(), max_size=3), st.just([]), NOT_A_NUMBER, st.just([[0], [1]])))
def test_bad_fixed_nodes_are_refused(bad: Any) -> None:
    count = block().node_count
    if isinstance(bad, list) and bad and all(isinstance(i, int) and 0 <= i < count for i in bad):
        return  # a valid choice of fixed nodes
    refused(lambda: tissue(fixed=bad), "fixed")


@given(st.integers(0, 3), st.integers(0, 3), st.sampled_from([-1, 10**6, 2**40]))
def test_a_tet_index_out_of_range_is_refused(row: int, corner: int, bad: int) -> None:
    mesh = block()
    tets = mesh.tets.copy()
    tets[row, corner] = bad
    with pytest.raises(NeedlersError, match=r"tet|index"):
        needlers.Tissue(mesh.nodes, tets, **MATERIAL, fixed=bottom(mesh))


@given(st.floats(-1e-3, 1e-3), st.floats(-1e-3, 1e-3), st.floats(-1e-3, 1e-3), st.booleans())
def test_a_static_solve_under_a_small_load_is_finite(
    fx: float, fy: float, fz: float, corotational: bool
) -> None:
    body = tissue()
    forces = np.zeros((body.node_count, 3))
    forces[0] = (fx, fy, fz)
    displacements = body.solve_static(forces, corotational=corotational)
    assert displacements.shape == (body.node_count, 3) and all_finite(displacements)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=0), st.sampled_from([10**7, 2**63, 2**64])))
def test_a_bad_iteration_limit_is_refused(bad: Any) -> None:
    body = tissue()
    refused(lambda: body.solve_static(None, corotational=True, max_iter=bad), "max_iter", bad)


@given(bad_positive_reals())
def test_a_bad_tolerance_is_refused(bad: Any) -> None:
    refused(lambda: tissue().solve_static(None, tol=bad), "tol", bad)


@given(st.sampled_from([np.nan, np.inf, 2.0, -1.0, 0.5]))
def test_prescribed_axes_must_be_booleans(bad: float) -> None:
    axes = np.ones((1, 3))
    axes[0, 1] = bad
    body = tissue()
    refused(
        lambda: body.solve_static(
            None, prescribed_nodes=[0], prescribed_displacements_m=[[0.0, 0.0, 1e-4]], prescribed_axes=axes
        ),
        "prescribed_axes",
    )


def test_a_node_prescribed_twice_is_refused() -> None:
    body = tissue()
    refused(
        lambda: body.solve_static(
            None, prescribed_nodes=[0, 0], prescribed_displacements_m=[[0, 0, 1e-4], [0, 0, 2e-4]]
        ),
        "prescribed_nodes",
    )


@given(st.floats(1e150, 1e300))
def test_forces_that_overflow_the_solution_are_an_error(scale: float) -> None:
    body = tissue()
    forces = np.full((body.node_count, 3), scale)
    try:
        displacements = body.solve_static(forces)
    except NeedlersError:
        return
    assert all_finite(displacements)


@given(st.floats(1e100, 1e300))
def test_positions_whose_forces_overflow_are_an_error(scale: float) -> None:
    body = tissue()
    try:
        body.positions = body.rest_positions * scale
        forces = body.internal_forces()
    except NeedlersError as error:
        assert "positions" in str(error) or "forces" in str(error)
        return
    assert all_finite(forces)


@given(bad_positive_reals())
def test_a_bad_time_step_is_refused(bad: Any) -> None:
    refused(lambda: tissue().step(bad), "dt_s", bad)


@given(positive_reals(1e-4, 1e-2), st.floats(-1e-3, 1e-3))
def test_a_step_under_a_small_force_is_finite(dt_s: float, force_n: float) -> None:
    body = tissue(rayleigh_mass=0.1)
    forces = np.zeros((body.node_count, 3))
    forces[0, 2] = force_n
    body.step(dt_s, forces)
    assert all_finite(body.positions, body.velocities)


@pytest.mark.parametrize("name", ["positions", "velocities"])
def test_nodal_arrays_of_the_wrong_shape_or_dtype_are_refused(name: str) -> None:
    body = tissue()
    for bad in (np.zeros((2, 3)), np.full((body.node_count, 3), 1j), np.full((body.node_count, 3), "1")):
        refused(lambda bad=bad: setattr(body, name, bad), name)
        refused(lambda bad=bad: body.step(0.01, bad), "forces_n")
