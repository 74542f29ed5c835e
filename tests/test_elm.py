"""The Extreme Learning Machine: accuracy on known maps, the least-squares solve, persistence, errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

from needlers.elm import ACTIVATIONS, ELMRegressor, unit_of
from needlers.errors import InvalidParameterError

FloatArray = npt.NDArray[np.float64]


def smooth_map(x: FloatArray) -> FloatArray:
    """A smooth 6 -> 3 function on [-1, 1]^6 (outputs have a standard deviation of about 0.5)."""
    return np.stack(
        [
            np.sin(2.0 * x[:, 0]) * x[:, 1],
            np.cos(x[:, 2] + x[:, 3]),
            x[:, 4] * x[:, 5] + 0.5 * np.sin(3.0 * x[:, 0]),
        ],
        axis=1,
    )


def rmse(a: FloatArray, b: FloatArray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


@pytest.fixture(scope="module")
def data() -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    rng = np.random.default_rng(1)
    x_train = rng.uniform(-1.0, 1.0, (2000, 6))
    x_test = rng.uniform(-1.0, 1.0, (500, 6))
    return x_train, smooth_map(x_train), x_test, smooth_map(x_test)


@pytest.fixture(scope="module")
def model(data: tuple[FloatArray, FloatArray, FloatArray, FloatArray]) -> ELMRegressor:
    x_train, y_train, _, _ = data
    names = [f"in_{i}_mm" for i in range(6)]
    return ELMRegressor(hidden=200).fit(
        x_train, y_train, input_columns=names, output_columns=["a_mm", "b_mm", "c_s"]
    )


def test_smooth_map_is_learned_to_a_stated_held_out_rmse(
    data: tuple[FloatArray, FloatArray, FloatArray, FloatArray], model: ELMRegressor
) -> None:
    _, y_train, x_test, y_test = data
    baseline = rmse(np.broadcast_to(y_train.mean(axis=0), y_test.shape), y_test)  # ~0.5: predicting the mean
    error = rmse(model.predict(x_test), y_test)
    assert error < 0.12, error  # 200 sigmoid neurons reach ~0.10
    assert error < 0.25 * baseline
    small = ELMRegressor(hidden=5).fit(data[0], y_train)
    assert rmse(small.predict(x_test), y_test) > 2.0 * error  # capacity matters


@pytest.mark.parametrize("activation", ACTIVATIONS)
def test_linear_map_with_25_neurons(activation: str) -> None:
    rng = np.random.default_rng(2)
    a = rng.normal(size=(6, 3))
    x = rng.uniform(-1.0, 1.0, (2000, 6))
    x_test = rng.uniform(-1.0, 1.0, (300, 6))
    y = x @ a + 0.3
    y_test = x_test @ a + 0.3
    scale = float(y.std())
    error_25 = rmse(ELMRegressor(25, activation).fit(x, y).predict(x_test), y_test)  # type: ignore[arg-type]
    error_400 = rmse(ELMRegressor(400, activation).fit(x, y).predict(x_test), y_test)  # type: ignore[arg-type]
    # 25 random neurons on z-scored 6-D inputs cannot cancel their curvature exactly: ~11-21 % of the
    # output spread remains (a plain pinv(H) T gives the same); many neurons do approach the linear map.
    assert error_25 < 0.3 * scale
    assert error_400 < 0.06 * scale
    assert error_400 < 0.5 * error_25


def _hidden_and_target(m: ELMRegressor, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Recompute the hidden matrix and the standardised target from the model's stored arrays."""
    arrays = m._arrays
    assert arrays is not None
    z = (x - arrays["x_mean"]) / arrays["x_std"] @ arrays["input_weights"].T + arrays["biases"]
    hidden = 1.0 / (1.0 + np.exp(-z))
    return hidden, (y - arrays["y_mean"]) / arrays["y_std"]


