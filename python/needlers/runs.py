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

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np
import polars as pl

from needlers import __version__
from needlers._arrays import FloatArray
from needlers.dataset.schema import COLUMN_NAMES, INPUT_COLUMNS, OUTPUT_COLUMNS, empty_frame, polars_schema
from needlers.elm import ELMRegressor
from needlers.errors import InvalidParameterError, NeedlersError
from needlers.metrics import trajectory_metrics
from needlers.models import pretrained_model_path
from needlers.plots import plot_tip_path
from needlers.provenance import check_model_scene
from needlers.rollout import ElmController, run_insertion, steps_for
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator, StepReport
from needlers.snapshots import SnapshotWriter
from needlers.trajectories import Trajectory, curved, straight

__all__ = [
    "CONTROLLERS",
    "LATERAL_AXES",
    "OPEN_LOOP_MODES",
    "TRAJECTORY_KINDS",
    "ControllerName",
    "LateralAxis",
    "OpenLoopMode",
    "RunSummary",
    "TrajectoryKind",
    "default_run_folder",
    "load_controller",
    "open_loop_plan",
    "report_row",
    "run_closed_loop",
    "run_open_loop",
    "simulate",
    "trajectory_from_mm",
]

ControllerName = Literal["inverse", "elm"]
OpenLoopMode = Literal["push", "offset", "pivot", "retract"]
TrajectoryKind = Literal["straight", "curved"]
LateralAxis = Literal["x", "y"]
CONTROLLERS: tuple[str, ...] = get_args(ControllerName)
OPEN_LOOP_MODES: tuple[str, ...] = get_args(OpenLoopMode)
TRAJECTORY_KINDS: tuple[str, ...] = get_args(TrajectoryKind)
LATERAL_AXES: tuple[str, ...] = get_args(LateralAxis)
RUNS_DIR = Path("runs")
RUN_FILES = ("log.parquet", "scene.toml", "summary.json", "tip_path.png")
_MM = 1e3
_FORCES = (
    "contact_force_n",
    "tip_axial_force_n",
    "tip_lateral_force_n",
    "shaft_axial_force_n",
    "shaft_lateral_force_n",
)

StepCallback = Callable[[int, int], None]


def _finite(name: str, value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"`{name}` must be a real number, got {value!r}") from None
    if not math.isfinite(number):
        raise InvalidParameterError(f"`{name}` must be finite, got {value!r}")
    return number


def trajectory_from_mm(
    kind: str, end_mm: Sequence[float], *, amplitude_mm: float = 10.0, axis: str = "x"
) -> Trajectory:
    """A trajectory from the entry point to ``end_mm`` (mm); ``curved`` adds the ``amplitude_mm`` sine
    along ``axis``. Errors name the mm parameters."""
    if kind not in TRAJECTORY_KINDS:
        raise InvalidParameterError(f"`trajectory` must be one of {list(TRAJECTORY_KINDS)}, got {kind!r}")
    if len(end_mm) != 3:
        raise InvalidParameterError(f"`end_mm` must be 3 numbers (x y z, mm), got {list(end_mm)!r}")
    end = tuple(_finite("end_mm", v) for v in end_mm)
    if math.hypot(*end) < 1e-6:
        raise InvalidParameterError(
            f"`end_mm` must differ from the entry point (0, 0, 0) mm: {end} gives a zero-length trajectory"
        )
    if kind == "curved" and axis not in ("x", "y"):
        raise InvalidParameterError(f"`axis` must be 'x' or 'y', got {axis!r}")
    amplitude = _finite("amplitude_mm", amplitude_mm)
    end_m = tuple(v / _MM for v in end)
    try:
        if kind == "straight":
            return straight(end_m)
        return curved(end_m, amplitude_m=amplitude / _MM, axis="x" if axis == "x" else "y")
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


def report_row(report: StepReport) -> dict[str, Any]:
    """The logged fields of a step report: constraint counts, forces (N), residual (m), stage times (ms)."""
    row: dict[str, Any] = {
        "coupling_points": report.coupling_points,
        "contact_blocks": report.contact_blocks,
        "cutting_blocks": report.cutting_blocks,
        "shaft_blocks": report.shaft_blocks,
        **{name: float(getattr(report, name)) for name in _FORCES},
        "max_bilateral_residual_m": float(report.max_bilateral_residual_m),
        "interface_gap_m": float(report.interface_gap_m),
        "solver_iterations": report.solver_iterations,
    }
    for stage, seconds in report.timings.to_dict().items():
        row[f"{stage.removesuffix('_s')}_ms"] = float(seconds) * 1e3
    return row


