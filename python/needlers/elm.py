"""Extreme Learning Machine regression (Huang, Zhu and Siew 2006).

One hidden layer whose input weights ``W ~ U(-1, 1)`` and biases ``b ~ U(0, 1)`` are drawn once and never
trained; only the output weights ``beta`` are fitted, by linear least squares on the hidden activations
``H = g(X_s W^T + b)`` of the standardised inputs ``X_s``. With ``ridge = alpha > 0`` the problem becomes
``min |H beta - T|^2 + alpha |beta|^2``, i.e. ``beta = (H^T H + I / C)^-1 H^T T`` with ``C = 1 / alpha``,
solved as the augmented least-squares system ``[H; sqrt(alpha) I] beta = [T; 0]`` (no explicit inverse,
and better conditioned than the normal equations).

``fit`` records each input column's training range (``x_min``, ``x_max``); with ``clip_inputs=True``
inference clamps inputs to it, so a state outside the data cannot drive the sigmoids into extrapolation
(a closed loop that has drifted off its training distribution then gets the command of the nearest state
it has seen instead of an arbitrary one).

A model is stored without pickle: ``<path>.npz`` holds only float64 arrays, ``<path>.json`` the column
names with units, hyper-parameters and provenance (``scene``, ``dataset``).
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from needlers import _core
from needlers._arrays import integer, positive, shown
from needlers.errors import InvalidParameterError, SolverError

FloatArray = npt.NDArray[np.float64]
Activation = Literal["sigmoid", "tanh", "relu"]

ACTIVATIONS: tuple[str, ...] = ("sigmoid", "tanh", "relu")
#: Most hidden neurons of a model: 12 times the largest the recipes try (800).
MAX_HIDDEN = 10_000
FORMAT_NAME = "needlers-elm"
FORMAT_VERSION = 1
_ARRAY_KEYS = ("input_weights", "biases", "output_weights", "x_mean", "x_std", "y_mean", "y_std")
# Absent from models saved before input ranges were recorded; such models cannot clip.
_RANGE_KEYS = ("x_min", "x_max")
# Unit suffixes of the package's external names (`depth_mm`, `young_pa`, ...).
_UNITS = {"mm": "mm", "um": "um", "m": "m", "s": "s", "ms": "ms", "pa": "Pa", "n": "N", "rad": "rad"}


def unit_of(column: str) -> str:
    """The unit named by a column's suffix (``command_x_mm`` -> ``mm``), ``""`` when it names none."""
    _, sep, suffix = column.rpartition("_")
    return _UNITS.get(suffix.lower(), "") if sep else ""


def _matrix(name: str, value: Any, columns: int | None = None) -> FloatArray:
    """``value`` as a finite, non-empty, C-contiguous float64 matrix (rows = samples)."""
    try:
        array = np.asarray(value)
    except Exception as error:  # ragged lists and other non-array input
        raise InvalidParameterError(f"`{name}` must be a 2-D array (rows = samples): {error}") from None
    if array.dtype == np.bool_ or not (
        np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)
    ):
        raise InvalidParameterError(f"`{name}` must hold real numbers, got dtype {array.dtype}")
    if array.ndim != 2:
        raise InvalidParameterError(
            f"`{name}` must be 2-D with shape (rows, columns), got shape {tuple(array.shape)}"
        )
    if array.shape[0] == 0:
        raise InvalidParameterError(f"`{name}` is empty: expected at least one row, got shape {array.shape}")
    if columns is not None and array.shape[1] != columns:
        raise InvalidParameterError(
            f"`{name}` must have {columns} columns (one per model input), got {array.shape[1]}"
        )
    if array.shape[1] == 0:
        raise InvalidParameterError(f"`{name}` must have at least one column, got shape {array.shape}")
    result = np.ascontiguousarray(array, dtype=np.float64)
    finite = np.isfinite(result)
    if not finite.all():
        row, col = (int(i) for i in np.argwhere(~finite)[0])
        raise InvalidParameterError(
            f"`{name}` must be finite, got {result[row, col]} at row {row}, column {col}"
        )
    return result


