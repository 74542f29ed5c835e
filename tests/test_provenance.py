"""Models record their scene; simulate and evaluate refuse a model from another scene unless allowed."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.elm import ELMRegressor
from needlers.errors import SceneMismatchError, SceneMismatchWarning
from needlers.provenance import check_model_scene, scene_name, scene_sha256
from needlers.scenes import builtin_scene_text
from needlers.simulation import Simulator
from small_case import SMALL_SCENE, train_tiny_model, write_scene

runner = CliRunner()
# The small scene with a softer foam: another scene, as cheap to simulate.
OTHER_SCENE = SMALL_SCENE.replace("[tissue]\n", "[tissue]\nyoung_pa = 20000.0\n")


@pytest.fixture(scope="module")
def model_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return train_tiny_model(tmp_path_factory.mktemp("model"))


def resolved(text: str | None) -> str:
    return Simulator(text).scene_toml


def test_scene_hash_ignores_layout_but_not_values() -> None:
    text = resolved(SMALL_SCENE)
    assert scene_sha256("# a comment\n" + text) == scene_sha256(text)
    assert scene_sha256(resolved(OTHER_SCENE)) != scene_sha256(text)
    assert scene_name(resolved(None)) == "default"
    assert scene_name(resolved(builtin_scene_text("thin-needle"))) == "thin-needle"
    # `steerable` is the default scene under its former name: the same content, so the same scene.
    assert scene_name(resolved(builtin_scene_text("steerable"))) == "default"
    assert scene_name(text) is None


def test_a_trained_model_records_its_scene_and_dataset(model_path: Path) -> None:
    meta = json.loads(model_path.with_suffix(".json").read_text())
    assert meta["scene"] == {"name": None, "sha256": scene_sha256(resolved(SMALL_SCENE))}
    assert meta["dataset"]["path"].endswith("tiny-dataset") and len(meta["dataset"]["manifest_sha256"]) == 64


def test_check_model_scene(model_path: Path) -> None:
    model = ELMRegressor.load(model_path)
    check_model_scene(model, resolved(SMALL_SCENE))  # its own scene: silent
    with pytest.raises(SceneMismatchError) as caught:
        check_model_scene(model, resolved(None), model_path=model_path)
    message = str(caught.value)
    assert str(model_path) in message and "'default'" in message and "--allow-scene-mismatch" in message
    assert scene_sha256(resolved(SMALL_SCENE))[:12] in message
    with pytest.warns(SceneMismatchWarning, match="used anyway"):
        check_model_scene(model, resolved(None), allow_scene_mismatch=True)
    model.metadata.pop("scene")  # as saved by an older version
    with pytest.warns(SceneMismatchWarning, match="does not record"):
        check_model_scene(model, resolved(None))


def test_simulate_refuses_a_model_from_another_scene(model_path: Path, tmp_path: Path) -> None:
    scene = tmp_path / "other.toml"
    scene.write_text(OTHER_SCENE, encoding="utf-8")
    base = ["simulate", "--controller", "elm", "--model", str(model_path), "--scene", str(scene)]
    args = [*base, "--end-mm", "1", "0", "10", "--out", str(tmp_path / "run")]
    refused = runner.invoke(app, args)
    assert refused.exit_code == 2, refused.output
    assert "error:" in refused.output and "Traceback" not in refused.output
    for named in (str(model_path), str(scene), "--allow-scene-mismatch"):
        assert named in refused.output
    assert not (tmp_path / "run").exists()  # refused before anything is written

    allowed = runner.invoke(app, [*args, "--allow-scene-mismatch"])
    assert allowed.exit_code == 0, allowed.output
    assert "warning:" in allowed.output and "used anyway" in allowed.output


def test_simulate_warns_on_a_model_without_a_scene(model_path: Path, tmp_path: Path) -> None:
    old = tmp_path / "old"
    for suffix in (".npz", ".json"):
        (old.with_suffix(suffix)).write_bytes(model_path.with_suffix(suffix).read_bytes())
    meta = json.loads(old.with_suffix(".json").read_text())
    del meta["scene"]
    old.with_suffix(".json").write_text(json.dumps(meta))
    args = ["simulate", "--controller", "elm", "--model", str(old), "--scene", str(write_scene(tmp_path))]
    result = runner.invoke(app, [*args, "--end-mm", "1", "0", "10", "--out", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    assert "warning:" in result.output and "does not record the scene" in result.output


def test_evaluate_refuses_a_model_from_another_scene(model_path: Path, tmp_path: Path) -> None:
    scene = tmp_path / "other.toml"
    scene.write_text(OTHER_SCENE, encoding="utf-8")
    args = ["evaluate", "--model", str(model_path), "--scene", str(scene), "--workers", "1"]
    args += ["--limit", "1", "--straight-grid", "1x1", "--curved-count", "2", "--out", str(tmp_path / "r")]
    refused = runner.invoke(app, args)
    assert refused.exit_code == 2 and "--allow-scene-mismatch" in refused.output, refused.output
    assert str(model_path) in refused.output and "Traceback" not in refused.output
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the CLI must print the warning, not leave it to Python
        allowed = runner.invoke(app, [*args, "--allow-scene-mismatch"])
    assert allowed.exit_code == 0, allowed.output
    assert "warning:" in allowed.output
    assert "(25 sigmoid neurons, ridge 0)" in (tmp_path / "r" / "results.md").read_text()
