"""User paths: the spline (analytic checks), reading files, the scene's checks with their messages, and the
path as one more trajectory kind (closed loop, ``needlers simulate --path``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.errors import InvalidParameterError
from needlers.paths import PathLimits, check_path, path, read_path, read_paths
from needlers.rollout import run_insertion
from needlers.splines import NaturalCubicSpline
from needlers.trajectories import Trajectory, curved, straight
from small_case import SMALL_SCENE, write_scene

runner = CliRunner()


def foam_scene(size_m: tuple[float, float, float]) -> str:
    """The small scene with another foam block (its trajectory grid, 20 mm deep, fits inside)."""
    return SMALL_SCENE.replace("[tissue]\n", f"[tissue]\nsize_m = {list(size_m)}\n")


# A bend 12 mm deep (points in mm): a 0.1 mm sine in x and a drift in y, its curvature (about 7 1/m) within
# the default 1 mm needle's 10 1/m.
_Z_MM = np.linspace(0.0, 12.0, 5)
S_BEND_MM = np.column_stack([0.1 * np.sin(np.pi * _Z_MM / 12.0), 0.03 * (_Z_MM / 12.0) ** 2, _Z_MM])


def arc_points_m(radius_m: float, angle_rad: float, count: int) -> np.ndarray:
    """``count`` points on a circle of ``radius_m`` in the x-z plane, from the origin heading along +z."""
    theta = np.linspace(0.0, angle_rad, count)
    return np.column_stack([radius_m * (1.0 - np.cos(theta)), np.zeros(count), radius_m * np.sin(theta)])


def write_csv(file: Path, points_mm: np.ndarray, names: tuple[str, str, str] = ("x", "y", "z")) -> Path:
    pl.DataFrame({name: points_mm[:, i] for i, name in enumerate(names)}).write_csv(file)
    return file


def test_the_spline_passes_through_its_points() -> None:
    trajectory = path(S_BEND_MM / 1e3)
    at_points = trajectory.points(trajectory.point_arc_lengths_m)
    np.testing.assert_allclose(at_points, S_BEND_MM / 1e3, atol=1e-15)
    assert trajectory.start_m == (0.0, 0.0, 0.0) and trajectory.end_m == tuple(S_BEND_MM[-1] / 1e3)


def test_the_spline_of_collinear_points_is_their_segment() -> None:
    # Unevenly spaced points on one line: the natural spline has no reason to bend.
    points = np.outer([0.0, 0.1, 0.15, 0.6, 1.0], [0.01, -0.02, 0.1])
    trajectory = path(points)
    assert trajectory.length_m == pytest.approx(np.linalg.norm(points[-1]), rel=1e-12)
    s = np.linspace(0.0, trajectory.length_m, 101)
    np.testing.assert_allclose(
        trajectory.points(s), np.outer(s / trajectory.length_m, points[-1]), atol=1e-15
    )
    np.testing.assert_allclose(trajectory.curvatures(s), 0.0, atol=1e-9)


def test_positions_are_parameterised_by_arc_length() -> None:
    trajectory = path(S_BEND_MM / 1e3)
    s = np.linspace(0.0, trajectory.length_m, 20001)
    points = trajectory.points(s)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    # Unit speed: each chord of a fine sampling is as long as its arc-length step (to the 1e-5 ripple of
    # the tabulated parameter, linear between its samples 12 um apart), and they add up to the length.
    np.testing.assert_allclose(steps / np.diff(s), 1.0, atol=3e-5)
    assert steps.sum() == pytest.approx(trajectory.length_m, rel=1e-8)
    # The arc length of every point against Gauss-Legendre quadrature of the spline's speed, per segment.
    spline = NaturalCubicSpline(S_BEND_MM / 1e3)
    nodes, weights = np.polynomial.legendre.leggauss(20)
    segments = []
    for left, right in zip(spline.knots[:-1], spline.knots[1:], strict=True):
        u = 0.5 * (right - left) * nodes + 0.5 * (right + left)
        speed = np.linalg.norm(spline.evaluate(u, 1), axis=1)
        segments.append(0.5 * (right - left) * float(weights @ speed))
    expected = np.concatenate(([0.0], np.cumsum(segments)))
    np.testing.assert_allclose(trajectory.point_arc_lengths_m, expected, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(trajectory.directions(s), axis=1), 1.0, atol=1e-12)


def test_the_spline_through_circle_points_has_the_circles_curvature() -> None:
    radius_m = 0.2
    trajectory = path(arc_points_m(radius_m, 0.6, 41))
    assert trajectory.length_m == pytest.approx(radius_m * 0.6, rel=1e-5)
    s = np.linspace(0.25, 0.75, 51) * trajectory.length_m
    np.testing.assert_allclose(trajectory.curvatures(s), 1.0 / radius_m, rtol=2e-3)
    # Natural ends: the path leaves the entry point and reaches its end without bending.
    np.testing.assert_allclose(trajectory.curvatures([0.0, trajectory.length_m]), 0.0, atol=1e-9)


def test_the_curved_kinds_curvature_is_the_sines() -> None:
    amplitude, depth = 0.01, 0.11
    trajectory = curved((0.0, 0.0, depth), amplitude_m=amplitude, axis="x")
    middle = trajectory.curvatures([0.5 * trajectory.length_m])[0]
    assert middle == pytest.approx(amplitude * (math.pi / depth) ** 2, rel=1e-6)
    assert straight((0.0, 0.0, depth)).curvatures([0.05])[0] == 0.0


def test_two_points_make_the_straight_trajectory() -> None:
    line, segment = straight((0.002, 0.001, 0.015)), path([[0, 0, 0], [0.002, 0.001, 0.015]])
    s = np.linspace(0.0, line.length_m, 33)
    assert segment.length_m == pytest.approx(line.length_m, rel=1e-15)
    np.testing.assert_allclose(segment.points(s), line.points(s), atol=1e-18)


def test_a_path_round_trips_through_its_description() -> None:
    trajectory = path(S_BEND_MM / 1e3, trajectory_id=4)
    data = json.loads(json.dumps(trajectory.to_dict()))
    assert data["kind"] == "path" and len(data["points_m"]) == len(S_BEND_MM)
    assert Trajectory.from_dict(data) == trajectory


def test_csv_and_parquet_files_give_the_same_path(tmp_path: Path) -> None:
    from_csv = read_path(write_csv(tmp_path / "p.csv", S_BEND_MM), scene_toml=SMALL_SCENE)
    frame = pl.DataFrame({f"{a}_mm": S_BEND_MM[:, i] for i, a in enumerate("xyz")})
    frame.write_parquet(tmp_path / "p.parquet")
    from_parquet = read_path(tmp_path / "p.parquet", scene_toml=SMALL_SCENE)
    assert from_csv == from_parquet == path(S_BEND_MM / 1e3)


def test_a_folder_is_a_path_set_in_file_name_order(tmp_path: Path) -> None:
    write_csv(tmp_path / "b.csv", S_BEND_MM)
    write_csv(tmp_path / "a.csv", S_BEND_MM * [1.0, -1.0, 1.0])
    (tmp_path / "notes.txt").write_text("not a path")
    paths = read_paths(tmp_path, scene_toml=SMALL_SCENE)
    assert [p.trajectory_id for p in paths] == [0, 1]
    assert paths[0].end_m[1] < 0.0 < paths[1].end_m[1]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(
        InvalidParameterError, match=r"`paths` folder .* holds no \.csv or \.parquet path files"
    ):
        read_paths(empty, scene_toml=SMALL_SCENE)


def test_limits_come_from_the_scene() -> None:
    default = PathLimits.from_scene(None)
    assert (default.half_width_x_m, default.half_width_y_m, default.depth_m) == pytest.approx(
        (0.05, 0.05, 0.14)
    )
    assert default.max_curvature_1_m == pytest.approx(10.0)
    thin = PathLimits.from_scene("[needle]\nradius_m = 0.0005\n")
    assert thin.max_curvature_1_m == pytest.approx(20.0)
    small = PathLimits.from_scene(foam_scene((0.02, 0.03, 0.04)))
    assert (small.half_width_x_m, small.half_width_y_m, small.depth_m) == pytest.approx((0.01, 0.015, 0.04))


def test_bad_files_are_refused_naming_the_file_and_what_was_expected(tmp_path: Path) -> None:
    cases = {
        "columns": (
            write_csv(tmp_path / "c.csv", S_BEND_MM, ("a", "b", "c")),
            r"must have columns x, y, z or x_mm, y_mm, z_mm \(mm\), got \['a', 'b', 'c'\]",
        ),
        "suffix": (
            tmp_path / "p.txt",
            r"must be a \.csv or \.parquet file of x, y, z in mm, got suffix '\.txt'",
        ),
        "missing": (tmp_path / "absent.csv", "does not exist"),
        "entry": (
            write_csv(tmp_path / "e.csv", S_BEND_MM + np.array([0.0, 0.0, 2.0])),
            r"must start at the entry point \(0, 0, 0\) mm.*got a first point at \(0\.0, 0\.0, 2\.0\) mm",
        ),
        "repeated": (write_csv(tmp_path / "r.csv", S_BEND_MM[[0, 1, 1, 2]]), "points 1 and 2 coincide"),
    }
    (tmp_path / "t.csv").write_text("x,y,z\n0,0,0\n1,a,2\n")
    cases["text"] = (tmp_path / "t.csv", r"columns \['x', 'y', 'z'\] must be numbers \(mm\)")
    # A boolean column would cast to 0/1 mm.
    pl.DataFrame({"x": [False, True], "y": [0.0, 1.0], "z": [0.0, 2.0]}).write_parquet(tmp_path / "b.parquet")
    cases["boolean"] = (tmp_path / "b.parquet", r"columns \['x', 'y', 'z'\] must be numbers \(mm\).*Boolean")
    for name, (file, message) in cases.items():
        with pytest.raises(InvalidParameterError, match=message) as error:
            read_path(file, scene_toml=SMALL_SCENE)
        assert str(file) in str(error.value), name


def test_paths_that_do_not_fit_the_scene_are_refused_with_the_bound() -> None:
    narrow = PathLimits.from_scene(foam_scene((0.02, 0.02, 0.05)))
    wide = path(np.array([[0.0, 0.0, 0.0], [6.0, 0.0, 20.0], [12.0, 0.0, 40.0]]) / 1e3)
    with pytest.raises(
        InvalidParameterError,
        match=r"`path` leaves the foam at s = .* x in \[-10, 10\] mm, y in \[-10, 10\] mm, "
        r"z in \[0, 50\] mm \(\[tissue\] size_m\)",
    ):
        check_path(wide, narrow)
    check_path(wide, PathLimits.from_scene(None))  # the default 100 mm foam holds it

    rising = path(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 10.0], [8.0, 0.0, 9.0]]) / 1e3)
    with pytest.raises(InvalidParameterError, match=r"must go deeper all along .* stops increasing at s ="):
        check_path(rising, PathLimits.from_scene(None))

    # A 70 mm radius arc from the entry (the natural end raises its curvature to 18 1/m near the entry):
    # within the 0.5 mm needle's 20 1/m, beyond the 1 mm needle's 10 1/m.
    tight = path(arc_points_m(0.07, 0.8, 25))
    with pytest.raises(
        InvalidParameterError,
        match=r"bends too sharply for the needle: curvature 1\d\.\d 1/m .* expected at most 10 1/m "
        r"\(radius >= 100\.0 mm\), max_bending_strain 0\.01 / needle radius 1 mm",
    ):
        check_path(tight, PathLimits.from_scene(None))
    check_path(tight, PathLimits.from_scene("[needle]\nradius_m = 0.0005\n"))
    check_path(tight, PathLimits.from_scene(None, max_bending_strain=0.02))
    with pytest.raises(InvalidParameterError, match=r"`max_bending_strain` must be in \(0, 1\)"):
        PathLimits.from_scene(None, max_bending_strain=0.0)


def test_a_two_point_path_runs_as_its_straight_line() -> None:
    line = run_insertion(straight((0.002, 0.001, 0.012)), scene_toml=SMALL_SCENE)
    segment = run_insertion(path([[0, 0, 0], [0.002, 0.001, 0.012]]), scene_toml=SMALL_SCENE)
    assert segment["trajectory_kind"].unique().to_list() == ["path"]
    assert segment.height == line.height
    for column in ("tip_x_mm", "tip_y_mm", "tip_z_mm", "command_x_mm", "target_z_mm"):
        np.testing.assert_allclose(segment[column].to_numpy(), line[column].to_numpy(), atol=1e-9)


def test_run_insertion_checks_a_path_against_its_scene() -> None:
    deep = path([[0.0, 0.0, 0.0], [0.0, 0.0, 0.05]])
    with pytest.raises(InvalidParameterError, match=r"leaves the foam .* z in \[0, 30\] mm"):
        run_insertion(deep, scene_toml=foam_scene((0.1, 0.1, 0.03)))


def test_simulate_cli_runs_a_path_file(tmp_path: Path) -> None:
    file = write_csv(tmp_path / "bend.csv", S_BEND_MM)
    out = tmp_path / "run"
    scene = str(write_scene(tmp_path))
    result = runner.invoke(app, ["simulate", "--scene", scene, "--path", str(file), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "inverse controller, path trajectory" in result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trajectory"]["kind"] == "path"
    assert Trajectory.from_dict(summary["trajectory"]) == path(S_BEND_MM / 1e3)
    assert 0.0 < summary["tip_rmse_um"] < 1000.0
    log = pl.read_parquet(out / "log.parquet")
    assert log["target_z_mm"][-1] == pytest.approx(12.0)

    for extra in (["--trajectory", "curved"], ["--end-mm", "1", "0", "9"], ["--axis", "y"]):
        both = runner.invoke(app, ["simulate", "--scene", scene, "--path", str(file), *extra])
        assert both.exit_code == 2, both.output
        assert both.output.startswith(f"error: {extra[0]} does not apply with --path"), both.output
    scripted = runner.invoke(app, ["simulate", "--scene", scene, "--open-loop", "push", "--path", str(file)])
    assert scripted.exit_code == 2
    assert scripted.output.startswith("error: --path does not apply to --open-loop push"), scripted.output
    outside = write_csv(
        tmp_path / "wide.csv", np.array([[0.0, 0.0, 0.0], [30.0, 0.0, 6.0], [60.0, 0.0, 12.0]])
    )
    refused = runner.invoke(
        app, ["simulate", "--scene", scene, "--path", str(outside), "--out", str(tmp_path / "x")]
    )
    assert refused.exit_code == 2 and "leaves the foam" in refused.output and "wide.csv" in refused.output
    assert refused.output.startswith("error: --path file"), refused.output
    assert not (tmp_path / "x").exists()
