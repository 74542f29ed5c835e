"""Input adapters: turn user values into the exact float64/int64 layouts the native core expects.

Each function names the parameter, the shape, dtype or range it expected and what it got. Numbers are
taken as they are: a bool, a string of digits or a complex number is refused, never converted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from needlers.errors import InvalidParameterError

#: Largest iteration limit a solver accepts (``max_iter``): far more than any converging solve needs.
MAX_SOLVER_ITERATIONS = 10_000

_INT64_MAX = int(np.iinfo(np.int64).max)
# Longest repr of a value shown in an error message.
_SHOWN_CHARACTERS = 80

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def _shape_text(shape: Sequence[int | None]) -> str:
    """``(3,)``, ``(N, 3)``: the shape as Python writes a tuple, ``N`` for any length."""
    items = ["N" if s is None else str(s) for s in shape]
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


def shown(value: Any) -> str:
    """``repr(value)``, cut to a readable length for error messages."""
    text = repr(value)
    return text if len(text) <= _SHOWN_CHARACTERS else text[: _SHOWN_CHARACTERS - 3] + "..."


def float_array(name: str, value: Any, shape: Sequence[int | None]) -> FloatArray:
    """Return ``value`` as a C-contiguous float64 array of ``shape`` (``None`` = any length), all finite."""
    try:
        array = np.asarray(value)
    except Exception as error:  # ragged lists and other non-array input
        raise InvalidParameterError(
            f"`{name}` must be an array of shape {_shape_text(shape)}: {error}"
        ) from None
    real_dtype = np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)
    if array.dtype == np.bool_ or holds_bools(value) or not real_dtype:
        got = "bools" if real_dtype else f"dtype {array.dtype}"
        raise InvalidParameterError(f"`{name}` must hold real numbers (float64), got {got}: {shown(value)}")
    if array.ndim != len(shape) or any(
        e is not None and e != s for e, s in zip(shape, array.shape, strict=True)
    ):
        raise InvalidParameterError(
            f"`{name}` must have shape {_shape_text(shape)}, got {tuple(array.shape)}"
        )
    result = np.ascontiguousarray(array, dtype=np.float64)
    if not np.all(np.isfinite(result)):
        bad = np.argwhere(~np.isfinite(result))[0]
        raise InvalidParameterError(
            f"`{name}` must be finite, got {result[tuple(bad)]} at index {tuple(int(i) for i in bad)}"
        )
    return result


def index_array(name: str, value: Any, shape: Sequence[int | None]) -> IntArray:
    """Return ``value`` as a C-contiguous int64 array of ``shape``; float input is refused, not rounded."""
    try:
        array = np.asarray(value)
    except Exception as error:  # ragged lists and other non-array input
        raise InvalidParameterError(
            f"`{name}` must be an integer array of shape {_shape_text(shape)}: {error}"
        ) from None
    if array.size == 0 and array.dtype == np.float64:
        array = array.astype(np.int64)  # an empty Python list arrives as float64
    if holds_bools(value) or not np.issubdtype(array.dtype, np.integer):
        got = "bools" if np.issubdtype(array.dtype, np.integer) else f"dtype {array.dtype}"
        raise InvalidParameterError(f"`{name}` must hold integer indices (int64), got {got}: {shown(value)}")
    if array.ndim != len(shape) or any(
        e is not None and e != s for e, s in zip(shape, array.shape, strict=True)
    ):
        raise InvalidParameterError(
            f"`{name}` must have shape {_shape_text(shape)}, got {tuple(array.shape)}"
        )
    if array.size and array.max() > _INT64_MAX:  # uint64 beyond int64
        raise InvalidParameterError(f"`{name}` indices must be at most {_INT64_MAX}, got {int(array.max())}")
    result = np.ascontiguousarray(array, dtype=np.int64)
    if result.size and result.min() < 0:
        raise InvalidParameterError(f"`{name}` indices must be >= 0, got {int(result.min())}")
    return result


def holds_bools(value: Any) -> bool:
    """Whether a (nested) list or tuple holds a bool, which NumPy would silently turn into 0 or 1."""
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, (list, tuple)):
        return any(holds_bools(item) for item in value)
    return False


def vector3(name: str, value: Any) -> tuple[float, float, float]:
    """Return ``value`` as a finite 3-tuple of floats."""
    array = float_array(name, value, (3,))
    return (float(array[0]), float(array[1]), float(array[2]))


def real(name: str, value: Any) -> float:
    """Return ``value`` as a finite float (range checks are left to the caller or the core).

    Python and NumPy ints and floats are accepted (a 0-d array too); bools, strings, bytes, complex
    numbers and ``None`` are refused.
    """
    number = value.item() if isinstance(value, np.ndarray) and value.ndim == 0 else value
    if isinstance(number, (bool, np.bool_)) or not isinstance(number, (int, float, np.integer, np.floating)):
        raise InvalidParameterError(f"`{name}` must be a real number, got {shown(value)}")
    try:
        result = float(number)
    except OverflowError:  # an int beyond the float range
        result = math.inf
    if not math.isfinite(result):
        raise InvalidParameterError(f"`{name}` must be finite, got {shown(value)}")
    return result


def positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float after checking it is a finite real number > 0 (or >= 0)."""
    number = real(name, value)
    if not (number >= 0.0 if allow_zero else number > 0.0):
        expected = ">= 0" if allow_zero else "> 0"
        raise InvalidParameterError(f"`{name}` must be finite and {expected}, got {shown(value)}")
    return number


def integer(name: str, value: Any, *, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int in ``[minimum, maximum]``; floats and bools are refused, not rounded."""
    expected = f"an integer >= {minimum}" + ("" if maximum is None else f" and <= {maximum}")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidParameterError(f"`{name}` must be {expected}, got {shown(value)}")
    if value < minimum or (maximum is not None and value > maximum):
        raise InvalidParameterError(f"`{name}` must be {expected}, got {shown(value)}")
    return int(value)


def flag(name: str, value: Any) -> bool:
    """Return ``value`` if it is a bool (Python's or NumPy's); 0, 1, ``None`` and strings are refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidParameterError(f"`{name}` must be True or False, got {shown(value)}")
    return bool(value)
