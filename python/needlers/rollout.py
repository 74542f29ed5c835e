"""Closed-loop insertions: a controller steers the simulated needle along a trajectory, one row per step.

Each step ``k`` the clean target is the trajectory point reached at time ``(k + 1) dt`` at the insertion
speed (it stays at the end once reached; with ``[trajectory] targets_follow_tissue`` the foam's material point
there, :mod:`needlers.targets`), the noisy target adds ``U(-noise_m, noise_m)`` per axis, and the
controller turns the effector position and the tip-to-(noisy)-target error into a base command:

- ``"inverse"``: the inverse FE controller (QP on the linearised needle-tissue system, in Rust);
- an :class:`ElmController`: the ELM predicts the command ``C`` and the base moves by ``C`` clipped to the
  speed limit per axis (the paper's rollout rule), the network evaluated inside the native step; the
  orientation always follows the RCM.

Before the first step the needle is aligned with the trajectory's chord (entry point to endpoint): the robot
points the needle at the goal before inserting. For a straight trajectory that is its direction; a curved one
must then be followed by steering.

With ``teacher_labels=True`` an ELM rollout also asks the inverse controller what it would command at every
state the ELM visits (``Simulator.inverse_command``, which does not step) and logs that as the row's
command: the labels of data aggregation (:mod:`needlers.dagger`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import polars as pl

from needlers._arrays import flag, integer, positive, shown
from needlers.dataset.schema import COLUMNS
from needlers.elm import ELMRegressor
from needlers.errors import InvalidParameterError
from needlers.paths import PathLimits, check_path
from needlers.simulation import Simulator, StepReport
from needlers.targets import StepTargets, step_targets, steps_for
from needlers.trajectories import Trajectory

__all__ = ["ElmController", "run_insertion", "step_targets", "steps_for"]

_MM = 1e3

#: The log's vector columns, ``<prefix>_{x,y,z}_mm``, in the schema's order.
_VECTORS = ("effector", "error", "command", "target", "noise", "tip")


@dataclass
class ElmController:
    """Drives the base with an ELM trained on (effector position, tip error) [mm] -> command [mm]; the
    network is evaluated inside the native step (:meth:`ELMRegressor.native_policy`)."""

    model: ELMRegressor

    def __post_init__(self) -> None:
        if not isinstance(self.model, ELMRegressor):
            raise InvalidParameterError(f"`model` must be an ELMRegressor, got {shown(self.model)}")
        self.policy = self.model.native_policy()


def run_insertion(
    trajectory: Trajectory,
    *,
    scene_toml: str | None = None,
    controller: Literal["inverse"] | ElmController = "inverse",
    noise_m: float = 0.0,
    seed: int = 0,
    on_step: Callable[[int, int], None] | None = None,
    on_report: Callable[[Simulator, StepReport, dict[str, Any]], None] | None = None,
    teacher_labels: bool = False,
    on_start: Callable[[Simulator], None] | None = None,
) -> pl.DataFrame:
    """Runs one insertion and returns its per-step log with the dataset schema (``needlers.dataset.schema``).

    ``on_step(k, total)`` is called after every step (for progress bars); ``on_report(sim, report, row)``
    too, with the simulator, the step's report (forces, timings, state after the step) and the row just
    logged; ``on_start(sim)`` once before the first step, the needle aligned with the trajectory. A user
    path (kind ``"path"``) is first checked against the scene (:func:`needlers.paths.check_path`).
    Simulation failures raise :class:`~needlers.errors.SolverError` or
    :class:`~needlers.errors.DivergenceError` naming the step. ``teacher_labels`` (ELM controller only):
    the rows' ``command_*``, ``command_status`` and ``command_time_s`` are the inverse controller's at the
    visited state instead of the executed ELM command. ``noise_m`` must be a real number >= 0 and ``seed``
    an integer >= 0; an insertion of more than :data:`needlers.targets.MAX_INSERTION_STEPS` steps is refused
    before it starts (:func:`needlers.targets.steps_for`).
    """
    if not isinstance(trajectory, Trajectory):
        raise InvalidParameterError(f"`trajectory` must be a Trajectory, got {shown(trajectory)}")
    noise_m = positive("noise_m", noise_m, allow_zero=True)
    seed = integer("seed", seed, minimum=0)
    if not (
        controller == "inverse" if isinstance(controller, str) else isinstance(controller, ElmController)
    ):
        raise InvalidParameterError(
            f"`controller` must be 'inverse' or an ElmController, got {shown(controller)}"
        )
    if flag("teacher_labels", teacher_labels) and controller == "inverse":
        raise InvalidParameterError(
            "`teacher_labels` labels an ELM rollout; the inverse controller is the teacher"
        )
    sim = Simulator(scene_toml)
    if trajectory.kind == "path":
        check_path(trajectory, PathLimits.from_scene(sim))
    else:
        trajectory.check_inside_foam(sim.scene.foam_size_m)
    start = trajectory.point(0.0)
    sim.align_needle(trajectory.point(trajectory.length_m) - start)
    dt = sim.dt_s
    targets = StepTargets(trajectory, sim)
    total = targets.steps
    # One draw for every step: the same numbers as a draw of 3 per step, in order.
    rng = np.random.default_rng(seed)
    noises = rng.uniform(-noise_m, noise_m, (total, 3)) if noise_m > 0 else np.zeros((total, 3))
    # Per step, in m: the vectors of the log's xyz columns, filled as the insertion runs.
    logged = {prefix: np.zeros((total, 3)) for prefix in _VECTORS}
    logged["noise"] = noises
    punctured_log = np.zeros(total, dtype=bool)
    command_times = np.zeros(total)
    statuses: list[str] = []
    log = _Log(trajectory, dt, punctured_log, command_times, statuses, logged)
    if on_start is not None:
        on_start(sim)
    for k in range(total):
        # The look-ahead target is the clean path ahead: the noise perturbs where the target is, not
        # where the path goes (a noisy look-ahead point turns +-0.25 mm into +-6 mrad of heading demand
        # at 40 mm, which saturated the lateral commands in 99 % of the training rows).
        clean, ahead = targets.command(k)
        target = clean + noises[k]
        logged["effector"][k] = sim.base_position_m
        logged["tip"][k] = tip = sim.tip_position_m
        punctured_log[k] = sim.punctured
        logged["error"][k] = target - tip
        if controller == "inverse":
            report, command = sim.step_inverse(target, ahead)
            displacement = command.displacement_m
            command_time, status = command.time_s, command.status
        else:
            if teacher_labels:
                # Begins the step linearised about the previous (ELM) command, as the teacher's own
                # rollouts are; step_elm then finishes it with the ELM's command.
                label = sim.inverse_command(target, ahead)
            report, displacement, command_time = sim.step_elm(controller.policy, target)
            status = "elm"
            if teacher_labels:
                displacement, status, command_time = label.displacement_m, label.status, label.time_s
        logged["command"][k] = displacement
        logged["target"][k] = targets.reached(k)
        command_times[k] = command_time
        statuses.append(status)
        if on_report is not None:
            on_report(sim, report, log.row(k))
        if on_step is not None:
            on_step(k + 1, total)
    return pl.DataFrame(log.columns(slice(0, total)), schema={c.name: c.dtype for c in COLUMNS})


@dataclass
class _Log:
    """The insertion's log as it fills: rows for ``on_report``, columns for the frame, from one mapping."""

    trajectory: Trajectory
    dt: float
    punctured: np.ndarray
    command_times: np.ndarray
    statuses: list[str]
    logged: dict[str, np.ndarray]

    def columns(self, steps: slice) -> dict[str, Any]:
        """The columns of steps ``steps``, in the schema's order (vectors in mm)."""
        index = np.arange(len(self.punctured))[steps]
        columns: dict[str, Any] = {
            "trajectory_id": np.full(index.size, self.trajectory.trajectory_id),
            "trajectory_kind": [self.trajectory.kind] * index.size,
            "step": index,
            "time_s": index * self.dt,
        }
        for prefix in _VECTORS:
            for axis, values in zip("xyz", (self.logged[prefix][steps] * _MM).T, strict=True):
                columns[f"{prefix}_{axis}_mm"] = values
        columns["punctured"] = self.punctured[steps]
        columns["command_time_s"] = self.command_times[steps]
        columns["command_status"] = self.statuses[steps]
        return {c.name: columns[c.name] for c in COLUMNS}

    def row(self, k: int) -> dict[str, Any]:
        """Step ``k``'s row, as Python values."""
        return {
            name: (values.tolist() if isinstance(values, np.ndarray) else values)[0]
            for name, values in self.columns(slice(k, k + 1)).items()
        }
