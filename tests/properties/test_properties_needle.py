"""Properties of ``Needle`` and ``rcm_orientation``: parameter refusals, finite static solves and steps,
and the RCM orientation as a rotation taking the shaft axis onto the base-to-RCM direction."""

from __future__ import annotations

from typing import Any

import numpy as np
from hostile import (
    HUGE_INTEGERS,
    NON_FINITE,
    NOT_A_NUMBER,
    NOT_AN_INTEGER,
    all_finite,
    bad_positive_reals,
    bad_vectors3,
    positive_reals,
    refused,
)
from hypothesis import assume, given
from hypothesis import strategies as st

import needlers

GEOMETRY: dict[str, Any] = {
    "length_m": 0.1,
    "radius_m": 4e-4,
    "young_pa": 200e9,
    "poisson": 0.3,
    "elements": 4,
}
VECTORS = st.tuples(*(st.floats(-0.1, 0.1) for _ in range(3)))


def needle(**overrides: Any) -> needlers.Needle:
    return needlers.Needle(**{**GEOMETRY, **overrides})


@given(st.sampled_from(["length_m", "radius_m", "young_pa", "density_kg_m3"]), bad_positive_reals())
def test_a_bad_length_radius_modulus_or_density_is_refused(name: str, bad: Any) -> None:
    refused(lambda: needle(**{name: bad}), name, bad)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(0.5, 10.0), st.floats(-10.0, -1.0)))
def test_a_bad_poisson_ratio_is_refused(bad: Any) -> None:
    refused(lambda: needle(poisson=bad), "poisson", bad)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(-1.0, -1e-300), st.floats(4e-4, 1.0)))
def test_a_bad_inner_radius_is_refused(bad: Any) -> None:
    refused(lambda: needle(inner_radius_m=bad), "inner_radius_m", bad)


@given(st.sampled_from(["rayleigh_mass", "rayleigh_stiffness"]), st.one_of(NOT_A_NUMBER, NON_FINITE))
def test_a_bad_damping_coefficient_is_refused(name: str, bad: Any) -> None:
    refused(lambda: needle(**{name: bad}), name, bad)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=0), HUGE_INTEGERS))
def test_a_bad_element_count_is_refused_with_its_limit(bad: Any) -> None:
    refused(lambda: needle(elements=bad), "elements", bad)


@given(VECTORS)
def test_a_static_solve_under_a_moderate_tip_force_is_finite(force: tuple[float, float, float]) -> None:
    body = needle()
    positions = body.solve_static(force)
    assert positions.shape == (5, 3) and all_finite(positions)
    assert np.isclose(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum(), 0.1, rtol=0.05)


@given(bad_vectors3())
def test_a_bad_tip_force_is_refused(bad: Any) -> None:
    refused(lambda: needle().solve_static(bad), "tip_force_n")


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=0), HUGE_INTEGERS))
def test_a_bad_iteration_limit_is_refused(bad: Any) -> None:
    refused(lambda: needle().solve_static((0.0, 0.0, 0.0), max_iter=bad), "max_iter", bad)


@given(bad_vectors3())
def test_a_bad_base_position_is_refused(bad: Any) -> None:
    refused(lambda: needle().set_base_pose(bad, (1.0, 0.0, 0.0, 0.0)), "position_m")


@given(
    st.one_of(
        st.none(),
        NOT_A_NUMBER,
        st.lists(st.floats(-2.0, 2.0), min_size=4, max_size=4).filter(
            lambda q: abs(float(np.linalg.norm(q)) - 1.0) > 1e-6
        ),
        st.just(2.0 * np.eye(3)),
        st.just(np.diag([1.0, 1.0, -1.0])),
    )
)
def test_a_base_rotation_that_is_no_rotation_is_refused(bad: Any) -> None:
    refused(lambda: needle().set_base_pose((0.0, 0.0, 0.0), bad), "rotation")


@given(bad_positive_reals())
def test_a_bad_time_step_is_refused(bad: Any) -> None:
    refused(lambda: needle().step(bad), "dt_s", bad)


@given(positive_reals(1e-4, 1e-2), VECTORS)
def test_a_step_is_finite(dt_s: float, force: tuple[float, float, float]) -> None:
    body = needle(rayleigh_mass=0.1)
    body.step(dt_s, force)
    assert all_finite(body.positions_m, body.orientations_wxyz, body.internal_forces())


@given(VECTORS, VECTORS)
def test_the_rcm_orientation_is_a_rotation_pointing_the_shaft_at_the_rcm(
    base: tuple[float, float, float], rcm: tuple[float, float, float]
) -> None:
    offset = np.subtract(rcm, base)
    assume(np.linalg.norm(offset) > 1e-6)
    q = needlers.rcm_orientation(base, rcm)
    assert q.shape == (4,) and np.isclose(np.linalg.norm(q), 1.0, atol=1e-12)
    w, x, y, z = q
    shaft = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])  # R e_z
    assert np.allclose(shaft, offset / np.linalg.norm(offset), atol=1e-9)


@given(st.sampled_from(["base_position_m", "rcm_point_m"]), bad_vectors3())
def test_a_bad_rcm_input_is_refused(name: str, bad: Any) -> None:
    points = {"base_position_m": (0.0, 0.0, -0.1), "rcm_point_m": (0.0, 0.0, 0.0), name: bad}
    refused(lambda: needlers.rcm_orientation(points["base_position_m"], points["rcm_point_m"]), name)


def test_a_base_on_the_rcm_point_is_refused() -> None:
    refused(lambda: needlers.rcm_orientation((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), "base_position_m")
