"""A Gymnasium environment for needle steering: ``needlers/NeedleSteering-v0``.

Importing this module registers the environment, so ``gymnasium.make("needlers/NeedleSteering-v0")`` works
after ``import needlers.gym`` (or in one call, ``gymnasium.make("needlers.gym:needlers/NeedleSteering-v0")``,
which is also what worker processes of an asynchronous vector environment need). It requires the optional
dependency ``gymnasium`` (``pip install 'needlers[gym]'``); the rest of needlers does not.

docs/gym.md documents the observation, action, reward, episode and path sets.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as error:  # pragma: no cover - exercised only without the extra installed
    raise ImportError(
        "needlers.gym needs the optional dependency gymnasium: pip install 'needlers[gym]'"
    ) from error

from needlers.gym.env import ENV_ID, NeedleSteeringEnv
from needlers.gym.episodes import Episode, Policy, run_episode
from needlers.gym.path_sets import PATH_SETS, resolve_paths
from needlers.gym.policies import ElmPolicy, InversePolicy
from needlers.gym.reward import REWARD_KINDS, Reward

__all__ = [
    "ENV_ID",
    "PATH_SETS",
    "REWARD_KINDS",
    "ElmPolicy",
    "Episode",
    "InversePolicy",
    "NeedleSteeringEnv",
    "Policy",
    "Reward",
    "resolve_paths",
    "run_episode",
]

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="needlers.gym.env:NeedleSteeringEnv")
