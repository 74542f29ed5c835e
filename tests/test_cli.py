"""The command line: version, the press check on the default foam, and how errors reach the user."""

from __future__ import annotations

from pathlib import Path
from typing import get_args

import pytest
from typer.testing import CliRunner

import needlers
import needlers.cli.dataset as dataset_cli
from needlers.cli import app
from needlers.errors import DivergenceError
from needlers.recipes import PRESETS, PresetName

runner = CliRunner()


def test_version() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert needlers.__version__ in result.output


def test_press_reports_reaction_and_analytic_stiffness() -> None:
    result = runner.invoke(app, ["press", "--depth-mm", "0.5"])
    assert result.exit_code == 0, result.output
    assert "reaction force" in result.output and "stiffness (analytic)" in result.output
    # The default scene's graded foam, 10 kPa over a 0.1 x 0.1 m face 0.14 m high: k = E A / H.
    assert "3549 nodes" in result.output and "714.2857 N/m" in result.output


def test_press_takes_a_packaged_scene_s_foam() -> None:
    result = runner.invoke(app, ["press", "--scene", "thin-needle"])
    assert result.exit_code == 0, result.output
    # thin-needle: 8 x 8 x 12 cells (1 053 nodes), 30 kPa: k = E A / H = 2142.9 N/m.
    assert "1053 nodes" in result.output and "2142.8571 N/m" in result.output


def test_press_rejects_an_unknown_mode() -> None:
    result = runner.invoke(app, ["press", "--mode", "squeezed"])
    assert result.exit_code == 2
    assert "--mode" in result.output and "squeezed" in result.output


def test_a_bug_is_one_line_unless_debug(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:

    def broken(folder: object) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(dataset_cli, "load_manifest", broken)
    quiet = runner.invoke(app, ["dataset", "info", str(tmp_path)])
    assert quiet.exit_code == 1 and "internal error (RuntimeError: boom)" in quiet.output
    assert "--debug" in quiet.output and "Traceback" not in quiet.output
    loud = runner.invoke(app, ["--debug", "dataset", "info", str(tmp_path)])
    assert isinstance(loud.exception, RuntimeError) and str(loud.exception) == "boom"


@pytest.mark.parametrize(
    ("command", "shown"),
    [
        ("simulate", ["--controller <inverse|elm>", "--trajectory <straight|curved>", "--end-mm X Y Z"]),
        ("simulate", ["--open-loop <push|offset|pivot|retract>", "--axis <x|y>"]),
        ("press", ["--mode <unconfined|confined>", "--corotational "]),
        ("train", ["--preset <paper|steer>", "--activation <sigmoid|tanh|relu>", "--split <row|trajectory>"]),
        ("evaluate", ["--straight-grid NXxNY", "--controllers inverse,elm", "--overwrite "]),
        ("generate", ["--grid NXxNY", "--overwrite "]),
    ],
)
def test_help_shows_choices_metavars_and_plain_switches(command: str, shown: list[str]) -> None:
    result = runner.invoke(app, [command, "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    for text in shown:
        assert text in result.output, text
    options = [line for line in result.output.splitlines() if line.lstrip().startswith("--")]
    assert not any("<bool>" in line or "<str>" in line for line in options), options
    assert "--no-overwrite" not in result.output and "<float,float,float>" not in result.output


def test_presets_offered_by_the_command_line_are_the_recipes() -> None:
    assert get_args(PresetName) == tuple(PRESETS)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["press", "--depth-mm", "abc"], "error: --depth-mm 'abc': input should be a valid number"),
        (["press", "--mode", "squeezed"], "error: --mode: 'squeezed' is not one of 'unconfined', 'confined'"),
        (["press", "--young-pa", "-5"], "error: invalid parameter --young-pa: got -5"),
        (["press", "--depth-mm", "-1"], "error: --depth-mm / 1000 must be in (0, 0.14) m, got -0.001"),
        (["simulate", "--no-such-flag"], "error: no such option: --no-such-flag"),
        (["train", "--workers", "3"], "error: missing argument 'FOLDER'"),
    ],
)
def test_a_usage_error_is_one_line_exit_2(args: list[str], expected: str) -> None:
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    assert result.output.startswith(expected) and result.output.count("\n") == 1, result.output


def test_train_refuses_dagger_options_without_rounds(tmp_path: Path) -> None:
    for args in (["--workers", "3"], ["--dagger-curves", "2"], ["--scene", "steerable"]):
        result = runner.invoke(app, ["train", str(tmp_path), *args])
        assert result.exit_code == 2, result.output
        flag = args[0]
        assert result.output.startswith(f"error: {flag} does not apply without --dagger-rounds"), (
            result.output
        )


def test_a_runtime_failure_exits_1(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def unreadable(folder: object) -> None:
        raise DivergenceError("simulation diverged: step 3")

    monkeypatch.setattr(dataset_cli, "load_manifest", unreadable)
    result = runner.invoke(app, ["dataset", "info", str(tmp_path)])
    assert result.exit_code == 1 and result.output == "error: simulation diverged: step 3\n"


def test_generate_refuses_a_seed_when_nothing_is_drawn(tmp_path: Path) -> None:
    out = tmp_path / "data"
    result = runner.invoke(app, ["generate", "--noise-mm", "0", "--seed", "3", "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "--seed does not apply without target noise (--noise-mm 0) or --randomise" in result.output
    assert not out.exists()
