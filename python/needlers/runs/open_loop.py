"""Open-loop runs: a scripted base motion (see :data:`~needlers.runs.OPEN_LOOP_MODES`)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from needlers.errors import InvalidParameterError
from needlers.runs._common import MM, OPEN_LOOP_MODES, StepCallback, finite
from needlers.runs.log import RunLog, Snapshots, report_row
from needlers.simulation import Simulator, StepReport


def open_loop_plan(
    mode: str,
    *,
    depth_m: float,
    lateral_m: float,
    axis: str,
    tip_start_z_m: float,
    step_m: float,
    step_limit_m: float,
    foam_depth_m: float,
) -> list[tuple[str, np.ndarray[Any, np.dtype[np.float64]]]]:
    """The scripted base displacement (m) of every step, with its phase name.

    ``step_m`` is the insertion speed times ``dt``; the push reaches tip depth ``depth_m`` (within the
    foam's ``foam_depth_m``) from the tip's start height ``tip_start_z_m`` in equal steps no longer than
    ``step_m``.
    """
    if mode not in OPEN_LOOP_MODES:
        raise InvalidParameterError(f"`open_loop` must be one of {list(OPEN_LOOP_MODES)}, got {mode!r}")
    depth = finite("depth_mm", depth_m)
    if not 0.0 < depth <= foam_depth_m:
        raise InvalidParameterError(
            f"`depth_mm` must be in (0, {foam_depth_m * MM:g}] mm (inside the foam), got {depth * MM:g}"
        )
    lateral = finite("lateral_mm", lateral_m)
    if lateral < 0.0:
        raise InvalidParameterError(f"`lateral_mm` must be >= 0 mm, got {lateral * MM:g}")
    if axis not in ("x", "y"):
        raise InvalidParameterError(f"`axis` must be 'x' or 'y', got {axis!r}")
    side = np.zeros(3)
    side[0 if axis == "x" else 1] = 1.0
    push_distance = depth - tip_start_z_m
    pushes = math.ceil(push_distance / step_m - 1e-9)
    push = np.array([0.0, 0.0, push_distance / pushes])
    plan: list[tuple[str, np.ndarray[Any, np.dtype[np.float64]]]] = []
    if mode == "offset":
        rate = lateral / pushes
        if rate > step_limit_m:
            raise InvalidParameterError(
                f"`lateral_mm` = {lateral * MM:g} over a {pushes}-step push exceeds the robot speed limit "
                f"({step_limit_m * MM:g} mm per step); at most {step_limit_m * pushes * MM:g} mm"
            )
        plan += [("offset", push + rate * side)] * pushes
        return plan
    plan += [("push", push)] * pushes
    if mode == "pivot" and lateral > 0.0:
        pivots = math.ceil(lateral / step_m - 1e-9)
        plan += [("pivot", lateral / pivots * side)] * pivots
    elif mode == "retract":
        plan += [("retract", -push)] * pushes
    return plan


def plan_for(
    sim: Simulator, mode: str, *, depth_m: float, lateral_m: float, axis: str
) -> list[tuple[str, np.ndarray[Any, np.dtype[np.float64]]]]:
    """:func:`open_loop_plan` for the simulator ``sim`` in its initial state (tip height, step, speed
    limit and foam depth of its scene)."""
    return open_loop_plan(
        mode,
        depth_m=depth_m,
        lateral_m=lateral_m,
        axis=axis,
        tip_start_z_m=float(sim.tip_position_m[2]),
        step_m=sim.insertion_speed_m_s * sim.dt_s,
        step_limit_m=sim.step_limit_m,
        foam_depth_m=sim.scene.foam_size_m[2],
    )


def run_open_loop(
    mode: str,
    *,
    depth_m: float = 0.03,
    lateral_m: float = 0.002,
    axis: str = "x",
    scene_toml: str | None = None,
    snapshots: int = 0,
    snapshot_folder: Path | None = None,
    on_step: StepCallback | None = None,
    log: RunLog | None = None,
    on_report: Callable[[Simulator, StepReport], None] | None = None,
) -> RunLog:
    """A scripted open-loop run (see the module notes), logged into ``log`` (a new one by default).

    ``on_report(sim, report)`` is called after every step with the simulator and the step's report."""
    record = log if log is not None else RunLog(closed_loop=False)
    sim = Simulator(scene_toml)
    plan = plan_for(sim, mode, depth_m=depth_m, lateral_m=lateral_m, axis=axis)
    writer = Snapshots(snapshot_folder, snapshots)
    writer.initial(sim)
    record.snapshots = writer.count
    for k, (phase, displacement) in enumerate(plan):
        started = time.perf_counter()
        report = sim.step_command(displacement)
        wall_ms = (time.perf_counter() - started) * 1e3
        row: dict[str, Any] = {"step": k, "phase": phase, "time_s": float(report.time_s)}
        for prefix, value in (
            ("tip", report.tip_position_m),
            ("base", report.base_position_m),
            ("command", report.base_displacement_m),
        ):
            for a, v in zip("xyz", value, strict=True):
                row[f"{prefix}_{a}_mm"] = float(v) * MM
        row["punctured"] = bool(report.punctured)
        row.update(report_row(report))
        row["step_wall_ms"] = wall_ms
        record.rows.append(row)
        record.final_tip_m = report.tip_position_m
        record.final_punctured = bool(report.punctured)
        writer.after_step(sim, k + 1, len(plan))
        record.snapshots = writer.count
        if on_report is not None:
            on_report(sim, report)
        if on_step is not None:
            on_step(k + 1, len(plan))
    return record
