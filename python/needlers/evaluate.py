"""The paper's evaluation: inverse controller vs ELM on the straight training set and the unseen curved set.

With ``paths`` (user paths, :func:`needlers.paths.read_paths`) a third set, ``paths``, is run beside them.

Every (controller, set, trajectory) insertion is one noise-free closed-loop run whose log (dataset
columns) is stored as ``<out>/runs/<controller>-<set>-<id>.parquet`` (a user path's name adds a hash of
its points, so an edited path file is simulated again). Workers (this machine's processes or a Ray
cluster's, :mod:`needlers.backend`) return each run's rows; this process writes them atomically, and they
are kept across calls, so an interrupted evaluation resumes; a stored run counts only if it reads back with
the dataset schema, one row per control step, ends at its trajectory's end point and carries the state
after its last step (the final tip, which the metrics pair with the last target) in its metadata.
``<out>/runs/_config.json`` records the resolved scene and the model checksum the runs were made with;
other settings are refused unless ``overwrite=True``, which deletes the runs they invalidate (all for a new
scene, the ELM runs for a new model).

Outputs: ``results.parquet`` (one row per run: tip RMSE, final and largest error, median command time),
``results.md`` (per set and controller mean +/- std, command times, the paper's numbers beside them),
``rmse_distributions.png`` and ``example_paths.png``.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pyarrow.parquet as pq

from needlers import __version__
from needlers.backend import Backend, as_backend
from needlers.batch import run_batch, write_atomically
from needlers.dataset.schema import INPUT_COLUMNS, OUTPUT_COLUMNS, schema_problems
from needlers.elm import ELMRegressor
from needlers.errors import DatasetError, InvalidParameterError
from needlers.generation import default_trajectories
from needlers.metrics import plus_minus, summarise, trajectory_metrics
from needlers.paths import PathLimits, check_path
from needlers.plots import plot_example_paths, plot_rmse_distributions
from needlers.provenance import check_model_scene
from needlers.recipes import training_of
from needlers.rollout import ElmController, run_insertion, steps_for
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator
from needlers.training import PAPER_TEST_RMSE_MM
from needlers.trajectories import Trajectory, curved_set

__all__ = [
    "CONTROLLERS",
    "PAPER",
    "PATH_SET",
    "SETS",
    "EvaluationSummary",
    "check_controllers",
    "command_time_stats",
    "curved_counts",
    "evaluate",
    "evaluation_sets",
    "model_description",
    "predict_times_s",
]

# The paper's sets; user paths, when given, are the set PATH_SET after them.
SETS: tuple[str, ...] = ("straight", "curved")
PATH_SET = "paths"
CONTROLLERS: tuple[str, ...] = ("inverse", "elm")
CONFIG_NAME = "_config.json"
# The paper's numbers (reference only): mean and std.
PAPER: dict[str, tuple[float, float]] = {
    "straight/inverse": (70.0, 1.0),
    "straight/elm": (91.0, 23.0),
    "curved/inverse": (818.0, 108.0),
    "curved/elm": (213.0, 517.0),
    "command/inverse": (2.69, 0.34),
    "command/elm": (0.91, 0.67),
}
_END_TOLERANCE_MM = 1e-6
_PREDICT_SAMPLES = 20_000
_FINAL_STATE_KEY = "needlers_final_state"


@dataclass(frozen=True)
class EvaluationSummary:
    """What :func:`evaluate` produced: per-run metrics, per (set, controller) summary, command times."""

    out: Path
    metrics: pl.DataFrame
    summary: pl.DataFrame
    command_times: pl.DataFrame
    simulated: int
    reused: int
    failures: tuple[tuple[str, str], ...]
    wall_time_s: float
    # Runs planned per (controller, set): completed ones plus those that failed.
    planned: dict[tuple[str, str], int]


def curved_counts(count: int) -> tuple[int, int]:
    """The endpoint grid (nx, ny), nx >= ny as square as possible, of a curved set of ``count``
    trajectories (half with the sine along x, half along y)."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 2 or count % 2:
        raise InvalidParameterError(f"`curved_count` must be an even integer >= 2, got {count!r}")
    half = count // 2
    ny = max(d for d in range(1, math.isqrt(half) + 1) if half % d == 0)
    return half // ny, ny


