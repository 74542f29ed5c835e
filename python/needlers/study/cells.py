"""A study's cells: what each trains on, how, and what it is tested on, keyed by a hash of all of it.

A cell's key is the SHA-256 of its full configuration as canonical JSON (the study's shared settings, the
training dataset, the network and its training, the test scene): a finished cell is stored under its key
and never recomputed, and two sections of a study that ask for the same cell (the baseline inside every
sweep, the diagonal of the transfer matrix) share it. Datasets are keyed the same way by what determines
their rows, so cells that need the same data share one folder.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from typing import Any

from needlers.dataset.randomisation import Randomisation, scene_values, scene_with
from needlers.provenance import scene_sha256
from needlers.scenes import resolve_scene
from needlers.study.grid import SWEEP_AXES, TRANSFER_PARAMETER, Settings, StudyGrid, TrainingPoint

__all__ = ["FORMAT", "Cell", "DatasetSpec", "digest", "expand"]

# Part of every key: a change of what a cell computes bumps it, so old cells are not reused.
FORMAT = "needlers-study-1"
_KEY_CHARS = 16


def digest(record: Any) -> str:
    """SHA-256 (hex, shortened) of ``record`` as canonical JSON."""
    text = json.dumps(record, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:_KEY_CHARS]


@dataclass(frozen=True)
class DatasetSpec:
    """A dataset the study generates: the teacher's noisy straight insertions of the scene's grid."""

    scene_toml: str  # resolved
    noise_mm: float
    seed: int
    randomisation: Randomisation | None = None

    def record(self) -> dict[str, Any]:
        return {
            "scene_sha256": scene_sha256(self.scene_toml),
            "noise_mm": self.noise_mm,
            "seed": self.seed,
            "randomisation": None if self.randomisation is None else self.randomisation.to_dict(),
        }

    @property
    def key(self) -> str:
        return digest([FORMAT, "dataset", self.record()])

    @property
    def young_kpa(self) -> float:
        return scene_values(self.scene_toml, (TRANSFER_PARAMETER,))[TRANSFER_PARAMETER] / 1e3

    @property
    def label(self) -> str:
        tissue = "randomised" if self.randomisation is not None else f"E {self.young_kpa:g} kPa"
        return f"{tissue}, noise {self.noise_mm:g} mm"


@dataclass(frozen=True)
class Cell:
    """One network configuration, trained on one dataset, tested on one scene."""

    point: TrainingPoint
    train: DatasetSpec
    # The test scene's dataset at the cell's noise: its held-out trajectories score the commands.
    test: DatasetSpec
    scene_inputs: tuple[str, ...]
    settings: Settings

    def training_record(self) -> dict[str, Any]:
        """Everything that determines the model."""
        point = asdict(self.point)
        return {
            "dataset": self.train.key,
            "network": {k: v for k, v in point.items() if k != "noise_mm"},  # noise: the dataset's
            "scene_inputs": list(self.scene_inputs),
            "seed": self.settings.seed,
            "held_out_fraction": self.settings.held_out_fraction,
            "dagger": [self.settings.dagger_trajectories, self.settings.dagger_curves]
            if self.point.dagger_rounds
            else None,
        }

    @property
    def model_key(self) -> str:
        return digest([FORMAT, "model", self.training_record()])

    def record(self) -> dict[str, Any]:
        """Everything that determines the cell's results."""
        return {
            "model": self.model_key,
            "test_dataset": self.test.key,
            "test_scene_sha256": scene_sha256(self.test.scene_toml),
            "closed_loop_straight": list(self.settings.closed_loop_straight),
            "closed_loop_curves": self.settings.closed_loop_curves,
        }

    @property
    def key(self) -> str:
        return digest([FORMAT, "cell", self.record()])

    @property
    def inputs_label(self) -> str:
        return "kinematic" + "".join(f"+{name}" for name in self.scene_inputs)

    def describe(self) -> dict[str, Any]:
        """The cell's configuration as table columns."""
        ranges = self.train.randomisation
        return {
            **asdict(self.point),
            "train_young_kpa": float("nan") if ranges is not None else self.train.young_kpa,
            "train_randomised": "" if ranges is None else json.dumps(ranges.to_dict(), sort_keys=True),
            "inputs": self.inputs_label,
            "test_young_kpa": self.test.young_kpa,
        }

    @property
    def label(self) -> str:
        p = self.point
        trained = "randomised" if self.train.randomisation is not None else f"{self.train.young_kpa:g} kPa"
        return (
            f"{p.hidden} {p.activation}, noise {p.noise_mm:g} mm, {p.trajectories} traj, "
            f"{p.dagger_rounds} DAgger, train {trained}, test {self.test.young_kpa:g} kPa, "
            f"{self.inputs_label}"
        )


def _scene_at(base: str, young_pa: float) -> str:
    return resolve_scene(scene_with(base, {TRANSFER_PARAMETER: young_pa})).scene_toml


def expand(grid: StudyGrid) -> list[tuple[Cell, tuple[str, ...]]]:
    """Every distinct cell of the study with the groups (sections) that ask for it, in study order."""
    base = resolve_scene(grid.scene_toml).scene_toml
    seed = grid.settings.seed
    cells: dict[str, tuple[Cell, list[str]]] = {}

    def add(
        group: str, point: TrainingPoint, train: DatasetSpec, test_scene: str, inputs: tuple[str, ...]
    ) -> None:
        test = DatasetSpec(test_scene, point.noise_mm, seed)
        cell = Cell(point, train, test, inputs, grid.settings)
        entry = cells.setdefault(cell.key, (cell, []))
        if group not in entry[1]:
            entry[1].append(group)

    baseline = grid.baseline
    add("baseline", baseline, DatasetSpec(base, baseline.noise_mm, seed), base, ())
    for axis in SWEEP_AXES:
        for value in grid.sweeps.get(axis, ()):
            point = grid.point(axis, value)
            add(axis, point, DatasetSpec(base, point.noise_mm, seed), base, ())
    scenes = [_scene_at(base, young) for young in grid.young_pa]
    for train_scene in scenes:
        for test_scene in scenes:
            add("transfer", baseline, DatasetSpec(train_scene, baseline.noise_mm, seed), test_scene, ())
    if grid.randomisation is not None:
        randomised = DatasetSpec(base, baseline.noise_mm, seed, grid.randomisation)
        for choice in grid.range_inputs:
            inputs = grid.randomisation.names if choice == "scene" else ()
            for test_scene in scenes or [base]:
                add("range", baseline, randomised, test_scene, inputs)
    return [(cell, tuple(groups)) for cell, groups in cells.values()]
