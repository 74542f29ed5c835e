"""The whole study in three resumable stages: dataset, ELM, evaluation (``needlers reproduce``).

1. Generate the straight training dataset (``needlers.dataset.generate``; intact shards are kept).
2. Train the ELM (``needlers.training.train_elm``) and save it as ``<out>/model``; a saved model made
   from the same dataset (same manifest checksum) is kept.
3. Evaluate both controllers (``needlers.evaluate.evaluate``); valid stored runs are kept, runs made with
   another scene or model are replaced.

``quick=True`` runs the same pipeline for smoke tests (:data:`QUICK_SCENE`): a coarse mesh, a 3 x 2 grid of
20 mm deep trajectories within 3 mm of the axis and four curves of 0.4 mm amplitude (the default 10 mm over
110 mm, scaled with the squared depth so the curvature stays alike).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from needlers.dataset.generate import GenerateSummary, generate
from needlers.dataset.manifest import load_manifest
from needlers.elm import ELMRegressor
from needlers.errors import DatasetError, InvalidParameterError
from needlers.evaluate import EvaluationSummary, evaluate
from needlers.simulation import Simulator
from needlers.training import manifest_checksum, train_elm

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["QUICK_SCENE", "ReproduceSummary", "reproduce"]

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


@dataclass(frozen=True)
class ReproduceSummary:
    """What each stage did."""

    dataset: GenerateSummary
    model_path: Path
    trained: bool
    test_rmse_mm: float | None
    evaluation: EvaluationSummary
    wall_time_s: float


def _model_is_current(model_path: Path, checksum: str) -> bool:
    try:
        model = ELMRegressor.load(model_path)
    except InvalidParameterError:
        return False
    dataset = model.metadata.get("dataset")
    return isinstance(dataset, dict) and dataset.get("manifest_sha256") == checksum


def reproduce(
    out: str | Path = "results",
    *,
    workers: int = 2,
    quick: bool = False,
    dataset: str | Path | None = None,
    scene_toml: str | None = None,
    overwrite: bool = False,
    on_stage: Callable[[str], None] | None = None,
    on_run: Callable[[int, int], None] | None = None,
    progress: bool = True,
) -> ReproduceSummary:
    """Run the three stages (see the module notes) and return what they did.

    ``scene_toml`` (keys over the default scene) is used by all three stages; it cannot be combined with
    ``quick``, which has its own coarse scene. ``dataset`` defaults to ``datasets/straight``
    (``datasets/straight-quick`` with ``quick``); a dataset folder made with another configuration is
    refused unless ``overwrite=True``, which regenerates it;
    ``on_stage(message)`` reports each stage; ``on_run`` is passed to the evaluation; ``progress``
    shows the dataset generation's progress bar.
    """
    started = time.perf_counter()
    say = on_stage if on_stage is not None else (lambda message: None)
    if quick and scene_toml is not None:
        raise InvalidParameterError(
            "scene_toml: a scene cannot be combined with quick=True (its own coarse scene)"
        )
    scene = QUICK_SCENE if quick else scene_toml
    scene_text = Simulator(scene).scene_toml
    noise_m = float(tomllib.loads(scene_text)["trajectory"]["target_noise_m"])
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    data_folder = Path(dataset) if dataset is not None else (QUICK_DATASET if quick else DATASET)

    say(f"stage 1/3: dataset {data_folder}")
    generated = generate(
        data_folder,
        noise_m=noise_m,
        scene_toml=scene,
        workers=workers,
        overwrite=overwrite,
        progress=progress,
    )
    if generated.failures:
        listed = "; ".join(f"trajectory {i}: {error}" for i, error in generated.failures)
        raise DatasetError(f"dataset generation failed for {len(generated.failures)} trajectories ({listed})")

    model_path = folder / MODEL_NAME
    checksum = manifest_checksum(load_manifest(data_folder))
    trained = not _model_is_current(model_path, checksum)
    if trained:
        say(f"stage 2/3: training the ELM on {data_folder}")
        result = train_elm(data_folder)
        result.save(model_path)
        test_rmse: float | None = result.test_rmse.overall_mm
    else:
        say(f"stage 2/3: keeping {model_path} (trained on this dataset)")
        stored = ELMRegressor.load(model_path).metadata.get("test_rmse") or {}
        value = stored.get("overall_mm") if isinstance(stored, dict) else None
        test_rmse = float(value) if isinstance(value, (int, float)) else None

    say(f"stage 3/3: evaluation into {folder}")
    evaluation = evaluate(
        model_path, scene_toml=scene, workers=workers, out=folder, overwrite=True, on_run=on_run
    )
    return ReproduceSummary(
        dataset=generated,
        model_path=model_path,
        trained=trained,
        test_rmse_mm=test_rmse,
        evaluation=evaluation,
        wall_time_s=time.perf_counter() - started,
    )
