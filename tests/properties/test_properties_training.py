"""Properties of training: ``train_elm`` refuses bad settings before reading the dataset, ``fit_elm`` and
``command_rmse`` refuse bad frames, and a fit on a small dataset reports finite RMSE values."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pytest
from hostile import HUGE_INTEGERS, NON_FINITE, NOT_A_NUMBER, NOT_AN_INTEGER, refused
from hypothesis import given, settings
from hypothesis import strategies as st

from needlers.dagger import train_with_dagger
from needlers.dataset.schema import INPUT_COLUMNS, OUTPUT_COLUMNS
from needlers.errors import DatasetError
from needlers.generation import generate
from needlers.pipeline import QUICK_SCENE
from needlers.recipes import resolve_recipe, train_recipe
from needlers.training import command_rmse, fit_elm, train_elm
from needlers.trajectories import straight


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("training") / "tiny"
    trajectories = [straight((0.0005 * (k - 1), 0.0, 0.002), trajectory_id=k) for k in range(4)]
    generate(folder, trajectories=trajectories, scene_toml=QUICK_SCENE, workers=1)
    return folder


def never_read() -> Path:
    return Path(tempfile.mkdtemp()) / "absent"


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.sampled_from([0.0, 1.0, -0.1, 1.5])))
def test_a_bad_test_fraction_is_refused(bad: Any) -> None:
    refused(lambda: train_elm(never_read(), test_fraction=bad), "test_fraction", bad)


@given(
    st.sampled_from(["hidden", "seed"]), st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1), HUGE_INTEGERS)
)
def test_a_bad_hyper_parameter_is_refused_before_reading(name: str, bad: Any) -> None:
    if name == "seed" and isinstance(bad, int) and not isinstance(bad, bool) and bad >= 0:
        return  # any seed >= 0 is valid
    refused(lambda: train_elm(never_read(), **{name: bad}), name, bad)


@given(st.one_of(NOT_A_NUMBER, st.just("rows")))
def test_a_bad_split_is_refused(bad: Any) -> None:
    refused(lambda: train_elm(never_read(), split_by=bad), "split_by", bad)


@given(st.sampled_from([None, 1, "yes"]))
def test_a_bad_clip_flag_is_refused(bad: Any) -> None:
    refused(lambda: train_elm(never_read(), clip_inputs=bad), "clip_inputs", bad)


def test_a_missing_dataset_is_a_dataset_error() -> None:
    with pytest.raises(DatasetError, match="absent"):
        train_elm(never_read())


@settings(max_examples=6)
@given(st.integers(1, 20), st.sampled_from(["row", "trajectory"]), st.floats(0.2, 0.5))
def test_training_on_a_small_dataset_reports_finite_rmse(
    dataset: Path, hidden: int, split_by: Any, fraction: float
) -> None:
    result = train_elm(dataset, hidden=hidden, split_by=split_by, test_fraction=fraction)
    for rmse in (result.train_rmse, result.test_rmse):
        assert all(math.isfinite(v) and v >= 0.0 for v in rmse.as_dict().values())
    assert result.train_rows > 0 and result.test_rows > 0


@given(st.sampled_from([*INPUT_COLUMNS, *OUTPUT_COLUMNS]), st.sampled_from([np.nan, np.inf, "x"]))
def test_a_frame_with_a_bad_column_is_refused(column: str, bad: Any) -> None:
    frame = pl.DataFrame({c: [0.1 * k for k in range(4)] for c in (*INPUT_COLUMNS, *OUTPUT_COLUMNS)})
    frame = frame.with_columns(pl.lit(bad).alias(column))
    refused(
        lambda: fit_elm(frame, hidden=3), column if bad == "x" else ("X" if column in INPUT_COLUMNS else "Y")
    )


@given(
    st.one_of(
        NOT_A_NUMBER,
        st.just(np.zeros((0, 3))),
        st.just(np.zeros((2, 2))),
        st.just(np.full((2, 3), np.nan)),
        st.just(np.full((2, 3), 1j)),
    )
)
def test_command_rmse_refuses_bad_arrays(bad: Any) -> None:
    refused(lambda: command_rmse(bad, np.zeros((2, 3))), "y_true")
    refused(lambda: command_rmse(np.zeros((2, 3)), bad), "y_pred")


@given(
    st.sampled_from(["preset", "activation", "split_by", "clip_inputs"]),
    st.one_of(NOT_A_NUMBER, st.just("PAPER")),
)
def test_a_bad_recipe_setting_is_refused(name: str, bad: Any) -> None:
    if bad is None or (name == "clip_inputs" and isinstance(bad, bool)):
        return  # None leaves the preset's value; True and False are valid switches
    refused(lambda: resolve_recipe(**{name: bad}), name)


@given(
    st.sampled_from(["rounds", "trajectories", "curves", "workers", "seed"]),
    st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1), HUGE_INTEGERS),
)
def test_a_bad_aggregation_setting_is_refused_before_reading(name: str, bad: Any) -> None:
    if bad is None and name == "trajectories":
        return  # None: every training trajectory
    if name in ("trajectories", "workers", "seed") and type(bad) is int and bad > 0:
        return  # no upper limit: a cap beyond the pool, more workers than rollouts, any seed
    arguments: dict[str, Any] = {"rounds": 1, name: bad}
    refused(lambda: train_with_dagger(never_read(), resolve_recipe(), **arguments), name, bad)


@given(st.one_of(NOT_A_NUMBER, st.just("paper")))
def test_a_recipe_that_is_no_recipe_is_refused(bad: Any) -> None:
    refused(lambda: train_recipe(never_read(), bad), "recipe")
    refused(lambda: train_with_dagger(never_read(), bad, rounds=0), "recipe")