def _column_names(name: str, value: Sequence[str] | None, count: int, prefix: str) -> list[str]:
    if value is None:
        return [f"{prefix}{i}" for i in range(count)]
    names = list(value)
    if len(names) != count or not all(isinstance(n, str) and n for n in names):
        raise InvalidParameterError(f"`{name}` must be {count} non-empty strings, got {names!r}")
    if len(set(names)) != len(names):
        raise InvalidParameterError(f"`{name}` must not repeat a name, got {names!r}")
    return names


def _standardise(data: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Column means and standard deviations; a constant column gets scale 1 so it maps to 0, not NaN."""
    mean = data.mean(axis=0)
    std = data.std(axis=0)
    # Relative threshold: a constant column of 0.1 has a rounding-level std (~1e-17), which must not
    # be blown up to unit variance.
    constant = std <= 1e-12 * np.maximum(np.abs(mean), np.finfo(np.float64).tiny)
    std[constant] = 1.0
    return mean, std


def _check_hyper(hidden: Any, activation: Any, ridge: Any, seed: Any) -> tuple[int, str, float, int]:
    if not (isinstance(activation, str) and activation in ACTIVATIONS):
        raise InvalidParameterError(
            f"`activation` must be one of {list(ACTIVATIONS)}, got {shown(activation)}"
        )
    return (
        integer("hidden", hidden, minimum=1, maximum=MAX_HIDDEN),
        activation,
        positive("ridge", ridge, allow_zero=True),
        integer("seed", seed, minimum=0),
    )


class ELMRegressor:
    """Single-hidden-layer ELM mapping ``n_inputs`` columns to ``n_outputs`` columns.

    ``ridge = 0`` solves plain least squares (the pseudo-inverse solution ``beta = pinv(H) T``);
    ``ridge > 0`` adds Tikhonov regularisation ``alpha = ridge`` (``C = 1 / ridge`` in the ELM papers).
    The same ``seed`` always draws the same hidden layer. ``clip_inputs`` clamps inputs to the training
    range at inference. ``hidden`` is 1 to :data:`MAX_HIDDEN`. A prediction that overflows (an input far
    outside the training data) raises :class:`~needlers.errors.InvalidParameterError` instead of
    returning infinities.
    """

    def __init__(
        self,
        hidden: int = 25,
        activation: Activation = "sigmoid",
        ridge: float = 0.0,
        seed: int = 0,
        *,
        clip_inputs: bool = False,
    ) -> None:
        self.hidden, self.activation, self.ridge, self.seed = _check_hyper(hidden, activation, ridge, seed)
        if not isinstance(clip_inputs, bool):
            raise InvalidParameterError(f"`clip_inputs` must be True or False, got {clip_inputs!r}")
        self.clip_inputs = clip_inputs
        self.input_columns: list[str] = []
        self.output_columns: list[str] = []
        # Provenance read back by `load` (dataset checksum, RMSE, ...); empty for a freshly fitted model.
        self.metadata: dict[str, Any] = {}
        self._arrays: dict[str, FloatArray] | None = None
        self._policy: _core.ElmPolicy | None = None

    # ----------------------------------------------------------------------------------------------------
    # fitting

    def fit(
        self,
        X: npt.ArrayLike,  # noqa: N803 (scikit-learn convention)
        Y: npt.ArrayLike,  # noqa: N803
        *,
        input_columns: Sequence[str] | None = None,
        output_columns: Sequence[str] | None = None,
    ) -> ELMRegressor:
        """Draw the hidden layer from ``seed`` and solve the output weights; returns ``self``."""
        x = _matrix("X", X)
        y = _matrix("Y", Y)
        if x.shape[0] != y.shape[0]:
            raise InvalidParameterError(
                f"`X` and `Y` must have the same number of rows, got {x.shape[0]} and {y.shape[0]}"
            )
        inputs = _column_names("input_columns", input_columns, x.shape[1], "x")
        outputs = _column_names("output_columns", output_columns, y.shape[1], "y")

        rng = np.random.default_rng(self.seed)
        # Drawn as in the original code: one row of input weights per neuron, then the biases.
        weights = rng.uniform(-1.0, 1.0, size=(self.hidden, x.shape[1]))
        biases = rng.uniform(0.0, 1.0, size=self.hidden)
        x_mean, x_std = _standardise(x)
        y_mean, y_std = _standardise(y)
        hidden = self._activate((x - x_mean) / x_std @ weights.T + biases)
        target = (y - y_mean) / y_std
        if self.ridge > 0.0:
            hidden = np.vstack([hidden, math.sqrt(self.ridge) * np.eye(self.hidden)])
            target = np.vstack([target, np.zeros((self.hidden, target.shape[1]))])
        try:
            beta = np.linalg.lstsq(hidden, target, rcond=None)[0]
        except np.linalg.LinAlgError as error:
            raise SolverError(f"ELM output-weight least squares failed: {error}") from None
        if not np.all(np.isfinite(beta)):
            raise SolverError("ELM output weights are not finite; try `ridge` > 0 or fewer `hidden` neurons")

        self.input_columns, self.output_columns = inputs, outputs
        self.metadata = {}
        self._set_arrays(
            {
                "input_weights": weights,
                "biases": biases,
                "output_weights": np.ascontiguousarray(beta),
                "x_mean": x_mean,
                "x_std": x_std,
                "y_mean": y_mean,
                "y_std": y_std,
                "x_min": x.min(axis=0),
                "x_max": x.max(axis=0),
            }
        )
        return self

    def _activate(self, z: FloatArray) -> FloatArray:
        if self.activation == "sigmoid":
            return 0.5 + 0.5 * np.tanh(0.5 * z)  # = 1 / (1 + exp(-z)) without overflow warnings
        if self.activation == "tanh":
            return np.tanh(z)
        return np.maximum(z, 0.0)

    def _set_arrays(self, arrays: dict[str, FloatArray]) -> None:
        """Keep the stored arrays and fold scaling into the weights for inference.

        ``y = g(x W_f + b_f) B_f + c``: standardisation is absorbed into ``W_f, b_f, B_f, c``; for the
        sigmoid ``g(z) = 1/2 + tanh(z / 2) / 2`` the halves are absorbed too, leaving one ``tanh``.
        """
        self._arrays = arrays
        self._policy = None
        w, b, beta = arrays["input_weights"], arrays["biases"], arrays["output_weights"]
        w_f = (w / arrays["x_std"]).T
        b_f = b - (arrays["x_mean"] / arrays["x_std"]) @ w.T
        out = beta * arrays["y_std"]
        offset = arrays["y_mean"].copy()
        if self.activation == "sigmoid":
            w_f, b_f = 0.5 * w_f, 0.5 * b_f
            offset = offset + 0.5 * out.sum(axis=0)
            out = 0.5 * out
        self._w_f = np.ascontiguousarray(w_f)
        self._b_f = np.ascontiguousarray(b_f)
        self._out = np.ascontiguousarray(out)
        self._offset = offset
        self._n_in = w.shape[1]
        self._relu = self.activation == "relu"
        self._clip: tuple[FloatArray, FloatArray] | None = (
            (arrays["x_min"], arrays["x_max"]) if self.clip_inputs else None
        )

    # ----------------------------------------------------------------------------------------------------
    # inference

    @property
    def fitted(self) -> bool:
        return self._arrays is not None

    def _require_fitted(self) -> dict[str, FloatArray]:
        if self._arrays is None:
            raise InvalidParameterError(
                "this ELMRegressor is not fitted: call fit(X, Y) or ELMRegressor.load"
            )
        return self._arrays

    @property
    def input_range(self) -> tuple[FloatArray, FloatArray] | None:
        """Per-input ``(min, max)`` of the training data (copies); ``None`` for a model saved without it."""
        arrays = self._require_fitted()
        if "x_min" not in arrays:
            return None
        return arrays["x_min"].copy(), arrays["x_max"].copy()

    def native_policy(self) -> _core.ElmPolicy:
        """The fitted network as a native ``needlers._core.ElmPolicy``, built once and kept: the form the
        control loop evaluates inside the simulator's step (:meth:`needlers.simulation.Simulator.step_elm`).

        The learned controller's network maps (effector mm, error mm) to a command (mm): 6 inputs and 3
        outputs; another shape raises :class:`~needlers.errors.InvalidParameterError`."""
        arrays = self._require_fitted()
        if self._policy is None:
            n_in, n_out = arrays["input_weights"].shape[1], arrays["output_weights"].shape[1]
            if (n_in, n_out) != (6, 3):
                raise InvalidParameterError(
                    f"a controller network maps 6 inputs (effector, error) to 3 outputs (command), "
                    f"this model has {n_in} inputs and {n_out} outputs"
                )
            clip = (None, None) if self._clip is None else self._clip
            self._policy = _core.ElmPolicy(
                self._w_f.ravel(),
                self._b_f,
                self._out.ravel(),
                self._offset,
                "relu" if self._relu else "tanh",
                *clip,
            )
        return self._policy

    def with_inputs_fixed(self, values: Mapping[str, float]) -> ELMRegressor:
        """The same network with the named inputs held at ``values``: a model of the other inputs only.

        The fixed inputs' terms of the hidden layer are constant, so they fold exactly into its biases
        (after clipping to the training range when the model clips): the reduced model predicts what this
        one predicts with those values. This is how a network that takes scene parameters runs in the
        native step, which takes the effector and error only. Unknown names are refused.
        """
        arrays = self._require_fitted()
        unknown = [name for name in values if name not in self.input_columns]
        if unknown:
            raise InvalidParameterError(
                f"`values` names inputs the model does not take: {unknown}; "
                f"its inputs are {self.input_columns}"
            )
        fixed = [i for i, name in enumerate(self.input_columns) if name in values]
        kept = [i for i, name in enumerate(self.input_columns) if name not in values]
        given = np.array([float(values[self.input_columns[i]]) for i in fixed])
        if self.clip_inputs and "x_min" in arrays:
            given = np.clip(given, arrays["x_min"][fixed], arrays["x_max"][fixed])
        standard = (given - arrays["x_mean"][fixed]) / arrays["x_std"][fixed]
        weights = arrays["input_weights"]
        reduced = {key: value.copy() for key, value in arrays.items()}
        reduced["biases"] = arrays["biases"] + weights[:, fixed] @ standard
        reduced["input_weights"] = np.ascontiguousarray(weights[:, kept])
        for key in ("x_mean", "x_std", "x_min", "x_max"):
            if key in arrays:
                reduced[key] = arrays[key][kept].copy()
        model = ELMRegressor(
            hidden=self.hidden,
            activation=self.activation,  # type: ignore[arg-type]
            ridge=self.ridge,
            seed=self.seed,
            clip_inputs=self.clip_inputs,
        )
        model.input_columns = [self.input_columns[i] for i in kept]
        model.output_columns = list(self.output_columns)
        model.metadata = dict(self.metadata)
        model._set_arrays(reduced)
        return model

    @property
    def n_inputs(self) -> int:
        return int(self._require_fitted()["input_weights"].shape[1])

    @property
    def n_outputs(self) -> int:
        return int(self._require_fitted()["output_weights"].shape[1])

    @property
    def input_weights(self) -> FloatArray:
        """Hidden-layer weights, shape ``(hidden, n_inputs)``, acting on standardised inputs (a copy)."""
        return self._require_fitted()["input_weights"].copy()

    @property
    def biases(self) -> FloatArray:
        """Hidden-layer biases, shape ``(hidden,)`` (a copy)."""
        return self._require_fitted()["biases"].copy()

    @property
    def output_weights(self) -> FloatArray:
        """``beta``, shape ``(hidden, n_outputs)``, producing standardised outputs (a copy)."""
        return self._require_fitted()["output_weights"].copy()

    def predict(self, X: npt.ArrayLike) -> FloatArray:  # noqa: N803
        """Predict ``(rows, n_outputs)`` from ``(rows, n_inputs)``."""
        self._require_fitted()
        x = _matrix("X", X, self._n_in)
        if self._clip is not None:
            x = np.clip(x, *self._clip)
        z = x @ self._w_f + self._b_f
        h = np.maximum(z, 0.0) if self._relu else np.tanh(z)
        result: FloatArray = h @ self._out + self._offset
        if not np.all(np.isfinite(result)):
            row = int(np.argwhere(~np.isfinite(result))[0][0])
            raise InvalidParameterError(
                f"`X` row {row} ({x[row].tolist()}) is so far outside the training data that the prediction "
                "overflows"
            )
        return result

    def predict_one(self, x: npt.ArrayLike) -> FloatArray:
        """Predict one sample ``(n_inputs,) -> (n_outputs,)`` with as little overhead as possible.

        Meant for the control loop: the input is checked for length and finiteness only.
        """
        if self._arrays is None:
            self._require_fitted()
        v = np.asarray(x)
        if v.dtype.kind not in "iuf":  # strings and complex numbers are refused, not converted
            raise InvalidParameterError(f"`x` must hold real numbers, got dtype {v.dtype}: {shown(x)}")
        if v.shape != (self._n_in,):
            raise InvalidParameterError(f"`x` must have shape ({self._n_in},), got {v.shape}")
        v = v.astype(np.float64, copy=False)
        # The sum of the entries is finite exactly when every entry is (barring overflow near 1e308).
        if not math.isfinite(v.sum()):
            raise InvalidParameterError(f"`x` must be finite, got {v.tolist()}")
        if self._clip is not None:
            v = np.minimum(np.maximum(v, self._clip[0]), self._clip[1])
        z = v @ self._w_f + self._b_f
        h = np.maximum(z, 0.0) if self._relu else np.tanh(z)
        result: FloatArray = h @ self._out + self._offset
        if not math.isfinite(result.sum()):
            raise InvalidParameterError(
                f"`x` = {v.tolist()} is so far outside the training data that the prediction overflows"
            )
        return result

    def check_columns(
        self, input_columns: Sequence[str], output_columns: Sequence[str] | None = None
    ) -> None:
        """Refuse data whose input (and, if given, output) columns differ from the model's, in order."""
        self._require_fitted()
        for name, expected, got in (
            ("input_columns", self.input_columns, input_columns),
            ("output_columns", self.output_columns, output_columns),
        ):
            if got is None:
                continue
            got_list = list(got)
            if got_list != expected:
                missing = [c for c in expected if c not in got_list]
                extra = [c for c in got_list if c not in expected]
                detail = f"; missing {missing}" if missing else ""
                detail += f"; unexpected {extra}" if extra else ""
                if not missing and not extra:
                    detail = "; same names in another order"
                raise InvalidParameterError(
                    f"`{name}` do not match the model: expected {expected}, got {got_list}{detail}"
                )

    def __repr__(self) -> str:
        state = f"{self.n_inputs}->{self.n_outputs}" if self.fitted else "unfitted"
        return (
            f"ELMRegressor(hidden={self.hidden}, activation={self.activation!r}, ridge={self.ridge}, "
            f"seed={self.seed}, clip_inputs={self.clip_inputs}; {state})"
        )

    # ----------------------------------------------------------------------------------------------------
    # persistence

    @staticmethod
    def paths(path: str | Path, *, parameter: str = "path") -> tuple[Path, Path]:
        """The ``(.npz, .json)`` pair for ``path``; a trailing ``.npz`` or ``.json`` is ignored. A ``path``
        that is no ``str`` or ``os.PathLike`` is refused, naming ``parameter``."""
        if not isinstance(path, (str, os.PathLike)):
            raise InvalidParameterError(f"`{parameter}` must be a str or os.PathLike, got {shown(path)}")
        base = Path(path)
        if base.suffix in (".npz", ".json"):
            base = base.with_suffix("")
        return base.with_name(base.name + ".npz"), base.with_name(base.name + ".json")

    def save(
        self,
        path: str | Path,
        *,
        scene: Mapping[str, Any] | None = None,
        dataset: Mapping[str, Any] | None = None,
        train_rmse: Mapping[str, float] | None = None,
        test_rmse: Mapping[str, float] | None = None,
        extra: Mapping[str, Any] | None = None,
    ) -> tuple[Path, Path]:
        """Write ``<path>.npz`` (float64 arrays only) and ``<path>.json``; returns both paths.

        ``scene`` (``{"name", "sha256"}``, see :func:`needlers.provenance.scene_record`) and ``dataset``
        (``{"path", "manifest_sha256"}``) say what the model was trained on; ``train_rmse``/``test_rmse``
        map a name (e.g. ``x_mm``, ``overall_mm``) to an RMSE in the output units; ``extra`` is any
        JSON-serialisable provenance (split, row counts, recipe, ...).
        """
        from needlers import __version__

        arrays = self._require_fitted()
        npz_path, json_path = self.paths(path)
        metadata: dict[str, Any] = {
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "package_version": __version__,
            "hidden": self.hidden,
            "activation": self.activation,
            "ridge": self.ridge,
            "seed": self.seed,
            "clip_inputs": self.clip_inputs,
            "input_columns": [{"name": c, "unit": unit_of(c)} for c in self.input_columns],
            "output_columns": [{"name": c, "unit": unit_of(c)} for c in self.output_columns],
            "scaling": {
                "method": "standard",
                "description": "u_s = (u - mean) / std per column (population std); std of a constant "
                "column set to 1; arrays x_mean, x_std, y_mean, y_std in the .npz",
            },
            "arrays": {key: list(value.shape) for key, value in arrays.items()},
            "scene": _json_mapping("scene", scene),
            "dataset": _json_mapping("dataset", dataset),
            "train_rmse": _rmse_dict("train_rmse", train_rmse),
            "test_rmse": _rmse_dict("test_rmse", test_rmse),
            "extra": _json_mapping("extra", extra) or {},
        }
        text = json.dumps(metadata, indent=2, allow_nan=False)
        npz_path.parent.mkdir(parents=True, exist_ok=True)
        with npz_path.open("wb") as handle:  # a file handle stops numpy from appending another suffix
            np.savez(handle, **arrays)  # type: ignore[arg-type]  # numpy stubs type `allow_pickle` into **kwds
        json_path.write_text(text + "\n", encoding="utf-8")
        self.metadata = metadata
        return npz_path, json_path

    @classmethod
    def load(cls, path: str | Path, *, parameter: str = "path") -> ELMRegressor:
        """Read a model written by :meth:`save` (no pickle is ever loaded).

        Errors name ``path`` as ``parameter`` (a caller passing its own argument names it so)."""
        npz_path, json_path = cls.paths(path, parameter=parameter)
        _check_model_files(Path(path), npz_path, json_path, parameter)
        try:
            metadata = json.loads(json_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            raise InvalidParameterError(
                f"`{parameter}`: {str(json_path)!r} is not a needlers model description: "
                f"not valid JSON ({error})"
            ) from None
        if not isinstance(metadata, dict) or metadata.get("format") != FORMAT_NAME:
            raise InvalidParameterError(
                f"`{parameter}`: {str(json_path)!r} is not a needlers model description "
                f'(no "format": "{FORMAT_NAME}" entry){_MODEL_FILES}'
            )
        if metadata.get("format_version") != FORMAT_VERSION:
            raise InvalidParameterError(
                f"`{parameter}`: {str(json_path)!r} has format_version {metadata.get('format_version')!r}, "
                f"this package reads {FORMAT_VERSION}"
            )
        try:
            model = cls(
                metadata["hidden"],
                metadata["activation"],
                metadata["ridge"],
                metadata["seed"],
                clip_inputs=metadata.get("clip_inputs", False),
            )
            inputs = [str(c["name"]) for c in metadata["input_columns"]]
            outputs = [str(c["name"]) for c in metadata["output_columns"]]
        except (KeyError, TypeError) as error:
            raise InvalidParameterError(
                f"`{parameter}`: {str(json_path)!r} lacks the entry {error}"
            ) from None

        arrays = _read_model_arrays(npz_path, parameter)
        missing = [key for key in _ARRAY_KEYS if key not in arrays]
        ranges = [key for key in _RANGE_KEYS if key in arrays]
        if (ranges and len(ranges) != len(_RANGE_KEYS)) or (model.clip_inputs and not ranges):
            missing += [key for key in _RANGE_KEYS if key not in arrays]
        if missing:
            raise InvalidParameterError(
                f"`{parameter}`: {str(npz_path)!r} is not a needlers model: it lacks the arrays {missing}"
            )
        n_in, n_out, hidden = len(inputs), len(outputs), model.hidden
        expected = {
            "input_weights": (hidden, n_in),
            "biases": (hidden,),
            "output_weights": (hidden, n_out),
            "x_mean": (n_in,),
            "x_std": (n_in,),
            "y_mean": (n_out,),
            "y_std": (n_out,),
            **{key: (n_in,) for key in ranges},
        }
        for key, shape in expected.items():
            array = arrays[key]
            if array.dtype != np.float64 or array.shape != shape or not np.all(np.isfinite(array)):
                raise InvalidParameterError(
                    f"`{parameter}`: array {key!r} in {str(npz_path)!r} must be finite float64 "
                    f"of shape {shape}, "
                    f"got {array.dtype} {array.shape}"
                )
        for key in ("x_std", "y_std"):
            if not np.all(arrays[key] > 0.0):
                raise InvalidParameterError(
                    f"`{parameter}`: array {key!r} in {str(npz_path)!r} must hold scales > 0, "
                    f"got {arrays[key].tolist()}"
                )
        model.input_columns = _column_names("input_columns", inputs, n_in, "x")
        model.output_columns = _column_names("output_columns", outputs, n_out, "y")
        model._set_arrays({key: np.ascontiguousarray(arrays[key]) for key in expected})
        model.metadata = metadata
        return model


_MODEL_FILES = "; a model is a <name>.npz + <name>.json pair written by `needlers train`"


def _check_model_files(given: Path, npz_path: Path, json_path: Path, parameter: str) -> None:
    """Both files of the model at ``given`` exist, or an error saying which is missing or why ``given`` is
    not a model."""
    if given.is_file() and given.suffix not in (".npz", ".json"):
        raise InvalidParameterError(
            f"`{parameter}`: {str(given)!r} is not a needlers model{_MODEL_FILES} "
            "(pass either file, or <name>)"
        )
    present = [file for file in (npz_path, json_path) if file.is_file()]
    if not present:
        raise InvalidParameterError(
            f"`{parameter}`: no model at {str(given)!r}: "
            f"neither {str(npz_path)!r} nor {str(json_path)!r} exists"
            f"{_MODEL_FILES}"
        )
    for file in (npz_path, json_path):
        if file not in present:
            raise InvalidParameterError(
                f"`{parameter}`: {str(file)!r} does not exist: "
                f"{str(present[0])!r} alone is not a needlers model"
                f"{_MODEL_FILES}"
            )


def _read_model_arrays(npz_path: Path, parameter: str) -> dict[str, np.ndarray[Any, Any]]:
    """The model arrays stored in ``npz_path`` (never unpickling anything)."""
    try:
        stored = np.load(npz_path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise InvalidParameterError(
            f"`{parameter}`: {str(npz_path)!r} is not a needlers model: not a NumPy .npz archive ({error})"
        ) from None
    if not isinstance(stored, np.lib.npyio.NpzFile):
        raise InvalidParameterError(
            f"`{parameter}`: {str(npz_path)!r} is not a needlers model: a single array, not a .npz archive"
        )
    arrays: dict[str, np.ndarray[Any, Any]] = {}
    with stored:
        for key in (*_ARRAY_KEYS, *_RANGE_KEYS):
            if key not in stored:
                continue
            try:
                arrays[key] = stored[key]
            except (OSError, ValueError, zipfile.BadZipFile):  # corrupt, or objects needing unpickling
                raise InvalidParameterError(
                    f"`{parameter}`: {str(npz_path)!r} is not a needlers model: "
                    f"its array {key!r} is not stored "
                    "as plain numbers (a model holds float64 arrays only)"
                ) from None
    return arrays


def _json_mapping(name: str, value: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """``value`` as a dict that JSON can write (finite numbers only), or an error naming ``name``."""
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise InvalidParameterError(f"`{name}` must be a mapping (JSON object), got {shown(value)}")
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as error:
        raise InvalidParameterError(f"`{name}` must be JSON-serialisable and finite: {error}") from None
    return dict(value)


def _rmse_dict(name: str, value: Mapping[str, float] | None) -> dict[str, float] | None:
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise InvalidParameterError(f"`{name}` must map names to RMSE values, got {shown(value)}")
    return {str(k): positive(f"{name}[{k!r}]", v, allow_zero=True) for k, v in value.items()}


__all__ = ["ACTIVATIONS", "MAX_HIDDEN", "Activation", "ELMRegressor", "unit_of"]
