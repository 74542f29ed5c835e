"""The inverse controller on the default scene: full 110 mm straight insertions to the centre and a corner of
the training grid, its invariants at every step (speed limit, remote centre of motion), and command inputs it
must refuse."""

from __future__ import annotations

import numpy as np
import pytest

from needlers.errors import ConfigError, DivergenceError, InvalidParameterError
from needlers.metrics import trajectory_metrics
from needlers.rollout import run_insertion, steps_for
from needlers.simulation import Simulator, read_scene_file
from needlers.trajectories import curved, straight


@pytest.mark.parametrize("end_mm", [(0.0, 0.0, 110.0), (21.0, 9.0, 110.0)], ids=["centre", "corner"])
def test_straight_insertion_to_110_mm_is_followed_within_100_um(end_mm: tuple[float, float, float]) -> None:
    # One corner stands for all four: the mesh is mirror-symmetric about x = 0 and y = 0.
    log = run_insertion(straight(end_m=tuple(c * 1e-3 for c in end_mm)))
    metrics = trajectory_metrics(log)
    rmse_um = float(metrics["tip_rmse_um"][0])
    assert rmse_um <= 100.0, f"tip RMSE {rmse_um:.1f} um"
    limit_mm = Simulator().step_limit_m * 1e3
    commands = log.select("command_x_mm", "command_y_mm", "command_z_mm").to_numpy()
    assert np.abs(commands).max() <= limit_mm + 1e-9


def test_curved_insertion_on_the_default_scene_is_followed_within_1_mm() -> None:
    path = curved(end_m=(0.0, 0.0, 0.11), amplitude_m=0.01, axis="x")
    log = run_insertion(path)  # a divergence would raise
    assert log.height == steps_for(path, Simulator())
    rmse_um = float(trajectory_metrics(log)["tip_rmse_um"][0])
    assert rmse_um <= 1000.0, f"tip RMSE {rmse_um:.0f} um"


def test_curved_insertion_on_the_thin_needle_runs_without_divergence_and_bends_toward_the_curve() -> None:
    # With the thin needle the 1 mm on 10 mm sines are out of reach (docs/controller.md); what must hold is
    # that the run completes and steers: staying on the chord would leave A / sqrt(2) = 7.07 mm RMS.
    scene = read_scene_file("thin-needle")
    amplitude_m = 0.01
    path = curved(end_m=(0.0, 0.0, 0.11), amplitude_m=amplitude_m, axis="x")
    log = run_insertion(path, scene_toml=scene)  # a divergence would raise
    assert log.height == steps_for(path, Simulator(scene))
    rmse_um = float(trajectory_metrics(log)["tip_rmse_um"][0])
    assert rmse_um < 0.8 * amplitude_m / np.sqrt(2.0) * 1e6, f"tip RMSE {rmse_um:.0f} um"
    tip_x_mm = log["tip_x_mm"].to_numpy()
    assert tip_x_mm.max() > 3.0  # the tip left the chord toward the sine's side


def test_base_axis_passes_through_the_rcm_every_step() -> None:
    sim = Simulator("[tissue]\ncells = [4, 4, 6]\n")
    worst = 0.0
    for k in range(120):
        target = np.array([0.0005, -0.0003, 1.16e-4 * (k + 1)])
        report, command = sim.step_inverse(target)
        w, x, y, z = report.base_rotation_wxyz
        # Rotated +z axis of the base.
        axis = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
        to_rcm = -report.base_position_m
        worst = max(worst, float(np.linalg.norm(to_rcm - axis * axis.dot(to_rcm))))
        assert np.abs(command.displacement_m).max() <= sim.step_limit_m + 1e-12
        assert command.status == "solved"
    assert worst < 1e-6


@pytest.mark.parametrize("value", [[0.0, 0.0, 2e-3], [np.nan, 0.0, 0.0]])
def test_commands_beyond_the_speed_limit_or_not_finite_are_refused(value: list[float]) -> None:
    sim = Simulator("[tissue]\ncells = [4, 4, 6]\n")
    with pytest.raises(InvalidParameterError, match="displacement"):
        sim.step_command(value)
    assert sim.step_index == 0


def test_a_command_taking_the_base_below_the_foams_top_face_stops_the_run_and_keeps_the_state() -> None:
    # A 12 mm needle pushed down at 1 mm per step: its base reaches the top face (z = 0) after about 12 steps.
    sim = Simulator(
        "[tissue]\ncells = [4, 4, 6]\n[needle]\nlength_m = 0.012\nelements = 6\n"
        "[controller]\nrobot_speed_limit_m_s = 0.1\n"
    )
    down = [0.0, 0.0, sim.step_limit_m]
    for _ in range(40):
        before = sim.base_position_m.copy()
        if before[2] + down[2] > 0.0:
            break
        sim.step_command(down)
    else:
        pytest.fail("the base never reached the top face")
    steps = sim.step_index
    with pytest.raises(DivergenceError, match=rf"step {steps}: .*below the foam's top face"):
        sim.step_command(down)
    assert sim.step_index == steps
    np.testing.assert_array_equal(sim.base_position_m, before)


@pytest.mark.parametrize("ahead", [[np.nan, 0.0, 0.01], [0.0, 0.01]])
def test_a_bad_look_ahead_target_is_refused_by_name(ahead: list[float]) -> None:
    sim = Simulator("[tissue]\ncells = [4, 4, 6]\n")
    with pytest.raises(InvalidParameterError, match="ahead_m"):
        sim.step_inverse((0.0, 0.0, 0.001), ahead)
    assert sim.step_index == 0


def test_the_kept_tangent_reports_its_refactorisations_and_tracks_the_exact_step() -> None:
    coarse = "[tissue]\ncells = [4, 4, 6]\n"
    exact = Simulator(coarse + "[simulation]\ntangent_max_rotation_rad = 0.0\n")
    kept = Simulator(coarse)
    flags: list[bool] = []
    worst_m = 0.0
    for k in range(80):
        target = np.array([0.0005, -0.0003, 1.16e-4 * (k + 1)])
        report_exact, _ = exact.step_inverse(target)
        report_kept, _ = kept.step_inverse(target)
        assert report_exact.tissue_refactorized
        flags.append(report_kept.tissue_refactorized)
        difference_m = report_exact.tip_position_m - report_kept.tip_position_m
        worst_m = max(worst_m, float(np.linalg.norm(difference_m)))
    assert flags[0], "the first step has no factorisation to keep"
    assert 1 < flags.count(False) < len(flags)
    assert worst_m < 10e-6


def test_a_negative_tangent_tolerance_is_refused_by_name() -> None:
    with pytest.raises(ConfigError, match=r"simulation\.tangent_max_rotation_rad"):
        Simulator("[simulation]\ntangent_max_rotation_rad = -0.01\n")
