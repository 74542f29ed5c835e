"""Running a study: its datasets, then every cell (train, score the commands, roll out), then the report.

Layout of the output folder:

- ``datasets/<key>/``: one dataset per distinct (scene, noise, randomisation), made by
  :func:`needlers.generation.generate` (resumable shard by shard);
- ``models/<key>/model.{npz,json}``: one model per distinct training, and ``trained.json`` once it is
  complete (a model without it is trained again);
- ``evaluations/<cell key>/``: the cell's closed-loop runs by :func:`needlers.evaluate.evaluate`
  (resumable run by run);
- ``cells/<cell key>.json``: a finished cell's configuration and results, written atomically; a cell with
  this file is never recomputed;
- ``study.parquet``, ``study.md``, ``sweeps.png``, ``transfer.png``: the report of the current grid's
  cells (:mod:`needlers.study.report`), rewritten on every call.
"""

from __future__ import annotations

import json
import os
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from needlers.backend import Backend, as_backend
from needlers.dagger import train_with_dagger
from needlers.dataset.randomisation import scene_values, with_scene_parameters
from needlers.elm import ELMRegressor
from needlers.errors import DatasetError, SceneMismatchWarning
from needlers.evaluate import SETS, EvaluationSummary, evaluate
from needlers.generation import ProgressCallback, default_trajectories, generate
from needlers.recipes import Recipe, resolve_recipe
from needlers.scenes import resolve_scene
from needlers.study.cells import FORMAT, Cell, DatasetSpec, expand
from needlers.study.grid import StudyGrid, held_out_ids
from needlers.study.report import write_report
from needlers.training import TrainingData, frame_rmse, load_training_data

__all__ = ["CellOutcome", "StudySummary", "run_study"]

CELLS_DIR, DATASETS_DIR, MODELS_DIR, EVALUATIONS_DIR = "cells", "datasets", "models", "evaluations"
_TRAINED_MARK = "trained.json"


@dataclass(frozen=True)
class CellOutcome:
    """A cell as reported to ``on_cell``: its position, whether this call computed it, its results."""

    index: int
    total: int
    cell: Cell
    groups: tuple[str, ...]
    computed: bool
    results: dict[str, Any]


@dataclass(frozen=True)
class StudySummary:
    """What :func:`run_study` did and where the report is."""

    out: Path
    cells: int
    computed: int
    kept: int
    datasets: int
    dataset_failures: int
    table: pl.DataFrame
    wall_time_s: float


