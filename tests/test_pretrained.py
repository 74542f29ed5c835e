"""The pretrained ELM shipped in the package: trained on today's default scene, used when no model is given,
refused on another scene unless the user allows it."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from needlers.cli import app
from needlers.elm import ELMRegressor
from needlers.models import pretrained_model_path
from needlers.pipeline import DEFAULT_RECIPE
from needlers.provenance import scene_sha256
from needlers.recipes import training_of
from needlers.simulation import Simulator
from small_case import write_scene

runner = CliRunner()


def test_the_shipped_model_was_trained_on_the_default_scene() -> None:
    model = ELMRegressor.load(pretrained_model_path())
    # Fails when the default scene changes without the model being retrained on it.
    assert model.metadata["scene"]["sha256"] == scene_sha256(Simulator().scene_toml)
    assert model.metadata["dataset"]["manifest_sha256"]
    assert training_of(model) == DEFAULT_RECIPE  # what `needlers reproduce` trains


def test_simulate_with_the_elm_and_no_model_uses_the_shipped_one(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(
        app, ["simulate", "--controller", "elm", "--end-mm", "1", "0.5", "10", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["controller"] == "elm" and summary["steps"] > 0
    assert Path(summary["settings"]["model"]) == pretrained_model_path()
    assert summary["tip_rmse_um"] < 1000.0


def test_the_shipped_model_is_refused_on_another_scene_unless_allowed(tmp_path: Path) -> None:
    scene = str(write_scene(tmp_path))
    args = ["simulate", "--controller", "elm", "--scene", scene, "--end-mm", "1", "0", "8"]
    refused = runner.invoke(app, [*args, "--out", str(tmp_path / "refused")])
    assert refused.exit_code == 2 and "not on this run's scene" in refused.output, refused.output
    assert "Traceback" not in refused.output and not (tmp_path / "refused").exists()
    allowed = runner.invoke(app, [*args, "--allow-scene-mismatch", "--out", str(tmp_path / "allowed")])
    assert allowed.exit_code == 0, allowed.output
