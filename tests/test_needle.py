"""The Python needle API: cantilever closed forms, frame invariance, RCM orientation, dynamics, errors."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import needlers
from needlers.errors import InvalidParameterError

STEEL: dict[str, Any] = {"length_m": 0.18, "radius_m": 0.5e-3, "young_pa": 200e9, "poisson": 0.3}


def matrix_of(q: Any) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(q, dtype=float)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def cantilever_deflection(
    length_m: float, radius_m: float, inner_m: float, e: float, nu: float, p: float
) -> float:
    """Timoshenko tip deflection ``P L^3 / (3 E I) + P L / (kappa G A)``, kappa from Cowper (1966)."""
    i = np.pi * (radius_m**4 - inner_m**4) / 4.0
    a = np.pi * (radius_m**2 - inner_m**2)
    m2 = (inner_m / radius_m) ** 2
    k = 6 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)
    g = e / (2 * (1 + nu))
    return p * length_m**3 / (3 * e * i) + p * length_m / (k * g * a)


@pytest.mark.parametrize(
    ("length_m", "radius_m", "inner_radius_m"),
    [
        (0.18, 0.5e-3, 0.0),  # the default needle: bending dominates
        (0.01, 2e-3, 0.0),  # stubby rod: shear adds ~9 %, so a missing shear term fails the test
        (0.05, 1e-3, 0.6e-3),  # tube
    ],
)
def test_cantilever_tip_deflection_matches_timoshenko(
    length_m: float, radius_m: float, inner_radius_m: float
) -> None:
    needle = needlers.Needle(
        length_m=length_m,
        radius_m=radius_m,
        inner_radius_m=inner_radius_m,
        young_pa=200e9,
        poisson=0.3,
        elements=10,
    )
    i = np.pi * (radius_m**4 - inner_radius_m**4) / 4.0
    p = 1e-3 * 200e9 * i / length_m**2  # P L^2 / (E I) = 1e-3: linear regime
    positions = needle.solve_static((p, 0.0, 0.0))
    assert positions.shape == (11, 3)
    expected = cantilever_deflection(length_m, radius_m, inner_radius_m, 200e9, 0.3, p)
    assert positions[-1, 0] == pytest.approx(expected, rel=1e-2)
    assert np.allclose(positions[-1], needle.tip_position_m)
    assert np.allclose(positions[0], 0.0)
    # Tip rotation P L^2 / (2 E I) (no shear contribution for a tip load).
    theta = p * length_m**2 / (2 * 200e9 * i)
    assert np.arcsin(needle.tip_direction[0]) == pytest.approx(theta, rel=1e-2)
    stats = needle.last_static
    assert stats is not None and stats.iterations >= 1


def test_internal_forces_balance_the_tip_load() -> None:
    needle = needlers.Needle(**STEEL, elements=8)
    force = np.array([2e-3, -1e-3, 0.0])
    needle.solve_static(force)
    loads = needle.internal_forces()
    assert loads.shape == (9, 6)
    assert np.allclose(loads[-1, :3], -force, atol=1e-9)
    # The base row is minus the clamp's reaction: the applied force and its moment about the base.
    assert np.allclose(loads[0, :3], force, atol=1e-9)
    moment = np.cross(needle.tip_position_m - needle.positions_m[0], force)
    assert np.allclose(loads[0, 3:], moment, atol=1e-9)


def test_rotated_base_gives_the_rotated_solution() -> None:
    q = np.array([0.8, 0.3, -0.4, 0.2])
    q /= np.linalg.norm(q)
    r = matrix_of(q)
    base = np.array([0.01, -0.02, 0.03])
    local_force = np.array([5e-3, 2e-3, -1e-3])  # bends the tip by about 1 mm
    needle = needlers.Needle(**STEEL, elements=12)
    reference = needle.solve_static(local_force)
    reference_q = needle.orientations_wxyz
    rotated = needle.solve_static(r @ local_force, base_position_m=base, base_rotation=q)
    scale = np.abs(reference[:, :2]).max()
    assert scale > 5e-4
    assert np.abs(rotated - (base + reference @ r.T)).max() < 1e-12
    for local, world in zip(reference_q, needle.orientations_wxyz, strict=True):
        assert np.allclose(matrix_of(world), r @ matrix_of(local), atol=1e-9)
    assert np.linalg.norm(needle.orientations_wxyz, axis=1) == pytest.approx(1.0, abs=1e-12)
    # The matrix form of the same rotation gives the same answer.
    again = needle.solve_static(r @ local_force, base_position_m=base, base_rotation=r)
    assert np.abs(again - rotated).max() < 1e-12


@pytest.mark.parametrize(
    "base",
    [(0.0, 0.0, -0.05), (0.012, -0.007, -0.04), (0.03, 0.02, 0.001), (0.0, 0.0, 0.05)],
)
def test_rcm_orientation_points_the_needle_at_the_rcm_point(base: tuple[float, float, float]) -> None:
    rcm = np.array([0.001, 0.002, 0.0])
    q = needlers.rcm_orientation(base, rcm)
    assert q.shape == (4,)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    assert q[3] == 0.0  # no roll about the shaft
    d = (rcm - np.asarray(base)) / np.linalg.norm(rcm - np.asarray(base))
    assert np.abs(matrix_of(q)[:, 2] - d).max() < 1e-12
    needle = needlers.Needle(**STEEL, elements=6)
    positions = needle.solve_static((0.0, 0.0, 0.0), base_position_m=base, base_rotation=q)
    assert np.abs(needle.tip_direction - d).max() < 1e-12
    # Every node lies on the line from the base through the RCM point.
    offsets = positions - np.asarray(base)
    assert np.abs(np.cross(offsets, d)).max() < 1e-12


def test_step_from_rest_stays_at_rest_and_follows_a_moved_base() -> None:
    needle = needlers.Needle(**STEEL, elements=6, rayleigh_stiffness=0.01)
    rest = needle.positions_m.copy()
    needle.step(0.01)
    assert np.abs(needle.positions_m - rest).max() < 1e-15
    shift = np.array([1e-3, -2e-3, 0.5e-3])
    needle.set_base_pose(shift, (1.0, 0.0, 0.0, 0.0))
    for _ in range(60):
        needle.step(0.01)
    assert np.abs(needle.positions_m - (rest + shift)).max() < 1e-12


def test_damped_steps_settle_to_the_static_solution() -> None:
    force = (1e-3, 0.0, 0.0)
    static = needlers.Needle(**STEEL, elements=6).solve_static(force)
    # r_K = 0.01 s damps the first bending mode (~140 rad/s) near critically.
    needle = needlers.Needle(**STEEL, elements=6, rayleigh_stiffness=0.01)
    for _ in range(60):
        needle.step(0.01, force)
    assert needle.tip_position_m[0] > 0.0
    assert np.abs(needle.positions_m - static).max() < 1e-5 * static[-1, 0]


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"length_m": 0.0}, "length_m"),
        ({"length_m": -0.1}, "length_m"),
        ({"inner_radius_m": 0.5e-3}, "inner_radius_m"),
        ({"inner_radius_m": 0.7e-3}, "inner_radius_m"),
        ({"poisson": 0.5}, "poisson"),
        ({"elements": 0}, "elements"),
        ({"elements": 2.5}, "elements"),
        ({"young_pa": float("nan")}, "young_pa"),
    ],
)
def test_bad_parameters_name_the_parameter(overrides: dict[str, Any], name: str) -> None:
    kwargs: dict[str, Any] = {**STEEL, "elements": 4, **overrides}
    with pytest.raises(InvalidParameterError, match=name):
        needlers.Needle(**kwargs)


def test_bad_poses_and_loads_name_the_parameter() -> None:
    needle = needlers.Needle(**STEEL, elements=4)
    with pytest.raises(InvalidParameterError, match="base_rotation"):
        needle.solve_static((0.0, 0.0, 0.0), base_rotation=(1.0, 0.0, 0.0, 0.1))
    with pytest.raises(InvalidParameterError, match="base_rotation"):
        needle.solve_static((0.0, 0.0, 0.0), base_rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InvalidParameterError, match="base_rotation"):
        needle.solve_static((0.0, 0.0, 0.0), base_rotation=(1.0, 0.0, 0.0))
    with pytest.raises(InvalidParameterError, match="rotation"):
        needle.set_base_pose((0.0, 0.0, 0.0), (0.9, 0.0, 0.0, 0.0))
    with pytest.raises(InvalidParameterError, match="tip_force_n"):
        needle.solve_static((np.nan, 0.0, 0.0))
    with pytest.raises(InvalidParameterError, match="dt_s"):
        needle.step(0.0)
    with pytest.raises(InvalidParameterError, match="base_position_m"):
        needlers.rcm_orientation((0.01, 0.0, 0.0), (0.01, 0.0, 0.0))
    with pytest.raises(InvalidParameterError, match="rcm_point_m"):
        needlers.rcm_orientation((0.0, 0.0, -0.05), (0.0, np.inf, 0.0))
    # The errors are ValueErrors too.
    with pytest.raises(ValueError, match="poisson"):
        needlers.Needle(**{**STEEL, "poisson": 0.5}, elements=4)
