"""Running one episode of :class:`~needlers.gym.env.NeedleSteeringEnv` with a policy, and its tracking score.

The score is the one ``needlers simulate`` reports (:mod:`needlers.metrics`): the RMSE of the distance from
the tip after each step to the step's clean target, over the steps after which the tip is inside the foam.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium

from needlers._arrays import FloatArray
from needlers.gym.env import Observation

__all__ = ["Episode", "Policy", "run_episode"]

# A policy maps an observation to an action [mm]: InversePolicy, ElmPolicy or any callable.
Policy = Callable[[Observation], FloatArray]


@dataclass
class Episode:
    """One episode: every step's ``info``, the summed reward and how it ended (``truncation_reason`` is
    ``None`` unless the simulation failed)."""

    infos: list[dict[str, Any]] = field(default_factory=list)
    total_reward: float = 0.0
    terminated: bool = False
    truncation_reason: str | None = None

    @property
    def steps(self) -> int:
        return len(self.infos)

    @property
    def punctured_steps(self) -> int:
        return sum(1 for info in self.infos if info.get("punctured", False))

    @property
    def tip_rmse_um(self) -> float:
        """RMSE [um] of the tip error over the punctured steps (NaN if the tip never punctured)."""
        errors = [info["tip_error_mm"] for info in self.infos if info.get("punctured", False)]
        if not errors:
            return math.nan
        return 1e3 * math.sqrt(sum(e * e for e in errors) / len(errors))

    @property
    def final_error_um(self) -> float:
        """Tip error [um] after the last step (NaN for an episode without steps)."""
        return 1e3 * float(self.infos[-1]["tip_error_mm"]) if self.infos else math.nan


def run_episode(
    env: gymnasium.Env[Any, Any],
    policy: Policy,
    *,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
) -> Episode:
    """Resets ``env`` (``seed``, ``options`` as for its ``reset``) and steps it with ``policy`` until the
    episode terminates or is truncated."""
    observation, _ = env.reset(seed=seed, options=options)
    episode = Episode()
    while True:
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        episode.infos.append(info)
        episode.total_reward += float(reward)
        if terminated or truncated:
            episode.terminated = terminated
            episode.truncation_reason = info.get("truncation_reason")
            return episode
