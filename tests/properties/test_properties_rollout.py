"""Properties of ``run_insertion``: bad settings are refused before anything is simulated, an insertion that
would take more steps than the stated limit is refused instead of running for hours, and a valid short
insertion on the small scene logs finite rows, the same for the same seed."""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl
from hostile import NON_FINITE, NOT_A_NUMBER, NOT_AN_INTEGER, refused
from hypothesis import given, settings
from hypothesis import strategies as st

from needlers.elm import ELMRegressor
from needlers.pipeline import QUICK_SCENE
from needlers.rollout import ElmController, run_insertion
from needlers.trajectories import straight

SHORT = straight((0.0005, -0.0005, 0.002))


def insert(**overrides: Any) -> pl.DataFrame:
    arguments: dict[str, Any] = {"scene_toml": QUICK_SCENE, **overrides}
    return run_insertion(arguments.pop("trajectory", SHORT), **arguments)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(max_value=-1e-300)))
def test_a_bad_noise_is_refused(bad: Any) -> None:
    refused(lambda: insert(noise_m=bad), "noise_m", bad)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1)))
def test_a_bad_seed_is_refused(bad: Any) -> None:
    refused(lambda: insert(seed=bad), "seed", bad)


@given(st.one_of(NOT_A_NUMBER, st.just("elm")))
def test_a_bad_controller_is_refused(bad: Any) -> None:
    refused(lambda: insert(controller=bad), "controller", bad)


@given(st.one_of(NOT_A_NUMBER, st.just("model.npz")))
def test_a_learned_controller_without_a_model_is_refused(bad: Any) -> None:
    refused(lambda: ElmController(bad), "model")


@settings(max_examples=3)
@given(st.booleans())
def test_a_learned_insertion_logs_finite_rows(teacher_labels: bool) -> None:
    rng = np.random.default_rng(2)
    model = ELMRegressor(hidden=5).fit(rng.normal(size=(30, 6)), 0.05 * rng.normal(size=(30, 3)))
    rows = insert(controller=ElmController(model), teacher_labels=teacher_labels)
    assert rows.height > 0 and np.all(np.isfinite(rows.select(pl.col(pl.Float64)).to_numpy()))
    assert set(rows["command_status"]) <= (
        {"solved", "fallback_scaled", "fallback_hold"} if teacher_labels else {"elm"}
    )


@given(st.one_of(NOT_A_NUMBER, st.just(SHORT.to_dict())))
def test_a_bad_trajectory_is_refused(bad: Any) -> None:
    refused(lambda: insert(trajectory=bad), "trajectory")


@given(st.sampled_from([None, 1, 0, "yes", 1.0]))
def test_a_bad_teacher_flag_is_refused(bad: Any) -> None:
    refused(lambda: insert(teacher_labels=bad), "teacher_labels", bad)


@given(
    st.sampled_from(["simulation.dt_s", "controller.insertion_speed_m_s"]),
    st.sampled_from([1e-9, 1e-12, 1e-300]),
)
def test_an_insertion_of_too_many_steps_is_refused_with_its_limit(key: str, tiny: float) -> None:
    section, name = key.split(".")
    scene = f"{QUICK_SCENE}\n[{section}]\n{name} = {tiny!r}\n"
    error = refused(lambda: insert(scene_toml=scene), key)
    assert "at most" in str(error)


@settings(max_examples=4)
@given(st.floats(0.0, 5e-4), st.integers(0, 2**32))
def test_a_short_insertion_logs_finite_rows_reproducibly(noise_m: float, seed: int) -> None:
    first = insert(noise_m=noise_m, seed=seed)
    assert first.height > 0 and first["step"].to_list() == list(range(first.height))
    numbers = first.select(pl.col(pl.Float64)).to_numpy()
    assert np.all(np.isfinite(numbers))
    second = insert(noise_m=noise_m, seed=seed)
    assert first.drop("command_time_s").equals(second.drop("command_time_s"))
