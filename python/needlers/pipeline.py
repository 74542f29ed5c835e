"""The whole study in four resumable stages: dataset, two ELMs, two evaluations (``needlers reproduce``).

1. Generate the straight training dataset (``needlers.generation.generate``; intact shards are kept).
2. Train the default recipe (:data:`DEFAULT_RECIPE`: the ``steer`` preset and DAgger rounds) as
   ``<out>/model`` and the paper's configuration (the ``paper`` preset: 25 sigmoid neurons, one fit) as
   ``<out>/model-paper``; a saved model made from the same dataset (same manifest checksum) with the same
   recipe is kept.
3. Evaluate the inverse controller and the default recipe's ELM into ``<out>`` (``needlers.evaluate``;
   valid stored runs are kept, runs made with another scene or model are replaced).
4. Evaluate the paper configuration's ELM alone into ``<out>/paper``, then write ``<out>/reproduction.md``:
   the paper's table with both ELMs (:mod:`needlers.comparison`).

``quick=True`` runs the same pipeline for smoke tests (:data:`QUICK_SCENE`): a coarse mesh, a 3 x 2 grid of
20 mm deep trajectories within 3 mm of the axis and four curves of 0.4 mm amplitude (the default 10 mm over
110 mm, scaled with the squared depth so the curvature stays alike).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from needlers.backend import Backend, as_backend
from needlers.comparison import Entry, comparison_markdown
from needlers.dagger import train_with_dagger
from needlers.dataset.manifest import load_manifest
from needlers.elm import ELMRegressor
from needlers.errors import DatasetError, InvalidParameterError
from needlers.evaluate import EvaluationSummary, evaluate
from needlers.generation import GenerateSummary, ProgressCallback, generate
from needlers.recipes import PRESETS, Training, training_of
from needlers.scenes import resolve_scene
from needlers.training import load_training_data, manifest_checksum

__all__ = ["DEFAULT_RECIPE", "QUICK_SCENE", "ReproduceSummary", "TrainedModel", "reproduce"]

QUICK_SCENE = """\
[tissue]
cells = [4, 4, 6]

[trajectory]
depth_m = 0.02
grid_x_m = [-0.003, 0.003]
grid_y_m = [-0.002, 0.002]
grid_counts = [3, 2]
curved_grid_counts = [2, 1]
curve_amplitude_m = 0.0004
"""
DATASET = Path("datasets/straight")
QUICK_DATASET = Path("datasets/straight-quick")
MODEL_NAME = "model"
PAPER_MODEL_NAME = "model-paper"
PAPER_FOLDER = "paper"
REPORT_NAME = "reproduction.md"


# The default recipe: hidden size and ridge chosen on held-out trajectories, then one round of data
# aggregation on 30 of the training trajectories and 30 exploration curves (docs/results.md has the
# ablation behind it).
DEFAULT_RECIPE = Training("steer", dagger_rounds=1, dagger_trajectories=30, dagger_curves=30)
PAPER_RECIPE = Training("paper")


@dataclass(frozen=True)
class TrainedModel:
    """Where a model is, whether this call trained it, and its test RMSE (mm) on the dataset's test split."""

    path: Path
    trained: bool
    test_rmse_mm: float | None


@dataclass(frozen=True)
class ReproduceSummary:
    """What each stage did."""

    dataset: GenerateSummary
    model: TrainedModel
    paper_model: TrainedModel
    evaluation: EvaluationSummary
    paper_evaluation: EvaluationSummary
    report: Path
    wall_time_s: float


def _model_is_current(model_path: Path, checksum: str, training: Training) -> bool:
    try:
        model = ELMRegressor.load(model_path)
    except InvalidParameterError:
        return False
    dataset = model.metadata.get("dataset")
    if not (isinstance(dataset, dict) and dataset.get("manifest_sha256") == checksum):
        return False
    stored = training_of(model)
    if stored is None or stored.preset != training.preset:
        return False
    if training.dagger_rounds == 0:
        return stored.dagger_rounds == 0
    # The stored straight rollouts can be fewer than asked for (a small pool keeps all of it).
    return (stored.dagger_rounds, stored.dagger_curves) == (training.dagger_rounds, training.dagger_curves)


def _stored_test_rmse(model_path: Path) -> float | None:
    stored = ELMRegressor.load(model_path).metadata.get("test_rmse") or {}
    value = stored.get("overall_mm") if isinstance(stored, dict) else None
    return float(value) if isinstance(value, (int, float)) else None


def _train(
    data_folder: Path,
    model_path: Path,
    training: Training,
    workers: int | Backend,
    say: Callable[[str], None],
) -> TrainedModel:
    """Train ``training`` on the dataset (DAgger on the dataset's own scene), or keep a current model."""
    checksum = manifest_checksum(load_manifest(data_folder))
    if _model_is_current(model_path, checksum, training):
        say(f"  keeping {model_path} (recipe {training.preset!r}, trained on this dataset)")
        return TrainedModel(model_path, False, _stored_test_rmse(model_path))
    rounds = (
        f" with {training.dagger_rounds} DAgger round(s) ({training.dagger_trajectories} straight "
        f"rollouts, {training.dagger_curves} exploration curves)"
        if training.dagger_rounds
        else ""
    )
    say(f"  training recipe {training.preset!r}{rounds} into {model_path}")
    result = train_with_dagger(
        load_training_data(data_folder),
        PRESETS[training.preset],
        rounds=training.dagger_rounds,
        trajectories=training.dagger_trajectories,
        curves=training.dagger_curves,
        workers=workers,
    )
    result.save(model_path)
    return TrainedModel(model_path, True, result.test_rmse.overall_mm)