class _Snapshots:
    """Writes a snapshot of the initial state (step 0), every ``every`` steps and after the last one
    (``every`` = 0: never)."""

    def __init__(self, folder: Path | None, every: int) -> None:
        if isinstance(every, bool) or not isinstance(every, int) or every < 0:
            raise InvalidParameterError(f"`snapshots` must be an integer >= 0 (steps), got {every!r}")
        self.every = every
        self.folder = folder if every > 0 else None
        self.writer: SnapshotWriter | None = None

    def _write(self, sim: Simulator, done: int) -> None:
        if self.writer is not None:
            positions = sim.needle_positions()
            self.writer.write(
                done, sim.time_s, sim.tissue_positions(), positions, sim.needle_internal_forces()
            )

    def initial(self, sim: Simulator) -> None:
        """The state before the first step (and the rest mesh every snapshot refers to)."""
        if self.folder is not None:
            self.writer = SnapshotWriter(self.folder, sim.tissue_positions(), sim.tissue_tets())
        self._write(sim, 0)

    def after_step(self, sim: Simulator, done: int, total: int) -> None:
        if done % max(self.every, 1) == 0 or done == total:
            self._write(sim, done)

    @property
    def count(self) -> int:
        return 0 if self.writer is None else len(self.writer.files) // 2


@dataclass
class RunLog:
    """A run's rows as they are made (kept when the simulation fails part-way), the state after its last
    step and the number of snapshots written."""

    closed_loop: bool
    rows: list[dict[str, Any]] = field(default_factory=list)
    final_tip_m: FloatArray | None = None
    final_punctured: bool = False
    snapshots: int = 0

    def frame(self) -> pl.DataFrame:
        """The rows as a frame; a closed-loop log keeps the dataset dtypes for the dataset columns."""
        if not self.rows:
            return empty_frame() if self.closed_loop else pl.DataFrame()
        if not self.closed_loop:
            return pl.DataFrame(self.rows, infer_schema_length=None)
        frame = pl.DataFrame(self.rows, schema_overrides=dict(polars_schema()), infer_schema_length=None)
        return frame.select(*COLUMN_NAMES, *(c for c in frame.columns if c not in COLUMN_NAMES))

    def final_tips(self) -> pl.DataFrame | None:
        """The state after the last step in the layout of :func:`needlers.metrics.aligned_errors`."""
        if self.final_tip_m is None:
            return None
        tip = {f"tip_{a}_mm": [float(v) * _MM] for a, v in zip("xyz", self.final_tip_m, strict=True)}
        return pl.DataFrame({**tip, "punctured": [self.final_punctured]})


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
    writer = _Snapshots(snapshot_folder, snapshots)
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
    depth = _finite("depth_mm", depth_m)
    if not 0.0 < depth <= foam_depth_m:
        raise InvalidParameterError(
            f"`depth_mm` must be in (0, {foam_depth_m * _MM:g}] mm (inside the foam), got {depth * _MM:g}"
        )
    lateral = _finite("lateral_mm", lateral_m)
    if lateral < 0.0:
        raise InvalidParameterError(f"`lateral_mm` must be >= 0 mm, got {lateral * _MM:g}")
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
                f"`lateral_mm` = {lateral * _MM:g} over a {pushes}-step push exceeds the robot speed limit "
                f"({step_limit_m * _MM:g} mm per step); at most {step_limit_m * pushes * _MM:g} mm"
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
    plan = open_loop_plan(
        mode,
        depth_m=depth_m,
        lateral_m=lateral_m,
        axis=axis,
        tip_start_z_m=float(sim.tip_position_m[2]),
        step_m=sim.insertion_speed_m_s * sim.dt_s,
        step_limit_m=sim.step_limit_m,
        foam_depth_m=sim.scene.foam_size_m[2],
    )
    writer = _Snapshots(snapshot_folder, snapshots)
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
                row[f"{prefix}_{a}_mm"] = float(v) * _MM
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


@dataclass(frozen=True)
class RunSummary:
    """What a run did; written as ``summary.json`` (lengths in mm, errors in um, times in ms or s)."""

    out: Path
    mode: str
    steps: int
    punctured_steps: int
    median_step_ms: float
    median_step_wall_ms: float
    wall_time_s: float
    final_tip_mm: tuple[float, float, float]
    max_forces_n: dict[str, float]
    snapshots: int
    settings: dict[str, Any] = field(default_factory=dict)
    controller: str | None = None
    trajectory: dict[str, Any] | None = None
    tip_rmse_um: float | None = None
    final_error_um: float | None = None
    max_error_um: float | None = None
    median_command_ms: float | None = None

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["out"] = str(self.out)
        data["needlers_version"] = __version__
        return data


