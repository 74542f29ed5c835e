"""Single simulated runs (``needlers simulate``) and their run folders.

A run is either

- closed loop: a controller (the inverse FE controller or an ELM) steers the tip along a straight or curved
  trajectory (:func:`needlers.rollout.run_insertion`); its log has the dataset columns (row ``k``: state
  *before* step ``k``) followed by the step's report (forces, residual, stage times); or
- open loop: a scripted base motion (:data:`OPEN_LOOP_MODES`), logged one row per step with the state
  *after* the step (``time_s`` is the end of the step):

  - ``push``: axial push at the insertion speed until the tip is ``depth`` below the surface;
  - ``offset``: the same push with a constant lateral base offset rate, ``lateral`` in all;
  - ``pivot``: the push, then the base moves ``lateral`` sideways at the insertion speed (the needle
    pivots about the remote centre of motion);
  - ``retract``: the push, then the base moves back out by the same distance.

The run folder holds ``log.parquet``, ``scene.toml`` (the exact resolved configuration), ``summary.json``,
``tip_path.png`` and, with snapshots, ``snapshots/`` (ParaView ``.vtu`` files and ``snapshots.pvd``).
"""

from __future__ import annotations

from needlers.runs._common import (
    CONTROLLERS,
    LATERAL_AXES,
    OPEN_LOOP_MODES,
    TRAJECTORY_KINDS,
    ControllerName,
    LateralAxis,
    OpenLoopMode,
    StepCallback,
    TrajectoryKind,
)
from needlers.runs.closed_loop import load_controller, run_closed_loop, trajectory_from_mm
from needlers.runs.folder import RUN_FILES, RUNS_DIR, RunSummary, default_run_folder, prepare_folder
from needlers.runs.log import RunLog, report_row
from needlers.runs.open_loop import open_loop_plan, run_open_loop
from needlers.runs.simulate import simulate

__all__ = [
    "CONTROLLERS",
    "LATERAL_AXES",
    "OPEN_LOOP_MODES",
    "RUNS_DIR",
    "RUN_FILES",
    "TRAJECTORY_KINDS",
    "ControllerName",
    "LateralAxis",
    "OpenLoopMode",
    "RunLog",
    "RunSummary",
    "StepCallback",
    "TrajectoryKind",
    "default_run_folder",
    "load_controller",
    "open_loop_plan",
    "prepare_folder",
    "report_row",
    "run_closed_loop",
    "run_open_loop",
    "simulate",
    "trajectory_from_mm",
]
