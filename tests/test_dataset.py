"""Dataset machinery with a small deterministic stand-in for the simulator (fast, no physics).

The runners below are module-level functions so that spawned worker processes can unpickle them.
"""

from __future__ import annotations

import importlib
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import polars as pl
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.dataset import COLUMNS, info, load_manifest, read_dataset, split_rows, validate
from needlers.dataset.lock import writer_lock
from needlers.dataset.schema import polars_schema
from needlers.errors import DatasetError, InvalidParameterError, SolverError
from needlers.generation import GenerateSummary, generate, trajectory_seed
from needlers.trajectories import Trajectory, training_grid

generate_module = importlib.import_module("needlers.generation")
DEFAULT_SCENE = (
    Path(__file__).resolve().parents[1] / "rust" / "needlers-core" / "src" / "scene" / "default_scene.toml"
).read_text(encoding="utf-8")
SPEED_M_S = 0.0116
DT_S = 0.01
FAILING_ID = 1


def fake_runner(trajectory: Trajectory, *, scene_toml: str | None, noise_m: float, seed: int) -> pl.DataFrame:
    """Rows with the dataset schema: a tip lagging 10 % behind the noisy target, one row per step."""
    rng = np.random.default_rng(seed)
    steps = int(np.ceil(trajectory.length_m / (SPEED_M_S * DT_S))) + 2
    time_s = np.arange(steps) * DT_S
    target = trajectory.points(SPEED_M_S * time_s)
    noise = rng.uniform(-noise_m, noise_m, size=(steps, 3))
    tip = 0.9 * target
    effector = tip - np.array([0.0, 0.0, 0.05])
    error = target + noise - tip
    command = np.clip(error, -2e-4, 2e-4)
    columns: dict[str, Any] = {
        "trajectory_id": pl.Series([trajectory.trajectory_id] * steps, dtype=pl.Int32),
        "trajectory_kind": [trajectory.kind] * steps,
        "step": pl.Series(np.arange(steps), dtype=pl.Int32),
        "time_s": time_s,
    }
    for prefix, values in (
        ("effector", effector),
        ("error", error),
        ("command", command),
        ("target", target),
        ("noise", noise),
        ("tip", tip),
    ):
        for axis, column in zip("xyz", values.T, strict=True):
            columns[f"{prefix}_{axis}_mm"] = column * 1e3
    columns["punctured"] = tip[:, 2] > 0.0
    columns["command_time_s"] = np.full(steps, 1e-4)
    columns["command_status"] = ["solved"] * steps
    return pl.DataFrame(columns)


def failing_runner(
    trajectory: Trajectory, *, scene_toml: str | None, noise_m: float, seed: int
) -> pl.DataFrame:
    if trajectory.trajectory_id == FAILING_ID:
        raise SolverError("constraint solve failed at step 3")
    return fake_runner(trajectory, scene_toml=scene_toml, noise_m=noise_m, seed=seed)


def wrong_schema_runner(
    trajectory: Trajectory, *, scene_toml: str | None, noise_m: float, seed: int
) -> pl.DataFrame:
    return fake_runner(trajectory, scene_toml=scene_toml, noise_m=noise_m, seed=seed).drop("noise_z_mm")


def small_set() -> list[Trajectory]:
    """Four short insertions (5 mm deep, about 45 steps each)."""
    return training_grid(depth_m=0.005, counts=(2, 2))


@pytest.fixture(autouse=True)
def _scene_without_simulator(monkeypatch: pytest.MonkeyPatch) -> None:
    # The resolved scene is the defaults or, in these tests, a complete user file; no simulator is built.
    monkeypatch.setattr(
        generate_module, "resolve_scene_toml", lambda text: DEFAULT_SCENE if text is None else text
    )


def make(folder: Path, **kwargs: Any) -> GenerateSummary:
    settings: dict[str, Any] = {
        "trajectories": small_set(),
        "runner": fake_runner,
        "workers": 1,
    }
    settings.update(kwargs)
    return generate(folder, **settings)


