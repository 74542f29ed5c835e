"""DAgger: ELM rollouts labelled by the inverse controller, aggregated and refitted (small scene)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import needlers.dagger as dagger
from needlers.cli import app
from needlers.elm import ELMRegressor
from needlers.errors import DivergenceError, InvalidParameterError
from needlers.generation import generate
from needlers.provenance import scene_sha256
from needlers.recipes import resolve_recipe, split_data
from needlers.rollout import ElmController, run_insertion, steps_for
from needlers.simulation import Simulator
from needlers.training import load_training_data
from needlers.trajectories import straight
from small_case import SMALL_SCENE, write_scene

runner = CliRunner()
TRAJECTORIES = [
    straight((0.002, 0.001, 0.012), trajectory_id=0),
    straight((-0.002, -0.001, 0.012), trajectory_id=1),
    straight((0.002, -0.001, 0.012), trajectory_id=2),
    straight((-0.002, 0.001, 0.012), trajectory_id=3),
]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("dagger") / "data"
    summary = generate(folder, trajectories=TRAJECTORIES, scene_toml=SMALL_SCENE, noise_m=2.5e-4, workers=1)
    assert summary.failures == ()
    return folder


@pytest.fixture(scope="module")
def model(dataset: Path) -> ELMRegressor:
    from needlers.recipes import train_recipe

    return train_recipe(dataset, resolve_recipe("paper", hidden=20)).model


def test_teacher_labels_are_the_inverse_command_at_the_visited_state(model: ELMRegressor) -> None:
    trajectory = TRAJECTORIES[0]
    kwargs: dict[str, Any] = {"scene_toml": SMALL_SCENE, "controller": ElmController(model), "seed": 3}
    labelled = run_insertion(trajectory, teacher_labels=True, noise_m=2.5e-4, **kwargs)
    assert set(labelled["command_status"]) <= {"solved", "fallback_scaled", "fallback_hold"}
    # step 0 starts from the same state in any simulator: its label is the teacher's first command there
    sim = Simulator(SMALL_SCENE)
    sim.align_needle(np.array(trajectory.end_m) - np.array(trajectory.start_m))
    target = np.array([labelled[f"target_{a}_mm"][0] + labelled[f"noise_{a}_mm"][0] for a in "xyz"]) / 1e3
    ahead = trajectory.point_beyond(sim.insertion_speed_m_s * sim.dt_s + sim.lookahead_m)
    first = sim.inverse_command(target, ahead).displacement_m * 1e3
    got = np.array([labelled[f"command_{a}_mm"][0] for a in "xyz"])
    np.testing.assert_allclose(got, first, rtol=1e-9, atol=1e-12)
    # the visited states are the learner's: its executed commands differ from the labels it logs
    plain = run_insertion(trajectory, noise_m=2.5e-4, **kwargs)
    executed = plain.select("command_x_mm", "command_y_mm", "command_z_mm").to_numpy()
    labels = labelled.select("command_x_mm", "command_y_mm", "command_z_mm").to_numpy()
    assert not np.allclose(executed, labels)
    with pytest.raises(InvalidParameterError, match="teacher_labels"):
        run_insertion(trajectory, scene_toml=SMALL_SCENE, teacher_labels=True)


def test_a_round_aggregates_the_rollouts_and_refits(dataset: Path, tmp_path: Path) -> None:
    rounds: list[dagger.DaggerRound] = []
    recipe = resolve_recipe("steer", hidden=20, ridge=0.01)
    result = dagger.train_with_dagger(
        dataset, recipe, rounds=2, trajectories=2, test_fraction=0.25, on_round=rounds.append
    )
    assert [r.round for r in rounds] == [1, 2] and all(r.rollouts == 2 for r in rounds)
    sim = Simulator(SMALL_SCENE)
    steps = [steps_for(t, sim) for t in TRAJECTORIES]
    _, test_df = split_data(load_training_data(dataset), recipe, seed=0, test_fraction=0.25)
    (test_id,) = test_df["trajectory_id"].unique().to_list()  # one of four trajectories tests
    rolled = result.recipe["dagger"]["trajectories"]
    assert len(rolled) == 2 and test_id not in rolled  # the rollouts never see the test trajectory
    added = sum(steps[i] for i in rolled)
    base_rows = sum(steps) - steps[test_id]
    assert rounds[0].rows_added == added and rounds[0].training_rows == base_rows + added
    assert rounds[1].training_rows == base_rows + 2 * added == result.train_rows
    assert result.test_rows == steps[test_id]
    history = result.recipe["dagger"]["history"]
    assert len(history) == 2 and history[0]["completed"] == 2
    _, json_path = result.save(tmp_path / "m")
    meta = json.loads(json_path.read_text())
    assert meta["scene"]["sha256"] == scene_sha256(Simulator(SMALL_SCENE).scene_toml)
    assert meta["extra"]["recipe"]["dagger"]["rounds"] == 2


def test_exploration_curves_join_the_rollouts_and_workers_do_not_change_the_model(dataset: Path) -> None:
    recipe = resolve_recipe("steer", hidden=20, ridge=0.01)
    kwargs: dict[str, Any] = {"rounds": 1, "trajectories": 1, "curves": 2, "test_fraction": 0.25}
    rounds: list[dagger.DaggerRound] = []
    inline = dagger.train_with_dagger(dataset, recipe, workers=1, on_round=rounds.append, **kwargs)
    parallel = dagger.train_with_dagger(dataset, recipe, workers=2, **kwargs)
    assert rounds[0].rollouts == 3 and rounds[0].completed == 3
    np.testing.assert_array_equal(inline.model.output_weights, parallel.model.output_weights)
    record = inline.recipe["dagger"]
    assert record["curves"] == 2 and record["curve_seeds"] == [dagger.curve_seed(0, 1)]
    assert inline.train_rows == parallel.train_rows
    with pytest.raises(InvalidParameterError, match="`curves` must be an integer >= 0 and <= 10000, got -1"):
        dagger.train_with_dagger(dataset, recipe, rounds=1, curves=-1)
    with pytest.raises(InvalidParameterError, match="`workers` must be an integer >= 1, got 0"):
        dagger.train_with_dagger(dataset, recipe, rounds=1, workers=0)


def test_a_stopped_rollout_keeps_its_rows(
    dataset: Path, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    real = dagger.run_insertion

    def stops_after_five_steps(*args: Any, on_report: Any = None, **kwargs: Any) -> Any:
        def report(sim: Any, step_report: Any, row: dict[str, Any]) -> None:
            on_report(sim, step_report, row)
            if row["step"] == 4:
                raise DivergenceError("inverted elements at step 4")

        return real(*args, on_report=report, **kwargs)

    monkeypatch.setattr(dagger, "run_insertion", stops_after_five_steps)
    rounds: list[dagger.DaggerRound] = []
    dagger.train_with_dagger(
        dataset, resolve_recipe("paper", hidden=20), rounds=1, trajectories=2, on_round=rounds.append
    )
    outcome = rounds[0]
    assert (outcome.rollouts, outcome.completed, outcome.rows_added) == (2, 0, 10)
    assert len(outcome.stopped) == 2 and "inverted elements" in outcome.stopped[0][1]


def test_train_cli_runs_dagger_and_prints_each_round(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "dagger"
    args = [
        "train",
        str(dataset),
        "--out",
        str(out),
        "--preset",
        "steer",
        "--hidden",
        "20",
        "--ridge",
        "0.01",
        "--test-fraction",
        "0.25",
    ]
    result = runner.invoke(app, [*args, "--dagger-rounds", "1", "--dagger-trajectories", "1"])
    assert result.exit_code == 0, result.output
    assert "DAgger round 1: 1 of 1 rollouts completed" in result.output
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["extra"]["recipe"]["dagger"]["history"][0]["rows_added"] > 0

    same = runner.invoke(app, [*args, "--dagger-rounds", "1", "--dagger-trajectories", "1"])
    assert same.exit_code == 0
    scene = runner.invoke(
        app,
        [*args, "--dagger-rounds", "1", "--scene", str(write_scene(tmp_path)), "--dagger-trajectories", "1"],
    )
    assert scene.exit_code == 0, scene.output  # the dataset's own scene, given explicitly
    other = runner.invoke(app, [*args, "--dagger-rounds", "1", "--scene", "thin-needle"])
    assert other.exit_code == 2 and "not the scene dataset" in other.output, other.output
    assert "Traceback" not in other.output
