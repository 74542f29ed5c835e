"""A small scene and a tiny trained ELM shared by the simulation tests (imported by them, not collected).

The coarse mesh keeps a step under a millisecond; the trajectory section shrinks the grid to shallow
(20 mm) trajectories near the axis so that evaluation sets are small too.
"""

from __future__ import annotations

from pathlib import Path

from needlers.generation import generate
from needlers.pipeline import QUICK_SCENE
from needlers.training import train_elm
from needlers.trajectories import straight

SMALL_SCENE = QUICK_SCENE


def write_scene(folder: Path) -> Path:
    path = folder / "small.toml"
    path.write_text(SMALL_SCENE, encoding="utf-8")
    return path


def train_tiny_model(folder: Path) -> Path:
    """Two short noisy insertions on the small scene, and an ELM fitted on their rows; returns its path."""
    trajectories = [
        straight((0.002, 0.001, 0.012), trajectory_id=0),
        straight((-0.002, -0.001, 0.012), trajectory_id=1),
    ]
    dataset = folder / "tiny-dataset"
    summary = generate(dataset, trajectories=trajectories, scene_toml=SMALL_SCENE, workers=1)
    assert summary.failures == ()
    model_path = folder / "tiny-model"
    train_elm(dataset, test_fraction=0.2).save(model_path)
    return model_path