def default_run_folder(label: str) -> Path:
    """``runs/<YYYYmmdd-HHMMSS>-<label>``."""
    return RUNS_DIR / f"{datetime.now().strftime('%Y%m%d-%H%M%S')}-{label}"


def prepare_folder(out: Path, overwrite: bool) -> None:
    """Creates ``out``; refuses a file there, or a non-empty folder unless ``overwrite``."""
    if out.exists() and not out.is_dir():
        raise InvalidParameterError(f"`out`: {str(out)!r} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise InvalidParameterError(
            f"`out`: {str(out)!r} is not empty; choose another folder or pass overwrite (CLI: --overwrite)"
        )
    out.mkdir(parents=True, exist_ok=True)


def _median(frame: pl.DataFrame, column: str) -> float:
    value = frame[column].median()
    return float(value) if isinstance(value, (int, float)) else float("nan")


def _none_if_nan(value: Any) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


def _write_partial(
    folder: Path, log: RunLog, scene_text: str, settings: dict[str, Any], error: BaseException
) -> None:
    """What a failed or interrupted run leaves: the rows made before it stopped, the scene and a summary
    naming why (``interrupted`` true for Ctrl-C)."""
    frame = log.frame()
    frame.write_parquet(folder / "log.parquet")
    (folder / "scene.toml").write_text(scene_text, encoding="utf-8")
    if frame.height >= 2:
        plot_tip_path(frame, folder / "tip_path.png", closed_loop=log.closed_loop)
    summary = {
        "out": str(folder),
        "mode": "closed_loop" if log.closed_loop else "open_loop",
        "error": f"{type(error).__name__}: {error}",
        "interrupted": isinstance(error, KeyboardInterrupt),
        "steps_completed": frame.height,
        "settings": settings,
        "needlers_version": __version__,
    }
    (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")


def simulate(
    out: str | Path,
    *,
    controller: str = "inverse",
    model_path: str | Path | None = None,
    trajectory: str | Trajectory = "straight",
    end_mm: Sequence[float] = (0.0, 0.0, 110.0),
    amplitude_mm: float = 10.0,
    axis: str = "x",
    noise_mm: float = 0.0,
    seed: int = 0,
    scene_toml: str | None = None,
    open_loop: str | None = None,
    depth_mm: float = 30.0,
    lateral_mm: float = 2.0,
    snapshots: int = 0,
    overwrite: bool = False,
    on_step: StepCallback | None = None,
    scene_label: str | None = None,
    allow_scene_mismatch: bool = False,
) -> RunSummary:
    """Run one simulation (closed loop, or open loop when ``open_loop`` names a mode) and write its folder.

    ``trajectory`` is a kind (``"straight"``, ``"curved"``: built from ``end_mm``, ``amplitude_mm`` and
    ``axis`` by :func:`trajectory_from_mm`) or a :class:`~needlers.trajectories.Trajectory` run as it is
    (for example a user path, :func:`needlers.paths.read_path`).

    Inputs are checked before anything is simulated or written; errors are
    :class:`~needlers.errors.NeedlersError` naming the parameter; an ELM trained on another scene is a
    :class:`~needlers.errors.SceneMismatchError` unless ``allow_scene_mismatch`` (``scene_label`` names the
    run's scene in that message). When the simulation itself fails (e.g. a
    :class:`~needlers.errors.DivergenceError`), the folder still receives the steps made so far
    (``log.parquet``, ``scene.toml``, ``summary.json`` with the error) and the error is raised again; an
    interruption (``KeyboardInterrupt``, Ctrl-C) leaves the same, its summary marked ``interrupted``.
    """
    started = time.perf_counter()
    noise = _finite("noise_mm", noise_mm)
    if noise < 0.0:
        raise InvalidParameterError(f"`noise_mm` must be >= 0 mm, got {noise_mm!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidParameterError(f"`seed` must be an integer >= 0, got {seed!r}")
    if isinstance(snapshots, bool) or not isinstance(snapshots, int) or snapshots < 0:
        raise InvalidParameterError(f"`snapshots` must be an integer >= 0 (steps), got {snapshots!r}")
    folder = Path(out)
    scene_text = resolve_scene(scene_toml).scene_toml  # checks the scene before any output is written
    snapshot_folder = folder / "snapshots" if snapshots > 0 else None
    settings: dict[str, Any] = {"scene_overrides": scene_toml, "snapshots_every": snapshots}
    log = RunLog(closed_loop=open_loop is None)
    if open_loop is None:
        chosen = (
            trajectory
            if isinstance(trajectory, Trajectory)
            else trajectory_from_mm(trajectory, end_mm, amplitude_mm=amplitude_mm, axis=axis)
        )
        if controller == "elm" and model_path is None:
            model_path = pretrained_model_path()
        steering = load_controller(
            controller,
            model_path,
            scene_text=scene_text,
            scene_label=scene_label,
            allow_scene_mismatch=allow_scene_mismatch,
        )
        settings.update(noise_mm=noise, seed=seed, model=None if model_path is None else str(model_path))

        def run() -> None:
            run_closed_loop(
                chosen,
                controller=steering,
                scene_toml=scene_toml,
                noise_m=noise / _MM,
                seed=seed,
                snapshots=snapshots,
                snapshot_folder=snapshot_folder,
                on_step=on_step,
                log=log,
            )
    else:
        if controller != "inverse" or model_path is not None:
            raise InvalidParameterError(
                f"`open_loop` = {open_loop!r} scripts the base motion: no `controller`/`model` applies"
            )
        depth_m, lateral_m = _finite("depth_mm", depth_mm) / _MM, _finite("lateral_mm", lateral_mm) / _MM
        probe = Simulator(scene_toml)
        open_loop_plan(  # checks the plan before the folder is touched
            open_loop,
            depth_m=depth_m,
            lateral_m=lateral_m,
            axis=axis,
            tip_start_z_m=float(probe.tip_position_m[2]),
            step_m=probe.insertion_speed_m_s * probe.dt_s,
            step_limit_m=probe.step_limit_m,
            foam_depth_m=probe.scene.foam_size_m[2],
        )
        settings.update(open_loop=open_loop, depth_mm=depth_mm, lateral_mm=lateral_mm, axis=axis)

        def run() -> None:
            run_open_loop(
                open_loop,
                depth_m=depth_m,
                lateral_m=lateral_m,
                axis=axis,
                scene_toml=scene_toml,
                snapshots=snapshots,
                snapshot_folder=snapshot_folder,
                on_step=on_step,
                log=log,
            )

    prepare_folder(folder, overwrite)
    try:
        run()
    except NeedlersError as error:
        _write_partial(folder, log, scene_text, settings, error)
        raise type(error)(
            f"{error} (the {len(log.rows)} steps before it are in {folder / 'log.parquet'})"
        ) from None
    except KeyboardInterrupt as interrupt:
        _write_partial(folder, log, scene_text, settings, interrupt)
        raise

    frame = log.frame()
    final_tip = log.final_tip_m if log.final_tip_m is not None else probe.tip_position_m
    extra: dict[str, Any] = {}
    if open_loop is None:
        metrics = trajectory_metrics(frame, keys=(), final_tips=log.final_tips()).row(0, named=True)
        extra = {
            "controller": controller,
            "trajectory": chosen.to_dict(),
            "tip_rmse_um": _none_if_nan(metrics["tip_rmse_um"]),
            "final_error_um": _none_if_nan(metrics["final_error_um"]),
            "max_error_um": _none_if_nan(metrics["max_error_um"]),
            "median_command_ms": _median(frame, "command_time_s") * 1e3,
        }
        punctured_steps = int(metrics["punctured_steps"])
    else:
        punctured_steps = int(frame["punctured"].sum())
    frame.write_parquet(folder / "log.parquet")
    (folder / "scene.toml").write_text(scene_text, encoding="utf-8")
    plot_tip_path(frame, folder / "tip_path.png", closed_loop=open_loop is None, final_tips=log.final_tips())
    summary = RunSummary(
        out=folder,
        mode="closed_loop" if open_loop is None else "open_loop",
        steps=frame.height,
        punctured_steps=punctured_steps,
        median_step_ms=_median(frame, "total_ms"),
        median_step_wall_ms=_median(frame, "step_wall_ms"),
        wall_time_s=time.perf_counter() - started,
        final_tip_mm=(float(final_tip[0] * _MM), float(final_tip[1] * _MM), float(final_tip[2] * _MM)),
        max_forces_n={name: float(frame[name].abs().max()) for name in _FORCES},  # type: ignore[arg-type]
        snapshots=log.snapshots,
        settings=settings,
        **extra,
    )
    (folder / "summary.json").write_text(json.dumps(summary.to_dict(), indent=2) + "\n", encoding="utf-8")
    return summary
