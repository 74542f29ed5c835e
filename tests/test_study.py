"""A tiny study end to end on the quick scene: three cells, then a rerun that recomputes none of them, then
a lost cell record recomputed from its kept model; and the command line's report of each cell."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import polars as pl
import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.study import CellOutcome, parse_grid, run_study
from needlers.study import run as study_run

runner = CliRunner()

TINY_STUDY = """
[study]
scene = "quick"
held_out_fraction = 0.2
closed_loop_straight = [1, 1]
closed_loop_curves = 2

[scene]
trajectory = { depth_m = 0.012 }

[baseline]
hidden = 10
trajectories = 5

[sweeps]
hidden = [5, 10]

[tissue]
randomise = { tissue_young_pa = [5000.0, 20000.0] }
range_inputs = ["scene"]
"""


def _refuse(*args: Any, **kwargs: Any) -> Any:
    raise AssertionError("a finished cell was computed again")


def _stamps(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def test_a_tiny_study_runs_and_a_rerun_recomputes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    grid = parse_grid(TINY_STUDY, source="tiny.toml")
    out = tmp_path / "study"
    outcomes: list[CellOutcome] = []
    stages: list[str] = []
    insertions: list[tuple[int, int, int]] = []
    summary = run_study(
        grid,
        out,
        workers=1,
        on_cell=outcomes.append,
        on_stage=stages.append,
        on_insertion=lambda *call: insertions.append(call),
    )
    assert (summary.cells, summary.computed, summary.kept, summary.datasets) == (3, 3, 0, 2)
    # Each dataset's insertions, from none done to all of them, numbered as its stage message.
    for dataset in (1, 2):
        calls = [(done, total) for d, done, total in insertions if d == dataset]
        assert calls[0][0] == 0 and calls[-1][0] == calls[-1][1] > 0
        assert [done for done, _ in calls] == sorted(done for done, _ in calls)
    assert [o.computed for o in outcomes] == [True, True, True]
    assert [o.index for o in outcomes] == [1, 2, 3] and {o.total for o in outcomes} == {3}
    assert any(s.startswith("dataset 2/2: randomised") for s in stages)

    table = pl.read_parquet(out / "study.parquet")
    assert sorted(table["group"].to_list()) == ["baseline", "hidden", "hidden", "range"]
    assert sorted(table.filter(pl.col("group") == "hidden")["hidden"].to_list()) == [5, 10]
    assert table.filter(pl.col("group") == "range")["inputs"].to_list() == ["kinematic+tissue_young_pa"]
    for row in table.to_dicts():
        assert math.isfinite(row["command_rmse_mm"]) and row["command_rmse_mm"] > 0.0
        assert row["trajectories_trained"] == 5
        assert (row["straight_runs_planned"], row["curved_runs_planned"]) == (1, 2)
        assert 0 <= row["curved_runs_completed"] <= 2
        # A run that did not complete counts as +inf in the quartiles, never dropped.
        if row["curved_runs_completed"] < 2:
            assert row["curved_tip_rmse_q75_um"] == math.inf
        else:
            assert math.isfinite(row["curved_tip_rmse_median_um"])
    for name in ("study.md", "sweeps.png", "transfer.png"):
        assert (out / name).stat().st_size > 0
    assert "## Hidden neurons" in (out / "study.md").read_text(encoding="utf-8")
    assert not list(out.rglob("*.tmp*"))

    # Rerun: every cell is found finished; nothing is trained or rolled out, no cell file rewritten.
    stamps = _stamps(out / "cells") | _stamps(out / "models")
    evaluate = study_run.evaluate
    monkeypatch.setattr(study_run, "train_with_dagger", _refuse)
    monkeypatch.setattr(study_run, "evaluate", _refuse)
    again: list[CellOutcome] = []
    rerun = run_study(grid, out, workers=1, on_cell=again.append)
    assert (rerun.computed, rerun.kept) == (0, 3)
    assert [o.computed for o in again] == [False, False, False]
    assert [o.results for o in again] == [o.results for o in outcomes]
    assert _stamps(out / "cells") | _stamps(out / "models") == stamps
    assert rerun.table.equals(summary.table)

    # A cell whose record was lost (interrupted before it was written) is computed again, from its kept
    # model: rolled out, not retrained.
    lost = outcomes[1].cell
    (out / "cells" / f"{lost.key}.json").unlink()
    monkeypatch.setattr(study_run, "evaluate", evaluate)
    resumed: list[CellOutcome] = []
    third = run_study(grid, out, workers=1, on_cell=resumed.append)
    assert (third.computed, third.kept) == (1, 2)
    assert [o.computed for o in resumed] == [False, True, False]
    assert resumed[1].cell.key == lost.key

    def measured(results: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in results.items() if k != "wall_time_s"}

    assert measured(resumed[1].results) == measured(outcomes[1].results)


def test_the_command_line_reports_each_cell_and_keeps_them_on_a_rerun(tmp_path: Path) -> None:
    file = tmp_path / "tiny.toml"
    file.write_text(TINY_STUDY.replace("hidden = [5, 10]", "hidden = [10]"), encoding="utf-8")
    args = ["study", str(file), "--out", str(tmp_path / "out"), "--workers", "1"]
    first = runner.invoke(app, args)
    assert first.exit_code == 0, first.output
    assert "[1/2] done:" in first.output and "[2/2] done:" in first.output
    assert "2 cells (2 computed, 0 kept) on 2 datasets" in first.output
    assert first.output.count("6/6 insertions") == 2  # each dataset's bar, at its end
    again = runner.invoke(app, args)
    assert again.exit_code == 0, again.output
    assert "[1/2] kept:" in again.output and "[2/2] kept:" in again.output
    assert "2 cells (0 computed, 2 kept)" in again.output
    bad = runner.invoke(app, [*args[:-1], "0"])
    assert bad.exit_code == 2 and "--workers" in bad.stderr and "0" in bad.stderr
