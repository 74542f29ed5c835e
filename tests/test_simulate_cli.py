"""``needlers simulate``: closed- and open-loop runs on a small scene, snapshots, bad input."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pytest
import tomllib
from typer.testing import CliRunner

from needlers.cli import app
from needlers.dataset.schema import COLUMN_NAMES
from needlers.errors import DivergenceError
from needlers.rollout import steps_for
from needlers.runs import RUN_FILES
from needlers.simulation import Simulator
from needlers.trajectories import straight
from small_case import SMALL_SCENE, write_scene

runner = CliRunner()
END_MM = ("2", "1", "15")


def simulate(tmp_path: Path, *args: str) -> Any:
    return runner.invoke(app, ["simulate", "--scene", str(write_scene(tmp_path)), *args])


def test_closed_loop_inverse_run_writes_its_folder_and_prints_the_summary(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = simulate(tmp_path, "--end-mm", *END_MM, "--out", str(out))
    assert result.exit_code == 0, result.output
    for name in RUN_FILES:
        assert (out / name).is_file(), name
    for label in ("tip RMSE after puncture (um)", "final tip error (um)", "median step time (ms)"):
        assert label in result.output
    assert "median command time (ms)" in result.output

    log = pl.read_parquet(out / "log.parquet")
    expected_steps = steps_for(straight((0.002, 0.001, 0.015)), Simulator(SMALL_SCENE))
    assert log.height == expected_steps
    assert list(log.columns[: len(COLUMN_NAMES)]) == list(COLUMN_NAMES)
    logged = ("contact_force_n", "coupling_points", "total_ms", "max_bilateral_residual_m", "interface_gap_m")
    for column in logged:
        assert column in log.columns
    # The interface's stretch is a fraction of the needle's radius, never negative.
    radius_m = tomllib.loads(Simulator(SMALL_SCENE).scene_toml)["needle"]["radius_m"]
    assert 0.0 <= log["interface_gap_m"].max() < radius_m
    assert set(log["command_status"].unique()) <= {"solved", "fallback_scaled", "fallback_hold"}

    summary = json.loads((out / "summary.json").read_text())
    assert summary["mode"] == "closed_loop" and summary["controller"] == "inverse"
    assert summary["steps"] == expected_steps
    assert 0 < summary["punctured_steps"] <= expected_steps
    # The controller steers the tip to the end point: a fraction of a millimetre off at most.
    assert 0.0 < summary["tip_rmse_um"] < 1000.0
    assert summary["final_error_um"] < 1000.0
    assert abs(summary["final_tip_mm"][2] - 15.0) < 1.0
    assert (out / "scene.toml").read_text() == Simulator(SMALL_SCENE).scene_toml


def test_open_loop_push_reaches_the_depth_and_retract_comes_back(tmp_path: Path) -> None:
    push, retract = tmp_path / "push", tmp_path / "retract"
    result = simulate(tmp_path, "--open-loop", "push", "--depth-mm", "10", "--out", str(push))
    assert result.exit_code == 0, result.output
    log = pl.read_parquet(push / "log.parquet")
    assert set(log["phase"]) == {"push"}
    assert log["tip_z_mm"][-1] == pytest.approx(10.0, abs=0.5)
    assert log["punctured"][-1]
    assert "max |contact_force| (N)" in result.output

    result = simulate(tmp_path, "--open-loop", "retract", "--depth-mm", "10", "--out", str(retract))
    assert result.exit_code == 0, result.output
    log = pl.read_parquet(retract / "log.parquet")
    assert log["phase"].to_list() == ["push"] * (log.height // 2) + ["retract"] * (log.height // 2)
    assert log["tip_z_mm"].max() == pytest.approx(10.0, abs=0.5)
    # The base goes back to where it started, and the needle comes out with it.
    start_base_z = log["base_z_mm"][0] - log["command_z_mm"][0]
    assert log["base_z_mm"][-1] == pytest.approx(start_base_z, abs=1e-6)
    assert log["tip_z_mm"][-1] < 0.5


def test_open_loop_offset_moves_the_base_sideways(tmp_path: Path) -> None:
    out = tmp_path / "offset"
    result = simulate(
        tmp_path,
        "--open-loop",
        "offset",
        "--depth-mm",
        "5",
        "--lateral-mm",
        "1",
        "--axis",
        "y",
        "--out",
        str(out),
    )
    assert result.exit_code == 0, result.output
    log = pl.read_parquet(out / "log.parquet")
    assert log["base_y_mm"][-1] == pytest.approx(1.0, abs=1e-6)
    assert np.abs(log["base_x_mm"].to_numpy()).max() < 1e-9


def _piece(path: Path) -> tuple[ET.Element, int, int]:
    piece = ET.parse(path).getroot().find("UnstructuredGrid/Piece")
    assert piece is not None
    return piece, int(piece.get("NumberOfPoints", -1)), int(piece.get("NumberOfCells", -1))


def _array(piece: ET.Element, name: str) -> np.ndarray[Any, Any]:
    for element in piece.iter("DataArray"):
        if element.get("Name") == name:
            return np.array((element.text or "").split(), dtype=float)
    raise AssertionError(f"no DataArray {name!r}")


def test_snapshots_are_vtu_files_with_the_mesh_and_needle_counts(tmp_path: Path) -> None:
    out = tmp_path / "snap"
    result = simulate(
        tmp_path, "--open-loop", "push", "--depth-mm", "5", "--snapshots", "20", "--out", str(out)
    )
    assert result.exit_code == 0, result.output
    sim = Simulator(SMALL_SCENE)
    nodes, tets = sim.tissue_positions().shape[0], sim.tissue_tets().shape[0]
    needle_nodes = tomllib.loads(sim.scene_toml)["needle"]["elements"] + 1
    steps = pl.read_parquet(out / "log.parquet").height
    expected = sorted({0, *range(20, steps + 1, 20), steps})  # the initial state first
    tissue_files = sorted((out / "snapshots").glob("tissue_*.vtu"))
    assert [int(p.stem.split("_")[1]) for p in tissue_files] == expected
    assert json.loads((out / "summary.json").read_text())["snapshots"] == len(expected)

    piece, points, cells = _piece(tissue_files[-1])
    assert (points, cells) == (nodes, tets)
    assert _array(piece, "connectivity").size == 4 * tets
    assert set(_array(piece, "types")) == {10.0}
    displacement = _array(piece, "displacement_m").reshape(-1, 3)
    assert displacement.shape == (nodes, 3) and np.abs(displacement).max() > 0.0
    assert np.abs(_array(_piece(tissue_files[0])[0], "displacement_m")).max() == 0.0  # at rest

    # The needle: one line cell per beam element, base to tip, with its loads per node.
    piece, points, cells = _piece(out / "snapshots" / f"needle_{steps:06d}.vtu")
    assert (points, cells) == (needle_nodes, needle_nodes - 1)
    assert set(_array(piece, "types")) == {3.0}
    segments = _array(piece, "connectivity").reshape(-1, 2)
    assert segments.tolist() == [[i, i + 1] for i in range(needle_nodes - 1)]
    tip_z_m = _array(piece, "position_m").reshape(-1, 3)[-1, 2]
    assert tip_z_m * 1e3 == pytest.approx(pl.read_parquet(out / "log.parquet")["tip_z_mm"][-1], abs=1e-6)
    force = _array(piece, "internal_force_n").reshape(-1, 3)
    moment = _array(piece, "internal_moment_n_m").reshape(-1, 3)
    assert force.shape == moment.shape == (needle_nodes, 3)
    assert np.abs(force).max() > 0.0  # the pushed needle is loaded by the tissue
    moved = _array(piece, "displacement_m").reshape(-1, 3)
    # Pushed 5 mm deep from above the surface: every node moved along +z by the base's travel or less.
    assert moved[0, 2] > 0.004 and np.abs(moved).max() < 0.02
    start = _piece(out / "snapshots" / "needle_000000.vtu")[0]
    assert np.abs(_array(start, "displacement_m")).max() == 0.0

    collection = ET.parse(out / "snapshots" / "snapshots.pvd").getroot()
    files = [d.get("file") for d in collection.iter("DataSet")]
    assert len(files) == 2 * len(expected)
    assert all((out / "snapshots" / str(f)).is_file() for f in files)


def test_snapshots_are_read_by_meshio(tmp_path: Path) -> None:
    meshio = pytest.importorskip("meshio")
    out = tmp_path / "snap"
    result = simulate(tmp_path, "--end-mm", "1", "0", "6", "--snapshots", "1000", "--out", str(out))
    assert result.exit_code == 0, result.output
    needle = meshio.read(out / "snapshots" / "needle_000000.vtu")
    assert [block.type for block in needle.cells] == ["line"]
    assert set(needle.point_data) == {"displacement_m", "internal_force_n", "internal_moment_n_m"}
    last = sorted((out / "snapshots").glob("needle_*.vtu"))[-1]
    assert last.name != "needle_000000.vtu"
    loaded = meshio.read(last)
    assert loaded.point_data["internal_force_n"].shape == (loaded.points.shape[0], 3)
    tissue = meshio.read(out / "snapshots" / "tissue_000000.vtu")
    assert [block.type for block in tissue.cells] == ["tetra"]
    assert tissue.point_data["displacement_m"].shape == tissue.points.shape


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--controller", "pid"], "--controller: 'pid' is not one of 'inverse', 'elm'"),
        (["--controller", "elm", "--model", "missing/model"], "--model: no model at 'missing/model'"),
        (["--end-mm", "0", "0", "200"], "--end-mm"),
        (["--end-mm", "80", "0", "50"], "--end-mm"),
        (["--end-mm", "0", "0", "0"], "zero-length"),
        (["--end-mm", "1", "2"], "'--end-mm' requires 3 arguments"),
        (["--end-mm", "1", "2", "z"], "--end-mm 'z': input should be a valid number"),
        (["--noise-mm", "-0.1"], "--noise-mm must be >= 0 mm, got -0.1"),
        (["--open-loop", "twist"], "--open-loop: 'twist' is not one of"),
        (["--open-loop", "push", "--depth-mm", "-3"], "--depth-mm must be in (0, 140] mm"),
        (["--scene", "no/such.toml"], "--scene: cannot read scene file 'no/such.toml'"),
        (["--snapshots", "-1"], "--snapshots must be an integer >= 0"),
        (["--bogus"], "no such option: --bogus"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_flag(tmp_path: Path, args: list[str], named: str) -> None:
    out = tmp_path / "bad"
    result = runner.invoke(app, ["simulate", "--scene", str(write_scene(tmp_path)), "--out", str(out), *args])
    assert result.exit_code == 2, result.output
    assert result.output.startswith("error: ") and result.output.count("\n") == 1, result.output
    assert named in result.output
    for internal in ("noise_mm", "end_mm", "depth_mm", "`path`", "Traceback", "Usage:"):
        assert internal not in result.output
    assert not out.exists()  # nothing is written for input that was refused


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--depth-mm", "5"], "--depth-mm does not apply without --open-loop"),
        (["--lateral-mm", "1"], "--lateral-mm does not apply without --open-loop"),
        (
            ["--open-loop", "push", "--trajectory", "curved"],
            "--trajectory does not apply to --open-loop push",
        ),
        (["--open-loop", "push", "--noise-mm", "0.1"], "--noise-mm does not apply to --open-loop push"),
        (["--open-loop", "push", "--end-mm", "1", "0", "9"], "--end-mm does not apply to --open-loop push"),
        (["--open-loop", "pivot", "--controller", "elm"], "--controller does not apply to --open-loop pivot"),
        (["--open-loop", "retract", "--axis", "y"], "--axis does not apply to --open-loop retract"),
        (["--open-loop", "push", "--lateral-mm", "1"], "--lateral-mm does not apply to --open-loop push"),
        (["--model", "m"], "--model does not apply to --controller inverse"),
        (["--allow-scene-mismatch"], "--allow-scene-mismatch does not apply to --controller inverse"),
        (["--amplitude-mm", "3"], "--amplitude-mm does not apply to --trajectory straight"),
        (["--axis", "y"], "--axis does not apply to --trajectory straight"),
        (["--seed", "3"], "--seed does not apply with --noise-mm 0"),
    ],
)
def test_options_that_do_not_apply_are_refused_naming_both_flags(
    tmp_path: Path, args: list[str], named: str
) -> None:
    out = tmp_path / "refused"
    result = simulate(tmp_path, *args, "--out", str(out))
    assert result.exit_code == 2, result.output
    assert result.output == f"error: {named}" + result.output.removeprefix(f"error: {named}")
    assert result.output.count("\n") == 1 and not out.exists()


def test_options_that_apply_are_accepted(tmp_path: Path) -> None:
    """The refusals above leave each mode its own options: a curved noisy run and a pivot."""
    curved = simulate(
        tmp_path,
        *("--trajectory", "curved", "--amplitude-mm", "1", "--axis", "y", "--end-mm", "0", "0", "6"),
        *("--noise-mm", "0.05", "--seed", "2", "--out", str(tmp_path / "curved")),
    )
    assert curved.exit_code == 0, curved.output
    pivot = simulate(
        tmp_path,
        *("--open-loop", "pivot", "--depth-mm", "3", "--lateral-mm", "0.5", "--axis", "y"),
        *("--out", str(tmp_path / "pivot")),
    )
    assert pivot.exit_code == 0, pivot.output


def test_a_file_that_is_not_a_model_is_refused_as_such(tmp_path: Path) -> None:
    other = tmp_path / "file.bin"
    other.write_bytes(b"not a model")
    result = simulate(tmp_path, "--controller", "elm", "--model", str(other), "--out", str(tmp_path / "r"))
    assert result.exit_code == 2, result.output
    assert f"error: --model: '{other}' is not a needlers model" in result.output
    assert "file.bin.npz" not in result.output


def _documented_columns() -> set[str]:
    text = (Path(__file__).parents[1] / "docs" / "outputs.md").read_text(encoding="utf-8")
    section = text.split("## `log.parquet`", 1)[1].split("\n## ", 1)[0]
    names: set[str] = set()
    for line in section.splitlines():
        cells = line.split("|")
        if len(cells) > 2 and cells[1].strip().startswith("`"):
            names.update(name.strip().strip("`") for name in cells[1].split(","))
    return names


def test_every_log_column_is_documented(tmp_path: Path) -> None:
    closed, opened = tmp_path / "closed", tmp_path / "open"
    assert simulate(tmp_path, "--end-mm", "0", "0", "5", "--out", str(closed)).exit_code == 0
    assert simulate(tmp_path, "--open-loop", "push", "--depth-mm", "2", "--out", str(opened)).exit_code == 0
    logged = set(pl.read_parquet(closed / "log.parquet").columns)
    logged |= set(pl.read_parquet(opened / "log.parquet").columns)
    documented = _documented_columns()
    assert logged - documented == set(), "columns of log.parquet missing from docs/outputs.md"
    assert documented - logged == set(), "docs/outputs.md documents columns no log has"


def test_a_failing_simulation_keeps_the_steps_made_so_far(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = Simulator.step_inverse
    calls = [0]

    def step_then_fail(self: Simulator, target_m: Any, ahead_m: Any = None) -> Any:
        calls[0] += 1
        if calls[0] > 25:
            raise DivergenceError("simulation diverged: step 25: element 3 inverted")
        return original(self, target_m, ahead_m)

    monkeypatch.setattr(Simulator, "step_inverse", step_then_fail)
    out = tmp_path / "failed"
    result = simulate(tmp_path, "--end-mm", *END_MM, "--out", str(out))
    assert result.exit_code == 1
    assert "diverged" in result.output and "log.parquet" in result.output
    assert pl.read_parquet(out / "log.parquet").height == 25
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"].startswith("DivergenceError") and summary["steps_completed"] == 25


def test_ctrl_c_leaves_the_steps_so_far_and_a_summary_marked_interrupted(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = Simulator.step_inverse
    calls = [0]

    def step_then_interrupt(self: Simulator, target_m: Any, ahead_m: Any = None) -> Any:
        calls[0] += 1
        if calls[0] > 12:
            raise KeyboardInterrupt
        return original(self, target_m, ahead_m)

    monkeypatch.setattr(Simulator, "step_inverse", step_then_interrupt)
    out = tmp_path / "interrupted"
    result = simulate(tmp_path, "--end-mm", *END_MM, "--out", str(out))
    assert result.exit_code == 130 and "interrupted (Ctrl-C)" in result.output
    assert "Traceback" not in result.output
    assert pl.read_parquet(out / "log.parquet").height == 12
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["steps_completed"] == 12
    assert (out / "scene.toml").is_file()
