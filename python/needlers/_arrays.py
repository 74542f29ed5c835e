"""Input adapters: turn user arrays into the exact float64/int64 layouts the native core expects.

Each function names the parameter, the shape or dtype it expected and what it got.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from needlers.errors import InvalidParameterError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def _shape_text(shape: Sequence[int | None]) -> str:
    return "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"


def float_array(name: str, value: Any, shape: Sequence[int | None]) -> FloatArray:
    """Return ``value`` as a C-contiguous float64 array of ``shape`` (``None`` = any length), all finite."""
    try:
        array = np.asarray(value)
    except Exception as error:  # ragged lists and other non-array input
        raise InvalidParameterError(
            f"`{name}` must be an array of shape {_shape_text(shape)}: {error}"
        ) from None
    if array.dtype == np.bool_ or not (
        np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)
    ):
        raise InvalidParameterError(f"`{name}` must hold real numbers (float64), got dtype {array.dtype}")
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
    array = np.asarray(value)
    if array.size == 0 and array.dtype == np.float64:
        array = array.astype(np.int64)  # an empty Python list arrives as float64
    if not np.issubdtype(array.dtype, np.integer):
        raise InvalidParameterError(f"`{name}` must hold integer indices (int64), got dtype {array.dtype}")
    if array.ndim != len(shape) or any(
        e is not None and e != s for e, s in zip(shape, array.shape, strict=True)
    ):
        raise InvalidParameterError(
            f"`{name}` must have shape {_shape_text(shape)}, got {tuple(array.shape)}"
        )
    result = np.ascontiguousarray(array, dtype=np.int64)
    if result.size and result.min() < 0:
        raise InvalidParameterError(f"`{name}` indices must be >= 0, got {int(result.min())}")
    return result


def vector3(name: str, value: Any) -> tuple[float, float, float]:
    """Return ``value`` as a finite 3-tuple of floats."""
    array = float_array(name, value, (3,))
    return (float(array[0]), float(array[1]), float(array[2]))


def positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float after checking it is finite and > 0 (or >= 0)."""
    number = float(value)
    ok = number >= 0.0 if allow_zero else number > 0.0
    if not np.isfinite(number) or not ok:
        expected = ">= 0" if allow_zero else "> 0"
        raise InvalidParameterError(f"`{name}` must be finite and {expected}, got {value!r}")
    return number


def real(name: str, value: Any) -> float:
    """Return ``value`` as a finite float (range checks are left to the caller or the core)."""
    # ascontiguousarray turns a 0-d array into shape (1,).
    return float(float_array(name, value, ()).reshape(-1)[0])


def integer(name: str, value: Any, *, minimum: int) -> int:
    """Return ``value`` as an int >= ``minimum``; floats and bools are refused, not rounded."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidParameterError(f"`{name}` must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise InvalidParameterError(f"`{name}` must be an integer >= {minimum}, got {value!r}")
    return int(value)