def evaluation_sets(
    scene_text: str,
    *,
    straight_grid: tuple[int, int] | None = None,
    curved_count: int | None = None,
    limit: int | None = None,
) -> dict[str, list[Trajectory]]:
    """The straight training grid and the curved set of the scene's ``[trajectory]`` section.

    ``straight_grid`` (nx, ny) and ``curved_count`` override the scene's counts; the curved endpoints
    always sit half a pitch off the scene's own training grid (a coarser ``straight_grid`` would spread
    them towards the foam's walls). ``limit`` keeps the first ``limit`` trajectories (by id) of each set.
    """
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise InvalidParameterError(f"`limit` must be an integer >= 1 or None, got {limit!r}")
    scene = resolve_scene(scene_text)
    section = scene.trajectory
    grid = section.grid_counts if straight_grid is None else straight_grid
    straight = default_trajectories(scene_text, counts=(int(grid[0]), int(grid[1])))
    counts = section.curved_grid_counts if curved_count is None else curved_counts(curved_count)
    curves = curved_set(
        depth_m=section.depth_m,
        x_range_m=section.grid_x_m,
        y_range_m=section.grid_y_m,
        training_counts=section.grid_counts,
        counts=(int(counts[0]), int(counts[1])),
        amplitude_m=section.curve_amplitude_m,
        foam_size_m=scene.foam_size_m,
    )
    sets = {"straight": straight, "curved": curves}
    return {name: items[:limit] if limit is not None else items for name, items in sets.items()}


def check_controllers(controllers: Sequence[str]) -> tuple[str, ...]:
    """``controllers`` in :data:`CONTROLLERS` order; empty, unknown or repeated names are refused."""
    names = tuple(controllers)
    unknown = [c for c in names if c not in CONTROLLERS]
    if not names or unknown or len(set(names)) != len(names):
        raise InvalidParameterError(
            f"`controllers` must be distinct names among {list(CONTROLLERS)}, got {list(names)!r}"
        )
    return tuple(c for c in CONTROLLERS if c in names)


def _run_name(controller: str, set_name: str, trajectory: Trajectory) -> str:
    stem = f"{controller}-{set_name}-{trajectory.trajectory_id:05d}"
    if trajectory.points_m is not None:
        points = json.dumps(trajectory.points_m).encode()
        stem += "-" + hashlib.sha256(points).hexdigest()[:12]
    return f"{stem}.parquet"


def _path_set(paths: Sequence[Trajectory], sim: Simulator) -> list[Trajectory]:
    """User paths checked against the scene, with distinct ids (they name the run files)."""
    limits = PathLimits.from_scene(sim)
    for trajectory in paths:
        if not isinstance(trajectory, Trajectory):
            raise InvalidParameterError(f"`paths` must hold Trajectory objects, got {trajectory!r}")
        if trajectory.kind == "path":
            check_path(trajectory, limits, name=f"`paths` entry {trajectory.trajectory_id}")
    ids = [t.trajectory_id for t in paths]
    if len(set(ids)) != len(ids):
        raise InvalidParameterError(f"`paths` must have distinct trajectory ids, got {ids}")
    return list(paths)


