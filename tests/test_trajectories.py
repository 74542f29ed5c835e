"""Trajectory geometry: end points, the sine overlay, target timing, the grids and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from needlers.errors import InvalidParameterError
from needlers.trajectories import (
    EXPLORATION_ID_BASE,
    Trajectory,
    curved,
    curved_set,
    exploration_curves,
    straight,
    training_grid,
)

SPEED = 0.0116


def test_straight_runs_from_start_to_end_at_the_insertion_speed() -> None:
    t = straight(end_m=(0.01, -0.005, 0.11))
    assert t.kind == "straight" and t.trajectory_id == 0
    assert t.length_m == pytest.approx(math.dist((0, 0, 0), (0.01, -0.005, 0.11)), rel=1e-12)
    np.testing.assert_allclose(t.point(0.0), [0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(t.point(t.length_m), [0.01, -0.005, 0.11], atol=1e-15)
    after_one_second = t.target_at(1.0, SPEED)
    assert np.linalg.norm(after_one_second) == pytest.approx(SPEED, rel=1e-12)
    assert t.duration_s(SPEED) == pytest.approx(t.length_m / SPEED)


def test_target_stays_at_the_end_after_the_duration() -> None:
    t = straight(end_m=(0.0, 0.0, 0.05), start_m=(0.0, 0.0, 0.01))
    end = np.array([0.0, 0.0, 0.05])
    np.testing.assert_allclose(t.target_at(t.duration_s(SPEED), SPEED), end, atol=1e-15)
    np.testing.assert_allclose(t.target_at(1000.0, SPEED), end, atol=1e-15)
    np.testing.assert_allclose(t.point(-1.0), [0.0, 0.0, 0.01], atol=1e-15)


def test_point_beyond_continues_along_the_final_tangent() -> None:
    line = straight(end_m=(0.0, 0.0, 0.05))
    np.testing.assert_allclose(line.point_beyond(0.02), line.point(0.02), atol=1e-15)
    np.testing.assert_allclose(line.point_beyond(0.07), [0.0, 0.0, 0.07], atol=1e-12)
    wave = curved(end_m=(0.0, 0.0, 0.1), amplitude_m=0.01, axis="x")
    # d/du of A sin(pi u / S) at u = S is -A pi / S: the extension heads back across the line.
    beyond = wave.point_beyond(wave.length_m + 0.01)
    slope = -0.01 * math.pi / 0.1
    np.testing.assert_allclose(
        beyond, np.array([slope, 0.0, 1.0]) * 0.01 / math.hypot(slope, 1.0) + [0, 0, 0.1], atol=1e-8
    )
    with pytest.raises(InvalidParameterError, match="s_m"):
        line.point_beyond(float("nan"))


@pytest.mark.parametrize("axis", ["x", "y"])
def test_curved_starts_and_ends_on_the_line_with_the_amplitude_at_mid_path(axis: str) -> None:
    end = np.array([0.012, -0.006, 0.11])
    t = curved(end_m=tuple(end), amplitude_m=0.01, axis=axis, trajectory_id=7)  # type: ignore[arg-type]
    assert t.kind == "curved" and t.trajectory_id == 7
    np.testing.assert_allclose(t.point(0.0), [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(t.point(t.length_m), end, atol=1e-12)
    # Write every point as u * direction + w * axis: w is the overlay, u the position along the line.
    chord = float(np.linalg.norm(end))
    basis = np.column_stack([end / chord, np.eye(3)[0 if axis == "x" else 1]])
    points = t.points(np.linspace(0.0, t.length_m, 4001))
    (u, w), *_ = np.linalg.lstsq(basis, points.T, rcond=None)
    np.testing.assert_allclose(basis @ np.vstack([u, w]), points.T, atol=1e-12)  # only along the axis
    peak = int(np.argmax(w))
    assert w[peak] == pytest.approx(0.01, abs=1e-8)
    assert u[peak] == pytest.approx(chord / 2, abs=5e-5)
    np.testing.assert_allclose(w, 0.01 * np.sin(np.pi * u / chord), atol=1e-9)
    assert t.length_m > chord


def test_curved_target_advances_along_the_arc_at_the_insertion_speed() -> None:
    t = curved(end_m=(0.0, 0.0, 0.11), amplitude_m=0.01, axis="y")
    dt = 0.01
    targets = np.array([t.target_at(k * dt, SPEED) for k in range(0, 1200)])
    steps = np.linalg.norm(np.diff(targets, axis=0), axis=1)
    moving = steps[: int(t.length_m / (SPEED * dt)) - 1]
    # Chords of a gently curved path equal the arc advanced to well below a nanometre.
    np.testing.assert_allclose(moving, SPEED * dt, rtol=1e-6)
    np.testing.assert_allclose(targets[-1], [0.0, 0.0, 0.11], atol=1e-12)


def test_training_grid_is_15_by_7_at_3_mm_pitch() -> None:
    grid = training_grid()
    assert len(grid) == 105
    assert [t.trajectory_id for t in grid] == list(range(105))
    ends = np.array([t.end_m for t in grid])
    np.testing.assert_allclose(ends[:, 2], 0.11)
    xs, ys = np.unique(ends[:, 0].round(9)), np.unique(ends[:, 1].round(9))
    assert xs.size == 15 and ys.size == 7
    np.testing.assert_allclose(np.diff(xs), 0.003, atol=1e-12)
    np.testing.assert_allclose(np.diff(ys), 0.003, atol=1e-12)
    assert xs[0] == pytest.approx(-0.021) and ys[-1] == pytest.approx(0.009)
    assert all(t.kind == "straight" and t.start_m == (0.0, 0.0, 0.0) for t in grid)


def test_training_grid_honours_counts_and_depth() -> None:
    grid = training_grid(depth_m=0.05, counts=(3, 2))
    assert len(grid) == 6
    np.testing.assert_allclose([t.end_m[2] for t in grid], 0.05)
    assert grid[1].end_m[0] == pytest.approx(0.0) and grid[3].end_m[1] == pytest.approx(0.009)


def test_curved_set_has_200_paths_with_endpoints_off_the_training_grid() -> None:
    paths = curved_set()
    assert len(paths) == 200
    assert [t.trajectory_id for t in paths] == list(range(200))
    assert {t.axis for t in paths[:100]} == {"x"} and {t.axis for t in paths[100:]} == {"y"}
    assert all(t.kind == "curved" and t.amplitude_m == 0.01 for t in paths)
    ends = np.array([t.end_m for t in paths[:100]])
    np.testing.assert_allclose(ends, np.array([t.end_m for t in paths[100:]]))
    assert np.unique(ends.round(9), axis=0).shape[0] == 100
    # Every coordinate sits half a pitch between training-grid lines.
    for coordinate, low in ((ends[:, 0], -0.021), (ends[:, 1], -0.009)):
        np.testing.assert_allclose(np.mod((coordinate - low) / 0.003, 1.0), 0.5, atol=1e-9)
    training = np.array([t.end_m for t in training_grid()])
    distances = np.linalg.norm(ends[:, None, :] - training[None, :, :], axis=2)
    assert distances.min() > 0.002
    np.testing.assert_allclose(ends.mean(axis=0)[:2], [0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(
    "trajectory",
    [straight((0.02, 0.0, 0.1), trajectory_id=3), curved((0.0, 0.01, 0.11), amplitude_m=-0.005, axis="y")],
)
def test_json_round_trip(trajectory: Trajectory) -> None:
    text = json.dumps(trajectory.to_dict())
    assert Trajectory.from_dict(json.loads(text)) == trajectory


@pytest.mark.parametrize(
    ("build", "pattern"),
    [
        (lambda: straight((0.0, 0.0, 0.05), start_m=(0.0, 0.0, 0.05)), r"zero-length.*0\.05"),
        (lambda: straight((0.06, 0.0, 0.1)), r"`end_m` must lie inside the foam.*0\.06"),
        (lambda: straight((0.0, 0.0, 0.0)), r"`end_m` must lie inside the foam.*z in \(0, 0\.14\]"),
        (lambda: straight((0.0, 0.0, 0.15)), r"`end_m` must lie inside the foam.*0\.15"),
        (lambda: straight((0.0, 0.0, -0.01)), r"`end_m`.*-0\.01"),
        (lambda: straight((0.0, math.nan, 0.1)), r"`end_m` must be finite.*nan"),
        (lambda: straight((0.0, 0.1)), r"`end_m` must have shape \(3,\), got \(2,\)"),
        (lambda: straight((0.0, 0.0, 0.1), start_m=(0.0, 0.0, math.inf)), r"`start_m` must be finite"),
        (lambda: curved((0.0, 0.0, 0.1), amplitude_m=math.nan), r"`amplitude_m` must be finite.*nan"),
        (lambda: curved((0.04, 0.0, 0.1), amplitude_m=0.03), r"`amplitude_m` = 0\.03.*outside the foam"),
        (lambda: curved((0.0, 0.0, 0.1), axis="z"), r"`axis` must be 'x' or 'y', got 'z'"),  # type: ignore[arg-type]
        (lambda: straight((0.0, 0.0, 0.1), trajectory_id=-1), r"`trajectory_id`.*-1"),
        (lambda: straight((0.0, 0.0, 0.1)).target_at(1.0, 0.0), r"`speed_m_s` must be > 0, got 0\.0"),
        (lambda: straight((0.0, 0.0, 0.1)).target_at(1.0, -0.01), r"`speed_m_s` must be > 0, got -0\.01"),
        (lambda: straight((0.0, 0.0, 0.1)).target_at(1.0, math.nan), r"`speed_m_s` must be finite, got nan"),
        (lambda: straight((0.0, 0.0, 0.1)).target_at(-1.0, 0.01), r"`time_s` must be >= 0, got -1\.0"),
        (
            lambda: training_grid(counts=(0, 7)),
            r"`counts` must be two integers >= 1 with a product of at most 10000, got \(0, 7\)",
        ),
        (lambda: training_grid(depth_m=0.0), r"`depth_m` must be > 0, got 0\.0"),
        (lambda: training_grid(depth_m=0.2), r"`end_m` must lie inside the foam"),
        (lambda: Trajectory.from_dict({"kind": "straight", "end_m": [0, 0, 0.1]}), r"lacks keys.*start_m"),
        (
            lambda: Trajectory.from_dict({**straight((0.0, 0.0, 0.1)).to_dict(), "speed": 1}),
            r"unknown trajectory keys \['speed'\]",
        ),
    ],
)
def test_bad_input_names_the_parameter_and_value(build: object, pattern: str) -> None:
    with pytest.raises(InvalidParameterError, match=pattern):
        build()  # type: ignore[operator]


def test_exploration_curves_are_seeded_random_curves_around_the_training_lines() -> None:
    grid = training_grid()
    curves = exploration_curves(40, seed=7, around=grid)
    assert [c.trajectory_id for c in curves] == [EXPLORATION_ID_BASE + i for i in range(40)]
    assert curves == exploration_curves(40, seed=7, around=grid)  # the seed fixes the set
    assert curves != exploration_curves(40, seed=8, around=grid)
    ends = np.array([c.end_m for c in curves])
    # the square circumscribing the 42 x 18 mm training endpoints: 42 x 42 mm, at their 110 mm depth
    assert np.all(np.abs(ends[:, :2]) <= 0.021) and np.all(ends[:, 2] == 0.11)
    assert np.max(np.abs(ends[:, 1])) > 0.009  # wider than the training grid along y
    amplitudes = np.array([c.amplitude_m for c in curves])
    assert np.all((np.abs(amplitudes) >= 0.036 * 0.11) & (np.abs(amplitudes) <= 0.11 * 0.11))
    assert (amplitudes > 0).any() and (amplitudes < 0).any()
    assert {c.axis for c in curves} == {"x", "y"} and {c.kind for c in curves} == {"curved"}
    assert exploration_curves(0, seed=7, around=[]) == []
    with pytest.raises(InvalidParameterError, match="`count` must be an integer >= 0 and <= 10000, got -1"):
        exploration_curves(-1, seed=7, around=grid)
    with pytest.raises(InvalidParameterError, match="need the straight trajectories"):
        exploration_curves(2, seed=7, around=[])
