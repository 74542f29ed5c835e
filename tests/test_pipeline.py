"""End to end on a small scene: simulated dataset -> trained ELM -> closed-loop ELM insertion; and the
``needlers reproduce --quick`` pipeline with its resumable stages."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.dataset import read_dataset
from needlers.elm import ELMRegressor
from needlers.metrics import trajectory_metrics
from needlers.rollout import ElmController, run_insertion, steps_for
from needlers.simulation import Simulator
from needlers.trajectories import straight
from small_case import SMALL_SCENE, train_tiny_model

runner = CliRunner()


def test_a_trained_elm_steers_a_closed_loop_insertion(tmp_path: Path) -> None:
    model_path = train_tiny_model(tmp_path)
    rows = read_dataset(tmp_path / "tiny-dataset")
    assert set(rows["trajectory_id"]) == {0, 1} and set(rows["command_status"]) != {"elm"}
    model = ELMRegressor.load(model_path)
    limit_mm = Simulator(SMALL_SCENE).step_limit_m * 1e3
    # Commands span +/- the speed limit per axis; the fit explains them to a fraction of that.
    assert model.metadata["test_rmse"]["overall_mm"] < 0.5 * limit_mm

    trajectory = straight((0.001, 0.0005, 0.010))
    log = run_insertion(trajectory, scene_toml=SMALL_SCENE, controller=ElmController(model))
    assert log.height == steps_for(trajectory, Simulator(SMALL_SCENE))
    assert set(log["command_status"]) == {"elm"}
    assert log["punctured"][-1]
    # The commands respect the robot speed limit per step and axis ...
    commands = log.select("command_x_mm", "command_y_mm", "command_z_mm").to_numpy()
    assert np.abs(commands).max() <= limit_mm + 1e-9
    # ... and are the model's prediction for the logged inputs (evaluated natively), clipped to that limit.
    inputs = log.select(
        "effector_x_mm", "effector_y_mm", "effector_z_mm", "error_x_mm", "error_y_mm", "error_z_mm"
    )
    predicted = np.clip(model.predict(inputs.to_numpy()), -limit_mm, limit_mm)
    np.testing.assert_allclose(commands, predicted, rtol=0.0, atol=1e-9)
    assert (log["command_time_s"] > 0.0).all()
    # ... and the learnt controller drives the tip down to the end point's depth, close to the path.
    assert log["tip_z_mm"][-1] > 8.0
    assert trajectory_metrics(log)["tip_rmse_um"][0] < 1000.0


def test_reproduce_quick_runs_the_four_stages_and_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    args = ["reproduce", "--quick", "--out", "results", "--workers", "1"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert (tmp_path / "datasets" / "straight-quick" / "_manifest.json").is_file()
    results = tmp_path / "results"
    default_model = ELMRegressor.load(results / "model")
    paper_model = ELMRegressor.load(results / "model-paper")
    assert default_model.metadata["extra"]["recipe"]["preset"]["name"] == "steer"
    assert default_model.metadata["extra"]["recipe"]["dagger"]["rounds"] == 1
    assert (paper_model.hidden, paper_model.activation) == (25, "sigmoid")
    metrics = pl.read_parquet(results / "results.parquet")
    assert metrics.height == 2 * (6 + 4)  # both controllers on 3 x 2 straight and 4 curved trajectories
    assert pl.read_parquet(results / "paper" / "results.parquet").height == 6 + 4  # the paper's ELM alone
    assert result.output.count("(trained)") == 2 and "20 simulated" in result.output
    table = (results / "reproduction.md").read_text()
    rows = ("paper: ELM (published)", "inverse FE controller", "ELM, paper configuration", "default recipe")
    for row in rows:
        assert row in table, row
    assert "6/6" in table and "Wall time of this reproduction" in table
    assert "dataset 6 insertions generated, 0 kept; 2 of 2 models trained" in table
    assert "30 evaluation runs simulated, 0 kept" in table

    manifest = (tmp_path / "datasets" / "straight-quick" / "_manifest.json").read_text()
    again = runner.invoke(app, args)
    assert again.exit_code == 0, again.output
    assert again.output.count("(kept)") == 2 and "0 runs simulated, 20 reused" in again.output
    table = (results / "reproduction.md").read_text()
    assert "dataset 0 insertions generated, 6 kept; 0 of 2 models trained" in table
    assert "0 evaluation runs simulated, 30 kept" in table
    assert (
        json.loads(manifest)["shards"]
        == json.loads((tmp_path / "datasets" / "straight-quick" / "_manifest.json").read_text())["shards"]
    )

    # A smaller evaluation on the same dataset and models: 2 x 1 straight lines and 2 curves.
    subset = runner.invoke(app, [*args, "--straight-grid", "2x1", "--curved-count", "2"])
    assert subset.exit_code == 0, subset.output
    assert subset.output.count("(kept)") == 2
    assert pl.read_parquet(results / "results.parquet").height == 2 * (2 + 2)
    assert pl.read_parquet(results / "paper" / "results.parquet").height == 2 + 2
    assert "2/2" in (results / "reproduction.md").read_text()
    refused = runner.invoke(app, [*args, "--curved-count", "3"])
    assert refused.exit_code == 2 and "--curved-count" in refused.output, refused.output
