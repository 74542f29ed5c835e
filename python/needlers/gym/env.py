"""``NeedleSteeringEnv``: one closed-loop insertion as a Gymnasium episode.

Units are mm (the learning edge of needlers, as the dataset's and the ELM's columns), world frame with ``z``
into the foam and the entry point (the remote centre of motion) at the origin.

- Observation, a ``Dict`` of float64 vectors (3,) taken before the step: ``effector_mm`` (robot base
  position), ``error_mm`` (the step's target, noisy when ``noise_mm`` > 0, minus the tip) and
  ``tip_direction`` (unit vector of the tip's axis). ``effector_mm`` and ``error_mm`` are the ELM's inputs.
  Their boxes are bounds from the scene: the foam's diagonal plus twice the needle's length per coordinate
  (twice that for the error).
- Action: the base translation of the step [mm], a ``Box`` of half-width ``robot_speed_limit_m_s * dt_s``
  per axis (1 mm on the default scene); actions outside it are clipped to it. The base's orientation always
  follows the remote centre of motion.
- Step ``k`` aims at the path point reached at ``(k + 1) dt`` at the insertion speed (the rule of
  :func:`needlers.targets.step_targets`); its reward (:class:`~needlers.gym.reward.Reward`) scores the tip
  after the step against that clean target. With the scene's ``[trajectory] targets_follow_tissue`` the
  targets are the foam's material points (:class:`needlers.targets.StepTargets`): the observation refers to
  the target's predicted place at the end of the step, the reward to where it is then.
- The episode terminates after :func:`needlers.targets.steps_for` steps, when the target has reached the
  path's end. It is truncated when the simulation fails (:class:`~needlers.errors.DivergenceError` or
  :class:`~needlers.errors.SolverError`): ``info["truncation_reason"]`` names the error, the observation
  is the last one computed, the reward scores the tip before the failed step; reset to go on.

So a policy that maps ``(effector_mm, error_mm)`` to the command the rollout would apply reproduces
``needlers simulate`` step for step (``examples/gym_policies.py``).
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from needlers._arrays import FloatArray
from needlers.errors import DivergenceError, InvalidParameterError, SolverError
from needlers.gym.path_sets import PathSource, resolve_paths
from needlers.gym.reward import Reward, RewardKind, entry_gap_m
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator
from needlers.targets import StepTargets
from needlers.trajectories import Trajectory

__all__ = ["ENV_ID", "NeedleSteeringEnv", "Observation"]

ENV_ID = "needlers/NeedleSteering-v0"
_MM = 1e3

Observation = dict[str, FloatArray]
# Gymnasium types a Box's samples as arrays of any float or integer dtype; these are float64 throughout.
_Array = npt.NDArray[Any]


def _vector_space(bound: float) -> spaces.Box:
    return spaces.Box(low=-bound, high=bound, shape=(3,), dtype=np.float64)


def _reach_m(scene_toml: str) -> float:
    """A bound on every coordinate of the base and the tip [m]: the tip stays within a needle's length of
    the foam block (whose corners are within its diagonal of the origin), the base within one of the tip."""
    scene = resolve_scene(scene_toml)
    return float(np.linalg.norm(scene.foam_size_m)) + 2.0 * scene.needle_length_m


class NeedleSteeringEnv(gymnasium.Env[dict[str, Any], _Array]):
    """Steer the needle's tip along a path sampled at reset (see the module notes).

    ``scene_toml``: a scene over the default (``None``: the default scene). ``paths``: the paths sampled
    uniformly at reset (:func:`~needlers.gym.path_sets.resolve_paths`; default the scene's straight grid).
    ``reward`` (``"distance"`` or ``"squared"``) and ``entry_gap_weight``: see
    :class:`~needlers.gym.reward.Reward`. ``noise_mm``: half-width of the uniform noise added per axis to
    the target the observation's error refers to (the dataset's ``target_noise``; the reward uses the clean
    target).

    ``reset(seed=..., options=...)``: ``options={"path_index": i}`` picks path ``i`` of :attr:`paths`,
    ``options={"trajectory": t}`` runs ``t``; otherwise a path is drawn with the environment's generator.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - Gymnasium's class attribute

    def __init__(
        self,
        *,
        scene_toml: str | None = None,
        paths: PathSource = "straight",
        reward: RewardKind = "distance",
        entry_gap_weight: float = 0.0,
        noise_mm: float = 0.0,
    ) -> None:
        self._scene_toml = scene_toml
        self._sim = Simulator(scene_toml)
        self.reward_rule = Reward(reward, entry_gap_weight)
        if isinstance(noise_mm, bool) or not isinstance(noise_mm, (int, float)) or not noise_mm >= 0.0:
            raise InvalidParameterError(f"`noise_mm` must be a finite number >= 0 (mm), got {noise_mm!r}")
        if not np.isfinite(noise_mm):
            raise InvalidParameterError(f"`noise_mm` must be a finite number >= 0 (mm), got {noise_mm!r}")
        self.noise_mm = float(noise_mm)
        self.paths: tuple[Trajectory, ...] = resolve_paths(paths, self._sim.scene_toml)
        self.step_limit_mm = self._sim.step_limit_m * _MM
        self.action_space = _vector_space(self.step_limit_mm)
        reach_mm = _reach_m(self._sim.scene_toml) * _MM
        self.observation_space = spaces.Dict(
            {
                "effector_mm": _vector_space(reach_mm),
                "error_mm": _vector_space(2.0 * reach_mm),
                "tip_direction": _vector_space(1.0),
            }
        )
        self._trajectory: Trajectory | None = None
        self._path_index = -1
        self._step = 0
        self._steps = 0
        self._done = True
        self._target_m = np.zeros(3)
        self._ahead_m = np.zeros(3)
        self._observation: Observation = {}

    @property
    def simulator(self) -> Simulator:
        """The episode's simulator (a policy may query it, e.g. :class:`~needlers.gym.InversePolicy`)."""
        return self._sim

    @property
    def trajectory(self) -> Trajectory:
        """The episode's path; before the first reset an error."""
        if self._trajectory is None:
            raise ResetNeeded("call reset() before asking for the episode's trajectory")
        return self._trajectory

    @property
    def target_m(self) -> FloatArray:
        """The target of the coming step [m], noisy as in the observation's ``error_mm``."""
        return self._target_m.copy()

    @property
    def lookahead_target_m(self) -> FloatArray:
        """The clean path point :attr:`Simulator.lookahead_m` beyond the coming step's target [m]."""
        return self._ahead_m.copy()

    @property
    def steps(self) -> int:
        """Steps of the current episode until it terminates."""
        return self._steps

    def _aim(self) -> None:
        """Targets of the coming step and the observation that refers to them."""
        # After the last step the observation refers to the path's end, as the last step's target.
        clean, self._ahead_m = self._targets.command(min(self._step, self._steps - 1))
        noise = self.np_random.uniform(-self.noise_mm, self.noise_mm, 3) if self.noise_mm > 0 else 0.0
        self._clean_m = clean
        self._target_m = clean + np.asarray(noise) / _MM
        direction = np.clip(self._sim.tip_direction, -1.0, 1.0)
        self._observation = {
            "effector_mm": self._sim.base_position_m * _MM,
            "error_mm": (self._target_m - self._sim.tip_position_m) * _MM,
            "tip_direction": np.asarray(direction, dtype=np.float64),
        }

    def _copy_observation(self) -> Observation:
        return {name: value.copy() for name, value in self._observation.items()}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        chosen = dict(options or {})
        unknown = set(chosen) - {"path_index", "trajectory"}
        if unknown or len(chosen) > 1:
            raise InvalidParameterError(
                f"reset `options` takes one of 'path_index', 'trajectory', got {sorted(chosen)}"
            )
        if "trajectory" in chosen:
            if not isinstance(chosen["trajectory"], Trajectory):
                raise InvalidParameterError(
                    f"reset option `trajectory` must be a Trajectory, got {chosen['trajectory']!r}"
                )
            self._trajectory, self._path_index = chosen["trajectory"], -1
        else:
            index = chosen.get("path_index", int(self.np_random.integers(len(self.paths))))
            if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
                raise InvalidParameterError(f"reset option `path_index` must be an integer, got {index!r}")
            if not 0 <= index < len(self.paths):
                raise InvalidParameterError(
                    f"reset option `path_index` must be in [0, {len(self.paths) - 1}], got {index}"
                )
            self._trajectory, self._path_index = self.paths[int(index)], int(index)
        self._sim.reset()
        start = self._trajectory.point(0.0)
        self._sim.align_needle(self._trajectory.point(self._trajectory.length_m) - start)
        self._step = 0
        self._targets = StepTargets(self._trajectory, self._sim)
        self._steps = self._targets.steps
        self._done = False
        self._aim()
        info = {"path_index": self._path_index, "steps": self._steps}
        return self._copy_observation(), info

    def step(self, action: _Array) -> tuple[dict[str, Any], SupportsFloat, bool, bool, dict[str, Any]]:
        if self._done:
            raise ResetNeeded("the episode has ended (terminated or truncated); call reset()")
        command = np.asarray(action, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(command)):
            raise InvalidParameterError(f"`action` must be 3 finite displacements (mm), got {action!r}")
        command_mm = np.clip(command, -self.step_limit_mm, self.step_limit_mm)
        info: dict[str, Any] = {"step": self._step, "path_index": self._path_index}
        try:
            report = self._sim.step_command(command_mm / _MM)
        except (DivergenceError, SolverError) as error:
            self._done = True
            gap_mm = entry_gap_m(self._sim) * _MM
            error_mm = float(np.linalg.norm(self._clean_m - self._sim.tip_position_m)) * _MM
            info.update(truncation_reason=f"{type(error).__name__}: {error}", tip_error_mm=error_mm)
            reward = self.reward_rule(error_mm, gap_mm)
            return self._copy_observation(), reward, False, True, info
        tip_m = report.tip_position_m
        # Scored against the target where it is after the step (it moves with a moving foam).
        self._clean_m = self._targets.reached(self._step)
        error_mm = float(np.linalg.norm(tip_m - self._clean_m)) * _MM
        gap_mm = entry_gap_m(self._sim) * _MM
        info.update(
            punctured=bool(report.punctured),
            tip_mm=tip_m * _MM,
            target_mm=self._clean_m * _MM,
            tip_error_mm=error_mm,
            entry_gap_mm=gap_mm,
            command_mm=command_mm,
        )
        self._step += 1
        terminated = self._step >= self._steps
        self._done = terminated
        self._aim()
        return self._copy_observation(), self.reward_rule(error_mm, gap_mm), terminated, False, info
