"""``needlers evaluate``: both controllers on the first trajectory of each set, resumable runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.errors import DatasetError, InvalidParameterError
from needlers.evaluate import curved_counts, evaluate, evaluation_sets
from needlers.simulation import Simulator
from needlers.training import train_elm
from small_case import SMALL_SCENE, train_tiny_model, write_scene

runner = CliRunner()


@pytest.fixture(scope="module")
def model_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return train_tiny_model(tmp_path_factory.mktemp("model"))


def test_curved_counts_make_the_most_square_grid() -> None:
    assert curved_counts(200) == (10, 10)
    assert curved_counts(20) == (5, 2)
    assert curved_counts(14) == (7, 1)
    with pytest.raises(InvalidParameterError, match="curved_count"):
        curved_counts(7)


def test_the_default_sets_are_the_paper_sizes() -> None:
    sets = evaluation_sets(Simulator().scene_toml)
    assert (len(sets["straight"]), len(sets["curved"])) == (105, 200)
    assert {t.kind for t in sets["curved"]} == {"curved"}
    assert {t.axis for t in sets["curved"]} == {"x", "y"}
    training_ends = {t.end_m for t in sets["straight"]}
    assert not training_ends & {t.end_m for t in sets["curved"]}  # curved endpoints are unseen
    limited = evaluation_sets(Simulator().scene_toml, straight_grid=(3, 2), curved_count=8, limit=5)
    assert (len(limited["straight"]), len(limited["curved"])) == (5, 5)
    # A coarser straight grid leaves the curves on the scene's pitch, near the axis.
    coarse = evaluation_sets(Simulator().scene_toml, straight_grid=(5, 3))["curved"]
    assert [t.end_m for t in coarse] == [t.end_m for t in sets["curved"]]
    assert max(abs(t.end_m[0]) for t in coarse) == pytest.approx(0.0135)


def test_evaluate_writes_results_and_resumes(model_path: Path, tmp_path: Path) -> None:
    out = tmp_path / "results"
    scene = write_scene(tmp_path)
    args = ["evaluate", "--model", str(model_path), "--scene", str(scene), "--limit", "1", "--workers", "1"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in ("results.md", "results.parquet", "rmse_distributions.png", "example_paths.png"):
        assert (out / name).is_file(), name

    metrics = pl.read_parquet(out / "results.parquet")
    assert metrics.height == 4
    assert sorted(zip(metrics["set"], metrics["controller"], strict=True)) == [
        ("curved", "elm"),
        ("curved", "inverse"),
        ("straight", "elm"),
        ("straight", "inverse"),
    ]
    assert metrics["tip_rmse_um"].is_nan().sum() == 0 and (metrics["tip_rmse_um"] > 0).all()
    assert metrics["final_error_um"].is_not_null().all()

    text = (out / "results.md").read_text()
    for row in ("| straight | inverse | 1/1 |", "| straight | elm | 1/1 |", "| curved | inverse | 1/1 |"):
        assert row in text
    for paper in ("70 ± 1", "91 ± 23", "818 ± 108", "213 ± 517", "2.69 ± 0.34", "0.91 ± 0.67", "0.164"):
        assert paper in text
    assert "NumPy predict_one, for comparison" in text and "network in the native step" in text
    runs = sorted(p.name for p in (out / "runs").glob("*.parquet"))
    assert runs == [
        "elm-curved-00000.parquet",
        "elm-straight-00000.parquet",
        "inverse-curved-00000.parquet",
        "inverse-straight-00000.parquet",
    ]

    again = evaluate(model_path, scene_toml=SMALL_SCENE, workers=1, out=out, limit=1)
    assert (again.simulated, again.reused) == (0, 4)

    # A damaged run is simulated again, the others are kept.
    damaged = out / "runs" / "inverse-curved-00000.parquet"
    damaged.write_bytes(damaged.read_bytes()[:100])
    repaired = evaluate(model_path, scene_toml=SMALL_SCENE, workers=1, out=out, limit=1)
    assert (repaired.simulated, repaired.reused) == (1, 3)
    assert repaired.metrics["tip_rmse_um"].to_list() == pytest.approx(again.metrics["tip_rmse_um"].to_list())


def test_another_model_is_refused_unless_overwrite(model_path: Path, tmp_path: Path) -> None:
    out = tmp_path / "results"
    # Two spawned workers: the process-pool path.
    first = evaluate(model_path, scene_toml=SMALL_SCENE, workers=2, out=out, limit=1, curved_count=2)
    assert first.simulated == 4
    other_path = tmp_path / "other-model"
    train_elm(model_path.parent / "tiny-dataset", seed=1, test_fraction=0.2).save(other_path)
    with pytest.raises(DatasetError, match="different model"):
        evaluate(other_path, scene_toml=SMALL_SCENE, workers=1, out=out, limit=1, curved_count=2)
    # Only the ELM runs depend on the model: the inverse runs are kept.
    replaced = evaluate(
        other_path, scene_toml=SMALL_SCENE, workers=1, out=out, limit=1, curved_count=2, overwrite=True
    )
    assert (replaced.simulated, replaced.reused) == (2, 2)


def test_evaluate_cli_rejects_a_missing_model(tmp_path: Path) -> None:
    result = runner.invoke(app, ["evaluate", "--model", str(tmp_path / "nope"), "--out", str(tmp_path / "r")])
    assert result.exit_code == 2
    assert "--model" in result.output and "no model at" in result.output and "Traceback" not in result.output


def test_evaluate_cli_rejects_a_bad_grid(model_path: Path, tmp_path: Path) -> None:
    result = runner.invoke(app, ["evaluate", "--model", str(model_path), "--straight-grid", "3by2"])
    assert result.exit_code != 0
    assert "--straight-grid" in result.output


def test_user_paths_are_a_third_set_and_an_edited_path_runs_again(model_path: Path, tmp_path: Path) -> None:
    folder = tmp_path / "paths"
    folder.mkdir()
    z_mm = np.linspace(0.0, 10.0, 5)
    bend = pl.DataFrame({"x": 0.08 * np.sin(np.pi * z_mm / 10.0), "y": 0.0 * z_mm, "z": z_mm})
    bend.write_csv(folder / "bend.csv")
    out = tmp_path / "results"
    scene = write_scene(tmp_path)
    args = ["evaluate", "--model", str(model_path), "--scene", str(scene), "--limit", "1", "--workers", "1"]
    result = runner.invoke(
        app, [*args, "--controllers", "inverse", "--paths", str(folder), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    metrics = pl.read_parquet(out / "results.parquet")
    assert sorted(metrics["set"].to_list()) == ["curved", "paths", "straight"]
    assert "| paths | inverse | 1/1 |" in (out / "results.md").read_text()
    assert "1 straight, 1 curved, 1 paths" in (out / "results.md").read_text()
    (path_run,) = (out / "runs").glob("inverse-paths-00000-*.parquet")
    assert pl.read_parquet(path_run)["trajectory_kind"].unique().to_list() == ["path"]

    # The run's name carries the points' hash: an edited file with the same id is simulated again.
    bend.with_columns(pl.col("x") * -1.0).write_csv(folder / "bend.csv")
    again = runner.invoke(app, [*args, "--controllers", "inverse", "--paths", str(folder), "--out", str(out)])
    assert again.exit_code == 0, again.output
    assert "1 runs simulated, 2 reused" in again.output
    assert len(list((out / "runs").glob("inverse-paths-00000-*.parquet"))) == 2

    bad = tmp_path / "deep.csv"
    pl.DataFrame({"x": [0.0, 0.0], "y": [0.0, 0.0], "z": [0.0, 500.0]}).write_csv(bad)
    refused = runner.invoke(app, [*args, "--paths", str(bad), "--out", str(tmp_path / "other")])
    assert refused.exit_code == 2 and "deep.csv" in refused.output and "leaves the foam" in refused.output
