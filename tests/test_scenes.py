"""Packaged scenes by name, what a missing scene file tells the user, and a resolved scene's facts."""

from __future__ import annotations

from pathlib import Path

import pytest
import tomllib
from typer.testing import CliRunner

from needlers.cli import app
from needlers.errors import ConfigError, InvalidParameterError
from needlers.pipeline import reproduce
from needlers.rollout import run_insertion
from needlers.scenes import BUILTIN_SCENES, builtin_scene_text, resolve_scene
from needlers.simulation import Simulator, read_scene_file
from needlers.trajectories import straight

runner = CliRunner()


def test_the_default_scene_is_the_papers_regime_and_steerable_names_it() -> None:
    resolved = tomllib.loads(Simulator().scene_toml)
    assert resolved["needle"]["radius_m"] == pytest.approx(0.001)
    assert resolved["tissue"]["young_pa"] == pytest.approx(10_000.0)
    assert resolved["controller"]["lookahead_weight"] == 0.0
    assert "steerable" in BUILTIN_SCENES
    assert Simulator(read_scene_file("steerable")).scene_toml == Simulator().scene_toml


def test_the_thin_needle_scene_resolves_by_name_over_the_defaults() -> None:
    resolved = tomllib.loads(Simulator(read_scene_file("thin-needle")).scene_toml)
    assert resolved["needle"]["radius_m"] == pytest.approx(0.0005)
    assert resolved["tissue"]["young_pa"] == pytest.approx(30_000.0)
    assert resolved["tissue"]["cells"] == [8, 8, 12]
    assert resolved["controller"]["lookahead_weight"] == pytest.approx(30.0)
    # Keys the file leaves alone keep the default scene's values.
    assert resolved["interaction"]["puncture_force_n"] == pytest.approx(0.3)


def test_the_uniform_10mm_scene_is_the_default_on_the_former_uniform_grid() -> None:
    default = tomllib.loads(Simulator().scene_toml)
    resolved = tomllib.loads(Simulator(read_scene_file("uniform-10mm")).scene_toml)
    assert default["tissue"]["grading"]["enabled"]
    assert not resolved["tissue"]["grading"]["enabled"] and resolved["tissue"]["cells"] == [10, 10, 14]
    assert resolved["interaction"]["coupling_spacing_m"] == pytest.approx(0.003)
    # Only the mesh, the coupling spacing and the tangent tolerance differ from the default scene.
    assert resolved["needle"] == default["needle"] and resolved["controller"] == default["controller"]
    assert resolved["trajectory"] == default["trajectory"]


def test_a_file_of_the_same_name_wins_over_the_packaged_scene(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    Path("steerable").write_text("[tissue]\nyoung_pa = 20000.0\n", encoding="utf-8")
    assert read_scene_file("steerable") == "[tissue]\nyoung_pa = 20000.0\n"


def test_an_unknown_scene_names_the_file_and_the_packaged_scenes() -> None:
    assert builtin_scene_text("no-such-scene") is None
    with pytest.raises(ConfigError, match=r"no-such-scene.*packaged scenes: thin-needle, steerable"):
        read_scene_file("no-such-scene")


def test_generate_reports_a_missing_scene_file_without_writing(tmp_path: Path) -> None:
    out = tmp_path / "data"
    result = runner.invoke(app, ["generate", "--scene", "missing.toml", "--out", str(out)])
    assert result.exit_code == 2
    assert "--scene" in result.output and "missing.toml" in result.output
    assert not out.exists()


def test_reproduce_refuses_a_scene_with_quick(tmp_path: Path) -> None:
    with pytest.raises(InvalidParameterError, match="scene_toml"):
        reproduce(tmp_path / "results", quick=True, scene_toml="[tissue]\nyoung_pa = 20000.0\n")
    assert not (tmp_path / "results").exists()


def test_a_resolved_scene_reads_the_facts_of_the_toml_without_a_simulator() -> None:
    text = "[tissue]\nsize_m = [0.08, 0.06, 0.14]\ncells = [4, 4, 6]\n[trajectory]\ngrid_counts = [3, 2]\n"
    scene = resolve_scene(text)
    resolved = tomllib.loads(scene.scene_toml)
    assert scene.foam_size_m == tuple(resolved["tissue"]["size_m"]) == (0.08, 0.06, 0.14)
    assert scene.trajectory.grid_counts == (3, 2)
    assert scene.trajectory.grid_x_m == tuple(resolved["trajectory"]["grid_x_m"])
    assert scene.dt_s == resolved["simulation"]["dt_s"]
    assert scene.step_limit_m == pytest.approx(
        resolved["controller"]["robot_speed_limit_m_s"] * resolved["simulation"]["dt_s"]
    )
    assert scene.needle_radius_m == resolved["needle"]["radius_m"]
    simulator = Simulator(text)
    assert simulator.scene.scene_toml == simulator.scene_toml == scene.scene_toml
    assert simulator.step_limit_m == scene.step_limit_m
    with pytest.raises(ConfigError, match=r"tissue\.young_pa"):
        resolve_scene("[tissue]\nyoung_pa = -1.0\n")


def test_trajectories_follow_the_foam_of_their_scene() -> None:
    # Beyond the default foam's 50 mm half-width, inside a wider scene's.
    wide = resolve_scene("[tissue]\nsize_m = [0.2, 0.2, 0.14]\ncells = [4, 4, 4]\n")
    with pytest.raises(InvalidParameterError, match=r"`end_m` must lie inside the foam.*0\.05"):
        straight((0.07, 0.0, 0.1))
    assert straight((0.07, 0.0, 0.1), foam_size_m=wide.foam_size_m).end_m == (0.07, 0.0, 0.1)
    # A run checks its trajectory against the scene it runs on: this one leaves a narrow foam.
    narrow = (
        "[tissue]\nsize_m = [0.04, 0.04, 0.05]\ncells = [2, 2, 2]\n[trajectory]\ndepth_m = 0.03\n"
        "grid_x_m = [-0.005, 0.005]\ngrid_y_m = [-0.005, 0.005]\ncurve_amplitude_m = 0.005\n"
    )
    with pytest.raises(InvalidParameterError, match=r"`end_m` must lie inside the foam.*0\.02"):
        run_insertion(straight((0.03, 0.0, 0.03)), scene_toml=narrow)