def _model_checksum(npz_path: Path, json_path: Path) -> str:
    """SHA-256 of the model's description and array contents (not the zip container, which holds times)."""
    digest = hashlib.sha256(json_path.read_bytes())
    with np.load(npz_path, allow_pickle=False) as stored:
        for key in sorted(stored.files):
            digest.update(key.encode())
            digest.update(np.ascontiguousarray(stored[key]).tobytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class _Task:
    controller: str
    set_name: str
    trajectory: dict[str, Any]
    scene_toml: str
    # The network for the ELM controller (None for the inverse one): sent with the task, so a worker needs
    # no access to the model's files.
    model: ELMRegressor | None
    path: str


@dataclass(frozen=True)
class _Outcome:
    path: str
    rows: pl.DataFrame | None
    final_state: dict[str, Any]
    error: str | None


def _run_task(task: _Task) -> _Outcome:
    """Worker body: one insertion, its rows and final state; an exception becomes a recorded failure."""
    try:
        trajectory = Trajectory.from_dict(task.trajectory)
        controller: Any = ElmController(task.model) if task.model is not None else "inverse"
        # The simulator, kept to read the state after the last step (a per-step report callback would
        # build a log row at every step for nothing).
        simulators: list[Simulator] = []
        frame = run_insertion(
            trajectory, scene_toml=task.scene_toml, controller=controller, on_start=simulators.append
        )
        sim = simulators[0]
        state = {
            "tip_mm": [float(v) * 1e3 for v in sim.tip_position_m],
            "punctured": bool(sim.punctured),
        }
    except Exception as error:  # one failing run must not stop the others
        return _Outcome(task.path, None, {}, f"{type(error).__name__}: {error}")
    return _Outcome(task.path, frame, state, None)


def _store(outcome: _Outcome) -> str | None:
    """Write the outcome's run file; why there is none (the run's or the write's error), else ``None``."""
    if outcome.rows is None:
        return outcome.error
    try:
        _write_run(Path(outcome.path), outcome.rows, outcome.final_state)
    except Exception as error:  # a run that cannot be written is that run's failure
        return f"{type(error).__name__}: {error}"
    return None


def _write_run(path: Path, frame: pl.DataFrame, final_state: dict[str, Any]) -> None:
    """The run's rows, with the state after its last step in the file's key-value metadata; written to a
    temporary file and renamed, so a run file is either complete or absent."""
    table = frame.to_arrow()
    table = table.replace_schema_metadata({_FINAL_STATE_KEY: json.dumps(final_state)})
    write_atomically(path, lambda temporary: pq.write_table(table, temporary), durable=False)


def _final_state(path: Path) -> dict[str, Any] | None:
    """The stored state after the last step (``tip_mm``, ``punctured``), ``None`` if absent or malformed."""
    try:
        metadata = pq.read_schema(path).metadata or {}
        state = json.loads(metadata[_FINAL_STATE_KEY.encode()])
        tip = [float(v) for v in state["tip_mm"]]
        punctured = bool(state["punctured"])
    except Exception:  # missing key, unreadable file or bad JSON: the run is redone
        return None
    return {"tip_mm": tip, "punctured": punctured} if len(tip) == 3 else None


def _valid_run(path: Path, trajectory: Trajectory, steps: int) -> bool:
    if not path.is_file() or _final_state(path) is None:
        return False
    try:
        frame = pl.read_parquet(path)
    except Exception:  # unreadable or truncated file: simulate again
        return False
    if schema_problems(frame.schema) or frame.height != steps:
        return False
    end = np.array(trajectory.end_m) * 1e3
    last = np.array([frame[f"target_{a}_mm"][-1] for a in "xyz"])
    return bool(
        np.all(np.abs(last - end) <= _END_TOLERANCE_MM)
        and frame["trajectory_id"][0] == trajectory.trajectory_id
    )


def _check_config(runs: Path, config: dict[str, Any], overwrite: bool) -> None:
    """Refuse (or, with ``overwrite``, clear) runs made with another scene or model."""
    path = runs / CONFIG_NAME
    stored: dict[str, Any] = {}
    if path.is_file():
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            stored = {}
    elif any(runs.glob("*.parquet")):
        stored = {"scene_toml": None, "model_sha256": None}
    differ = [key for key in ("scene_toml", "model_sha256") if stored and stored.get(key) != config[key]]
    if differ and not overwrite:
        names = ", ".join("scene" if k == "scene_toml" else "model" for k in differ)
        raise DatasetError(
            f"{str(runs)!r} holds runs made with a different {names}; pass overwrite=True (CLI: --overwrite) "
            "to replace them or choose another output folder"
        )
    if differ:
        pattern = "*.parquet" if "scene_toml" in differ else "elm-*.parquet"
        for file in runs.glob(pattern):
            file.unlink()
    path.write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")


def predict_times_s(
    model: ELMRegressor, inputs: np.ndarray[Any, Any], repeats: int = 3
) -> np.ndarray[Any, Any]:
    """Wall time (s) of each of ``repeats * len(inputs)`` single :meth:`ELMRegressor.predict_one` calls."""
    rows = [np.ascontiguousarray(row) for row in np.asarray(inputs, dtype=np.float64)]
    for row in rows[:200]:  # warm caches and NumPy's dispatch before measuring
        model.predict_one(row)
    times = np.empty(repeats * len(rows))
    clock = time.perf_counter_ns
    i = 0
    for _ in range(repeats):
        for row in rows:
            start = clock()
            model.predict_one(row)
            times[i] = clock() - start
            i += 1
    return times * 1e-9


def command_time_stats(label: str, what: str, seconds: np.ndarray[Any, Any]) -> dict[str, Any]:
    """Median, quartiles, mean and std (ms) of a sample of command times (s)."""
    ms = np.asarray(seconds, dtype=np.float64) * 1e3
    q25, median, q75 = (float(v) for v in np.percentile(ms, [25, 50, 75]))
    return {
        "controller": label,
        "what": what,
        "samples": int(ms.size),
        "median_ms": median,
        "q25_ms": q25,
        "q75_ms": q75,
        "iqr_ms": q75 - q25,
        "mean_ms": float(ms.mean()),
        "std_ms": float(ms.std()),
    }


def model_description(model: ELMRegressor) -> str:
    """Size, ridge, clipping and, when the model records them, its recipe and DAgger rounds."""
    parts = [f"{model.hidden} {model.activation} neurons, ridge {model.ridge:g}"]
    if model.clip_inputs:
        parts.append("inputs clipped to the training range")
    training = training_of(model)
    if training is not None:
        parts.append(f"recipe {training.preset!r}")
        if training.dagger_rounds:
            curves = f" and {training.dagger_curves} curves" if training.dagger_curves else ""
            parts.append(
                f"{training.dagger_rounds} DAgger round(s) of {training.dagger_trajectories} straight "
                f"rollouts{curves}"
            )
    return ", ".join(parts)


def _markdown(
    summary: pl.DataFrame,
    times: pl.DataFrame,
    model: ELMRegressor,
    model_path: Path,
    sets: dict[str, list[Trajectory]],
    counts: tuple[int, int, int],
    failures: Sequence[tuple[str, str]],
) -> str:
    test_rmse = model.metadata.get("test_rmse") or {}
    overall = test_rmse.get("overall_mm") if isinstance(test_rmse, dict) else None
    lines = [
        "# Evaluation: inverse FE controller vs ELM",
        "",
        f"needlers {__version__}, {datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}. "
        f"Model `{model_path}` ({model_description(model)}). "
        f"Trajectories: {', '.join(f'{len(items)} {name}' for name, items in sets.items())} "
        f"(noise-free targets). Runs: {counts[0]} simulated, {counts[1]} reused, {counts[2]} failed.",
        "",
        "Tip RMSE: per trajectory, RMSE of the tip-to-target distance over the punctured steps against the "
        "clean target; final error: the distance at the last step. Values are mean ± std over the "
        "completed runs of a set; completed counts them against the set's trajectories (a run that "
        "stops, listed under Failed runs, counts against its controller). The paper column is for "
        "reference (its own setup).",
        "",
        "| set | controller | completed | tip RMSE (um) | final error (um) | paper tip RMSE (um) |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for row in summary.iter_rows(named=True):
        paper = PAPER.get(f"{row['set']}/{row['controller']}")
        lines.append(
            f"| {row['set']} | {row['controller']} | {row['trajectories']}/{len(sets[row['set']])} | "
            f"{plus_minus(row['tip_rmse_mean_um'], row['tip_rmse_std_um'])} | "
            f"{plus_minus(row['final_error_mean_um'], row['final_error_std_um'])} | "
            f"{plus_minus(*paper) if paper else ''} |"
        )
    lines += [
        "",
        "Command time per control step (ms): median and interquartile range (IQR), mean ± std.",
        "",
        "| controller | what | samples | median (ms) | IQR (ms) | mean ± std (ms) | paper (ms) |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for row in times.iter_rows(named=True):
        paper = PAPER.get(f"command/{row['controller']}")
        lines.append(
            f"| {row['controller']} | {row['what']} | {row['samples']} | {row['median_ms']:.4f} | "
            f"{row['iqr_ms']:.4f} ({row['q25_ms']:.4f}-{row['q75_ms']:.4f}) | "
            f"{plus_minus(row['mean_ms'], row['std_ms'], 4)} | {plus_minus(*paper, 2) if paper else ''} |"
        )
    lines += [
        "",
        f"ELM test RMSE on the dataset's test split: "
        f"{'n/a' if overall is None else f'{overall:.3f} mm'} (paper: {PAPER_TEST_RMSE_MM} mm).",
    ]
    if failures:
        lines += ["", "## Failed runs", ""]
        lines += [f"- `{name}`: {error}" for name, error in failures]
    return "\n".join(lines) + "\n"


def _collect_runs(
    planned: Sequence[tuple[str, str, Trajectory, Path]],
    sets: Mapping[str, Sequence[Trajectory]],
    failures: Sequence[tuple[str, str]],
) -> tuple[pl.DataFrame, pl.DataFrame, dict[str, dict[str, pl.DataFrame]]]:
    """Every finished run's rows (tagged with controller and set), the tip after each run's last step, and
    the first trajectory of each set per controller (for the example plot)."""
    failed = {name for name, _ in failures}
    logs: list[pl.DataFrame] = []
    finals: list[dict[str, Any]] = []
    examples: dict[str, dict[str, pl.DataFrame]] = {}
    for controller, set_name, t, path in planned:
        state = _final_state(path) if path.name not in failed and path.is_file() else None
        if state is None:
            continue
        log = pl.read_parquet(path).with_columns(
            pl.lit(controller).alias("controller"), pl.lit(set_name).alias("set")
        )
        logs.append(log)
        tip = dict(zip(("tip_x_mm", "tip_y_mm", "tip_z_mm"), state["tip_mm"], strict=True))
        finals.append(
            {"set": set_name, "controller": controller, "trajectory_id": t.trajectory_id, **tip}
            | {"punctured": state["punctured"]}
        )
        if t.trajectory_id == sets[set_name][0].trajectory_id:
            examples.setdefault(set_name, {})[controller] = log
    if not logs:
        raise DatasetError("every evaluation run failed: " + "; ".join(f"{n}: {e}" for n, e in failures))
    frame = pl.concat(logs, how="vertical")
    final_tips = pl.DataFrame(finals).with_columns(pl.col("trajectory_id").cast(frame["trajectory_id"].dtype))
    return frame, final_tips, examples


def _ordered(summary: pl.DataFrame, sets: Mapping[str, Sequence[Trajectory]]) -> pl.DataFrame:
    """The summary rows in the sets' order, then the controllers'."""
    set_order = {name: i for i, name in enumerate(sets)}
    controller_order = {name: i for i, name in enumerate(CONTROLLERS)}
    return summary.sort(
        pl.col("set").replace_strict(set_order, return_dtype=pl.Int32),
        pl.col("controller").replace_strict(controller_order, return_dtype=pl.Int32),
    )


def _command_times(frame: pl.DataFrame, model: ELMRegressor) -> pl.DataFrame:
    """Command-time statistics per controller as logged, and of the model's NumPy prediction on a sample of
    the ELM runs' inputs, for comparison."""
    rows = [
        command_time_stats(c, what, frame.filter(pl.col("controller") == c)["command_time_s"].to_numpy())
        for c, what in (("inverse", "sensitivities + QP (native)"), ("elm", "network in the native step"))
        if frame.filter(pl.col("controller") == c).height
    ]
    elm_inputs = frame.filter(pl.col("controller") == "elm").select(INPUT_COLUMNS).to_numpy()
    if elm_inputs.shape[0]:
        pick = np.random.default_rng(0).permutation(elm_inputs.shape[0])[:_PREDICT_SAMPLES]
        bare = predict_times_s(model, elm_inputs[pick])
        rows.append(command_time_stats("elm", "NumPy predict_one, for comparison", bare))
    return pl.DataFrame(rows)


def evaluate(
    model_path: str | Path,
    *,
    scene_toml: str | None = None,
    workers: int | Backend = 2,
    out: str | Path = "results",
    straight_grid: tuple[int, int] | None = None,
    curved_count: int | None = None,
    limit: int | None = None,
    overwrite: bool = False,
    on_run: Callable[[int, int], None] | None = None,
    scene_label: str | None = None,
    allow_scene_mismatch: bool = False,
    controllers: Sequence[str] = CONTROLLERS,
    paths: Sequence[Trajectory] = (),
) -> EvaluationSummary:
    """Run (or resume) the evaluation and write its results into ``out`` (see the module notes).

    ``controllers`` is a non-empty subset of :data:`CONTROLLERS` (``("elm",)`` evaluates only the model, for
    example a second model next to an evaluation that already ran the inverse controller). ``paths``: user
    paths (or any trajectories, distinct ids) evaluated as the set :data:`PATH_SET`, checked against the
    scene. ``workers``: processes on this machine, or a :class:`~needlers.backend.Backend` (Ray); the run
    files are written here either way.
    ``on_run(done, total)`` is called as runs finish (for progress bars; reused runs count as done). A model
    trained on another scene is refused (:class:`~needlers.errors.SceneMismatchError`, ``scene_label``
    naming the evaluation's scene) unless ``allow_scene_mismatch``, which downgrades it to a warning.
    """
    started = time.perf_counter()
    as_backend(workers)
    chosen = check_controllers(controllers)
    model = ELMRegressor.load(model_path, parameter="model_path")
    model.check_columns(INPUT_COLUMNS, OUTPUT_COLUMNS)
    npz_path, json_path = ELMRegressor.paths(model_path)
    sim = Simulator(scene_toml)
    scene_text = sim.scene_toml
    check_model_scene(
        model,
        scene_text,
        scene_label=scene_label,
        allow_scene_mismatch=allow_scene_mismatch,
        model_path=model_path,
    )
    sets = evaluation_sets(scene_text, straight_grid=straight_grid, curved_count=curved_count, limit=limit)
    if paths:
        sets[PATH_SET] = _path_set(paths, sim)[:limit] if limit is not None else _path_set(paths, sim)
    folder = Path(out)
    runs = folder / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    _check_config(
        runs, {"scene_toml": scene_text, "model_sha256": _model_checksum(npz_path, json_path)}, overwrite
    )

    planned: list[tuple[str, str, Trajectory, Path]] = [
        (controller, set_name, t, runs / _run_name(controller, set_name, t))
        for set_name in sets
        for t in sets[set_name]
        for controller in chosen
    ]
    tasks = [
        _Task(
            controller, set_name, t.to_dict(), scene_text, model if controller == "elm" else None, str(path)
        )
        for controller, set_name, t, path in planned
        if not _valid_run(path, t, steps_for(t, sim))
    ]
    reused = len(planned) - len(tasks)
    failures: list[tuple[str, str]] = []

    def store(outcome: _Outcome) -> None:
        error = _store(outcome)
        if error is not None:
            failures.append((Path(outcome.path).name, error))

    run_batch(
        _run_task,
        tasks,
        workers,
        store=store,
        kept=reused,
        on_progress=on_run,
        on_loss="finished runs are kept, so rerunning resumes",
    )

    frame, final_tips, examples = _collect_runs(planned, sets, failures)
    metrics = trajectory_metrics(frame, keys=("set", "controller", "trajectory_id"), final_tips=final_tips)
    summary = _ordered(summarise(metrics, by=("set", "controller")), sets)
    times = _command_times(frame, model)

    metrics.write_parquet(folder / "results.parquet")
    text = _markdown(
        summary,
        times,
        model,
        Path(model_path),
        sets,
        (len(tasks) - len(failures), reused, len(failures)),
        failures,
    )
    (folder / "results.md").write_text(text, encoding="utf-8")
    plot_rmse_distributions(metrics, folder / "rmse_distributions.png")
    plot_example_paths(examples, folder / "example_paths.png")
    return EvaluationSummary(
        out=folder,
        metrics=metrics,
        summary=summary,
        command_times=times,
        simulated=len(tasks) - len(failures),
        reused=reused,
        failures=tuple(failures),
        wall_time_s=time.perf_counter() - started,
        planned=dict(Counter((controller, set_name) for controller, set_name, _, _ in planned)),
    )
