"""Training the ELM on a dataset folder, and the ``needlers train`` command.

The dataset reader is replaced by an in-memory synthetic dataset; the real ``split_rows`` is used. Tests
that need :mod:`needlers.dataset` skip while that module is absent.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.elm import ELMRegressor
from needlers.errors import InvalidParameterError
from needlers.training import INPUT_COLUMNS, OUTPUT_COLUMNS, command_rmse, manifest_checksum

runner = CliRunner()
MANIFEST = {"name": "synthetic", "rows": 1200, "seed": 5}


def test_command_rmse_per_axis_and_overall() -> None:
    truth = np.zeros((2, 3))
    pred = np.array([[1.0, 0.0, 3.0], [1.0, 0.0, -3.0]])
    r = command_rmse(truth, pred)
    assert (r.x_mm, r.y_mm, r.z_mm) == (1.0, 0.0, 3.0)
    assert r.overall_mm == pytest.approx(np.sqrt((1 + 1 + 9 + 9) / 6))  # mean over rows and axes
    with pytest.raises(InvalidParameterError, match="y_true"):
        command_rmse(np.zeros((2, 2)), np.zeros((2, 2)))


def test_manifest_checksum_ignores_key_order() -> None:
    assert manifest_checksum({"a": 1, "b": [1, 2]}) == manifest_checksum({"b": [1, 2], "a": 1})
    assert manifest_checksum({"a": 1}) != manifest_checksum({"a": 2})


def test_train_command_is_registered(tmp_path: Path) -> None:
    result = runner.invoke(app, ["train", "--help"])
    assert result.exit_code == 0, result.output
    assert "--hidden" in result.output and "--split" in result.output
    bad = runner.invoke(app, ["train", str(tmp_path), "--activation", "softplus"])
    assert bad.exit_code != 0 and "softplus" in bad.output


def synthetic_frame(trajectories: int = 12, steps: int = 100) -> Any:
    """Rows with the dataset schema; the command is a smooth saturating function of the error."""
    import polars as pl

    rng = np.random.default_rng(5)
    n = trajectories * steps
    effector = rng.uniform(-20.0, 20.0, (n, 3))
    error = rng.uniform(-2.0, 2.0, (n, 3))
    command = 0.5 * np.tanh(error) + 0.01 * effector
    columns: dict[str, Any] = {
        "trajectory_id": pl.Series(np.repeat(np.arange(trajectories), steps), dtype=pl.Int32),
        "trajectory_kind": ["straight"] * n,
        "step": pl.Series(np.tile(np.arange(steps), trajectories), dtype=pl.Int32),
        "time_s": np.tile(np.arange(steps) * 0.01, trajectories),
    }
    for axis, i in (("x", 0), ("y", 1), ("z", 2)):
        columns[f"effector_{axis}_mm"] = effector[:, i]
        columns[f"error_{axis}_mm"] = error[:, i]
        columns[f"command_{axis}_mm"] = command[:, i]
        columns[f"target_{axis}_mm"] = effector[:, i] + error[:, i]
        columns[f"noise_{axis}_mm"] = np.zeros(n)
        columns[f"tip_{axis}_mm"] = effector[:, i]
    columns["punctured"] = [True] * n
    columns["command_time_s"] = np.full(n, 1e-3)
    columns["command_status"] = ["solved"] * n
    return pl.DataFrame(columns)


@pytest.fixture
def dataset_module(monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    dataset: ModuleType = pytest.importorskip("needlers.dataset", reason="needlers.dataset is not merged yet")
    frame = synthetic_frame()
    monkeypatch.setattr(dataset, "read_dataset", lambda folder: frame)
    monkeypatch.setattr(dataset, "load_manifest", lambda folder: dict(MANIFEST))
    return dataset


@pytest.mark.parametrize("split_by", ["row", "trajectory"])
def test_train_elm_reports_rmse_and_saves_provenance(
    dataset_module: ModuleType, tmp_path: Path, split_by: str
) -> None:
    from needlers.training import train_elm

    result = train_elm(tmp_path, hidden=40, test_fraction=0.25, split_by=split_by)  # type: ignore[arg-type]
    assert result.train_rows + result.test_rows == 1200
    assert 0 < result.test_rows < result.train_rows
    assert result.model.input_columns == list(INPUT_COLUMNS)
    assert result.model.output_columns == list(OUTPUT_COLUMNS)
    # the commands have a spread of ~0.37 mm; 40 neurons leave ~0.07 mm (predicting the mean: 0.37 mm)
    spread = float(np.sqrt(np.mean(np.var(synthetic_frame().select(OUTPUT_COLUMNS).to_numpy(), axis=0))))
    assert result.test_rmse.overall_mm < 0.3 * spread, (result.test_rmse, spread)
    assert result.train_rmse.overall_mm < 0.3 * spread
    for r in (result.train_rmse, result.test_rmse):
        axes = np.array([r.x_mm, r.y_mm, r.z_mm])
        assert r.overall_mm == pytest.approx(np.sqrt(np.mean(axes**2)))

    npz_path, json_path = result.save(tmp_path / "models" / "elm")
    meta = json.loads(json_path.read_text())
    assert meta["dataset"] == {"path": str(tmp_path), "manifest_sha256": manifest_checksum(MANIFEST)}
    assert meta["scene"] is None  # the synthetic manifest records no scene
    assert meta["test_rmse"]["overall_mm"] == result.test_rmse.overall_mm
    assert meta["extra"]["split_by"] == split_by
    loaded = ELMRegressor.load(npz_path)
    loaded.check_columns(list(INPUT_COLUMNS), list(OUTPUT_COLUMNS))


def test_train_elm_rejects_bad_arguments(dataset_module: ModuleType, tmp_path: Path) -> None:
    from needlers.training import train_elm

    with pytest.raises(InvalidParameterError, match="test_fraction"):
        train_elm(tmp_path, test_fraction=1.0)
    with pytest.raises(InvalidParameterError, match="split_by"):
        train_elm(tmp_path, split_by="shard")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="hidden"):
        train_elm(tmp_path, hidden=0)


def test_train_cli_prints_the_table_and_writes_the_model(dataset_module: ModuleType, tmp_path: Path) -> None:
    out = tmp_path / "m" / "elm"
    result = runner.invoke(app, ["train", str(tmp_path), "--out", str(out), "--hidden", "30"])
    assert result.exit_code == 0, result.output
    assert "overall" in result.output and "0.164" in result.output
    assert out.with_suffix(".npz").is_file() and out.with_suffix(".json").is_file()
