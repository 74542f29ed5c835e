"""Training presets: the paper's one fit, and hidden size and ridge chosen on held-out trajectories.

The dataset reader is replaced by the synthetic dataset of ``test_training`` (straight and curved
trajectories); the real splits and fits are used.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType
from typing import Any

import polars as pl
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.elm import ELMRegressor
from needlers.errors import InvalidParameterError
from needlers.recipes import PRESETS, Training, resolve_recipe, train_recipe, training_of
from test_training import MANIFEST, synthetic_frame

runner = CliRunner()
TRAJECTORIES = 16


def frame_with_curves() -> pl.DataFrame:
    """16 trajectories of 60 rows; the last four are curved."""
    frame = synthetic_frame(trajectories=TRAJECTORIES, steps=60)
    return frame.with_columns(
        pl.when(pl.col("trajectory_id") >= 12)
        .then(pl.lit("curved"))
        .otherwise(pl.col("trajectory_kind"))
        .alias("trajectory_kind")
    )


@pytest.fixture
def dataset_module(monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    import needlers.dataset as dataset

    frame = frame_with_curves()
    monkeypatch.setattr(dataset, "read_dataset", lambda folder: frame)
    monkeypatch.setattr(dataset, "load_manifest", lambda folder: dict(MANIFEST))
    return dataset


def test_presets_and_overrides() -> None:
    paper = resolve_recipe("paper")
    assert (paper.hidden, paper.ridge, paper.activation) == ((25,), (0.0,), "sigmoid")
    assert (paper.split_by, paper.clip_inputs, paper.kinds) == ("row", False, ("straight",))
    steer = resolve_recipe("steer")
    assert steer.hidden == (100, 200, 400, 800) and steer.ridge == (1e-3, 1e-2, 1e-1)
    assert (steer.split_by, steer.clip_inputs, len(steer.candidates)) == ("trajectory", True, 12)
    pinned = resolve_recipe("steer", hidden=50, split_by="row", clip_inputs=False, activation="tanh")
    assert pinned.candidates == [(50, 1e-3), (50, 1e-2), (50, 1e-1)]  # ridge is still searched
    assert (pinned.split_by, pinned.clip_inputs, pinned.activation) == ("row", False, "tanh")
    assert PRESETS["steer"].hidden == (100, 200, 400, 800)  # presets are not modified


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"preset": "fancy"}, "preset"),
        ({"hidden": 0}, "hidden"),
        ({"ridge": -1.0}, "ridge"),
        ({"activation": "softplus"}, "activation"),
        ({"split_by": "shard"}, "split_by"),
    ],
)
def test_bad_recipe_values_are_named(kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(InvalidParameterError, match=name):
        resolve_recipe(**kwargs)


def test_paper_preset_is_one_fit_on_straight_rows(dataset_module: ModuleType, tmp_path: Path) -> None:
    result = train_recipe(tmp_path, resolve_recipe("paper"))
    assert result.train_rows + result.test_rows == 12 * 60  # the four curved trajectories are left out
    assert result.test_rows == 72  # 10 % of the rows, split by row
    assert (result.model.hidden, result.model.ridge, result.model.clip_inputs) == (25, 0.0, False)
    selection = result.recipe["selection"]
    assert selection["selected_by"] == "fixed" and selection["validation_table"] == []


def test_steer_preset_chooses_on_held_out_trajectories(dataset_module: ModuleType, tmp_path: Path) -> None:
    recipe = resolve_recipe("steer", hidden=None)
    result = train_recipe(tmp_path, recipe, test_fraction=0.125)
    selection = result.recipe["selection"]
    table = selection["validation_table"]
    assert [(r["hidden"], r["ridge"]) for r in table] == recipe.candidates
    best = min(table, key=lambda r: r["validation_rmse_mm"])
    assert (selection["hidden"], selection["ridge"]) == (best["hidden"], best["ridge"])
    assert (result.model.hidden, result.model.ridge) == (best["hidden"], best["ridge"])
    assert result.model.clip_inputs and result.split_by == "trajectory"
    # 2 of 16 trajectories test; 20 % of the other 14 (3 whole trajectories) validate
    assert result.test_rows == 2 * 60 and result.train_rows == 14 * 60
    validation = selection["validation_trajectories"]
    assert len(validation) == 3 and set(validation) <= set(range(TRAJECTORIES))
    assert result.recipe["preset"]["name"] == "steer"


def test_train_cli_presets_and_flags(dataset_module: ModuleType, tmp_path: Path) -> None:
    out = tmp_path / "m" / "steer"
    args = ["train", str(tmp_path), "--out", str(out), "--preset", "steer", "--hidden", "40"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "validation on held-out trajectories" in result.output and "*" in result.output
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["hidden"] == 40 and meta["clip_inputs"] is True
    recipe = meta["extra"]["recipe"]
    assert recipe["preset"]["name"] == "steer" and recipe["preset"]["hidden"] == [40]
    assert len(recipe["selection"]["validation_table"]) == 3  # only ridge was searched
    assert recipe["selection"]["ridge"] in (1e-3, 1e-2, 1e-1)

    fixed = runner.invoke(
        app,
        ["train", str(tmp_path), "--out", str(out), "--preset", "steer", "--hidden", "40", "--ridge", "0.5"],
    )
    assert fixed.exit_code == 0, fixed.output
    meta = json.loads(out.with_suffix(".json").read_text())
    assert (meta["ridge"], meta["extra"]["recipe"]["selection"]["selected_by"]) == (0.5, "fixed")

    paper = runner.invoke(app, ["train", str(tmp_path), "--out", str(out), "--no-clip-inputs"])
    assert paper.exit_code == 0, paper.output
    meta = json.loads(out.with_suffix(".json").read_text())
    assert (meta["hidden"], meta["ridge"], meta["clip_inputs"]) == (25, 0.0, False)
    assert meta["extra"]["recipe"]["preset"]["name"] == "paper"


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--preset", "fancy"], "fancy"),
        (["--activation", "softplus"], "softplus"),
        (["--dagger-trajectories", "3"], "--dagger-rounds"),
        (["--dagger-rounds", "-1"], "dagger-rounds"),
    ],
)
def test_train_cli_rejects_bad_input(
    dataset_module: ModuleType, tmp_path: Path, args: list[str], named: str
) -> None:
    result = runner.invoke(app, ["train", str(tmp_path), "--out", str(tmp_path / "m"), *args])
    assert result.exit_code != 0 and named in result.output, result.output
    assert "Traceback" not in result.output


def test_training_of_reads_the_recorded_recipe_and_nothing_else() -> None:
    model = ELMRegressor(hidden=3)
    assert training_of(model) is None  # no metadata
    model.metadata = {"extra": {"recipe": {}}}
    assert training_of(model) is None  # an empty record names no recipe
    model.metadata = {
        "extra": {
            "recipe": {
                "preset": {"name": "steer"},
                "dagger": {"rounds": 1, "trajectories": [3, 4], "curves": 5},
            }
        }
    }
    assert training_of(model) == Training("steer", dagger_rounds=1, dagger_trajectories=2, dagger_curves=5)