def test_least_squares_residual_is_orthogonal_to_the_hidden_layer(
    data: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> None:
    x, y = data[0][:400], data[1][:400]
    m = ELMRegressor(30).fit(x, y)
    hidden, target = _hidden_and_target(m, x, y)
    residual = hidden @ m.output_weights - target
    assert np.abs(hidden.T @ residual).max() < 1e-8 * np.abs(hidden.T @ target).max()


def test_ridge_solves_the_regularised_normal_equations(
    data: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> None:
    x, y = data[0][:400], data[1][:400]
    alpha = 0.5
    m = ELMRegressor(30, ridge=alpha).fit(x, y)
    hidden, target = _hidden_and_target(m, x, y)
    beta = m.output_weights
    lhs = hidden.T @ hidden @ beta + alpha * beta
    np.testing.assert_allclose(lhs, hidden.T @ target, rtol=0, atol=1e-9 * np.abs(hidden.T @ target).max())
    plain = ELMRegressor(30).fit(x, y).output_weights
    assert np.linalg.norm(beta) < np.linalg.norm(plain)  # shrinkage
    huge = ELMRegressor(30, ridge=1e12).fit(x, y)
    np.testing.assert_allclose(huge.predict(x[:5]), np.broadcast_to(y.mean(axis=0), (5, 3)), atol=1e-6)


def test_save_load_round_trip_predicts_identically(
    tmp_path: Path, data: tuple[FloatArray, FloatArray, FloatArray, FloatArray], model: ELMRegressor
) -> None:
    x_test = data[2]
    npz_path, json_path = model.save(
        tmp_path / "sub" / "elm",
        scene={"name": "steerable", "sha256": "f00d"},
        dataset={"path": "datasets/x", "manifest_sha256": "abc123"},
        train_rmse={"overall_mm": 0.1},
        test_rmse={"overall_mm": 0.2},
        extra={"note": "x"},
    )
    assert npz_path == tmp_path / "sub" / "elm.npz" and json_path == tmp_path / "sub" / "elm.json"
    loaded = ELMRegressor.load(tmp_path / "sub" / "elm")
    assert np.array_equal(loaded.predict(x_test), model.predict(x_test))
    assert np.array_equal(loaded.predict_one(x_test[3]), model.predict_one(x_test[3]))
    assert loaded.input_columns == model.input_columns and loaded.output_columns == model.output_columns
    assert (loaded.hidden, loaded.activation, loaded.ridge, loaded.seed) == (200, "sigmoid", 0.0, 0)
    assert ELMRegressor.load(npz_path).hidden == 200  # either file name selects the pair

    meta = json.loads(json_path.read_text())
    assert meta["output_columns"] == [
        {"name": "a_mm", "unit": "mm"},
        {"name": "b_mm", "unit": "mm"},
        {"name": "c_s", "unit": "s"},
    ]
    assert meta["dataset"] == {"path": "datasets/x", "manifest_sha256": "abc123"}
    assert meta["scene"] == {"name": "steerable", "sha256": "f00d"}
    assert meta["train_rmse"] == {"overall_mm": 0.1} and meta["test_rmse"] == {"overall_mm": 0.2}
    assert meta["scaling"]["method"] == "standard" and "package_version" in meta
    assert loaded.metadata["extra"] == {"note": "x"}


def test_saved_npz_holds_only_plain_float_arrays(tmp_path: Path, model: ELMRegressor) -> None:
    npz_path, _ = model.save(tmp_path / "elm")
    with np.load(npz_path, allow_pickle=False) as stored:
        assert set(stored.files) == {
            "input_weights",
            "biases",
            "output_weights",
            "x_mean",
            "x_std",
            "y_mean",
            "y_std",
            "x_min",
            "x_max",
        }
        for key in stored.files:
            assert stored[key].dtype == np.float64, key
            assert not stored[key].dtype.hasobject


def test_same_seed_same_model_other_seed_other_weights(
    data: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
) -> None:
    x, y = data[0][:300], data[1][:300]
    a = ELMRegressor(20, seed=7).fit(x, y)
    b = ELMRegressor(20, seed=7).fit(x, y)
    c = ELMRegressor(20, seed=8).fit(x, y)
    assert np.array_equal(a.input_weights, b.input_weights) and np.array_equal(a.predict(x), b.predict(x))
    assert not np.array_equal(a.input_weights, c.input_weights)
    assert not np.array_equal(a.biases, c.biases)
    assert a.input_weights.min() >= -1.0 and a.input_weights.max() <= 1.0
    assert a.biases.min() >= 0.0 and a.biases.max() <= 1.0


@pytest.mark.parametrize("activation", ACTIVATIONS)
def test_predict_one_matches_predict(
    activation: str, data: tuple[FloatArray, FloatArray, FloatArray, FloatArray]
) -> None:
    x, y, x_test, _ = data
    m = ELMRegressor(40, activation).fit(x[:500], y[:500])  # type: ignore[arg-type]
    for row in x_test[:5]:
        one = m.predict_one(row)
        assert one.shape == (3,)
        np.testing.assert_allclose(one, m.predict(row[None, :])[0], rtol=1e-12, atol=1e-12)
    assert m.predict_one(list(x_test[0])).shape == (3,)


@pytest.mark.parametrize("activation", ACTIVATIONS)
@pytest.mark.parametrize("clip_inputs", [False, True])
def test_the_native_policy_predicts_as_numpy_does(
    activation: str, clip_inputs: bool, data: tuple[FloatArray, FloatArray, FloatArray, FloatArray]
) -> None:
    x, y, x_test, _ = data
    m = ELMRegressor(130, activation, clip_inputs=clip_inputs).fit(x[:500], y[:500])  # type: ignore[arg-type]
    policy = m.native_policy()
    assert policy is m.native_policy() and policy.hidden == 130  # built once
    # Inside the training range and far outside it (where clipping, if on, holds the output).
    for row in [*x_test[:20], 3.0 * x_test[0], np.array([50.0, -50.0, 0.0, 0.0, 9.0, -9.0])]:
        np.testing.assert_allclose(policy.predict(list(row)), m.predict_one(row), rtol=0.0, atol=1e-12)
    with pytest.raises(InvalidParameterError, match=r"ELM input.*index 2.*finite"):
        policy.predict([0.0, 0.0, float("nan"), 0.0, 0.0, 0.0])


def test_the_native_policy_needs_a_controller_network() -> None:
    rng = np.random.default_rng(2)
    x = rng.uniform(-1.0, 1.0, (100, 4))
    m = ELMRegressor(10).fit(x, x[:, :3])
    with pytest.raises(InvalidParameterError, match=r"6 inputs .* 3 outputs.*4 inputs and 3 outputs"):
        m.native_policy()
    with pytest.raises(InvalidParameterError, match="not fitted"):
        ELMRegressor(10).native_policy()


def test_constant_columns_are_handled() -> None:
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.0, 1.0, (200, 3))
    x[:, 1] = 0.1  # constant input: rounding-level std must not be amplified
    x[:, 2] = 0.0
    y = np.stack([x[:, 0] ** 2, np.full(200, 2.5)], axis=1)  # constant output
    m = ELMRegressor(20).fit(x, y)
    pred = m.predict(x)
    assert np.all(np.isfinite(pred))
    np.testing.assert_allclose(pred[:, 1], 2.5, atol=1e-9)
    assert rmse(pred[:, 0], y[:, 0]) < 0.01


def test_check_columns(model: ELMRegressor) -> None:
    model.check_columns(model.input_columns)
    model.check_columns(model.input_columns, model.output_columns)
    with pytest.raises(InvalidParameterError, match=r"input_columns.*expected.*in_0_mm.*got.*other"):
        model.check_columns(["other", *model.input_columns[1:]])
    with pytest.raises(InvalidParameterError, match="another order"):
        model.check_columns(list(reversed(model.input_columns)))
    with pytest.raises(InvalidParameterError, match=r"output_columns.*missing"):
        model.check_columns(model.input_columns, ["a_mm"])


def test_unit_of() -> None:
    assert (unit_of("command_x_mm"), unit_of("young_pa"), unit_of("time_s"), unit_of("x0")) == (
        "mm",
        "Pa",
        "s",
        "",
    )


GOOD_X = np.zeros((4, 2))
GOOD_Y = np.zeros((4, 1))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"hidden": 0}, "hidden"),
        ({"hidden": -3}, "hidden"),
        ({"hidden": 2.5}, "hidden"),
        ({"hidden": True}, "hidden"),
        ({"activation": "softplus"}, "activation"),
        ({"ridge": -1.0}, "ridge"),
        ({"ridge": float("nan")}, "ridge"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_hyper_parameters_are_named(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(InvalidParameterError, match=f"`{name}`"):
        ELMRegressor(**kwargs)  # type: ignore[arg-type]


def _with(array: FloatArray, index: tuple[int, int], value: float) -> FloatArray:
    copy = array.copy()
    copy[index] = value
    return copy


@pytest.mark.parametrize(
    ("x", "y", "pattern"),
    [
        (_with(GOOD_X, (1, 0), np.nan), GOOD_Y, r"`X` must be finite, got nan at row 1, column 0"),
        (_with(GOOD_X, (2, 1), np.inf), GOOD_Y, r"`X` must be finite, got inf"),
        (GOOD_X, _with(GOOD_Y, (0, 0), -np.inf), r"`Y` must be finite"),
        (np.zeros((0, 2)), np.zeros((0, 1)), r"`X` is empty"),
        (GOOD_X, np.zeros((3, 1)), r"`X` and `Y` must have the same number of rows, got 4 and 3"),
        (np.zeros(4), GOOD_Y, r"`X` must be 2-D"),
        (GOOD_X, np.array([["a"]] * 4), r"`Y` must hold real numbers"),
    ],
)
def test_bad_training_data_is_named(x: object, y: object, pattern: str) -> None:
    with pytest.raises(InvalidParameterError, match=pattern):
        ELMRegressor(hidden=3).fit(x, y)  # type: ignore[arg-type]


def test_bad_prediction_input_is_named(model: ELMRegressor) -> None:
    with pytest.raises(InvalidParameterError, match=r"`X` must have 6 columns .* got 5"):
        model.predict(np.zeros((2, 5)))
    with pytest.raises(InvalidParameterError, match=r"`X` must be finite"):
        model.predict(np.full((1, 6), np.nan))
    with pytest.raises(InvalidParameterError, match=r"`x` must have shape \(6,\), got \(7,\)"):
        model.predict_one(np.zeros(7))
    with pytest.raises(InvalidParameterError, match=r"`x` must be finite"):
        model.predict_one(np.array([0.0, 0.0, np.inf, 0.0, 0.0, 0.0]))
    with pytest.raises(InvalidParameterError, match="not fitted"):
        ELMRegressor().predict(np.zeros((1, 6)))
    with pytest.raises(InvalidParameterError, match="input_columns"):
        ELMRegressor(hidden=3).fit(GOOD_X, GOOD_Y, input_columns=["only_one"])


def test_load_refuses_missing_or_foreign_files(tmp_path: Path, model: ELMRegressor) -> None:
    with pytest.raises(InvalidParameterError, match="no model at"):
        ELMRegressor.load(tmp_path / "nothing")
    npz_path, json_path = model.save(tmp_path / "elm")
    meta = json.loads(json_path.read_text())
    json_path.write_text(json.dumps({**meta, "format_version": 99}))
    with pytest.raises(InvalidParameterError, match="format_version"):
        ELMRegressor.load(tmp_path / "elm")
    json_path.write_text(json.dumps({**meta, "hidden": 10}))  # arrays no longer fit the description
    with pytest.raises(InvalidParameterError, match="input_weights"):
        ELMRegressor.load(tmp_path / "elm")
    json_path.write_text(json.dumps(meta))
    np.savez(npz_path, input_weights=np.zeros(3))
    with pytest.raises(InvalidParameterError, match="lacks the arrays"):
        ELMRegressor.load(tmp_path / "elm")


def test_load_says_what_is_not_a_model_and_never_suggests_unpickling(
    tmp_path: Path, model: ELMRegressor
) -> None:
    npz_path, json_path = model.save(tmp_path / "elm")
    other = tmp_path / "file.bin"
    other.write_bytes(b"not a model")
    with pytest.raises(InvalidParameterError, match=r"'.*file\.bin' is not a needlers model"):
        ELMRegressor.load(other)
    lonely = tmp_path / "lonely.npz"
    np.savez(lonely, a=np.zeros(2))
    with pytest.raises(InvalidParameterError, match=r"lonely\.json' does not exist: .* alone is not"):
        ELMRegressor.load(lonely)
    # Arrays of Python objects beside a valid description: refused without loading them.
    objects = tmp_path / "objects"
    objects.with_suffix(".json").write_text(json_path.read_text())
    arrays = dict(np.load(npz_path))
    arrays["input_weights"] = np.array([{"x": 1}], dtype=object)
    np.savez(objects.with_suffix(".npz"), **arrays)
    with pytest.raises(InvalidParameterError, match="is not a needlers model") as refused:
        ELMRegressor.load(objects)
    assert "pickle" not in str(refused.value)
    objects.with_suffix(".npz").write_bytes(b"PK\x03\x04 broken")
    with pytest.raises(InvalidParameterError, match=r"not a NumPy \.npz archive"):
        ELMRegressor.load(objects)


def test_clipped_inputs_are_held_at_the_training_range(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.0, 1.0, (400, 2))
    y = np.column_stack([np.sin(3 * x[:, 0]), x[:, 1] ** 2])
    clipped = ELMRegressor(30, clip_inputs=True).fit(x, y)
    free = ELMRegressor(30).fit(x, y)
    low, high = clipped.input_range  # type: ignore[misc]
    np.testing.assert_array_equal(low, x.min(axis=0))
    np.testing.assert_array_equal(high, x.max(axis=0))
    far = np.array([[5.0, -7.0]])
    edge = np.array([[high[0], low[1]]])
    # outside the range the clipped model answers as at the nearest edge; the unclipped one extrapolates
    np.testing.assert_allclose(clipped.predict(far), clipped.predict(edge), atol=1e-12)
    np.testing.assert_allclose(clipped.predict_one(far[0]), clipped.predict(edge)[0], atol=1e-12)
    assert not np.allclose(free.predict(far), free.predict(edge))
    inside = x[:10]
    np.testing.assert_array_equal(clipped.predict(inside), free.predict(inside))

    npz_path, json_path = clipped.save(tmp_path / "clipped")
    assert json.loads(json_path.read_text())["clip_inputs"] is True
    loaded = ELMRegressor.load(npz_path)
    assert loaded.clip_inputs
    np.testing.assert_array_equal(loaded.predict(far), clipped.predict(far))


def test_a_model_without_input_range_loads_but_cannot_clip(tmp_path: Path, model: ELMRegressor) -> None:
    npz_path, json_path = model.save(tmp_path / "old")
    with np.load(npz_path) as stored:
        arrays = {k: stored[k] for k in stored.files if k not in ("x_min", "x_max")}
    np.savez(npz_path, **arrays)  # as saved before input ranges were recorded
    old = ELMRegressor.load(npz_path)
    assert old.input_range is None and not old.clip_inputs
    meta = json.loads(json_path.read_text())
    json_path.write_text(json.dumps({**meta, "clip_inputs": True}))
    with pytest.raises(InvalidParameterError, match="x_min"):
        ELMRegressor.load(npz_path)


def test_clip_inputs_must_be_a_bool() -> None:
    with pytest.raises(InvalidParameterError, match="clip_inputs"):
        ELMRegressor(10, clip_inputs=1)  # type: ignore[arg-type]
