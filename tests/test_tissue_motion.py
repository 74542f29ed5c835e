"""Moving supports (``[tissue.motion]``) and targets carried by the foam (``targets_follow_tissue``) from
Python: the default scene's hash is untouched, the options reach the simulator through the scene file, and
insertions under them run and log the deformed path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from needlers.errors import ConfigError
from needlers.provenance import scene_sha256
from needlers.rollout import run_insertion
from needlers.simulation import Simulator
from needlers.targets import StepTargets
from needlers.trajectories import straight
from small_case import SMALL_SCENE

# The content hash of the built-in default scene that the packaged model and the published results record.
DEFAULT_SCENE_SHA256 = "7dfcd552386e29ad2f870761509225ac8f8fd9fef6a799d38212fc5a0cc15826"

SINE = """
[tissue.motion]
kind = "sine"
amplitude_m = [0.005, 0, 0]
frequency_hz = 0.25
phase_rad = 0.0
"""
# The small scene with its targets carried by the foam (its own [trajectory] section gains the key).
FOLLOWING = SMALL_SCENE.replace("[trajectory]\n", "[trajectory]\ntargets_follow_tissue = true\n", 1)
assert FOLLOWING != SMALL_SCENE


def test_the_default_scene_keeps_its_hash_and_leaves_the_options_out() -> None:
    text = Simulator().scene_toml
    assert scene_sha256(text) == DEFAULT_SCENE_SHA256
    assert "motion" not in text and "targets_follow_tissue" not in text
    sim = Simulator()
    assert not sim.targets_follow_tissue
    assert np.array_equal(sim.support_displacement_m, np.zeros(3))


def test_the_options_come_through_the_scene_file_and_change_its_hash() -> None:
    sim = Simulator(FOLLOWING + SINE)
    assert sim.targets_follow_tissue
    assert 'kind = "sine"' in sim.scene_toml and "targets_follow_tissue = true" in sim.scene_toml
    assert scene_sha256(sim.scene_toml) != scene_sha256(Simulator(SMALL_SCENE).scene_toml)
    # Written back, the resolved scene builds the same simulator.
    assert Simulator(sim.scene_toml).scene_toml == sim.scene_toml


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        (
            "[tissue.motion]\nkind = 'sine'\namplitude_m = [0.005, 0, 0]\nfrequency_hz = -1\nphase_rad = 0\n",
            "tissue.motion.frequency_hz",
        ),
        ("[tissue.motion]\nkind = 'sine'\namplitude_mm = [5, 0, 0]\n", "tissue.motion.amplitude_mm"),
        (
            "[tissue.motion]\nkind = 'recorded'\nrecording_csv = 'no/such/file.csv'\n",
            "tissue.motion.recording_csv",
        ),
        ("[trajectory]\ntargets_follow_tissue = 1\n", "trajectory.targets_follow_tissue"),
    ],
)
def test_bad_options_name_their_key(extra: str, key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        Simulator(extra)


def test_a_recorded_motion_is_read_from_its_csv(tmp_path: Path) -> None:
    csv = tmp_path / "breathing.csv"
    csv.write_text("t_s,x_m,y_m,z_m\n0,0.001,0,0\n1,0.003,0,-0.001\n", encoding="utf-8")
    sim = Simulator(SMALL_SCENE + f"[tissue.motion]\nkind = 'recorded'\nrecording_csv = '{csv}'\n")
    for _ in range(50):
        sim.step_command((0.0, 0.0, 0.0))
    # Displacement from the first row, interpolated at 0.5 s.
    assert np.allclose(sim.support_displacement_m, [0.001, 0.0, -0.0005], atol=1e-15)


def test_fixed_targets_are_the_paths_points_and_following_ones_start_there() -> None:
    trajectory = straight((0.002, 0.0, 0.02))
    fixed = StepTargets(trajectory, Simulator(SMALL_SCENE))
    follow_sim = Simulator(FOLLOWING)
    following = StepTargets(trajectory, follow_sim)
    assert not fixed.follow_tissue and following.follow_tissue
    for k in (0, following.steps // 2, following.steps - 1):
        world, _ = fixed.command(k)
        carried, _ = following.command(k)
        assert np.allclose(carried, world, atol=1e-15)
        assert np.allclose(following.reached(k), world, atol=1e-15)
    with pytest.raises(ValueError, match="step `k`"):
        following.reached(following.steps)


def test_targets_outside_the_foam_cannot_follow_it() -> None:
    # A path whose end lies below a 25 mm thick foam.
    thin = FOLLOWING.replace("cells = [4, 4, 6]", "cells = [4, 4, 2]\nsize_m = [0.1, 0.1, 0.025]", 1)
    sim = Simulator(thin)
    path = straight((0.0, 0.0, 0.03))
    with pytest.raises(ValueError, match="outside the foam"):
        StepTargets(path, sim)


def test_an_insertion_under_motion_logs_the_deformed_path() -> None:
    trajectory = straight((0.001, 0.0, 0.02))
    log = run_insertion(trajectory, scene_toml=FOLLOWING + SINE)
    target = log.select("target_x_mm", "target_y_mm", "target_z_mm").to_numpy()
    tip = log.select("tip_x_mm", "tip_y_mm", "tip_z_mm").to_numpy()
    assert np.all(np.isfinite(target)) and np.all(np.isfinite(tip))
    world = np.array(
        [StepTargets(trajectory, Simulator(SMALL_SCENE)).command(k)[0] for k in range(log.height)]
    )
    shift_x = target[:, 0] - world[:, 0] * 1e3
    # The supports move 5 mm sin(pi t / 2) along x; by the end (~1.7 s) about 4.4 mm. The targets, carried by
    # the foam, move most of that way (the needle and the free top face hold the foam back a little).
    t_end = log["time_s"][-1] + 0.01
    supports_mm = 5.0 * np.sin(0.5 * np.pi * t_end)
    assert 0.5 * supports_mm < shift_x[-1] < 1.1 * supports_mm, (shift_x[-1], supports_mm)
    # And the tip follows them: its final error is far below the motion.
    assert np.linalg.norm(tip[-1] - target[-2]) < 0.5 * supports_mm


def test_the_gym_environment_scores_against_the_carried_targets() -> None:
    pytest.importorskip("gymnasium")
    from needlers.gym import InversePolicy, NeedleSteeringEnv, run_episode

    trajectory = straight((0.001, 0.0, 0.02))
    env = NeedleSteeringEnv(scene_toml=FOLLOWING + SINE)
    episode = run_episode(env, InversePolicy(env), options={"trajectory": trajectory})
    assert episode.terminated
    log = run_insertion(trajectory, scene_toml=FOLLOWING + SINE)
    # The environment with the inverse controller is the rollout, step for step, moving targets included.
    targets = np.array([info["target_mm"] for info in episode.infos])
    assert np.allclose(targets, log.select("target_x_mm", "target_y_mm", "target_z_mm").to_numpy(), atol=1e-9)
