"""Properties of the trajectories: straight and curved lines, their dictionaries and the grids of them.

Valid trajectories give finite points on the path with an arc length at least the chord; bad inputs are
refused by name; grids are bounded by a stated limit instead of filling the memory."""

from __future__ import annotations

from typing import Any

import numpy as np
from hostile import HUGE_INTEGERS, NON_FINITE, NOT_A_NUMBER, NOT_AN_INTEGER, all_finite, bad_vectors3, refused
from hypothesis import given
from hypothesis import strategies as st

from needlers.paths import MAX_PATH_POINTS
from needlers.paths import path as user_path
from needlers.trajectories import (
    Trajectory,
    curved,
    curved_set,
    exploration_curves,
    straight,
    training_grid,
)

ENDS = st.tuples(st.floats(-0.03, 0.03), st.floats(-0.03, 0.03), st.floats(0.005, 0.13))


@given(ENDS, st.floats(-0.01, 0.01), st.sampled_from(["x", "y"]), st.floats(-1.0, 2.0))
def test_valid_trajectories_have_finite_points_and_an_arc_at_least_the_chord(
    end: tuple[float, float, float], amplitude: float, axis: Any, fraction: float
) -> None:
    for path in (straight(end), curved(end, amplitude_m=amplitude, axis=axis)):
        assert path.length_m >= path.chord_length_m * (1 - 1e-9)
        s = fraction * path.length_m
        assert all_finite(path.point(s), path.directions(s), path.curvatures(s), path.point_beyond(s))
        assert np.allclose(path.point(0.0), 0.0) and np.allclose(path.point(path.length_m), end)
        assert Trajectory.from_dict(path.to_dict()) == path


@given(bad_vectors3())
def test_a_bad_end_point_is_refused(bad: Any) -> None:
    refused(lambda: straight(bad), "end_m")
    refused(lambda: curved(bad), "end_m")


@given(st.one_of(NOT_A_NUMBER, NON_FINITE))
def test_a_bad_amplitude_is_refused(bad: Any) -> None:
    refused(lambda: curved((0.0, 0.0, 0.05), amplitude_m=bad), "amplitude_m", bad)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE))
def test_a_bad_arc_length_is_refused(bad: Any) -> None:
    refused(lambda: straight((0.0, 0.0, 0.05)).point(bad), "s_m", bad)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(max_value=-1e-300)))
def test_a_bad_time_or_speed_is_refused(bad: Any) -> None:
    path = straight((0.0, 0.0, 0.05))
    refused(lambda: path.target_at(bad, 0.01), "time_s", bad)
    refused(lambda: path.target_at(0.0, bad), "speed_m_s", bad)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1)))
def test_a_bad_trajectory_id_is_refused(bad: Any) -> None:
    refused(lambda: straight((0.0, 0.0, 0.05), trajectory_id=bad), "trajectory_id", bad)


VALID_DESCRIPTION = {"trajectory_id": 0, "kind": "straight", "start_m": [0, 0, 0], "end_m": [0, 0, 0.05]}


@given(NOT_A_NUMBER.filter(lambda v: not isinstance(v, dict)))
def test_a_description_that_is_no_mapping_is_refused(bad: Any) -> None:
    refused(lambda: Trajectory.from_dict(bad), "trajectory description")


@given(
    st.sampled_from(sorted(VALID_DESCRIPTION)),
    st.one_of(NOT_A_NUMBER, st.sampled_from(["spiral", -1, [0, 0, -0.01], [0, 0, 0]])),
)
def test_a_description_with_a_bad_entry_is_refused_by_its_key(key: str, bad: Any) -> None:
    description = {**VALID_DESCRIPTION, key: bad}
    if Trajectory.from_dict(VALID_DESCRIPTION).to_dict() == description:
        return
    refused(lambda: Trajectory.from_dict(description), key)


@given(st.sampled_from(["x", "amplitude", "points"]))
def test_a_description_with_an_unknown_key_is_refused(key: str) -> None:
    refused(lambda: Trajectory.from_dict({**VALID_DESCRIPTION, key: 1}), key)


@given(st.tuples(st.integers(1, 4), st.integers(1, 4)), st.floats(0.005, 0.13))
def test_a_training_grid_has_the_counted_distinct_lines(counts: tuple[int, int], depth_m: float) -> None:
    grid = training_grid(depth_m, counts=counts)
    assert len(grid) == counts[0] * counts[1]
    assert sorted(t.trajectory_id for t in grid) == list(range(len(grid)))
    assert all(np.isclose(t.end_m[2], depth_m) for t in grid)


@given(
    st.one_of(
        st.tuples(st.integers(max_value=0), st.just(1)),
        st.tuples(st.just(2), NOT_AN_INTEGER),
        st.tuples(HUGE_INTEGERS, HUGE_INTEGERS),
        st.tuples(st.just(1000), st.just(1000)),
        st.sampled_from([b"\x01\x01", "22", {1: 1, 2: 2}]),  # pairs in disguise
        NOT_A_NUMBER,
    )
)
def test_bad_or_oversized_grid_counts_are_refused(bad: Any) -> None:
    refused(lambda: training_grid(counts=bad), "counts")
    refused(lambda: curved_set(counts=bad), "counts")


@given(
    st.one_of(
        NOT_A_NUMBER.filter(lambda v: not isinstance(v, list)),
        st.tuples(NON_FINITE, st.just(0.01)),
        st.sampled_from([(0.01, -0.01), (0.0,), ("-0.01", "0.01"), (True, 0.01), b"\x00\x01", {0: 0, 1: 1}]),
    )
)
def test_a_bad_grid_range_is_refused(bad: Any) -> None:
    refused(lambda: training_grid(x_range_m=bad), "x_range_m")


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1), HUGE_INTEGERS))
def test_a_bad_exploration_count_is_refused(bad: Any) -> None:
    refused(lambda: exploration_curves(bad, 0, training_grid(counts=(2, 2))), "count", bad)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1)))
def test_a_bad_exploration_seed_is_refused(bad: Any) -> None:
    refused(lambda: exploration_curves(2, bad, training_grid(counts=(2, 2))), "seed", bad)


@given(
    st.lists(
        st.tuples(*(st.floats(-0.002, 0.002) for _ in range(2)), st.floats(0.001, 0.004)),
        min_size=1,
        max_size=6,
    )
)
def test_a_user_path_from_the_entry_point_is_finite_along_its_length(
    tail: list[tuple[float, float, float]],
) -> None:
    points = np.cumsum([(0.0, 0.0, 0.0), *tail], axis=0)
    trajectory = user_path(points)
    s = np.linspace(0.0, trajectory.length_m, 7)
    assert trajectory.length_m >= trajectory.chord_length_m * (1 - 1e-9)
    assert all_finite(trajectory.points(s), trajectory.directions(s), trajectory.curvatures(s))
    assert np.allclose(trajectory.point(trajectory.length_m), points[-1])


@given(
    st.one_of(
        NOT_A_NUMBER,
        st.sampled_from(
            [
                [[0, 0, 0], ["0", "0", "0.01"]],
                [[0, 0, 0], [0, 0, 1j]],
                [[0, 0, 0], [True, False, True]],
                [[0, 0, 0]],
                [[0, 0, 0], [0, 0, 0.01, 0]],
                [[0, 0, 0], [0, 0, np.nan]],
            ]
        ),
        st.just(np.zeros((MAX_PATH_POINTS + 1, 3))),
    )
)
def test_bad_path_points_are_refused(bad: Any) -> None:
    refused(lambda: user_path(bad), "points_m")
