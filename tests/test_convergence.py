"""``needlers convergence``: a quick study on a small scene, the refinement rule, extrapolation, bad input."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner, Result

from needlers.cli import app
from needlers.convergence import OUTPUT_FILES, CaseSet, extrapolate, parse_levels, refined_scene
from needlers.convergence.sampling import probe_points_m, sampled_displacements_m
from needlers.errors import InvalidParameterError
from needlers.simulation import Simulator
from needlers.tissue import box_mesh

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

runner = CliRunner()
# Coarse enough that a quick level takes about a second; at 6x6x8 and 8x8x12 the quick pivot's tip
# deflection and lateral force sum agree within a few per cent.
SCENE = "[tissue]\ncells = [6, 6, 8]\n"
LEVELS = "1,1.34"


def convergence(tmp_path: Path, *args: str) -> Result:
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE, encoding="utf-8")
    return runner.invoke(app, ["convergence", "--scene", str(scene), *args])


def test_quick_study_writes_well_formed_outputs_that_agree_between_levels(tmp_path: Path) -> None:
    out = tmp_path / "study"
    result = convergence(tmp_path, "--quick", "--levels", LEVELS, "--out", str(out))
    assert result.exit_code == 0, result.output
    for name in OUTPUT_FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / "convergence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    frame = pl.read_parquet(out / "convergence.parquet")
    quantities = CaseSet.quick().quantities()
    assert frame.height == 2 * len(quantities)
    assert sorted(set(frame["factor"])) == [1.0, 1.34]
    assert set(frame["quantity"]) == {q.key for q in quantities}
    assert set(frame["mesh"]) == {"6x6x8 cells", "8x8x10 cells"}
    assert set(frame["curve_status"]) <= {"completed"} | {s for s in frame["curve_status"] if "fallback" in s}
    assert frame.filter(pl.col("factor") == 1.34)["relative_to_finest"].abs().max() == 0.0

    def values(key: str) -> list[float]:
        return frame.filter(pl.col("quantity") == key).sort("factor")["value"].to_list()

    for key in ("pivot_tip_x_um", "pivot_lateral_force_sum_n"):
        coarse, fine = values(key)
        assert math.isfinite(coarse) and fine != 0.0
        assert abs(coarse - fine) <= 0.10 * abs(fine), (key, coarse, fine)
    # The pivot moves the base +x about the entry point: the tip swings to -x.
    assert all(v < 0.0 for v in values("pivot_tip_x_um"))

    table = (out / "table.md").read_text(encoding="utf-8")
    assert table.startswith("# Mesh convergence: scene")
    for q in quantities:
        assert f"| {q.name} | {q.unit} |" in table
    assert "| x1 | 6x6x8 cells |" in table and "curve: completion" in table
    assert "wall time" in result.output


def test_refinement_scales_even_cell_counts_graded_spacings_and_the_coupling_points() -> None:
    cells = tomllib.loads(refined_scene("[tissue]\ncells = [8, 8, 12]\n", 1.5))["tissue"]["cells"]
    assert cells == [12, 12, 18]
    cells = tomllib.loads(refined_scene("[tissue]\ncells = [10, 10, 14]\n", 1.5))["tissue"]["cells"]
    assert cells == [16, 16, 22]  # 15 and 21 round up to the even counts
    graded = "[tissue.grading]\nenabled = true\nfine_spacing_m = 0.008\ncoarse_spacing_m = 0.02\n"
    grading = tomllib.loads(refined_scene(graded, 2.0))["tissue"]["grading"]
    assert grading["fine_spacing_m"] == pytest.approx(0.004)
    assert grading["coarse_spacing_m"] == pytest.approx(0.01)
    # The coupling points refine with the mesh: the spacing stays the same fraction of an element.
    spaced = "[interaction]\ncoupling_spacing_m = 0.003\n"
    interaction = tomllib.loads(refined_scene(spaced, 1.5))["interaction"]
    assert interaction["coupling_spacing_m"] == pytest.approx(0.002)
    # The refined scene is complete and equals the scene itself at factor 1.
    assert Simulator(refined_scene(None, 1.0)).scene_toml == Simulator().scene_toml


def test_richardson_recovers_a_known_order_and_falls_back_on_a_non_monotone_sequence() -> None:
    sizes = [4.0, 2.0, 1.0]
    exact = extrapolate(sizes, [3.0 + 0.5 * h**2 for h in sizes])
    assert exact.order == pytest.approx(2.0, abs=1e-6)
    assert exact.value == pytest.approx(3.0, abs=1e-9)
    uneven = [5.0, 3.1, 2.3]
    assert extrapolate(uneven, [1.0 - 0.2 * h for h in uneven]).value == pytest.approx(1.0, abs=1e-9)
    wobbly = extrapolate(sizes, [1.0, 1.2, 1.1])
    assert wobbly.order is None and wobbly.value == 1.1 and wobbly.note == "not monotone"
    assert extrapolate(sizes[:2], [1.0, 1.1]).value == 1.1


@pytest.mark.parametrize(
    ("levels", "expected"),
    [
        ("0", "finite numbers > 0"),
        ("abc", "'abc' is not a number"),
        ("1,-2", "finite numbers > 0"),
        ("1", "at least two distinct"),
        ("1,1.05", "give the same mesh"),
    ],
)
def test_bad_levels_exit_2_naming_the_flag(tmp_path: Path, levels: str, expected: str) -> None:
    out = tmp_path / "bad"
    result = convergence(tmp_path, "--quick", "--levels", levels, "--out", str(out))
    output = result.output
    assert result.exit_code == 2, output
    assert "error: --levels" in output and expected in output
    assert "Traceback" not in output
    assert not out.exists()  # nothing is written for input that was refused


@pytest.mark.parametrize(
    ("scene", "levels", "reason"),
    [
        # A 2 mm needle needs elements of at least 2 / 0.197 = 10.2 mm: 12x12x16 cells are 8.4 mm.
        (SCENE + "[needle]\nradius_m = 0.002\n", "1,2", "needle.radius_m"),
        # 60x60x80 cells are 300 000 nodes.
        (SCENE, "1,10", "at most 200000 nodes"),
    ],
)
def test_a_level_the_scene_refuses_exits_2_before_anything_runs(
    tmp_path: Path, scene: str, levels: str, reason: str
) -> None:
    path = tmp_path / "refusing.toml"
    path.write_text(scene, encoding="utf-8")
    out = tmp_path / "bad"
    result = runner.invoke(
        app, ["convergence", "--scene", str(path), "--quick", "--levels", levels, "--out", str(out)]
    )
    assert result.exit_code == 2, result.output
    factor = levels.split(",")[-1]
    assert f"--levels: factor {factor} gives a mesh the scene refuses" in result.output
    assert reason in result.output and "Traceback" not in result.output
    assert not out.exists()


def test_parse_levels_sorts_and_drops_duplicates() -> None:
    assert parse_levels("2, 1,1.5,2") == (1.0, 1.5, 2.0)
    with pytest.raises(InvalidParameterError, match="`levels`"):
        parse_levels("1,nan")


def test_sampled_displacements_interpolate_a_linear_field_exactly_and_refuse_points_outside() -> None:
    mesh = box_mesh(size_m=(0.1, 0.1, 0.14), cells=(4, 4, 6))
    rest = mesh.nodes
    gradient = np.array([[0.01, -0.02, 0.003], [0.0, 0.004, 0.01], [-0.005, 0.0, 0.02]])
    current = rest + rest @ gradient.T
    points = probe_points_m(rest)
    assert points.shape == (6 * 14, 3)  # six offsets at 5, 15, ..., 135 mm
    sampled = sampled_displacements_m(rest, current, mesh.tets, points)
    np.testing.assert_allclose(sampled, points @ gradient.T, atol=1e-15)
    with pytest.raises(ValueError, match="outside the mesh"):
        sampled_displacements_m(rest, current, mesh.tets, np.array([[0.0, 0.0, 0.2]]))
    # A block narrower than the probes' offsets keeps only the points inside it.
    narrow = box_mesh(size_m=(0.03, 0.03, 0.02), cells=(2, 2, 2)).nodes
    assert probe_points_m(narrow).shape == (8, 3)  # x = +-10 mm and y = +-10 mm at 5 and 15 mm
