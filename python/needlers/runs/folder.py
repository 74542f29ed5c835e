"""Run folders: where a run is written, its summary, and what a failed run leaves."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import polars as pl

from needlers import __version__
from needlers.errors import InvalidParameterError
from needlers.plots import plot_tip_path
from needlers.runs.log import RunLog

RUNS_DIR = Path("runs")
RUN_FILES = ("log.parquet", "scene.toml", "summary.json", "tip_path.png")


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


def median_of(frame: pl.DataFrame, column: str) -> float:
    value = frame[column].median()
    return float(value) if isinstance(value, (int, float)) else float("nan")


def none_if_nan(value: Any) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


def write_partial(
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
