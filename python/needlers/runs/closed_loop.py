"""Closed-loop runs: a controller steers the tip along a trajectory."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

from needlers.dataset.schema import INPUT_COLUMNS, OUTPUT_COLUMNS
from needlers.elm import ELMRegressor
from needlers.errors import InvalidParameterError
from needlers.models import pretrained_model_path
from needlers.provenance import check_model_scene
from needlers.rollout import ElmController, run_insertion, steps_for
from needlers.runs._common import CONTROLLERS, MM, TRAJECTORY_KINDS, StepCallback, finite
from needlers.runs.log import RunLog, Snapshots, report_row
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator, StepReport
from needlers.trajectories import Trajectory, curved, straight


def trajectory_from_mm(
    kind: str, end_mm: Sequence[float], *, amplitude_mm: float = 10.0, axis: str = "x"
) -> Trajectory:
    """A trajectory from the entry point to ``end_mm`` (mm); ``curved`` adds the ``amplitude_mm`` sine
    along ``axis``. Errors name the mm parameters."""
    if kind not in TRAJECTORY_KINDS:
        raise InvalidParameterError(f"`trajectory` must be one of {list(TRAJECTORY_KINDS)}, got {kind!r}")
    if len(end_mm) != 3:
        raise InvalidParameterError(f"`end_mm` must be 3 numbers (x y z, mm), got {list(end_mm)!r}")
    end = tuple(finite("end_mm", v) for v in end_mm)
    if math.hypot(*end) < 1e-6:
        raise InvalidParameterError(
            f"`end_mm` must differ from the entry point (0, 0, 0) mm: {end} gives a zero-length trajectory"
        )
    if kind == "curved" and axis not in ("x", "y"):
        raise InvalidParameterError(f"`axis` must be 'x' or 'y', got {axis!r}")
    amplitude = finite("amplitude_mm", amplitude_mm)
    end_m = tuple(v / MM for v in end)
    try:
        if kind == "straight":
            return straight(end_m)
        return curved(end_m, amplitude_m=amplitude / MM, axis="x" if axis == "x" else "y")
    except InvalidParameterError as error:
        raise InvalidParameterError(
            f"`end_mm` = {end} with `amplitude_mm` = {amplitude} leaves the foam: {error}"
        ) from None


def load_controller(
    controller: str,
    model_path: str | Path | None,
    *,
    scene_text: str | None = None,
    scene_label: str | None = None,
    allow_scene_mismatch: bool = False,
) -> Literal["inverse"] | ElmController:
    """``"inverse"``, or an :class:`ElmController` for the ELM saved at ``model_path`` (``None``: the
    package's pretrained model, :func:`needlers.models.pretrained_model_path`).

    With the resolved ``scene_text`` of the run, the model must have been trained on that scene
    (:func:`needlers.provenance.check_model_scene`; ``scene_label`` names it in messages).
    """
    if controller not in CONTROLLERS:
        raise InvalidParameterError(f"`controller` must be one of {list(CONTROLLERS)}, got {controller!r}")
    if controller == "inverse":
        if model_path is not None:
            raise InvalidParameterError(
                "`model` is only used with the 'elm' controller, got controller 'inverse'"
            )
        return "inverse"
    if model_path is None:
        model_path = pretrained_model_path()
    model = ELMRegressor.load(model_path, parameter="model_path")
    model.check_columns(INPUT_COLUMNS, OUTPUT_COLUMNS)
    if scene_text is not None:
        check_model_scene(
            model,
            scene_text,
            scene_label=scene_label,
            allow_scene_mismatch=allow_scene_mismatch,
            model_path=model_path,
        )
    return ElmController(model)


def run_closed_loop(
    trajectory: Trajectory,
    *,
    controller: Literal["inverse"] | ElmController = "inverse",
    scene_toml: str | None = None,
    noise_m: float = 0.0,
    seed: int = 0,
    snapshots: int = 0,
    snapshot_folder: Path | None = None,
    on_step: StepCallback | None = None,
    log: RunLog | None = None,
) -> RunLog:
    """One closed-loop insertion, logged into ``log`` (a new one by default), which is returned.

    Each row is the dataset row of the step followed by :func:`report_row` and ``step_wall_ms``.
    """
    record = log if log is not None else RunLog(closed_loop=True)
    total = steps_for(trajectory, resolve_scene(scene_toml))
    writer = Snapshots(snapshot_folder, snapshots)
    last = [time.perf_counter()]

    def observe(sim: Simulator, report: StepReport, row: dict[str, Any]) -> None:
        now = time.perf_counter()
        record.rows.append({**row, **report_row(report), "step_wall_ms": (now - last[0]) * 1e3})
        record.final_tip_m = report.tip_position_m
        record.final_punctured = bool(report.punctured)
        writer.after_step(sim, len(record.rows), total)
        record.snapshots = writer.count
        last[0] = time.perf_counter()

    def start(sim: Simulator) -> None:
        writer.initial(sim)
        record.snapshots = writer.count

    run_insertion(
        trajectory,
        scene_toml=scene_toml,
        controller=controller,
        noise_m=noise_m,
        seed=seed,
        on_step=on_step,
        on_report=observe,
        on_start=start,
    )
    return record
