"""``needlers.gym``: the environment's spaces, episodes, rewards and failures, and its agreement with
``needlers simulate`` for both controllers (small scene, short paths)."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env

import needlers.gym
from needlers.errors import DivergenceError, InvalidParameterError, SceneMismatchWarning
from needlers.gym import ElmPolicy, InversePolicy, NeedleSteeringEnv, run_episode
from needlers.paths import path
from needlers.rollout import steps_for
from needlers.runs import load_controller, simulate
from needlers.simulation import Simulator
from needlers.trajectories import Trajectory, straight
from small_case import SMALL_SCENE

SHORT = straight((0.002, 0.001, 0.008))
# A user path 9 mm deep: a 0.05 mm sine in x and a drift in y (curvature about 6 1/m, within the needle's 10).
_Z_MM = np.linspace(0.0, 9.0, 4)
BENT = path(np.column_stack([0.05 * np.sin(np.pi * _Z_MM / 9.0), 0.02 * (_Z_MM / 9.0) ** 2, _Z_MM]) * 1e-3)


def small_env(**kwargs: Any) -> NeedleSteeringEnv:
    kwargs.setdefault("paths", [SHORT])
    return NeedleSteeringEnv(scene_toml=SMALL_SCENE, **kwargs)


def test_the_environment_passes_gymnasiums_checker() -> None:
    check_env(small_env(paths=[SHORT, BENT]), skip_render_check=True)


def test_spaces_are_in_mm_and_the_action_box_is_the_robot_speed_limit_per_step() -> None:
    env = small_env()
    limit_mm = Simulator(SMALL_SCENE).step_limit_m * 1e3
    assert isinstance(env.action_space, gymnasium.spaces.Box)
    assert np.all(env.action_space.high == limit_mm) and np.all(env.action_space.low == -limit_mm)
    assert set(env.observation_space.keys()) == {"effector_mm", "error_mm", "tip_direction"}
    observation, info = env.reset(seed=0)
    assert info == {"path_index": 0, "steps": steps_for(SHORT, Simulator(SMALL_SCENE))}
    sim = env.simulator
    np.testing.assert_allclose(observation["effector_mm"], sim.base_position_m * 1e3)
    # The first step aims at the path point one step along: dt * insertion speed from the entry point.
    first_target = SHORT.point(sim.dt_s * sim.insertion_speed_m_s)
    np.testing.assert_allclose(observation["error_mm"], (first_target - sim.tip_position_m) * 1e3)
    assert np.linalg.norm(observation["tip_direction"]) == pytest.approx(1.0)


def test_an_action_beyond_the_box_is_clipped_to_it() -> None:
    env = small_env()
    before, _ = env.reset(seed=0)
    after, _, _, _, info = env.step(np.array([5.0, -5.0, 0.05]))
    limit_mm = env.step_limit_mm
    np.testing.assert_allclose(info["command_mm"], [limit_mm, -limit_mm, 0.05])
    moved = after["effector_mm"] - before["effector_mm"]
    np.testing.assert_allclose(moved, [limit_mm, -limit_mm, 0.05], atol=1e-9)


def test_make_and_make_vec_use_the_registered_id() -> None:
    env = gymnasium.make(needlers.gym.ENV_ID, scene_toml=SMALL_SCENE, paths=[SHORT])
    assert isinstance(env.unwrapped, NeedleSteeringEnv)
    vector = gymnasium.make_vec(
        needlers.gym.ENV_ID,
        num_envs=2,
        vectorization_mode="sync",
        scene_toml=SMALL_SCENE,
        paths=[SHORT, BENT],
    )
    observations, _ = vector.reset(seed=3)
    assert observations["error_mm"].shape == (2, 3)
    for _ in range(3):
        observations, rewards, terminated, truncated, _ = vector.step(np.zeros((2, 3)))
    assert rewards.shape == (2,) and not terminated.any() and not truncated.any()
    assert np.all(rewards <= 0.0)
    vector.close()


def test_seeded_resets_sample_paths_reproducibly() -> None:
    env = small_env(paths=[SHORT, BENT, straight((-0.002, 0.0, 0.008))])
    drawn = [env.reset(seed=seed)[1]["path_index"] for seed in range(12)]
    again = [env.reset(seed=seed)[1]["path_index"] for seed in range(12)]
    assert drawn == again
    assert set(drawn) == {0, 1, 2}
    _, info = env.reset(options={"path_index": 1})
    assert info["path_index"] == 1 and env.trajectory == BENT
    env.reset(options={"trajectory": SHORT})
    assert env.trajectory == SHORT


def test_path_sets_come_from_the_scene() -> None:
    env = small_env(paths=["straight", "curved"])
    kinds = [t.kind for t in env.paths]
    # The small scene's trajectory section: a 3 x 2 straight grid and 2 x 1 endpoints with two sine axes.
    assert kinds == ["straight"] * 6 + ["curved"] * 4
    assert all(t.end_m[2] == pytest.approx(0.02) for t in env.paths)


def test_the_episode_terminates_at_the_path_end_and_then_needs_a_reset() -> None:
    env = small_env()
    episode = run_episode(env, lambda observation: np.zeros(3), seed=0)
    assert episode.terminated and episode.truncation_reason is None
    assert episode.steps == steps_for(SHORT, Simulator(SMALL_SCENE))
    np.testing.assert_allclose(episode.infos[-1]["target_mm"], np.array(SHORT.end_m) * 1e3)
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(3))


def test_rewards_are_minus_the_tip_error_with_the_chosen_options() -> None:
    runs = {}
    for reward, weight in (("distance", 0.0), ("squared", 0.0), ("distance", 2.0)):
        env = small_env(reward=reward, entry_gap_weight=weight)
        policy = InversePolicy(env)
        observation, _ = env.reset(seed=0)
        rows = []
        for _ in range(40):
            observation, value, _, _, info = env.step(policy(observation))
            rows.append((float(value), info["tip_error_mm"], info["entry_gap_mm"], info["punctured"]))
        runs[(reward, weight)] = rows
    for value, error, _, _ in runs[("distance", 0.0)]:
        assert value == pytest.approx(-error)
    for value, error, _, _ in runs[("squared", 0.0)]:
        assert value == pytest.approx(-(error**2))
    penalised = runs[("distance", 2.0)]
    for value, error, gap, _ in penalised:
        assert value == pytest.approx(-(error + 2.0 * gap))
    # Before puncture there is no entry point, hence no gap; inside, the needle pushes the entry sideways.
    assert all(gap == 0.0 for _, _, gap, punctured in penalised if not punctured)
    assert any(gap > 0.0 for _, _, gap, _ in penalised)


def test_a_diverging_simulation_truncates_the_episode_and_names_the_error(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    env = small_env()
    original = Simulator.step_command
    calls = [0]

    def step_then_fail(self: Simulator, displacement_m: Any) -> Any:
        calls[0] += 1
        if calls[0] > 5:
            raise DivergenceError("simulation diverged: step 5: non-finite tissue velocity")
        return original(self, displacement_m)

    monkeypatch.setattr(Simulator, "step_command", step_then_fail)
    observation, _ = env.reset(seed=0)
    for _ in range(5):
        observation, _, terminated, truncated, _ = env.step(np.zeros(3))
        assert not (terminated or truncated)
    tip_mm = env.simulator.tip_position_m * 1e3
    kept, reward, terminated, truncated, info = env.step(np.zeros(3))
    assert truncated and not terminated
    assert info["truncation_reason"].startswith("DivergenceError: simulation diverged: step 5")
    for name, value in observation.items():  # the last observation computed is kept
        np.testing.assert_array_equal(kept[name], value)
    target_mm = np.array(SHORT.point(6 * env.simulator.dt_s * env.simulator.insertion_speed_m_s)) * 1e3
    assert float(reward) == pytest.approx(-np.linalg.norm(target_mm - tip_mm))
    with pytest.raises(ResetNeeded):
        env.step(np.zeros(3))


def _agreement(tmp_path: Path, controller: str, trajectory: Trajectory) -> tuple[float, float, int, int]:
    """Tip RMSE and steps of one episode and of the ``needlers simulate`` run of the same path. The ELM is
    the packaged model, trained on the default scene: on the small scene it steers poorly, but the same
    policy must still give the same run."""
    env = small_env(paths=[trajectory])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SceneMismatchWarning)
        if controller == "inverse":
            policy: Any = InversePolicy(env)
        else:
            elm = load_controller("elm", None, scene_text=env.simulator.scene_toml, allow_scene_mismatch=True)
            assert elm != "inverse"
            policy = ElmPolicy(elm.model, env.step_limit_mm)
        episode = run_episode(env, policy, options={"path_index": 0})
        summary = simulate(
            tmp_path / controller,
            controller=controller,
            trajectory=trajectory,
            scene_toml=SMALL_SCENE,
            allow_scene_mismatch=True,
        )
    assert summary.tip_rmse_um is not None
    return episode.tip_rmse_um, summary.tip_rmse_um, episode.steps, summary.steps


@pytest.mark.parametrize(("controller", "trajectory"), [("inverse", BENT), ("elm", SHORT)])
def test_the_controllers_as_policies_reproduce_needlers_simulate(
    tmp_path: Path, controller: str, trajectory: Trajectory
) -> None:
    env_rmse, simulate_rmse, env_steps, simulate_steps = _agreement(tmp_path, controller, trajectory)
    assert env_steps == simulate_steps
    assert math.isfinite(env_rmse) and env_rmse > 0.0
    assert env_rmse == pytest.approx(simulate_rmse, rel=1e-9, abs=1e-9)


def test_bad_arguments_name_the_parameter_and_what_was_expected() -> None:
    with pytest.raises(
        InvalidParameterError, match=r"`reward` must be one of \['distance', 'squared'\], got 'cubic'"
    ):
        small_env(reward="cubic")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="`entry_gap_weight` must be >= 0, got -1"):
        small_env(entry_gap_weight=-1.0)
    with pytest.raises(InvalidParameterError, match="`noise_mm` must be a finite number >= 0"):
        small_env(noise_mm=-0.1)
    with pytest.raises(InvalidParameterError, match="unknown path set 'zigzag'"):
        small_env(paths="zigzag")
    env = small_env()
    with pytest.raises(InvalidParameterError, match=r"`path_index` must be in \[0, 0\], got 4"):
        env.reset(options={"path_index": 4})
    with pytest.raises(InvalidParameterError, match="takes one of 'path_index', 'trajectory'"):
        env.reset(options={"path": 0})


def test_noise_perturbs_the_observed_error_only_and_is_seeded() -> None:
    noisy, clean = small_env(noise_mm=0.25), small_env()
    a, _ = noisy.reset(seed=7)
    b, _ = noisy.reset(seed=7)
    c, _ = clean.reset(seed=7)
    np.testing.assert_array_equal(a["error_mm"], b["error_mm"])
    offset = a["error_mm"] - c["error_mm"]
    assert np.all(np.abs(offset) <= 0.25) and np.any(offset != 0.0)
    _, reward_noisy, *_ = noisy.step(np.zeros(3))
    _, reward_clean, *_ = clean.step(np.zeros(3))
    assert reward_noisy == reward_clean  # scored against the clean target


def test_importing_needlers_does_not_need_gymnasium() -> None:
    code = (
        "import sys; import needlers, needlers.runs, needlers.evaluate, needlers.paths, needlers.cli; "
        "assert 'gymnasium' not in sys.modules, 'gymnasium imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