def _write_json(path: Path, record: dict[str, Any]) -> None:
    """Write through a temporary file and an atomic rename: the file is complete or absent."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        temporary.write_text(json.dumps(record, indent=2, allow_nan=True) + "\n", encoding="utf-8")
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def _evenly(ids: Sequence[int], count: int) -> list[int]:
    """``count`` of ``ids`` (sorted) spread evenly over them."""
    ordered = sorted(ids)
    if count >= len(ordered):
        return ordered
    picks = np.unique(np.linspace(0, len(ordered) - 1, count).round().astype(int))
    return [ordered[i] for i in picks]


class _Study:
    """One call's state: the folder, the held-out trajectories and the callbacks."""

    def __init__(
        self,
        grid: StudyGrid,
        out: Path,
        workers: int | Backend,
        on_stage: Callable[[str], None],
        on_run: Callable[[int, int], None] | None,
        on_insertion: Callable[[int, int, int], None] | None = None,
    ) -> None:
        self.grid, self.out, self.workers = grid, out, workers
        self.say, self.on_run, self.on_insertion = on_stage, on_run, on_insertion
        trajectories = default_trajectories(resolve_scene(grid.scene_toml).scene_toml)
        self.held_out = held_out_ids(
            [t.trajectory_id for t in trajectories], grid.settings.held_out_fraction, grid.settings.seed
        )

    def dataset_folder(self, spec: DatasetSpec) -> Path:
        return self.out / DATASETS_DIR / spec.key

    def _insertion_progress(self, dataset: int) -> ProgressCallback | None:
        """``generate``'s progress callback for dataset number ``dataset``, reporting to ``on_insertion``."""
        report = self.on_insertion
        if report is None:
            return None

        def on_progress(done: int, total: int, rows: int) -> None:
            report(dataset, done, total)

        return on_progress

    def generate(self, specs: Sequence[DatasetSpec]) -> int:
        """Generate (or complete) every dataset; returns the number of failed trajectories."""
        failed = 0
        for i, spec in enumerate(specs, start=1):
            self.say(f"dataset {i}/{len(specs)}: {spec.label} ({self.dataset_folder(spec)})")
            summary = generate(
                self.dataset_folder(spec),
                noise_m=spec.noise_mm * 1e-3,
                seed=spec.seed,
                scene_toml=spec.scene_toml,
                workers=self.workers,
                randomisation=spec.randomisation,
                on_progress=self._insertion_progress(i),
            )
            failed += len(summary.failures)
            self.say(
                f"  {summary.generated} insertions simulated, {summary.reused} kept, "
                f"{len(summary.failures)} failed, {summary.wall_time_s:.1f} s"
            )
        return failed

    def recipe(self, cell: Cell) -> Recipe:
        p = cell.point
        recipe = resolve_recipe(
            "paper",
            hidden=p.hidden,
            ridge=p.ridge,
            activation=p.activation,
            split_by="trajectory",
            clip_inputs=p.clip_inputs,
            scene_inputs=cell.scene_inputs,
        )
        return replace(recipe, name="study", kinds=None)

    def model(self, cell: Cell) -> tuple[Path, int]:
        """The cell's model, trained now or kept from an earlier call, and how many trajectories it was
        trained on (fewer than asked when some of its dataset's insertions failed)."""
        folder = self.out / MODELS_DIR / cell.model_key
        path = folder / "model"
        mark = _read_json(folder / _TRAINED_MARK)
        if mark is not None and mark.get("training") == cell.training_record():
            return path, len(mark.get("trajectories") or [])
        data = load_training_data(self.dataset_folder(cell.train))
        present = set(int(i) for i in data.frame["trajectory_id"].unique())
        trained_on = _evenly(sorted(present - set(self.held_out)), cell.point.trajectories)
        kept = pl.col("trajectory_id").is_in([*trained_on, *self.held_out])
        subset: TrainingData = replace(data, frame=data.frame.filter(kept))

        def on_rollout(round_index: int, done: int, total: int) -> None:
            if done == total:
                self.say(f"  DAgger round {round_index}: {total} rollouts done")

        started = time.perf_counter()
        result = train_with_dagger(
            subset,
            self.recipe(cell),
            rounds=cell.point.dagger_rounds,
            trajectories=self.grid.settings.dagger_trajectories,
            curves=self.grid.settings.dagger_curves,
            seed=self.grid.settings.seed,
            test_fraction=self.grid.settings.held_out_fraction,
            workers=self.workers,
            test_trajectories=self.held_out,
            on_rollout=on_rollout,
        )
        result.save(path)
        _write_json(
            folder / _TRAINED_MARK,
            {
                "format": FORMAT,
                "training": cell.training_record(),
                "trajectories": trained_on,
                "held_out": list(self.held_out),
                "train_time_s": time.perf_counter() - started,
            },
        )
        return path, len(trained_on)

    def command_rmse_mm(self, cell: Cell, model: ELMRegressor) -> float:
        """The model's command RMSE on the held-out trajectories of the test scene's dataset."""
        data = load_training_data(self.dataset_folder(cell.test))
        rows = data.frame.filter(pl.col("trajectory_id").is_in(list(self.held_out)))
        if rows.height == 0:
            return float("nan")
        rows = with_scene_parameters(rows, data.scene_toml, tuple(model.input_columns))
        return frame_rmse(model, rows).overall_mm

    def closed_loop(self, cell: Cell, model_path: Path) -> EvaluationSummary | None:
        """The cell's rollouts on its test scene (None when every one failed)."""
        folder = self.out / EVALUATIONS_DIR / cell.key
        steered = model_path
        if cell.scene_inputs:
            # The network's scene inputs are the test scene's values, folded into it for the native step.
            full = ELMRegressor.load(model_path)
            values = scene_values(cell.test.scene_toml, cell.scene_inputs)
            steered = folder / "model-on-test-scene"
            full.with_inputs_fixed(values).save(
                steered,
                scene=full.metadata.get("scene"),
                dataset=full.metadata.get("dataset"),
                extra={"inputs_fixed": values},
            )
        straight = self.grid.settings.closed_loop_straight
        curves = self.grid.settings.closed_loop_curves
        try:
            with warnings.catch_warnings():
                # A transfer cell steers another scene than its model's, on purpose.
                warnings.simplefilter("ignore", SceneMismatchWarning)
                return evaluate(
                    steered,
                    scene_toml=cell.test.scene_toml,
                    workers=self.workers,
                    out=folder,
                    straight_grid=straight,
                    curved_count=curves,
                    overwrite=True,
                    on_run=self.on_run,
                    allow_scene_mismatch=True,
                    controllers=("elm",),
                )
        except DatasetError as error:
            if str(error).startswith("every evaluation run failed"):
                return None
            raise

    def run_cell(self, cell: Cell) -> dict[str, Any]:
        started = time.perf_counter()
        model_path, trained_on = self.model(cell)
        model = ELMRegressor.load(model_path)
        command = self.command_rmse_mm(cell, model)
        summary = self.closed_loop(cell, model_path)
        results: dict[str, Any] = {"trajectories_trained": trained_on, "command_rmse_mm": command}
        results.update(_closed_loop_results(cell, summary))
        results["wall_time_s"] = time.perf_counter() - started
        return results


