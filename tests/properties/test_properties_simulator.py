"""Properties of ``Simulator``: its scene TOML (every bad value a ``ConfigError`` naming the full key) and its
step and command methods (bad vectors refused by name, valid steps finite). Scenes are the small
4 x 4 x 6 foam."""

from __future__ import annotations

import contextlib
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from hostile import NOT_A_NUMBER, all_finite, bad_vectors3, refused
from hypothesis import given
from hypothesis import strategies as st

from needlers.elm import ELMRegressor
from needlers.errors import ConfigError, InvalidParameterError
from needlers.pipeline import QUICK_SCENE
from needlers.simulation import Simulator, read_scene_file

SMALL_CELLS = "cells = [4, 4, 6]"

# TOML literals no key of the kind may take.
BAD_POSITIVE = ["0.0", "-1.0", "nan", "inf", "-inf", '"3e4"', "true", "[1.0]", "{}"]
BAD_COUNT = ["0", "-1", "1.5", "true", '"3"', "[]", "nan"]
HUGE_COUNT = ["2147483648", "9223372036854775807", "4294967296"]

POSITIVE_KEYS = [
    "tissue.young_pa",
    "tissue.density_kg_m3",
    "needle.length_m",
    "needle.radius_m",
    "needle.young_pa",
    "interaction.puncture_force_n",
    "interaction.coupling_spacing_m",
    "interaction.solver_tolerance_m",
    "simulation.dt_s",
    "controller.insertion_speed_m_s",
    "controller.robot_speed_limit_m_s",
    "trajectory.depth_m",
]
COUNT_KEYS = ["needle.elements", "interaction.solver_max_iterations"]
COUNT_ARRAY_KEYS = ["tissue.cells", "trajectory.grid_counts", "trajectory.curved_grid_counts"]


def scene_with(key: str, literal: str) -> str:
    """A small scene setting ``key`` (``section.name``) to the TOML ``literal``."""
    section, name = key.split(".")
    if section == "tissue":
        cells = "" if name == "cells" else SMALL_CELLS + "\n"
        return f"[tissue]\n{cells}{name} = {literal}\n"
    return f"[tissue]\n{SMALL_CELLS}\n\n[{section}]\n{name} = {literal}\n"


@given(st.sampled_from(POSITIVE_KEYS), st.sampled_from(BAD_POSITIVE))
def test_a_bad_positive_scene_value_is_refused_by_its_key(key: str, literal: str) -> None:
    refused(lambda: Simulator(scene_with(key, literal)), key)


@given(st.sampled_from(COUNT_KEYS), st.sampled_from(BAD_COUNT + HUGE_COUNT))
def test_a_bad_scene_count_is_refused_by_its_key(key: str, literal: str) -> None:
    refused(lambda: Simulator(scene_with(key, literal)), key)


@given(
    st.sampled_from(COUNT_ARRAY_KEYS),
    st.integers(0, 2),
    st.sampled_from(BAD_COUNT + HUGE_COUNT),
)
def test_a_bad_scene_count_in_an_array_is_refused_by_its_key(key: str, index: int, literal: str) -> None:
    counts = ["4", "4", "6"] if key == "tissue.cells" else ["2", "1"]
    if index >= len(counts):
        return
    counts[index] = literal
    refused(lambda: Simulator(scene_with(key, "[" + ", ".join(counts) + "]")), key)


@given(st.sampled_from(["1e150", "1e300", "1e40"]), st.integers(0, 2))
def test_a_foam_of_astronomical_size_is_refused_by_its_key(literal: str, axis: int) -> None:
    sizes = ["0.1", "0.1", "0.14"]
    sizes[axis] = literal
    refused(lambda: Simulator(scene_with("tissue.size_m", "[" + ", ".join(sizes) + "]")), "tissue.size_m")


@given(
    st.one_of(st.binary(max_size=8), st.integers(), st.floats(), st.lists(st.text(max_size=2), max_size=2))
)
def test_a_scene_that_is_no_text_is_refused(bad: Any) -> None:
    refused(lambda: Simulator(bad), "scene_toml")


@given(st.text(max_size=30))
def test_any_text_is_a_scene_or_a_config_error(text: str) -> None:
    with contextlib.suppress(ConfigError):
        Simulator(QUICK_SCENE + "\n" + text)


@given(st.one_of(st.none(), st.integers(), st.binary(max_size=4), st.lists(st.text(max_size=2), max_size=2)))
def test_a_scene_file_that_is_no_path_is_refused(bad: Any) -> None:
    refused(lambda: read_scene_file(bad), "scene")


