"""Train the ELM controller on a dataset folder: inputs ``E_ff`` and ``e``, output the base command ``C``.

RMSE is reported in mm per axis and overall, ``sqrt(mean over rows and axes of the squared error)``, the
quantity compared with the paper's 0.164 mm test RMSE.

:func:`train_elm` is one fit with given hyper-parameters; :mod:`needlers.recipes` chooses them by validation
and :mod:`needlers.dagger` adds data aggregation, both from the pieces here (:func:`load_training_data`,
:func:`fit_elm`, :class:`TrainResult`). A saved model records the scene and dataset it was trained on.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import polars as pl

from needlers._arrays import float_array, real, shown
from needlers.dataset.schema import INPUT_COLUMNS, OUTPUT_COLUMNS
from needlers.dataset.split import SplitBy, split_rows
from needlers.elm import Activation, ELMRegressor
from needlers.errors import InvalidParameterError
from needlers.provenance import dataset_scene_toml, scene_record
from needlers.trajectories import Trajectory

PAPER_TEST_RMSE_MM = 0.164


@dataclass(frozen=True)
class AxisRmse:
    """RMSE of the commanded displacement [mm] per axis and over all axes."""

    x_mm: float
    y_mm: float
    z_mm: float
    overall_mm: float

    def as_dict(self) -> dict[str, float]:
        return {"x_mm": self.x_mm, "y_mm": self.y_mm, "z_mm": self.z_mm, "overall_mm": self.overall_mm}


def command_rmse(y_true: npt.ArrayLike, y_pred: npt.ArrayLike) -> AxisRmse:
    """Per-axis and overall RMSE of ``(rows, 3)`` finite commands in mm."""
    truth = float_array("y_true", y_true, (None, 3))
    pred = float_array("y_pred", y_pred, (None, 3))
    if truth.shape != pred.shape or truth.shape[0] == 0:
        raise InvalidParameterError(
            f"`y_true` and `y_pred` must both have shape (rows >= 1, 3), got {truth.shape} and {pred.shape}"
        )
    squared = (pred - truth) ** 2
    per_axis = np.sqrt(squared.mean(axis=0))
    return AxisRmse(
        x_mm=float(per_axis[0]),
        y_mm=float(per_axis[1]),
        z_mm=float(per_axis[2]),
        overall_mm=float(np.sqrt(squared.mean())),
    )


@dataclass(frozen=True)
class TrainResult:
    """A fitted model with its train/test RMSE and the data it came from."""

    model: ELMRegressor
    train_rmse: AxisRmse
    test_rmse: AxisRmse
    train_rows: int
    test_rows: int
    dataset_folder: Path
    dataset_checksum: str
    split_by: SplitBy
    test_fraction: float
    # ``{"name", "sha256"}`` of the dataset's scene (None: its manifest records none).
    scene: dict[str, str | None] | None = None
    # How the model was made (preset, validation table, DAgger rounds); empty for a plain fit.
    recipe: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def measure(
        cls,
        model: ELMRegressor,
        data: TrainingData,
        train_df: pl.DataFrame,
        test_df: pl.DataFrame,
        *,
        split_by: SplitBy,
        test_fraction: float,
        recipe: dict[str, Any] | None = None,
    ) -> TrainResult:
        """The result of ``model`` fitted on ``train_df`` of ``data``, scored on both parts."""
        return cls(
            model=model,
            train_rmse=frame_rmse(model, train_df),
            test_rmse=frame_rmse(model, test_df),
            train_rows=int(train_df.height),
            test_rows=int(test_df.height),
            dataset_folder=data.folder,
            dataset_checksum=data.manifest_sha256,
            split_by=split_by,
            test_fraction=float(test_fraction),
            scene=data.scene,
            recipe=dict(recipe) if recipe is not None else {},
        )

    def save(self, path: str | Path) -> tuple[Path, Path]:
        """Write the model as ``<path>.npz`` + ``<path>.json`` with the RMSE, scene and dataset provenance."""
        return self.model.save(
            path,
            scene=self.scene,
            dataset={"path": str(self.dataset_folder), "manifest_sha256": self.dataset_checksum},
            train_rmse=self.train_rmse.as_dict(),
            test_rmse=self.test_rmse.as_dict(),
            extra={
                "split_by": self.split_by,
                "test_fraction": self.test_fraction,
                "train_rows": self.train_rows,
                "test_rows": self.test_rows,
                "paper_test_rmse_mm": PAPER_TEST_RMSE_MM,
                "recipe": self.recipe,
            },
        )


def manifest_checksum(manifest: dict[str, Any]) -> str:
    """SHA-256 of the manifest as canonical JSON (sorted keys), so key order and whitespace do not matter."""
    text = json.dumps(manifest, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _columns(df: Any, names: tuple[str, ...], role: str) -> npt.NDArray[np.float64]:
    missing = [name for name in names if name not in df.columns]
    if missing:
        raise InvalidParameterError(f"dataset lacks the {role} columns {missing}; it has {list(df.columns)}")
    not_numbers = [name for name in names if not df.schema[name].is_numeric()]
    if not_numbers:
        kinds = [str(df.schema[name]) for name in not_numbers]
        raise InvalidParameterError(f"the {role} columns {not_numbers} must hold numbers, got {kinds}")
    return np.asarray(df.select(list(names)).to_numpy(), dtype=np.float64)


@dataclass(frozen=True)
class TrainingData:
    """A dataset's rows and what its manifest says about them (scene, noise, trajectories)."""

    frame: pl.DataFrame
    folder: Path
    manifest_sha256: str
    # The resolved scene the rows were simulated on; None when the manifest records none.
    scene_toml: str | None
    noise_m: float | None
    seed: int | None
    trajectories: tuple[Trajectory, ...]

    @property
    def scene(self) -> dict[str, str | None] | None:
        return None if self.scene_toml is None else scene_record(self.scene_toml)


