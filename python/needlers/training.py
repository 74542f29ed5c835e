"""Train the ELM controller on a dataset folder: inputs ``E_ff`` and ``e``, output the base command ``C``.

RMSE is reported in mm per axis and overall, ``sqrt(mean over rows and axes of the squared error)``, the
quantity compared with the paper's 0.164 mm test RMSE.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from needlers.elm import Activation, ELMRegressor
from needlers.errors import InvalidParameterError

INPUT_COLUMNS: tuple[str, ...] = (
    "effector_x_mm",
    "effector_y_mm",
    "effector_z_mm",
    "error_x_mm",
    "error_y_mm",
    "error_z_mm",
)
OUTPUT_COLUMNS: tuple[str, ...] = ("command_x_mm", "command_y_mm", "command_z_mm")
PAPER_TEST_RMSE_MM = 0.164
SplitBy = Literal["row", "trajectory"]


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
    """Per-axis and overall RMSE of ``(rows, 3)`` commands in mm."""
    truth = np.asarray(y_true, dtype=np.float64)
    pred = np.asarray(y_pred, dtype=np.float64)
    if truth.ndim != 2 or truth.shape[1] != 3 or truth.shape != pred.shape or truth.shape[0] == 0:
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

    def save(self, path: str | Path) -> tuple[Path, Path]:
        """Write the model as ``<path>.npz`` + ``<path>.json`` with the RMSE and dataset provenance."""
        return self.model.save(
            path,
            dataset_checksum=self.dataset_checksum,
            train_rmse=self.train_rmse.as_dict(),
            test_rmse=self.test_rmse.as_dict(),
            extra={
                "dataset_folder": str(self.dataset_folder),
                "split_by": self.split_by,
                "test_fraction": self.test_fraction,
                "train_rows": self.train_rows,
                "test_rows": self.test_rows,
                "paper_test_rmse_mm": PAPER_TEST_RMSE_MM,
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
    return np.asarray(df.select(list(names)).to_numpy(), dtype=np.float64)


def train_elm(
    dataset_folder: str | Path,
    *,
    hidden: int = 25,
    activation: Activation = "sigmoid",
    ridge: float = 0.0,
    seed: int = 0,
    test_fraction: float = 0.1,
    split_by: SplitBy = "row",
) -> TrainResult:
    """Read a dataset folder, split it (seeded by ``seed``), fit an ELM and measure train/test RMSE."""
    # Imported here so the ELM itself works without the dataset module's dependencies. The ignore covers
    # the time before that module is merged; `unused-ignore` keeps strict mypy quiet afterwards.
    from needlers.dataset import (  # type: ignore[import-not-found, unused-ignore]
        load_manifest,
        read_dataset,
        split_rows,
    )

    if split_by not in ("row", "trajectory"):
        raise InvalidParameterError(f"`split_by` must be 'row' or 'trajectory', got {split_by!r}")
    fraction = float(test_fraction)
    if not math.isfinite(fraction) or not 0.0 < fraction < 1.0:
        raise InvalidParameterError(f"`test_fraction` must be in (0, 1), got {test_fraction!r}")
    model = ELMRegressor(hidden=hidden, activation=activation, ridge=ridge, seed=seed)

    folder = Path(dataset_folder)
    checksum = manifest_checksum(load_manifest(folder))
    frame = read_dataset(folder)
    train_df, test_df = split_rows(frame, test_fraction=fraction, seed=seed, by=split_by)
    if train_df.height == 0 or test_df.height == 0:
        raise InvalidParameterError(
            f"`test_fraction` = {fraction} split {frame.height} rows into {train_df.height} train and "
            f"{test_df.height} test rows; both must be non-empty"
        )
    x_train = _columns(train_df, INPUT_COLUMNS, "input")
    y_train = _columns(train_df, OUTPUT_COLUMNS, "output")
    x_test = _columns(test_df, INPUT_COLUMNS, "input")
    y_test = _columns(test_df, OUTPUT_COLUMNS, "output")

    model.fit(x_train, y_train, input_columns=INPUT_COLUMNS, output_columns=OUTPUT_COLUMNS)
    return TrainResult(
        model=model,
        train_rmse=command_rmse(y_train, model.predict(x_train)),
        test_rmse=command_rmse(y_test, model.predict(x_test)),
        train_rows=int(train_df.height),
        test_rows=int(test_df.height),
        dataset_folder=folder,
        dataset_checksum=checksum,
        split_by=split_by,
        test_fraction=fraction,
    )


__all__ = [
    "INPUT_COLUMNS",
    "OUTPUT_COLUMNS",
    "PAPER_TEST_RMSE_MM",
    "AxisRmse",
    "TrainResult",
    "command_rmse",
    "manifest_checksum",
    "train_elm",
]