@given(st.binary(min_size=1, max_size=16).filter(lambda b: not _is_utf8(b)))
def test_a_scene_file_that_is_no_text_is_a_config_error(content: bytes) -> None:
    file = Path(tempfile.mkdtemp()) / "scene.toml"
    file.write_bytes(content)
    error = refused(lambda: read_scene_file(file), "scene")
    assert isinstance(error, ConfigError)


def _is_utf8(content: bytes) -> bool:
    try:
        content.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


@cache
def _fresh_scene() -> str:
    return Simulator(QUICK_SCENE).scene_toml


def simulator() -> Simulator:
    return Simulator(_fresh_scene())


@given(
    st.sampled_from(["step_command", "inverse_command", "step_inverse", "step_toward", "align_needle"]),
    bad_vectors3(),
)
def test_a_bad_vector_to_a_step_method_is_refused(method: str, bad: Any) -> None:
    names = {
        "step_command": "displacement_m",
        "inverse_command": "target_m",
        "step_inverse": "target_m",
        "step_toward": "base_target_m",
        "align_needle": "direction",
    }
    sim = simulator()
    refused(lambda: getattr(sim, method)(bad), names[method])


@given(st.sampled_from(["inverse_command", "step_inverse"]), bad_vectors3())
def test_a_bad_look_ahead_point_is_refused(method: str, bad: Any) -> None:
    if bad is None:
        return  # no look-ahead point: the term is off
    sim = simulator()
    refused(lambda: getattr(sim, method)((0.0, 0.0, 0.01), bad), "ahead_m")


@given(st.integers(0, 2), st.sampled_from([1.01, 2.0, 1e6]), st.booleans())
def test_a_displacement_beyond_the_speed_limit_is_refused(axis: int, factor: float, negative: bool) -> None:
    sim = simulator()
    displacement = np.zeros(3)
    displacement[axis] = (-1.0 if negative else 1.0) * factor * sim.step_limit_m
    refused(lambda: sim.step_command(displacement), "displacement_m")


@given(st.lists(st.tuples(*(st.floats(-1.0, 1.0) for _ in range(3))), min_size=1, max_size=3))
def test_steps_within_the_speed_limit_give_finite_reports(
    fractions: list[tuple[float, float, float]],
) -> None:
    sim = simulator()
    for fraction in fractions:
        report = sim.step_command(np.multiply(fraction, sim.step_limit_m))
        assert all_finite(report.tip_position_m, report.base_position_m, report.lateral_force_n)
        assert all_finite(report.contact_force_n, report.max_bilateral_residual_m)
    assert all_finite(sim.tissue_positions(), sim.needle_positions())


@given(st.tuples(st.floats(-0.005, 0.005), st.floats(-0.005, 0.005), st.floats(0.002, 0.02)))
def test_an_inverse_step_toward_a_target_below_the_entry_is_finite(
    target: tuple[float, float, float],
) -> None:
    sim = simulator()
    report, command = sim.step_inverse(target)
    assert all_finite(report.tip_position_m, command.displacement_m, command.tip_jacobian)
    assert np.all(np.abs(command.displacement_m) <= sim.step_limit_m * (1 + 1e-9))


@cache
def controller_network() -> ELMRegressor:
    """A 6 -> 3 network of small commands (mm), the shape of a learned controller."""
    rng = np.random.default_rng(1)
    return ELMRegressor(hidden=5).fit(rng.normal(size=(30, 6)), 0.05 * rng.normal(size=(30, 3)))


@given(st.one_of(NOT_A_NUMBER, st.just(object())))
def test_a_policy_that_is_no_native_network_is_refused(bad: Any) -> None:
    refused(lambda: simulator().step_elm(bad, (0.0, 0.0, 0.01)), "policy")


@given(st.tuples(st.floats(-0.005, 0.005), st.floats(-0.005, 0.005), st.floats(0.002, 0.02)))
def test_a_learned_step_is_finite_and_within_the_speed_limit(target: tuple[float, float, float]) -> None:
    sim = simulator()
    report, displacement, command_s = sim.step_elm(controller_network().native_policy(), target)
    assert all_finite(report.tip_position_m, displacement, command_s)
    assert np.all(np.abs(displacement) <= sim.step_limit_m * (1 + 1e-12))


def test_aligning_after_the_first_step_is_a_parameter_error() -> None:
    sim = simulator()
    sim.step_command((0.0, 0.0, 0.0))
    error = refused(lambda: sim.align_needle((0.0, 0.0, 1.0)), "align_needle")
    assert isinstance(error, InvalidParameterError)


@given(st.one_of(NOT_A_NUMBER, st.just((0.0, 0.0, 0.0)), st.just((0.0, 0.0, -1.0))))
def test_a_direction_that_does_not_enter_the_tissue_is_refused(bad: Any) -> None:
    refused(lambda: simulator().align_needle(bad), "direction")
