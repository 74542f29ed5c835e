"""The command line: version, the press check on the default foam, and how errors reach the user."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

import needlers
import needlers.cli.dataset as dataset_cli
from needlers.cli import app

runner = CliRunner()


def test_version() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert needlers.__version__ in result.output


def test_press_reports_reaction_and_analytic_stiffness() -> None:
    result = runner.invoke(app, ["press", "--depth-mm", "0.5"])
    assert result.exit_code == 0, result.output
    assert "reaction force" in result.output and "stiffness (analytic)" in result.output


def test_press_rejects_an_unknown_mode() -> None:
    result = runner.invoke(app, ["press", "--mode", "squeezed"])
    assert result.exit_code != 0
    assert "squeezed" in result.output


def test_a_bug_is_one_line_unless_debug(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:

    def broken(folder: object) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(dataset_cli, "load_manifest", broken)
    quiet = runner.invoke(app, ["dataset", "info", str(tmp_path)])
    assert quiet.exit_code == 1 and "internal error (RuntimeError: boom)" in quiet.output
    assert "--debug" in quiet.output and "Traceback" not in quiet.output
    loud = runner.invoke(app, ["--debug", "dataset", "info", str(tmp_path)])
    assert isinstance(loud.exception, RuntimeError) and str(loud.exception) == "boom"