def _quantiles(values: np.ndarray[Any, Any]) -> tuple[float, float, float]:
    """25 %, 50 % and 75 % of a sample (failed runs are +inf), taken from its values, not interpolated."""
    if values.size == 0:
        return (float("nan"),) * 3
    q = np.quantile(values, [0.25, 0.5, 0.75], method="inverted_cdf")
    return float(q[0]), float(q[1]), float(q[2])


def _closed_loop_results(cell: Cell, summary: EvaluationSummary | None) -> dict[str, Any]:
    """Per set: runs planned and completed, tip RMSE quartiles (a failed or never punctured run counts as
    +inf), mean and std over the completed runs that punctured; the network's median command time."""
    settings = cell.settings
    planned = {
        "straight": settings.closed_loop_straight[0] * settings.closed_loop_straight[1],
        "curved": settings.closed_loop_curves,
    }
    results: dict[str, Any] = {}
    metrics = summary.metrics if summary is not None else None
    for set_name in SETS:
        rows = metrics.filter(pl.col("set") == set_name) if metrics is not None else None
        rmse = rows["tip_rmse_um"].to_numpy() if rows is not None else np.empty(0)
        completed = int(rmse.size)
        finite = rmse[np.isfinite(rmse)]
        sample = np.concatenate(
            [np.where(np.isfinite(rmse), rmse, np.inf), np.full(planned[set_name] - completed, np.inf)]
        )
        q25, median, q75 = _quantiles(sample)
        results |= {
            f"{set_name}_runs_planned": planned[set_name],
            f"{set_name}_runs_completed": completed,
            f"{set_name}_tip_rmse_median_um": median,
            f"{set_name}_tip_rmse_q25_um": q25,
            f"{set_name}_tip_rmse_q75_um": q75,
            f"{set_name}_tip_rmse_mean_um": float(finite.mean()) if finite.size else float("nan"),
            f"{set_name}_tip_rmse_std_um": float(finite.std()) if finite.size else float("nan"),
        }
    command_ms = float("nan")
    if summary is not None:
        native = summary.command_times.filter(
            (pl.col("controller") == "elm") & (pl.col("what") == "network in the native step")
        )
        if native.height:
            command_ms = float(native["median_ms"][0])
    results["command_time_median_ms"] = command_ms
    return results


def run_study(
    grid: StudyGrid,
    out: str | Path,
    *,
    workers: int | Backend = 2,
    on_stage: Callable[[str], None] | None = None,
    on_cell: Callable[[CellOutcome], None] | None = None,
    on_run: Callable[[int, int], None] | None = None,
    on_insertion: Callable[[int, int, int], None] | None = None,
) -> StudySummary:
    """Run (or resume) the study ``grid`` into ``out`` (layout in the module notes) and write its report.

    ``on_stage(message)`` reports datasets and training steps, ``on_cell(outcome)`` each cell as it
    finishes or is found finished, ``on_run(done, total)`` a cell's closed-loop runs,
    ``on_insertion(dataset, done, total)`` the insertions of dataset number ``dataset`` (from 1, as in
    the ``on_stage`` message that announces it) before the first and after each one. ``workers``:
    processes on this machine, or a :class:`~needlers.backend.Backend` (Ray) for every simulation.
    """
    started = time.perf_counter()
    as_backend(workers)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    say = on_stage if on_stage is not None else (lambda message: None)
    study = _Study(grid, folder, workers, say, on_run, on_insertion)
    cells = expand(grid)
    specs: dict[str, DatasetSpec] = {}
    for cell, _ in cells:
        specs.setdefault(cell.train.key, cell.train)
        specs.setdefault(cell.test.key, cell.test)
    say(f"{len(cells)} cells on {len(specs)} datasets into {folder}")
    failures = study.generate(list(specs.values()))

    rows: list[dict[str, Any]] = []
    computed = 0
    for index, (cell, groups) in enumerate(cells, start=1):
        path = folder / CELLS_DIR / f"{cell.key}.json"
        stored = _read_json(path)
        fresh = stored is None or stored.get("config") != cell.record()
        if fresh:
            say(f"cell {index}/{len(cells)}: {cell.label}")
            results = study.run_cell(cell)
            _write_json(
                path, {"format": FORMAT, "key": cell.key, "config": cell.record(), "results": results}
            )
            computed += 1
        else:
            results = dict(stored["results"]) if stored is not None else {}
        if on_cell is not None:
            on_cell(CellOutcome(index, len(cells), cell, groups, fresh, results))
        described = cell.describe()
        for group in groups:
            rows.append({"group": group, "cell": cell.key, **described, **results})
    table = pl.DataFrame(rows, infer_schema_length=None)
    write_report(table, folder, grid)
    return StudySummary(
        out=folder,
        cells=len(cells),
        computed=computed,
        kept=len(cells) - computed,
        datasets=len(specs),
        dataset_failures=failures,
        table=table,
        wall_time_s=time.perf_counter() - started,
    )