def test_progress_is_reported_through_the_callback_and_kept_shards_count_as_done(tmp_path: Path) -> None:
    calls: list[tuple[int, int, int]] = []
    summary = make(tmp_path / "d", on_progress=lambda *report: calls.append(report))
    # Once before the first trajectory, then once per trajectory, with the rows written so far.
    assert calls[0] == (0, 4, 0) and [done for done, _, _ in calls] == [0, 1, 2, 3, 4]
    assert calls[-1] == (4, 4, summary.rows) and all(total == 4 for _, total, _ in calls)
    assert [rows for _, _, rows in calls] == sorted(rows for _, _, rows in calls)
    calls.clear()
    make(tmp_path / "d", on_progress=lambda *report: calls.append(report))
    assert calls == [(4, 4, 0)]  # everything kept, nothing simulated
    with pytest.raises(InvalidParameterError, match="on_progress"):
        make(tmp_path / "e", on_progress="bar")


def shard_state(folder: Path) -> dict[str, tuple[int, str]]:
    manifest = load_manifest(folder)
    return {s["file"]: ((folder / s["file"]).stat().st_mtime_ns, s["sha256"]) for s in manifest["shards"]}


def test_rows_read_back_with_polars_and_pandas_with_the_documented_schema(tmp_path: Path) -> None:
    summary = make(tmp_path / "d")
    assert (
        summary.trajectories == 4 and summary.generated == 4 and summary.reused == 0 and not summary.failures
    )
    df = read_dataset(tmp_path / "d")
    assert df.schema == polars_schema()
    assert df.height == summary.rows > 4 * 40
    assert df.select(["trajectory_id", "step"]).equals(
        df.select(["trajectory_id", "step"]).sort(["trajectory_id", "step"])
    )
    scanned = pl.scan_parquet(tmp_path / "d" / "*.parquet").collect().sort(["trajectory_id", "step"])
    assert scanned.equals(df)
    frame = pd.read_parquet(tmp_path / "d")
    assert list(frame.columns) == [c.name for c in COLUMNS]
    assert len(frame) == df.height
    assert frame["trajectory_id"].dtype == np.int32 and frame["step"].dtype == np.int32
    assert frame["punctured"].dtype == np.bool_ and frame["error_x_mm"].dtype == np.float64
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == [
        ".needlers-lock",
        "_manifest.json",
        *(f"shard-{i:05d}.parquet" for i in range(4)),
    ]  # nothing else but hidden files, so Parquet readers of the folder see only shards


def test_manifest_records_configuration_columns_and_checksums(tmp_path: Path) -> None:
    make(tmp_path / "d", noise_m=0.0005, seed=3)
    manifest = load_manifest(tmp_path / "d")
    config = manifest["configuration"]
    assert config["scene_toml"] == DEFAULT_SCENE and config["seed"] == 3 and config["noise_m"] == 0.0005
    assert [Trajectory.from_dict(t) for t in config["trajectories"]] == small_set()
    assert [c["name"] for c in manifest["columns"]] == [c.name for c in COLUMNS]
    assert manifest["columns"][4] == {
        "name": "effector_x_mm",
        "dtype": "Float64",
        "unit": "mm",
        "meaning": "robot base (effector) position before the command (x)",
    }
    assert [s["trajectory_id"] for s in manifest["shards"]] == [0, 1, 2, 3]
    assert all(len(s["sha256"]) == 64 and s["rows"] > 0 for s in manifest["shards"])
    assert manifest["failures"] == []


def test_same_seed_gives_identical_rows_and_another_seed_different_noise(tmp_path: Path) -> None:
    a = read_dataset(make(tmp_path / "a", seed=5).folder)
    b = read_dataset(make(tmp_path / "b", seed=5).folder)
    c = read_dataset(make(tmp_path / "c", seed=6).folder)
    assert a.equals(b)
    assert not a["noise_x_mm"].equals(c["noise_x_mm"])
    assert a.drop([col for col in a.columns if col.startswith(("noise", "error", "command_"))]).equals(
        c.drop([col for col in c.columns if col.startswith(("noise", "error", "command_"))])
    )
    assert float(a["noise_x_mm"].abs().max()) <= 0.25  # default half-width 0.25 mm


