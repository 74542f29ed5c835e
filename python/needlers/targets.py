"""The targets of an insertion's steps, fixed in the world or carried by the foam.

Step ``k`` aims at the trajectory point reached at the end of the step, ``(k + 1) dt`` at the insertion speed
(:func:`step_targets`). With the scene's ``[trajectory] targets_follow_tissue = true`` every such point (and
its look-ahead point) is instead a material point of the foam, located in the rest mesh when the insertion
starts, and its position is read from the deformed mesh:

- :meth:`StepTargets.command` is what the controller aims at: the material point where it is now, moved on by
  one step at its current velocity (its predicted place at the end of the step, when the tip is measured);
- :meth:`StepTargets.reached` is what the step is scored against: the material point where it is at the end of
  the step (call it after the step).

Without the option both are the fixed trajectory point. Look-ahead points beyond the foam (past the end of a
deep path) stay fixed in the world: there is no material there to carry them.
"""

from __future__ import annotations

import numpy as np

from needlers._arrays import FloatArray
from needlers.errors import InvalidParameterError
from needlers.scenes import ResolvedScene
from needlers.simulation import Simulator
from needlers.trajectories import Trajectory

__all__ = ["MAX_INSERTION_STEPS", "StepTargets", "step_targets", "steps_for"]

#: Most control steps of one insertion: 100 times the default scene's 110 mm at 0.116 mm per step, so a
#: scene with a tiny time step or speed is refused instead of running for days.
MAX_INSERTION_STEPS = 100_000


def steps_for(trajectory: Trajectory, sim: Simulator | ResolvedScene) -> int:
    """Control steps of an insertion in the scene of ``sim`` (a simulator or a resolved scene): until
    the target reaches the trajectory's end; at most :data:`MAX_INSERTION_STEPS` (more raise
    :class:`~needlers.errors.InvalidParameterError`)."""
    speed, dt = sim.insertion_speed_m_s, sim.dt_s
    steps = np.ceil(trajectory.length_m / (speed * dt) - 1e-9)
    if not steps <= MAX_INSERTION_STEPS:
        raise InvalidParameterError(
            f"the insertion along `trajectory` ({trajectory.length_m:.6g} m) at "
            f"controller.insertion_speed_m_s = {speed!r} with simulation.dt_s = {dt!r} takes {steps:.3g} "
            f"steps; expected at most {MAX_INSERTION_STEPS} (raise the speed or the time step)"
        )
    return int(steps)


def step_targets(trajectory: Trajectory, sim: Simulator, k: int) -> tuple[FloatArray, FloatArray]:
    """The clean target of step ``k`` (the path point reached at the step's end, ``(k + 1) dt``, at the
    insertion speed) and the look-ahead point :attr:`Simulator.lookahead_m` further along the path [m], both
    fixed in the world."""
    clean, ahead = _world_targets(trajectory, sim, np.array([k]))
    return clean[0], ahead[0]


def _world_targets(
    trajectory: Trajectory, sim: Simulator, steps: np.ndarray
) -> tuple[FloatArray, FloatArray]:
    """:func:`step_targets` of the steps ``steps`` (N,) at once: targets and look-ahead points (N, 3) [m]."""
    speed, dt = sim.insertion_speed_m_s, sim.dt_s
    travelled = np.minimum((steps + 1) * dt * speed, trajectory.length_m)
    return trajectory.points(travelled), trajectory.points_beyond(travelled + sim.lookahead_m)


def _row(points: FloatArray, k: int) -> FloatArray:
    row: FloatArray = points[k].copy()
    return row


class StepTargets:
    """Every step's target and look-ahead point of one insertion of ``trajectory`` on ``sim``.

    Build it before the first step (the foam must be at rest for the targets to be located in its rest mesh).
    """

    def __init__(self, trajectory: Trajectory, sim: Simulator) -> None:
        self._sim = sim
        self.steps = steps_for(trajectory, sim)
        self._world, self._world_ahead = _world_targets(trajectory, sim, np.arange(self.steps))
        self.follow_tissue = sim.targets_follow_tissue
        if not self.follow_tissue:
            return
        if sim.step_index != 0:
            raise InvalidParameterError(
                "targets that follow the tissue are located at rest: build StepTargets before the first step"
            )
        self._tets, self._weights = sim.locate_rest_points(self._world)
        outside = np.flatnonzero(self._tets < 0)
        if outside.size:
            k = int(outside[0])
            raise InvalidParameterError(
                f"the target of step {k} at {np.round(self._world[k] * 1e3, 3).tolist()} mm is outside the "
                "foam, so it cannot follow the tissue ([trajectory] targets_follow_tissue)"
            )
        self._ahead_tets, self._ahead_weights = sim.locate_rest_points(self._world_ahead)

    def _check(self, k: int) -> None:
        if not 0 <= k < self.steps:
            raise InvalidParameterError(f"step `k` must be in [0, {self.steps - 1}], got {k}")

    def _carried(self, tets: np.ndarray, weights: np.ndarray, k: int, ahead_s: float) -> FloatArray:
        position: FloatArray = self._sim.material_positions_m(tets[k : k + 1], weights[k : k + 1], ahead_s)[0]
        return position

    def command(self, k: int) -> tuple[FloatArray, FloatArray]:
        """The clean target of step ``k`` and its look-ahead point [m], as the controller sees them before
        the step."""
        self._check(k)
        if not self.follow_tissue:
            return _row(self._world, k), _row(self._world_ahead, k)
        dt = self._sim.dt_s
        target = self._carried(self._tets, self._weights, k, dt)
        if self._ahead_tets[k] < 0:
            return target, _row(self._world_ahead, k)
        return target, self._carried(self._ahead_tets, self._ahead_weights, k, dt)

    def reached(self, k: int) -> FloatArray:
        """Where step ``k``'s target is at the end of the step [m] (call after the step): the tip after the
        step is scored against it."""
        self._check(k)
        if not self.follow_tissue:
            return _row(self._world, k)
        return self._carried(self._tets, self._weights, k, 0.0)
