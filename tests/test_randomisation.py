"""Tissue-parameter randomisation of generated datasets, and networks that take scene parameters."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.dagger import train_with_dagger
from needlers.dataset import load_manifest, read_dataset, validate
from needlers.dataset.manifest import Configuration
from needlers.dataset.randomisation import Randomisation, scene_values, scene_with
from needlers.dataset.schema import conform, schema_problems
from needlers.elm import ELMRegressor
from needlers.errors import DatasetError, InvalidParameterError
from needlers.generation import generate
from needlers.pipeline import QUICK_SCENE
from needlers.provenance import scene_sha256
from needlers.recipes import resolve_recipe, train_recipe
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator
from needlers.trajectories import Trajectory, training_grid
from test_dataset import fake_runner

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

RANGES = {"tissue_young_pa": [5000.0, 40000.0], "needle_young_pa": [1.5e11, 2.5e11]}
runner = CliRunner()
MODELS = Path(__file__).resolve().parents[1] / "python" / "needlers" / "models"


def scene_seen_runner(
    trajectory: Trajectory, *, scene_toml: str | None, noise_m: float, seed: int
) -> pl.DataFrame:
    """Stand-in rows whose ``command_time_s`` carries the foam modulus of the scene the runner was given."""
    young_pa = tomllib.loads(str(scene_toml))["tissue"]["young_pa"]
    rows = fake_runner(trajectory, scene_toml=scene_toml, noise_m=noise_m, seed=seed)
    return rows.with_columns(pl.lit(float(young_pa)).alias("command_time_s"))


def small_set() -> list[Trajectory]:
    return training_grid(depth_m=0.005, counts=(2, 2))


def test_the_same_seed_draws_the_same_values_within_the_ranges() -> None:
    ranges = Randomisation.from_mapping(RANGES)
    first = [ranges.draw(7, i) for i in range(20)]
    assert first == [ranges.draw(7, i) for i in range(20)]
    assert first != [ranges.draw(8, i) for i in range(20)]
    assert len({d["tissue_young_pa"] for d in first}) == 20  # each trajectory its own draw
    for draw in first:
        assert set(draw) == set(RANGES)
        for name, (low, high) in RANGES.items():
            assert low <= draw[name] <= high


@pytest.mark.parametrize(
    ("ranges", "named"),
    [
        ({"tissue_young": [1.0, 2.0]}, "`randomisation.tissue_young`"),
        ({"tissue_poisson": [0.3, 0.6]}, "`randomisation.tissue_poisson`"),
        ({"tissue_young_pa": [4e4, 5e3]}, "`randomisation.tissue_young_pa`"),
        ({"tissue_young_pa": 5000.0}, "`randomisation.tissue_young_pa`"),
    ],
)
def test_a_bad_range_is_refused_naming_it(ranges: dict[str, object], named: str) -> None:
    with pytest.raises(InvalidParameterError, match="expected") as error:
        Randomisation.from_mapping(ranges)
    assert named in str(error.value)
    assert repr(next(iter(ranges.values()))) in str(error.value)


def test_randomised_shards_and_manifest_record_each_trajectorys_values(tmp_path: Path) -> None:
    ranges = Randomisation.from_mapping(RANGES)
    folder = tmp_path / "randomised"
    summary = generate(
        folder, trajectories=small_set(), seed=3, workers=1,
        runner=scene_seen_runner, randomisation=ranges,
    )  # fmt: skip
    assert summary.failures == () and summary.generated == 4
    manifest = load_manifest(folder)
    recorded = manifest["configuration"]["randomisation"]
    assert recorded["ranges"] == RANGES
    values = {entry.pop("trajectory_id"): entry for entry in recorded["values"]}
    assert values == {i: ranges.draw(3, i) for i in range(4)}
    assert [c["name"] for c in manifest["columns"]][-2:] == ["tissue_young_pa", "needle_young_pa"]
    rows = read_dataset(folder)
    assert validate(folder) == []
    for trajectory_id, drawn in values.items():
        shard = rows.filter(pl.col("trajectory_id") == trajectory_id)
        for name, value in drawn.items():
            assert shard[name].unique().to_list() == [value]
        # ... and the trajectory was simulated on a scene with its own modulus.
        assert shard["command_time_s"].unique().to_list() == [drawn["tissue_young_pa"]]
    # Rerunning resumes: every shard is kept; another range is another configuration.
    again = generate(
        folder, trajectories=small_set(), seed=3, workers=1,
        runner=scene_seen_runner, randomisation=ranges,
    )  # fmt: skip
    assert (again.generated, again.reused) == (0, 4)
    with pytest.raises(DatasetError, match="randomisation"):
        generate(folder, trajectories=small_set(), seed=3, workers=1, runner=scene_seen_runner)


def test_the_default_scene_and_plain_manifests_are_unchanged() -> None:
    # The shipped model and the published results are tied to this hash of the default scene.
    shipped = json.loads((MODELS / "default.json").read_text(encoding="utf-8"))
    assert scene_sha256(Simulator().scene_toml) == shipped["scene"]["sha256"]
    plain = Configuration(scene_toml="x", seed=0, noise_m=0.0, controller="inverse", trajectories=())
    assert "randomisation" not in plain.to_dict()


def test_scene_with_sets_the_values_and_keeps_every_other_key() -> None:
    base = resolve_scene(QUICK_SCENE).scene_toml
    changed = resolve_scene(scene_with(base, {"tissue_young_pa": 20000.0})).scene_toml
    assert scene_values(changed)["tissue_young_pa"] == 20000.0
    before, after = tomllib.loads(base), tomllib.loads(changed)
    after["tissue"]["young_pa"] = before["tissue"]["young_pa"]
    assert after == before


def test_a_network_with_scene_inputs_trains_and_folds_them_for_the_native_step(tmp_path: Path) -> None:
    folder = tmp_path / "randomised"
    generate(
        folder, trajectories=training_grid(depth_m=0.005, counts=(3, 3)), seed=1, workers=1,
        runner=scene_seen_runner,
        randomisation=Randomisation.from_mapping({"tissue_young_pa": [5000.0, 40000.0]}),
    )  # fmt: skip
    recipe = resolve_recipe("paper", hidden=12, scene_inputs=("tissue_young_pa",), clip_inputs=True)
    model = train_recipe(folder, recipe, test_fraction=0.2).model
    assert model.input_columns[-1] == "tissue_young_pa" and model.n_inputs == 7
    # Held at a value, the scene input folds into the biases: the reduced 6-input network predicts the same.
    rows = np.random.default_rng(0).normal(size=(50, 6))
    for young_pa in (3000.0, 12000.0, 90000.0):  # inside and outside the training range (clipped)
        reduced = model.with_inputs_fixed({"tissue_young_pa": young_pa})
        assert reduced.n_inputs == 6 and reduced.input_columns == model.input_columns[:6]
        full = model.predict(np.hstack([rows, np.full((50, 1), young_pa)]))
        np.testing.assert_allclose(reduced.predict(rows), full, rtol=1e-12, atol=1e-12)
        reduced.native_policy()  # the shape the native step takes
    with pytest.raises(InvalidParameterError, match="needle_young_pa"):
        model.with_inputs_fixed({"needle_young_pa": 2e11})
    with pytest.raises(InvalidParameterError, match="`rounds` = 1"):
        train_with_dagger(folder, recipe, rounds=1)
    with pytest.raises(InvalidParameterError, match="`scene_inputs`"):
        resolve_recipe("paper", scene_inputs=("tissue_young",))


def test_scene_inputs_of_a_plain_dataset_come_from_its_scene(tmp_path: Path) -> None:
    folder = tmp_path / "plain"
    generate(folder, trajectories=small_set(), workers=1, runner=fake_runner)
    recipe = resolve_recipe("paper", hidden=5, scene_inputs=("tissue_poisson",))
    model = train_recipe(folder, recipe, test_fraction=0.25).model
    assert model.input_columns[-1] == "tissue_poisson"
    assert isinstance(model, ELMRegressor)


def test_the_command_line_generates_a_randomised_dataset_and_trains_on_its_values(tmp_path: Path) -> None:
    scene = tmp_path / "quick.toml"
    scene.write_text(QUICK_SCENE, encoding="utf-8")
    folder, model = tmp_path / "varied", tmp_path / "model"
    common = ["generate", "--out", str(folder), "--scene", str(scene), "--grid", "2x2", "--depth-mm", "5"]
    result = runner.invoke(app, [*common, "--workers", "1", "--randomise", "tissue_young_pa=5000:20000"])
    assert result.exit_code == 0, result.output
    rows = read_dataset(folder)
    assert rows["tissue_young_pa"].n_unique() == 4
    assert rows["tissue_young_pa"].is_between(5000.0, 20000.0).all()
    args = ["train", str(folder), "--out", str(model), "--hidden", "8", "--test-fraction", "0.5"]
    result = runner.invoke(app, [*args, "--split", "trajectory", "--scene-input", "tissue_young_pa"])
    assert result.exit_code == 0, result.output
    assert ELMRegressor.load(model).input_columns[-1] == "tissue_young_pa"

    for bad, shown in (
        ("tissue_young=1:2", "`tissue_young` = [1.0, 2.0]: expected a randomisable scene parameter"),
        ("tissue_young_pa=4e4:5e3", "`tissue_young_pa` = [40000.0, 5000.0]: expected a finite range"),
        ("tissue_young_pa=5e3", "expected NAME=LOW:HIGH"),
    ):
        result = runner.invoke(app, [*common, "--randomise", bad])
        assert result.exit_code == 2 and "--randomise" in result.stderr and shown in result.stderr
    result = runner.invoke(app, [*args, "--scene-input", "needle_young"])
    assert result.exit_code == 2 and "--scene-input" in result.stderr and "needle_young" in result.stderr


def test_the_schema_takes_parameter_columns_after_the_documented_ones_only() -> None:
    rows = fake_runner(small_set()[0], scene_toml=None, noise_m=0.0, seed=0)
    with_young = rows.with_columns(pl.lit(1e4).alias("tissue_young_pa"))
    assert schema_problems(with_young.schema) == []
    both = with_young.with_columns(pl.lit(2e11).alias("needle_young_pa"))
    assert schema_problems(both.schema) == []
    swapped = both.select(*rows.columns, "needle_young_pa", "tissue_young_pa")
    assert schema_problems(swapped.schema) == ["columns are not in the documented order"]
    assert conform(swapped).columns[-2:] == ["tissue_young_pa", "needle_young_pa"]
    as_integer = rows.with_columns(pl.lit(1, dtype=pl.Int32).alias("tissue_young_pa"))
    assert any("tissue_young_pa" in p for p in schema_problems(as_integer.schema))
    assert "unexpected columns ['tissue_modulus']" in schema_problems(
        rows.with_columns(pl.lit(1.0).alias("tissue_modulus")).schema
    )
    with pytest.raises(InvalidParameterError, match="`randomisation` must be a Randomisation"):
        generate("x", randomisation={"tissue_young_pa": [1.0, 2.0]})  # type: ignore[arg-type]