def test_trajectory_seeds_are_deterministic_and_distinct() -> None:
    seeds = [trajectory_seed(0, i) for i in range(100)]
    assert seeds == [trajectory_seed(0, i) for i in range(100)]
    assert len(set(seeds)) == 100
    assert trajectory_seed(1, 0) != trajectory_seed(0, 0)


def test_one_and_two_workers_give_identical_shards(tmp_path: Path) -> None:
    inline = make(tmp_path / "one", workers=1)
    pooled = make(tmp_path / "two", workers=2)
    assert read_dataset(inline.folder).equals(read_dataset(pooled.folder))
    assert load_manifest(inline.folder)["shards"] == load_manifest(pooled.folder)["shards"]


def test_resume_redoes_deleted_and_truncated_shards_and_keeps_the_others(tmp_path: Path) -> None:
    folder = tmp_path / "d"
    make(folder)
    before = shard_state(folder)
    (folder / "shard-00001.parquet").unlink()
    damaged = folder / "shard-00002.parquet"
    damaged.write_bytes(damaged.read_bytes()[:100])
    (folder / ".shard-00003.parquet.123.tmp").write_bytes(b"partial")
    summary = make(folder)
    assert summary.reused == 2 and summary.generated == 2 and not summary.failures
    after = shard_state(folder)
    assert after == {
        **before,
        "shard-00001.parquet": after["shard-00001.parquet"],
        "shard-00002.parquet": after["shard-00002.parquet"],
    }
    assert after["shard-00000.parquet"] == before["shard-00000.parquet"]  # untouched: same mtime and checksum
    assert after["shard-00003.parquet"] == before["shard-00003.parquet"]
    for name in ("shard-00001.parquet", "shard-00002.parquet"):
        assert after[name][1] == before[name][1]  # redone deterministically
    assert validate(folder) == []
    assert read_dataset(folder).height == summary.rows


def test_rerun_of_a_complete_folder_simulates_nothing(tmp_path: Path) -> None:
    make(tmp_path / "d")
    before = shard_state(tmp_path / "d")
    summary = make(tmp_path / "d")
    assert summary.generated == 0 and summary.reused == 4
    assert shard_state(tmp_path / "d") == before


def test_a_failing_trajectory_is_recorded_and_the_others_finish(tmp_path: Path) -> None:
    summary = make(tmp_path / "d", runner=failing_runner, workers=2)
    assert [i for i, _ in summary.failures] == [FAILING_ID]
    assert "SolverError: constraint solve failed at step 3" in summary.failures[0][1]
    manifest = load_manifest(tmp_path / "d")
    assert manifest["failures"] == [
        {"trajectory_id": 1, "error": "SolverError: constraint solve failed at step 3"}
    ]
    assert [s["trajectory_id"] for s in manifest["shards"]] == [0, 2, 3]
    assert sorted(read_dataset(tmp_path / "d")["trajectory_id"].unique().to_list()) == [0, 2, 3]
    assert any("trajectory 1 failed" in p for p in validate(tmp_path / "d"))
    # A rerun retries the failure; with a working runner the dataset completes.
    summary = make(tmp_path / "d")
    assert summary.generated == 1 and summary.reused == 3 and not summary.failures
    assert validate(tmp_path / "d") == []


def test_rows_with_a_wrong_schema_are_a_recorded_failure(tmp_path: Path) -> None:
    summary = make(tmp_path / "d", runner=wrong_schema_runner)
    assert len(summary.failures) == 4
    assert all("noise_z_mm" in error for _, error in summary.failures)
    assert not list((tmp_path / "d").glob("*.parquet"))


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"seed": 1}, "seed"),
        ({"noise_m": 0.0001}, "noise_m"),
        ({"scene_toml": DEFAULT_SCENE.replace("young_pa = 10000.0", "young_pa = 40000.0")}, "scene"),
        ({"trajectories": small_set()[:3]}, "trajectories"),
    ],
)
def test_a_different_configuration_is_refused_unless_overwrite(
    tmp_path: Path, change: dict[str, Any], named: str
) -> None:
    make(tmp_path / "d")
    with pytest.raises(DatasetError, match=rf"different configuration \({named} differ.*overwrite=True"):
        make(tmp_path / "d", **change)
    summary = make(tmp_path / "d", overwrite=True, **change)
    assert summary.generated == len(change.get("trajectories", small_set()))
    assert validate(tmp_path / "d") == []


