"""A run's log as it is made: rows, the state after the last step, snapshots."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from needlers._arrays import FloatArray
from needlers.dataset.schema import COLUMN_NAMES, empty_frame, polars_schema
from needlers.errors import InvalidParameterError
from needlers.runs._common import MM
from needlers.simulation import Simulator, StepReport
from needlers.snapshots import SnapshotWriter

# The step report's force fields (N) logged in every row.
FORCE_COLUMNS = (
    "contact_force_n",
    "tip_axial_force_n",
    "tip_lateral_force_n",
    "shaft_axial_force_n",
    "shaft_lateral_force_n",
)


def report_row(report: StepReport) -> dict[str, Any]:
    """The logged fields of a step report: constraint counts, forces (N), residual (m), stage times (ms)."""
    row: dict[str, Any] = {
        "coupling_points": report.coupling_points,
        "contact_blocks": report.contact_blocks,
        "cutting_blocks": report.cutting_blocks,
        "shaft_blocks": report.shaft_blocks,
        **{name: float(getattr(report, name)) for name in FORCE_COLUMNS},
        "max_bilateral_residual_m": float(report.max_bilateral_residual_m),
        "interface_gap_m": float(report.interface_gap_m),
        "solver_iterations": report.solver_iterations,
    }
    for stage, seconds in report.timings.to_dict().items():
        row[f"{stage.removesuffix('_s')}_ms"] = float(seconds) * 1e3
    return row


class Snapshots:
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
        tip = {f"tip_{a}_mm": [float(v) * MM] for a, v in zip("xyz", self.final_tip_m, strict=True)}
        return pl.DataFrame({**tip, "punctured": [self.final_punctured]})
