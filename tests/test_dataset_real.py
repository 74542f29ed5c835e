"""A tiny dataset made with the real simulator (small scene, two shallow trajectories): it reads back with
polars and pandas with the documented schema, and 1 and 2 workers give identical rows (all but the measured
command time)."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import polars as pl
import pytest

from needlers.dataset import read_dataset
from needlers.dataset.schema import COLUMNS
from needlers.errors import NeedlersError
from needlers.generation import generate
from needlers.trajectories import straight
from small_case import SMALL_SCENE


def _trajectories() -> list:  # type: ignore[type-arg]
    return [
        straight((0.002, 0.001, 0.008), trajectory_id=0),
        straight((-0.001, 0.002, 0.008), trajectory_id=1),
    ]


def _make(folder: Path, workers: int) -> None:
    summary = generate(folder, trajectories=_trajectories(), scene_toml=SMALL_SCENE, seed=3, workers=workers)
    assert summary.failures == ()


def test_real_dataset_reads_back_and_is_identical_for_one_and_two_workers(tmp_path: Path) -> None:
    _make(tmp_path / "one", workers=1)
    _make(tmp_path / "two", workers=2)
    one, two = read_dataset(tmp_path / "one"), read_dataset(tmp_path / "two")
    assert one.columns == [c.name for c in COLUMNS]
    assert one.schema == {c.name: c.dtype() for c in COLUMNS}
    assert one.height > 100 and one["punctured"].any()
    # Everything but the measured command time is bit-identical.
    assert one.drop("command_time_s").equals(two.drop("command_time_s"))
    scanned = pl.scan_parquet(tmp_path / "one" / "*.parquet").collect()
    assert scanned.height == one.height
    frame = pd.read_parquet(tmp_path / "one")
    assert list(frame.columns) == one.columns and len(frame) == one.height
    # Units in the names: millimetres at the dataset edge (the shallow targets stay within 9 mm).
    assert one["target_z_mm"].max() <= 8.0 + 1e-9


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write into read-only folders")
def test_unwritable_folder_is_a_clear_error(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises((NeedlersError, OSError)):
            _make(locked / "data", workers=1)
    finally:
        locked.chmod(0o700)
