"""``needlers simulate``: one run, closed or open loop, written to its folder."""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from needlers.errors import InvalidParameterError, NeedlersError
from needlers.metrics import trajectory_metrics
from needlers.models import pretrained_model_path
from needlers.plots import plot_tip_path
from needlers.runs._common import MM, StepCallback, finite
from needlers.runs.closed_loop import load_controller, run_closed_loop, trajectory_from_mm
from needlers.runs.folder import RunSummary, median_of, none_if_nan, prepare_folder, write_partial
from needlers.runs.log import FORCE_COLUMNS, RunLog
from needlers.runs.open_loop import plan_for, run_open_loop
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator
from needlers.trajectories import Trajectory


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
    noise = finite("noise_mm", noise_mm)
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
                noise_m=noise / MM,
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
        depth_m, lateral_m = finite("depth_mm", depth_mm) / MM, finite("lateral_mm", lateral_mm) / MM
        # Checks the plan before the folder is touched.
        plan_for(Simulator(scene_toml), open_loop, depth_m=depth_m, lateral_m=lateral_m, axis=axis)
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
        write_partial(folder, log, scene_text, settings, error)
        raise type(error)(
            f"{error} (the {len(log.rows)} steps before it are in {folder / 'log.parquet'})"
        ) from None
    except KeyboardInterrupt as interrupt:
        write_partial(folder, log, scene_text, settings, interrupt)
        raise

    frame = log.frame()
    final_tip = log.final_tip_m if log.final_tip_m is not None else Simulator(scene_toml).tip_position_m
    extra: dict[str, Any] = {}
    if open_loop is None:
        metrics = trajectory_metrics(frame, keys=(), final_tips=log.final_tips()).row(0, named=True)
        extra = {
            "controller": controller,
            "trajectory": chosen.to_dict(),
            "tip_rmse_um": none_if_nan(metrics["tip_rmse_um"]),
            "final_error_um": none_if_nan(metrics["final_error_um"]),
            "max_error_um": none_if_nan(metrics["max_error_um"]),
            "median_command_ms": median_of(frame, "command_time_s") * 1e3,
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
        median_step_ms=median_of(frame, "total_ms"),
        median_step_wall_ms=median_of(frame, "step_wall_ms"),
        wall_time_s=time.perf_counter() - started,
        final_tip_mm=(float(final_tip[0] * MM), float(final_tip[1] * MM), float(final_tip[2] * MM)),
        max_forces_n={name: float(frame[name].abs().max()) for name in FORCE_COLUMNS},  # type: ignore[arg-type]
        snapshots=log.snapshots,
        settings=settings,
        **extra,
    )
    (folder / "summary.json").write_text(json.dumps(summary.to_dict(), indent=2) + "\n", encoding="utf-8")
    return summary