def load_training_data(dataset_folder: str | Path) -> TrainingData:
    """Read a dataset folder's rows and manifest."""
    # Looked up at call time so that tests can substitute the dataset reader.
    from needlers.dataset import load_manifest, read_dataset

    folder = Path(dataset_folder)
    manifest = load_manifest(folder)
    configuration = manifest.get("configuration")
    config = configuration if isinstance(configuration, dict) else {}
    noise, seed = config.get("noise_m"), config.get("seed")
    return TrainingData(
        frame=read_dataset(folder),
        folder=folder,
        manifest_sha256=manifest_checksum(manifest),
        scene_toml=dataset_scene_toml(manifest),
        noise_m=float(noise) if isinstance(noise, (int, float)) else None,
        seed=int(seed) if isinstance(seed, int) else None,
        trajectories=tuple(Trajectory.from_dict(t) for t in config.get("trajectories", [])),
    )


def fit_elm(
    frame: pl.DataFrame,
    *,
    hidden: int,
    activation: Activation = "sigmoid",
    ridge: float = 0.0,
    seed: int = 0,
    clip_inputs: bool = False,
    input_columns: Sequence[str] = INPUT_COLUMNS,
) -> ELMRegressor:
    """One least-squares fit of an ELM on the ``input_columns`` (default: effector and error) and the
    output columns of ``frame``."""
    model = ELMRegressor(
        hidden=hidden, activation=activation, ridge=ridge, seed=seed, clip_inputs=clip_inputs
    )
    inputs = tuple(input_columns)
    x = _columns(frame, inputs, "input")
    y = _columns(frame, OUTPUT_COLUMNS, "output")
    return model.fit(x, y, input_columns=inputs, output_columns=OUTPUT_COLUMNS)


def frame_rmse(model: ELMRegressor, frame: pl.DataFrame) -> AxisRmse:
    """Command RMSE of ``model`` on the rows of ``frame`` (its inputs: the model's input columns)."""
    inputs = tuple(model.input_columns)
    return command_rmse(
        _columns(frame, OUTPUT_COLUMNS, "output"), model.predict(_columns(frame, inputs, "input"))
    )


def check_split(fraction: float, train_df: pl.DataFrame, test_df: pl.DataFrame, what: str = "test") -> None:
    """Refuse a split that left one side empty."""
    if train_df.height == 0 or test_df.height == 0:
        raise InvalidParameterError(
            f"`{what}_fraction` = {fraction} split {train_df.height + test_df.height} rows into "
            f"{train_df.height} train and {test_df.height} {what} rows; both must be non-empty"
        )


def check_fraction(name: str, value: float) -> float:
    """``value`` as a float in (0, 1), or an error naming ``name``."""
    fraction = real(name, value)
    if not 0.0 < fraction < 1.0:
        raise InvalidParameterError(f"`{name}` must be in (0, 1), got {shown(value)}")
    return fraction


def train_elm(
    dataset_folder: str | Path,
    *,
    hidden: int = 25,
    activation: Activation = "sigmoid",
    ridge: float = 0.0,
    seed: int = 0,
    test_fraction: float = 0.1,
    split_by: SplitBy = "row",
    clip_inputs: bool = False,
) -> TrainResult:
    """Read a dataset folder, split it (seeded by ``seed``), fit an ELM and measure train/test RMSE."""
    if not (isinstance(split_by, str) and split_by in ("row", "trajectory")):
        raise InvalidParameterError(f"`split_by` must be 'row' or 'trajectory', got {shown(split_by)}")
    fraction = check_fraction("test_fraction", test_fraction)
    # Checks the hyper-parameters before reading the dataset.
    ELMRegressor(hidden=hidden, activation=activation, ridge=ridge, seed=seed, clip_inputs=clip_inputs)

    data = load_training_data(dataset_folder)
    train_df, test_df = split_rows(data.frame, test_fraction=fraction, seed=seed, by=split_by)
    check_split(fraction, train_df, test_df)
    model = fit_elm(
        train_df, hidden=hidden, activation=activation, ridge=ridge, seed=seed, clip_inputs=clip_inputs
    )
    return TrainResult.measure(model, data, train_df, test_df, split_by=split_by, test_fraction=fraction)


__all__ = [
    "INPUT_COLUMNS",
    "OUTPUT_COLUMNS",
    "PAPER_TEST_RMSE_MM",
    "AxisRmse",
    "SplitBy",
    "TrainResult",
    "TrainingData",
    "check_fraction",
    "check_split",
    "command_rmse",
    "fit_elm",
    "frame_rmse",
    "load_training_data",
    "manifest_checksum",
    "train_elm",
]