def _header(
    data_folder: Path,
    folder: Path,
    generated: GenerateSummary,
    models: tuple[TrainedModel, ...],
    evaluations: tuple[EvaluationSummary, ...],
) -> str:
    """Where everything is and what this call computed itself (the wall time covers only that)."""
    trained = sum(model.trained for model in models)
    simulated = sum(e.simulated for e in evaluations)
    reused = sum(e.reused for e in evaluations)
    return (
        f"Dataset `{data_folder}`; evaluations in `{folder}` and `{folder / PAPER_FOLDER}`. This call: "
        f"dataset {generated.generated} insertions generated, {generated.reused} kept; {trained} of "
        f"{len(models)} models trained, the others kept; {simulated} evaluation runs simulated, "
        f"{reused} kept."
    )


def reproduce(
    out: str | Path = "results",
    *,
    workers: int | Backend = 2,
    quick: bool = False,
    dataset: str | Path | None = None,
    scene_toml: str | None = None,
    overwrite: bool = False,
    on_stage: Callable[[str], None] | None = None,
    on_run: Callable[[int, int], None] | None = None,
    on_trajectory: ProgressCallback | None = None,
    straight_grid: tuple[int, int] | None = None,
    curved_count: int | None = None,
) -> ReproduceSummary:
    """Run the four stages (see the module notes) and return what they did.

    ``scene_toml`` (keys over the default scene) is used by every stage; it cannot be combined with
    ``quick``, which has its own coarse scene. ``dataset`` defaults to ``datasets/straight``
    (``datasets/straight-quick`` with ``quick``); a dataset folder made with another configuration is
    refused unless ``overwrite=True``, which regenerates it;
    ``on_stage(message)`` reports each stage (and what the dataset generation did); ``on_trajectory`` is
    passed to the dataset generation as its ``on_progress``, ``on_run`` to the evaluations. ``workers``:
    processes on this machine, or a :class:`~needlers.backend.Backend` (Ray) for every stage's simulations.
    ``straight_grid`` (nx, ny) and ``curved_count`` evaluate on a smaller straight grid over the same range
    and fewer curves (:func:`~needlers.evaluate.evaluation_sets`); the dataset and the models are the same.
    """
    started = time.perf_counter()
    as_backend(workers)
    say = on_stage if on_stage is not None else (lambda message: None)
    if quick and scene_toml is not None:
        raise InvalidParameterError(
            "scene_toml: a scene cannot be combined with quick=True (its own coarse scene)"
        )
    scene = QUICK_SCENE if quick else scene_toml
    noise_m = resolve_scene(scene).trajectory.target_noise_m
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    data_folder = Path(dataset) if dataset is not None else (QUICK_DATASET if quick else DATASET)

    say(f"stage 1/4: dataset {data_folder}")
    generated = generate(
        data_folder,
        noise_m=noise_m,
        scene_toml=scene,
        workers=workers,
        overwrite=overwrite,
        on_progress=on_trajectory,
    )
    say(f"  {generated.describe()}")
    if generated.failures:
        listed = "; ".join(f"trajectory {i}: {error}" for i, error in generated.failures)
        raise DatasetError(f"dataset generation failed for {len(generated.failures)} trajectories ({listed})")

    say("stage 2/4: training both ELMs")
    trained = _train(data_folder, folder / MODEL_NAME, DEFAULT_RECIPE, workers, say)
    paper = _train(data_folder, folder / PAPER_MODEL_NAME, PAPER_RECIPE, workers, say)

    say(f"stage 3/4: evaluation of the inverse controller and the default recipe into {folder}")
    evaluation = evaluate(
        trained.path,
        scene_toml=scene,
        workers=workers,
        out=folder,
        overwrite=True,
        on_run=on_run,
        straight_grid=straight_grid,
        curved_count=curved_count,
    )
    say(f"stage 4/4: evaluation of the paper configuration into {folder / PAPER_FOLDER}")
    paper_evaluation = evaluate(
        paper.path,
        scene_toml=scene,
        workers=workers,
        out=folder / PAPER_FOLDER,
        overwrite=True,
        on_run=on_run,
        controllers=("elm",),
        straight_grid=straight_grid,
        curved_count=curved_count,
    )
    wall_time_s = time.perf_counter() - started
    default_label = f"ELM, default recipe ({DEFAULT_RECIPE.preset} + {DEFAULT_RECIPE.dagger_rounds} DAgger)"
    paper_label = "ELM, paper configuration"
    report = folder / REPORT_NAME
    report.write_text(
        comparison_markdown(
            [
                Entry("inverse FE controller", evaluation, "inverse"),
                Entry(paper_label, paper_evaluation, "elm"),
                Entry(default_label, evaluation, "elm"),
            ],
            {paper_label: ELMRegressor.load(paper.path), default_label: ELMRegressor.load(trained.path)},
            wall_time_s=wall_time_s,
            header=_header(data_folder, folder, generated, (trained, paper), (evaluation, paper_evaluation)),
        ),
        encoding="utf-8",
    )
    return ReproduceSummary(
        dataset=generated,
        model=trained,
        paper_model=paper,
        evaluation=evaluation,
        paper_evaluation=paper_evaluation,
        report=report,
        wall_time_s=wall_time_s,
    )
