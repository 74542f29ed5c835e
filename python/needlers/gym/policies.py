"""The project's two controllers as policies of :class:`~needlers.gym.env.NeedleSteeringEnv`.

Each maps an observation to an action [mm] exactly as :func:`needlers.rollout.run_insertion` commands the
base, so an episode driven by one reproduces the ``needlers simulate`` run of the same path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from needlers._arrays import FloatArray
from needlers.elm import ELMRegressor
from needlers.errors import InvalidParameterError
from needlers.gym.env import NeedleSteeringEnv, Observation

__all__ = ["ElmPolicy", "InversePolicy"]

_MM = 1e3


def _unwrapped(env: gymnasium.Env[Any, Any]) -> NeedleSteeringEnv:
    base = env.unwrapped
    if not isinstance(base, NeedleSteeringEnv):
        raise InvalidParameterError(f"`env` must wrap a NeedleSteeringEnv, got {type(base).__name__}")
    return base


@dataclass
class InversePolicy:
    """The inverse FE controller: the QP command toward the coming step's target, with the look-ahead point.

    It reads the target from the environment (the observation holds only the error) and asks its simulator
    for the command; that begins the step, which the environment's next ``step`` finishes with the action.
    Not for vector environments (each sub-environment has its own simulator: use one policy per copy).
    """

    env: gymnasium.Env[Any, Any]

    def __call__(self, observation: Observation) -> FloatArray:
        env = _unwrapped(self.env)
        command = env.simulator.inverse_command(env.target_m, env.lookahead_target_m)
        action: FloatArray = command.displacement_m * _MM
        return action


@dataclass
class ElmPolicy:
    """A trained ELM: ``(effector_mm, error_mm)`` -> command [mm], clipped to ``step_limit_mm`` per axis
    (the paper's rollout rule). Works on single observations and on a vector environment's batches."""

    model: ELMRegressor
    step_limit_mm: float

    def __call__(self, observation: Observation) -> FloatArray:
        inputs = np.concatenate([observation["effector_mm"], observation["error_mm"]], axis=-1)
        command = self.model.predict(np.atleast_2d(inputs))
        clipped: FloatArray = np.clip(command, -self.step_limit_mm, self.step_limit_mm)
        return clipped if inputs.ndim == 2 else clipped[0]
