"""The study TOML file: the shipped studies parse, and every bad key or value is refused naming it."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from needlers.cli import app
from needlers.errors import InvalidParameterError
from needlers.study import DEFAULT_STUDY, QUICK_STUDY, load_grid, parse_grid
from needlers.study.cells import expand

runner = CliRunner()

MINIMAL = """
[study]
scene = "quick"
[baseline]
trajectories = 4
"""


def test_the_shipped_studies_parse_into_their_cells() -> None:
    full = load_grid(DEFAULT_STUDY)
    assert full.sweeps["hidden"] == (5, 10, 25, 50, 100, 200, 400)
    assert full.young_pa == (5e3, 10e3, 40e3)
    cells = expand(full)
    groups = [group for _, cell_groups in cells for group in cell_groups]
    # The baseline is one cell shared by every sweep and the transfer matrix's 10 kPa diagonal:
    # 6 more hidden sizes, 2 activations, 2 noises, 4 data sizes, 1 DAgger count, 8 transfer, 6 range.
    assert groups.count("transfer") == 9 and groups.count("range") == 6
    assert len(cells) == 1 + 6 + 2 + 2 + 4 + 1 + 8 + 6
    assert len({cell.key for cell, _ in cells}) == len(cells)
    quick = load_grid(QUICK_STUDY)
    assert quick.settings.scene == "quick" and len(expand(quick)) == 13


def test_the_baseline_trains_on_every_trajectory_not_held_out_unless_told() -> None:
    assert parse_grid('[study]\nscene = "quick"\n').baseline.trajectories == 5  # 6 less 1 held out
    assert parse_grid("").baseline.trajectories == 95  # the default scene: 105 less 10
    assert parse_grid(MINIMAL).baseline.trajectories == 4


def test_keys_follow_the_whole_configuration() -> None:
    base = expand(parse_grid(MINIMAL))[0][0]
    other_seed = expand(parse_grid(MINIMAL.replace('"quick"', '"quick"\nseed = 1')))[0][0]
    more_runs = expand(parse_grid(MINIMAL.replace('"quick"', '"quick"\nclosed_loop_curves = 6')))[0][0]
    assert len({base.key, other_seed.key, more_runs.key}) == 3
    assert base.model_key == more_runs.model_key  # the same training, tested on more runs
    assert base.train.key == more_runs.train.key != other_seed.train.key
    assert expand(parse_grid(MINIMAL))[0][0].key == base.key


def document(sections: dict[str, list[str]]) -> str:
    """MINIMAL's sections with ``sections``' lines set over them (a key given replaces the same key)."""
    merged: dict[str, dict[str, str]] = {"study": {"scene": '"quick"'}, "baseline": {"trajectories": "4"}}
    for section, lines in sections.items():
        for line in lines:
            key, _, value = line.partition(" = ")
            merged.setdefault(section, {})[key] = value
    return "".join(
        f"[{name}]\n" + "".join(f"{k} = {v}\n" for k, v in table.items()) for name, table in merged.items()
    )


@pytest.mark.parametrize(
    ("section", "lines", "key", "value", "expected"),
    [
        ("sweeps", ["hiden = [5]"], "sweeps.hiden", "[5]", "a key among"),
        ("sweeps", ["hidden = [5, 0]"], "sweeps.hidden[1]", "0", "an integer >= 1"),
        ("sweeps", ["hidden = [5, 5]"], "sweeps.hidden", "[5, 5]", "distinct values"),
        ("sweeps", ["hidden = []"], "sweeps.hidden", "[]", "a non-empty list"),
        ("sweeps", ['activation = ["gelu"]'], "sweeps.activation[0]", "'gelu'", "one of ['sigmoid'"),
        ("sweeps", ["noise_mm = [-0.1]"], "sweeps.noise_mm[0]", "-0.1", "a finite number >= 0"),
        # The quick scene's 6 trajectories less 1 held out leave 5 to train on.
        ("sweeps", ["trajectories = [6]"], "sweeps.trajectories[0]", "6", "at most 5"),
        ("baseline", ["trajectories = 9"], "baseline.trajectories", "9", "at most 5"),
        ("baseline", ['clip_inputs = "yes"'], "baseline.clip_inputs", "'yes'", "true or false"),
        ("baseline", ["ridge = -1"], "baseline.ridge", "-1", "a finite number >= 0"),
        ("study", ['scene = "nowhere"'], "study.scene", "'nowhere'", "one of ['default', 'quick'"),
        ("study", ["closed_loop_curves = 3"], "study.closed_loop_curves", "3", "an even integer >= 2"),
        ("study", ["closed_loop_straight = [2]"], "study.closed_loop_straight", "[2]", "[nx, ny]"),
        ("study", ["held_out_fraction = 0.0"], "study.held_out_fraction", "0.0", "> 0"),
        ("study", ["held_out_fraction = 0.05"], "study.held_out_fraction", "0.05", "at least one"),
        ("study", ["seed = -1"], "study.seed", "-1", "an integer >= 0"),
        ("tissue", ["young_kpa = [0]"], "tissue.young_kpa[0]", "0", "> 0"),
        (
            "tissue",
            ["randomise = { tissue_young = [1.0, 2.0] }"],
            "tissue.randomise.tissue_young",
            "[1.0, 2.0]",
            "a randomisable scene parameter",
        ),
        (
            "tissue",
            ["randomise = { tissue_young_pa = [5e3, 4e4] }", 'range_inputs = ["both"]'],
            "tissue.range_inputs[0]",
            "'both'",
            "one of ['kinematic', 'scene']",
        ),
        ("tissue", ['range_inputs = ["scene"]'], "tissue.range_inputs", "['scene']", "a tissue.randomise"),
        ("grid", ["hidden = 1"], "grid", "{'hidden': 1}", "a key among"),
    ],
)
def test_a_bad_value_is_refused_naming_the_key_the_value_and_what_was_expected(
    section: str, lines: list[str], key: str, value: str, expected: str
) -> None:
    with pytest.raises(InvalidParameterError) as error:
        parse_grid(document({section: lines}), source="grid.toml")
    message = str(error.value)
    assert message.startswith("grid.toml: ")
    assert f"`{key}`" in message and value in message and expected in message, message


def test_a_bad_scene_key_and_bad_toml_are_refused() -> None:
    with pytest.raises(InvalidParameterError, match=r"grid.toml: `scene`: .*tissue\.poisson"):
        parse_grid(MINIMAL + "[scene]\ntissue = { poisson = 0.7 }\n", source="grid.toml")
    with pytest.raises(InvalidParameterError, match=r"grid\.toml: not valid TOML"):
        parse_grid("[study\n", source="grid.toml")


def test_the_command_line_refuses_a_bad_study_before_running(tmp_path: Path) -> None:
    file = tmp_path / "grid.toml"
    file.write_text(MINIMAL + "[sweeps]\nhidden = [0]\n", encoding="utf-8")
    result = runner.invoke(app, ["study", str(file), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "`sweeps.hidden[0]` = 0: expected an integer >= 1" in result.stderr
    assert not (tmp_path / "out").exists()
    result = runner.invoke(app, ["study", str(file), "--quick"])
    assert result.exit_code == 2 and "STUDY_FILE does not apply with --quick" in result.stderr
    result = runner.invoke(app, ["study", str(tmp_path / "missing.toml")])
    assert result.exit_code == 2 and "missing.toml" in result.stderr