def test_a_non_empty_folder_without_manifest_is_refused(tmp_path: Path) -> None:
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "notes.txt").write_text("mine")
    with pytest.raises(DatasetError, match=r"not empty and has no _manifest\.json"):
        make(tmp_path / "d")


def test_default_trajectories_come_from_the_scene(tmp_path: Path) -> None:
    assert len(generate_module.default_trajectories(DEFAULT_SCENE)) == 105
    scene = DEFAULT_SCENE.replace("grid_counts = [15, 7]", "grid_counts = [2, 3]").replace(
        "depth_m = 0.11", "depth_m = 0.004"
    )
    summary = make(tmp_path / "d", trajectories=None, scene_toml=scene)
    assert summary.trajectories == 6
    ends = [
        Trajectory.from_dict(t).end_m for t in load_manifest(tmp_path / "d")["configuration"]["trajectories"]
    ]
    assert ends[0] == pytest.approx((-0.021, -0.009, 0.004)) and ends[-1] == pytest.approx(
        (0.021, 0.009, 0.004)
    )


def test_bare_names_go_under_datasets(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    summary = make("tiny")  # type: ignore[arg-type]
    assert summary.folder == Path("datasets") / "tiny"
    assert (tmp_path / "datasets" / "tiny" / "_manifest.json").is_file()


@pytest.mark.parametrize("name", ["../../x", "/tmp/x", "", ".", "..", ".hidden", "a/b"])
def test_a_name_cannot_leave_datasets(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InvalidParameterError, match=r"`name` .* is not a dataset name"):
        make(name)  # type: ignore[arg-type]
    assert list(tmp_path.iterdir()) == []
    result = CliRunner().invoke(app, ["generate", name])
    assert result.exit_code == 2 and "is not a dataset name" in result.output, result.output


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"noise_m": -1e-4}, r"`noise_m` must be finite and >= 0, got -0\.0001"),
        ({"seed": -2}, r"`seed` must be an integer >= 0, got -2"),
        ({"workers": 0}, r"`workers` must be an integer >= 1, got 0"),
        ({"trajectories": []}, r"at least one trajectory"),
        ({"trajectories": [*small_set(), small_set()[0]]}, r"distinct trajectory ids, repeated: \[0\]"),
    ],
)
def test_bad_settings_are_refused(tmp_path: Path, kwargs: dict[str, Any], pattern: str) -> None:
    with pytest.raises(InvalidParameterError, match=pattern):
        make(tmp_path / "d", **kwargs)


@pytest.fixture
def rows() -> Iterator[pl.DataFrame]:
    yield pl.concat(
        [
            fake_runner(t, scene_toml=None, noise_m=1e-4, seed=0)
            for t in training_grid(depth_m=0.01, counts=(5, 2))
        ]
    )


def test_row_split_is_seeded_and_90_10(rows: pl.DataFrame) -> None:
    train, test = split_rows(rows, seed=4)
    again_train, again_test = split_rows(rows, seed=4)
    assert train.equals(again_train) and test.equals(again_test)
    assert test.height == round(0.1 * rows.height) and train.height + test.height == rows.height
    keys = ["trajectory_id", "step"]
    assert train.join(test, on=keys, how="inner").height == 0
    assert pl.concat([train, test]).sort(keys).equals(rows.sort(keys))
    _, other_test = split_rows(rows, seed=5)
    assert not other_test.equals(test)


