"""The environment's reward: minus the tip's tracking error, optionally with an entry-gap penalty.

Lengths are in mm, as in the observation. With ``e`` the distance from the tip after the step to the step's
clean target and ``g`` the entry gap (:func:`entry_gap_m`), a step's reward is

- ``"distance"``: ``-(e + w g)`` [mm];
- ``"squared"``: ``-(e^2 + w g^2)`` [mm^2];

with ``w = entry_gap_weight`` (0 by default: the paper's tip error alone). The inverse controller trades the
same two quantities in its QP (``[controller] entry_weight``, docs/controller.md); the ELM sees only the tip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from needlers.errors import InvalidParameterError
from needlers.simulation import Simulator

__all__ = ["REWARD_KINDS", "Reward", "RewardKind", "entry_gap_m"]

RewardKind = Literal["distance", "squared"]
REWARD_KINDS: tuple[RewardKind, ...] = ("distance", "squared")


@dataclass(frozen=True)
class Reward:
    """How a step is scored (see the module notes); the constructor checks both fields."""

    kind: RewardKind = "distance"
    entry_gap_weight: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in REWARD_KINDS:
            raise InvalidParameterError(f"`reward` must be one of {list(REWARD_KINDS)}, got {self.kind!r}")
        weight = self.entry_gap_weight
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not math.isfinite(weight):
            raise InvalidParameterError(f"`entry_gap_weight` must be a finite number >= 0, got {weight!r}")
        if weight < 0.0:
            raise InvalidParameterError(f"`entry_gap_weight` must be >= 0, got {weight!r}")

    def __call__(self, tip_error_mm: float, entry_gap_mm: float) -> float:
        if self.kind == "squared":
            return -(tip_error_mm**2 + self.entry_gap_weight * entry_gap_mm**2)
        return -(tip_error_mm + self.entry_gap_weight * entry_gap_mm)


def entry_gap_m(sim: Simulator) -> float:
    """Lateral (x, y) distance [m] from the entry point's rest position (the origin, the remote centre of
    motion) to the needle's axis where it passes the tissue's entry point; 0 before puncture.

    The tissue's entry point moves with the foam, so the gap is measured at the point of the needle's
    centreline closest to it: how far the needle has pushed the entry sideways.
    """
    entry = sim.entry_point_m
    if entry is None:
        return 0.0
    nodes = sim.needle_positions()
    starts, segments = nodes[:-1], np.diff(nodes, axis=0)
    lengths_sq = np.einsum("ij,ij->i", segments, segments)
    along = np.einsum("ij,ij->i", entry[None, :] - starts, segments) / np.maximum(lengths_sq, 1e-300)
    closest = starts + np.clip(along, 0.0, 1.0)[:, None] * segments
    nearest = closest[np.argmin(np.linalg.norm(closest - entry[None, :], axis=1))]
    return float(np.hypot(nearest[0], nearest[1]))
