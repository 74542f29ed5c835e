"""Properties of ``ELMRegressor``: hyper-parameter and data refusals, finite predictions (or an error),
the save/load round trip predicting identically, and tampered model files refused by ``load``."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from hostile import HUGE_INTEGERS, NON_FINITE, NOT_A_NUMBER, NOT_AN_INTEGER, all_finite, refused
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from needlers.elm import ELMRegressor
from needlers.errors import NeedlersError

ACTIVATION = st.sampled_from(["sigmoid", "tanh", "relu"])
ROWS = st.integers(2, 30)


@st.composite
def data(draw: st.DrawFn) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    rows, n_in, n_out = draw(ROWS), draw(st.integers(1, 6)), draw(st.integers(1, 3))
    values = st.floats(-100.0, 100.0)
    return (
        draw(hnp.arrays(np.float64, (rows, n_in), elements=values)),
        draw(hnp.arrays(np.float64, (rows, n_out), elements=values)),
    )


def fitted(x: Any, y: Any, **hyper: Any) -> ELMRegressor:
    return ELMRegressor(**{"hidden": 8, **hyper}).fit(x, y)


@given(data(), st.integers(1, 40), ACTIVATION, st.floats(0.0, 10.0), st.booleans())
def test_a_fit_predicts_finite_values_and_round_trips_through_files(
    xy: tuple[Any, Any], hidden: int, activation: str, ridge: float, clip: bool
) -> None:
    x, y = xy
    model = ELMRegressor(hidden, activation, ridge, seed=3, clip_inputs=clip)  # type: ignore[arg-type]
    try:
        model.fit(x, y)
    except NeedlersError:
        return  # an ill-posed fit is refused, typed
    prediction = model.predict(x)
    assert prediction.shape == y.shape and all_finite(prediction)
    scale = 1.0 + float(np.abs(y).max())
    assert np.allclose(model.predict_one(x[0]), prediction[0], rtol=1e-9, atol=1e-9 * scale)
    path = Path(tempfile.mkdtemp()) / "model"
    model.save(path)
    assert np.array_equal(ELMRegressor.load(path).predict(x), prediction)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=0), HUGE_INTEGERS))
def test_a_bad_hidden_size_is_refused(bad: Any) -> None:
    refused(lambda: ELMRegressor(hidden=bad), "hidden", bad)


@given(st.one_of(NOT_A_NUMBER, NON_FINITE, st.floats(max_value=-1e-300)))
def test_a_bad_ridge_is_refused(bad: Any) -> None:
    refused(lambda: ELMRegressor(ridge=bad), "ridge", bad)


@given(st.one_of(NOT_AN_INTEGER, st.integers(max_value=-1)))
def test_a_bad_seed_is_refused(bad: Any) -> None:
    refused(lambda: ELMRegressor(seed=bad), "seed", bad)


@given(st.one_of(NOT_A_NUMBER, st.just("SIGMOID")))
def test_a_bad_activation_is_refused(bad: Any) -> None:
    refused(lambda: ELMRegressor(activation=bad), "activation", bad)


BAD_MATRICES = st.one_of(
    NOT_A_NUMBER,
    st.just(np.zeros((0, 2))),
    st.just(np.zeros(3)),
    st.just(np.zeros((2, 2, 2))),
    st.just(np.full((3, 2), 1j)),
    st.just(np.full((3, 2), "1.0")),
    st.just(np.ones((3, 2), dtype=bool)),
    st.just([[1.0, 2.0], [3.0]]),
    st.sampled_from([np.nan, np.inf]).map(lambda v: np.full((3, 2), v)),
)


@given(BAD_MATRICES)
def test_bad_training_data_are_refused(bad: Any) -> None:
    good = np.arange(6.0).reshape(3, 2)
    refused(lambda: fitted(bad, good), "X")
    refused(lambda: fitted(good, bad), "Y")


@given(BAD_MATRICES)
def test_bad_inputs_to_predict_are_refused(bad: Any) -> None:
    model = fitted(np.arange(6.0).reshape(3, 2), np.arange(3.0).reshape(3, 1))
    refused(lambda: model.predict(bad), "X")


@given(
    st.one_of(
        NOT_A_NUMBER.filter(lambda v: not (isinstance(v, list) and len(v) == 2)),
        st.sampled_from([[1.0, 2j], ["1", "2"], [True, False], [np.nan, 0.0], [0.0], [[0.0, 0.0]]]),
    )
)
def test_bad_inputs_to_predict_one_are_refused(bad: Any) -> None:
    model = fitted(np.arange(6.0).reshape(3, 2), np.arange(3.0).reshape(3, 1))
    refused(lambda: model.predict_one(bad), "x")


@given(ACTIVATION, st.floats(1e150, 1e300))
def test_an_input_whose_prediction_overflows_is_an_error(activation: str, scale: float) -> None:
    model = fitted(np.arange(6.0).reshape(3, 2), np.arange(3.0).reshape(3, 1), activation=activation)
    x = np.array([[scale, -scale]])
    for predict in (lambda: model.predict(x), lambda: model.predict_one(x[0])):
        try:
            result = predict()
        except NeedlersError:
            continue
        assert all_finite(result)


def saved_model() -> Path:
    rng = np.random.default_rng(0)
    model = fitted(rng.normal(size=(20, 3)), rng.normal(size=(20, 2)))
    path = Path(tempfile.mkdtemp()) / "model"
    model.save(path)
    return path


@given(
    st.sampled_from(["x_std", "y_std"]),
    st.sampled_from([0.0, -1.0, -1e-300]),
    st.integers(0, 1),
)
def test_a_model_with_a_non_positive_scale_is_refused(key: str, bad: float, index: int) -> None:
    path = saved_model()
    npz = path.with_name("model.npz")
    with np.load(npz) as stored:
        arrays = {k: stored[k].copy() for k in stored}
    arrays[key][index] = bad
    np.savez(npz, **arrays)
    refused(lambda: ELMRegressor.load(path), key)


@given(
    st.sampled_from(
        ["hidden", "activation", "ridge", "seed", "clip_inputs", "input_columns", "format_version"]
    ),
    st.one_of(NOT_A_NUMBER, st.integers(-5, 5)),
)
def test_a_model_description_with_a_bad_entry_is_refused_or_consistent(key: str, value: Any) -> None:
    path = saved_model()
    description = path.with_name("model.json")
    metadata = json.loads(description.read_text(encoding="utf-8"))
    if metadata[key] == value:
        return
    try:
        metadata[key] = value
        description.write_text(json.dumps(metadata), encoding="utf-8")
    except (TypeError, ValueError):
        return  # not JSON (bytes, complex): cannot be written into a description
    try:
        model = ELMRegressor.load(path)
    except NeedlersError:
        return
    # Only a change to a setting that is still valid may load: the seed and ridge (labels of how the
    # stored weights were made) or switching the stored input clipping on or off.
    assert all_finite(model.predict(np.zeros((1, model.n_inputs))))
    assert key in ("seed", "ridge") or (key == "clip_inputs" and isinstance(value, bool))


NOT_JSON = st.sampled_from([{"x": object()}, {"x": np.nan}, {"x": [np.inf]}])
NOT_A_MAPPING = st.one_of(st.integers(), st.text(max_size=3), st.lists(st.integers(), max_size=2))


def saving_refuses(name: str, bad: Any) -> None:
    model = fitted(np.arange(6.0).reshape(3, 2), np.arange(3.0).reshape(3, 1))
    folder = Path(tempfile.mkdtemp())
    refused(lambda: model.save(folder / "model", **{name: bad}), name)
    assert list(folder.iterdir()) == []  # nothing written


@given(st.sampled_from(["extra", "scene", "dataset"]), st.one_of(NOT_JSON, NOT_A_MAPPING))
def test_provenance_that_json_cannot_hold_is_refused_when_saving(name: str, bad: Any) -> None:
    saving_refuses(name, bad)


@given(
    st.sampled_from(["train_rmse", "test_rmse"]),
    st.one_of(NOT_JSON, NOT_A_MAPPING, st.sampled_from([{"x_mm": -1.0}, {"x_mm": "0.1"}, {"x_mm": None}])),
)
def test_a_bad_rmse_is_refused_when_saving(name: str, bad: Any) -> None:
    saving_refuses(name, bad)


@given(st.one_of(st.none(), st.integers(), st.binary(max_size=4), st.just("no/such/model")))
def test_loading_what_is_no_model_is_refused(bad: Any) -> None:
    refused(lambda: ELMRegressor.load(bad), "path")
