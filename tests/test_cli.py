"""The command line: version, and the press check on the default foam."""

from __future__ import annotations

from typer.testing import CliRunner

import needlers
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
