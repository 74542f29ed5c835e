"""Tip-tracking metrics: pairing of targets with the tip after each step, puncture filter, summaries."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import polars as pl
import pytest

from needlers.errors import InvalidParameterError
from needlers.metrics import aligned_errors, summarise, trajectory_metrics
from needlers.rollout import run_insertion
from needlers.simulation import Simulator, StepReport
from needlers.trajectories import straight
from small_case import SMALL_SCENE

STEP_MM = 0.116


def log(
    trajectory_id: int, steps: int, offset_mm: tuple[float, float, float], punctured_from: int = 0
) -> pl.DataFrame:
    """A rollout-like log (row k holds the tip before step k) whose tip after each step sits ``offset_mm``
    from that step's target once punctured (from row ``punctured_from`` on), and 5 mm off before."""
    depth = STEP_MM * (np.arange(steps) + 1)
    target = np.column_stack([np.zeros(steps), np.zeros(steps), depth])
    after = target + np.where((np.arange(steps) + 1 >= punctured_from)[:, None], offset_mm, (5.0, 0.0, 0.0))
    before = np.vstack([[0.0, 0.0, -0.5], after[:-1]])
    columns: dict[str, Any] = {
        "trajectory_kind": ["straight"] * steps,
        "trajectory_id": [trajectory_id] * steps,
        "step": np.arange(steps),
        "punctured": np.arange(steps) >= punctured_from,
        "command_time_s": np.full(steps, 2e-3),
    }
    for i, a in enumerate("xyz"):
        columns[f"tip_{a}_mm"] = before[:, i]
        columns[f"target_{a}_mm"] = target[:, i]
    return pl.DataFrame(columns)


def test_a_tip_on_the_target_after_every_step_has_zero_error() -> None:
    metrics = trajectory_metrics(log(0, 50, (0.0, 0.0, 0.0)))
    row = metrics.row(0, named=True)
    assert row["tip_rmse_um"] == pytest.approx(0.0, abs=1e-9)
    assert row["final_error_um"] == pytest.approx(0.0, abs=1e-9)
    assert row["steps"] == 50 and row["punctured_steps"] == 49  # the last target has no later tip
    assert row["median_command_ms"] == pytest.approx(2.0)


def test_only_punctured_steps_count_and_the_error_is_a_distance_in_um() -> None:
    metrics = trajectory_metrics(log(0, 60, (0.03, 0.04, 0.0), punctured_from=10)).row(0, named=True)
    # 3-4-5 triangle: 50 um on every punctured step, whereas the 5 mm before puncture are left out.
    assert metrics["tip_rmse_um"] == pytest.approx(50.0)
    assert metrics["max_error_um"] == pytest.approx(50.0)
    # Steps 9..58: the tip after them (rows 10..59) is inside; step 59 has no later tip.
    assert metrics["punctured_steps"] == 50


def test_the_final_tip_pairs_with_the_last_target() -> None:
    frame = log(3, 20, (0.0, 0.0, 0.0))
    final = pl.DataFrame(
        {
            "trajectory_kind": ["straight"],
            "trajectory_id": [3],
            "tip_x_mm": [0.1],
            "tip_y_mm": [0.0],
            "tip_z_mm": [20 * STEP_MM],
            "punctured": [True],
        }
    )
    errors = aligned_errors(frame, final_tips=final)
    assert errors.height == 20
    assert errors["error_um"][-1] == pytest.approx(100.0)
    row = trajectory_metrics(frame, final_tips=final).row(0, named=True)
    assert row["final_error_um"] == pytest.approx(100.0)
    assert row["tip_rmse_um"] == pytest.approx(100.0 / math.sqrt(20))


def test_metrics_are_per_trajectory_and_summaries_per_group() -> None:
    frame = pl.concat(
        [log(1, 30, (0.0, 0.02, 0.0)), log(0, 30, (0.01, 0.0, 0.0)), log(2, 30, (0.0, 0.0, 0.03))]
    )
    metrics = trajectory_metrics(frame)
    assert metrics["trajectory_id"].to_list() == [0, 1, 2]
    assert metrics["tip_rmse_um"].to_list() == pytest.approx([10.0, 20.0, 30.0])
    summary = summarise(metrics, by=["trajectory_kind"]).row(0, named=True)
    assert summary["trajectories"] == 3 and summary["unpunctured"] == 0
    assert summary["tip_rmse_mean_um"] == pytest.approx(20.0)
    assert summary["tip_rmse_std_um"] == pytest.approx(10.0)  # sample std


def test_a_trajectory_that_never_punctures_has_no_rmse() -> None:
    frame = pl.concat([log(0, 20, (0.0, 0.0, 0.0), punctured_from=100), log(1, 20, (0.01, 0.0, 0.0))])
    metrics = trajectory_metrics(frame)
    assert math.isnan(metrics["tip_rmse_um"][0]) and metrics["punctured_steps"][0] == 0
    summary = summarise(metrics, by=["trajectory_kind"]).row(0, named=True)
    assert summary["unpunctured"] == 1
    assert summary["tip_rmse_mean_um"] == pytest.approx(10.0)


def test_missing_columns_are_named() -> None:
    with pytest.raises(InvalidParameterError, match="target_x_mm"):
        trajectory_metrics(log(0, 5, (0.0, 0.0, 0.0)).drop("target_x_mm"))


def test_pairs_match_the_simulator_tip_after_each_step() -> None:
    """On a real rollout, the next row's tip is the tip the simulator reports after the step."""
    after: list[np.ndarray[Any, Any]] = []
    punctured: list[bool] = []

    def keep(sim: Simulator, report: StepReport, row: dict[str, Any]) -> None:
        after.append(report.tip_position_m * 1e3)
        punctured.append(report.punctured)

    frame = run_insertion(straight((0.001, 0.0, 0.008)), scene_toml=SMALL_SCENE, on_report=keep)
    tips = np.array(after)
    final = pl.DataFrame(
        {
            "trajectory_kind": ["straight"],
            "trajectory_id": [0],
            **{f"tip_{a}_mm": [tips[-1, i]] for i, a in enumerate("xyz")},
            "punctured": [punctured[-1]],
        }
    )
    errors = aligned_errors(frame, final_tips=final)
    targets = frame.select("target_x_mm", "target_y_mm", "target_z_mm").to_numpy()
    expected_um = np.linalg.norm(tips - targets, axis=1) * 1e3
    np.testing.assert_allclose(errors["error_um"].to_numpy(), expected_um, rtol=1e-12, atol=1e-9)
    assert errors["punctured"].to_list() == punctured