def test_trajectory_split_keeps_trajectories_whole(rows: pl.DataFrame) -> None:
    train, test = split_rows(rows, test_fraction=0.2, seed=1, by="trajectory")
    test_ids = set(test["trajectory_id"].unique().to_list())
    assert len(test_ids) == 2
    assert test_ids.isdisjoint(train["trajectory_id"].unique().to_list())
    assert train.height + test.height == rows.height
    assert split_rows(rows, test_fraction=0.2, seed=1, by="trajectory")[1].equals(test)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"test_fraction": 0.0}, r"`test_fraction` must be in \(0, 1\), got 0\.0"),
        ({"test_fraction": 1.5}, r"`test_fraction` must be in \(0, 1\), got 1\.5"),
        ({"by": "step"}, r"`by` must be 'row' or 'trajectory', got 'step'"),
        ({"seed": -1}, r"`seed` must be an integer >= 0, got -1"),
    ],
)
def test_bad_split_settings(rows: pl.DataFrame, kwargs: dict[str, Any], pattern: str) -> None:
    with pytest.raises(InvalidParameterError, match=pattern):
        split_rows(rows, **kwargs)


def test_validate_catches_a_corrupted_shard_and_a_stray_file(tmp_path: Path) -> None:
    folder = tmp_path / "d"
    make(folder)
    assert validate(folder) == []
    shard = folder / "shard-00003.parquet"
    data = bytearray(shard.read_bytes())
    data[len(data) // 2] ^= 0xFF
    shard.write_bytes(bytes(data))
    problems = validate(folder)
    assert len(problems) == 1 and problems[0].startswith("shard-00003.parquet: checksum")
    (folder / "shard-00009.parquet").write_bytes(shard.read_bytes())
    assert any("shard-00009.parquet: shard not listed" in p for p in validate(folder))
    manifest = json.loads((folder / "_manifest.json").read_text())
    manifest["shards"][0]["rows"] += 1
    (folder / "_manifest.json").write_text(json.dumps(manifest))
    assert any(p.startswith("shard-00000.parquet: ") and "rows" in p for p in validate(folder))
    assert validate(tmp_path / "nowhere")[0].startswith("no _manifest.json")


def _edit_manifest(folder: Path, edit: Any) -> None:
    manifest = json.loads((folder / "_manifest.json").read_text())
    edit(manifest)
    (folder / "_manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize("name", ["../outside.parquet", "/etc/passwd", "shard-00001.parquet"])
def test_a_manifest_naming_a_file_other_than_its_shard_is_refused(tmp_path: Path, name: str) -> None:
    folder = tmp_path / "d"
    make(folder)
    (tmp_path / "outside.parquet").write_bytes((folder / "shard-00000.parquet").read_bytes())
    _edit_manifest(folder, lambda m: m["shards"][0].update(file=name))
    with pytest.raises(DatasetError, match=r"shard entry 0 of the manifest names .*shard-00000\.parquet"):
        read_dataset(folder)
    assert validate(folder)[0].startswith("shard entry 0 of the manifest names")


def test_a_trajectory_listed_twice_is_refused_not_read_twice(tmp_path: Path) -> None:
    folder = tmp_path / "d"
    make(folder)
    _edit_manifest(folder, lambda m: m["shards"].append(dict(m["shards"][1])))
    with pytest.raises(DatasetError, match="both list trajectory 1; expected each trajectory once"):
        read_dataset(folder)
    assert "both list trajectory 1" in validate(folder)[0]


def test_validate_reports_an_empty_or_incomplete_configuration(tmp_path: Path) -> None:
    folder = tmp_path / "d"
    make(folder)
    _edit_manifest(folder, lambda m: m.update(configuration={}))
    problems = validate(folder)
    for key in ("scene_toml", "seed", "noise_m", "controller", "trajectories"):
        assert f"configuration lacks {key!r}" in problems
    _edit_manifest(folder, lambda m: m.update(configuration={**m["configuration"], "trajectories": []}))
    assert "configuration lists no trajectories" in validate(folder)


def test_read_dataset_verifies_checksums_unless_told_not_to(tmp_path: Path) -> None:
    folder = tmp_path / "d"
    make(folder)
    intact = read_dataset(folder)
    _edit_manifest(folder, lambda m: m["shards"][2].update(sha256="0" * 64))
    with pytest.raises(DatasetError, match=r"does not match its manifest: shard-00002\.parquet: checksum"):
        read_dataset(folder)
    assert read_dataset(folder, verify=False).equals(intact)


def test_a_second_writer_is_refused_while_the_first_holds_the_folder(tmp_path: Path) -> None:
    folder = tmp_path / "d"
    folder.mkdir()
    with writer_lock(folder):  # what a running `generate` holds
        with pytest.raises(DatasetError, match=rf"is being written by another process \(pid {os.getpid()}\)"):
            make(folder)
        assert not (folder / "_manifest.json").exists()
    summary = make(folder)  # released with the block (or with the process, however it ends)
    assert summary.generated == len(small_set()) and validate(folder) == []


def test_overwrite_removes_only_what_the_manifest_lists(tmp_path: Path) -> None:
    folder = tmp_path / "d"
    make(folder)
    (folder / "notes.txt").write_text("mine")
    make(folder, seed=9, overwrite=True)
    assert (folder / "notes.txt").read_text() == "mine" and validate(folder) == []
    user = tmp_path / "u"
    user.mkdir()
    (user / "shard-00000.parquet").write_text("a user's file, not a shard")
    with pytest.raises(DatasetError, match=r"has no _manifest\.json: overwrite replaces only a needlers"):
        make(user, overwrite=True)
    assert (user / "shard-00000.parquet").read_text() == "a user's file, not a shard"


def test_a_finished_shard_missing_from_the_manifest_is_adopted_not_redone(tmp_path: Path) -> None:
    # A parent killed between a worker's rename and its own manifest update leaves such a shard.
    folder = tmp_path / "d"
    make(folder)
    before = shard_state(folder)
    _edit_manifest(folder, lambda m: m.update(shards=[s for s in m["shards"] if s["trajectory_id"] != 2]))
    (folder / "shard-00003.parquet").write_bytes(b"not parquet")  # listed but damaged: redone
    (folder / "shard-00007.parquet").write_bytes((folder / "shard-00001.parquet").read_bytes())  # a stray
    summary = make(folder)
    assert summary.reused == 3 and summary.generated == 1
    after = shard_state(folder)
    assert after["shard-00002.parquet"] == before["shard-00002.parquet"]  # same file, same checksum
    assert not (folder / "shard-00007.parquet").exists() and validate(folder) == []


def test_info_summarises_every_column(tmp_path: Path) -> None:
    summary = make(tmp_path / "d")
    table = info(tmp_path / "d")
    assert table["column"].to_list() == [c.name for c in COLUMNS]
    assert set(table["count"].to_list()) == {summary.rows}
    step = table.filter(pl.col("column") == "step").row(0, named=True)
    assert step["min"] == 0.0 and step["distinct"] > 40
    kind = table.filter(pl.col("column") == "trajectory_kind").row(0, named=True)
    assert kind["distinct"] == 1 and kind["min"] is None


def test_cli_dataset_info_and_validate(tmp_path: Path) -> None:
    cli = CliRunner()
    folder = tmp_path / "d"
    make(folder)
    result = cli.invoke(app, ["dataset", "info", str(folder)], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "effector_x_mm" in result.output and "4/4 trajectories" in result.output
    result = cli.invoke(app, ["dataset", "validate", str(folder)])
    assert result.exit_code == 0 and "ok" in result.output
    os.truncate(folder / "shard-00000.parquet", 10)
    result = cli.invoke(app, ["dataset", "validate", str(folder)])
    assert result.exit_code == 1
    assert "shard-00000.parquet" in result.output


def test_cli_generate_rejects_a_bad_grid() -> None:
    result = CliRunner().invoke(app, ["generate", "tiny", "--grid", "3by2"])
    assert result.exit_code != 0
    assert "3by2" in result.output
