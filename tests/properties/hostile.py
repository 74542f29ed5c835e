"""Strategies of hostile inputs and the check that a refusal is typed and says what was wrong.

Imported by the property tests (not collected). A refusal must be a ``NeedlersError`` subclass whose
message names the parameter and, for a scalar, shows the value it got.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np
from hypothesis import strategies as st

from needlers.errors import NeedlersError

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])

# Values that are no number at all, or a number in disguise that must not be coerced.
NOT_A_NUMBER = st.one_of(
    st.none(),
    st.booleans(),
    st.complex_numbers(allow_nan=False, allow_infinity=False).filter(lambda z: z.imag != 0.0),
    st.binary(max_size=4),
    st.text(max_size=4),
    st.sampled_from(["3e4", "0.01", "1", "nan", "inf"]),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.lists(st.floats(allow_nan=False), max_size=2),
)

# Values that are not an integer count (floats, even integral ones, and bools are refused, not rounded).
NOT_AN_INTEGER = st.one_of(
    NOT_A_NUMBER.filter(lambda v: not isinstance(v, list)),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1.0, 2.5, np.float64(3.0)]),
)

# Integers no array or loop of this package may be sized by.
HUGE_INTEGERS = st.one_of(
    st.integers(min_value=10**7, max_value=2**64 + 1), st.sampled_from([2**31, 2**40, 2**63, 2**64])
)


def positive_reals(low: float, high: float) -> st.SearchStrategy[float]:
    """Finite floats in ``[low, high]`` (``low > 0``), sampled log-uniformly."""
    return st.floats(math.log(low), math.log(high)).map(math.exp)


def bad_positive_reals() -> st.SearchStrategy[Any]:
    """Anything a parameter that must be a finite real > 0 has to refuse."""
    return st.one_of(
        NOT_A_NUMBER, NON_FINITE, st.floats(max_value=0.0, allow_nan=False, allow_infinity=False)
    )


def bad_vectors3() -> st.SearchStrategy[Any]:
    """Anything that is not three finite real numbers."""
    return st.one_of(
        NOT_A_NUMBER.filter(lambda v: not (isinstance(v, list) and len(v) == 3)),
        st.lists(st.floats(-1.0, 1.0), min_size=0, max_size=6).filter(lambda v: len(v) != 3),
        st.tuples(NON_FINITE, st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
        st.tuples(st.floats(-1.0, 1.0), st.complex_numbers(max_magnitude=1.0), st.floats(-1.0, 1.0)).filter(
            lambda v: v[1].imag != 0.0
        ),
        st.sampled_from([("0", "0", "0.01"), (True, False, True), [[0.0, 0.0, 0.01]], np.zeros((3, 1))]),
    )


_NUMBER = re.compile(r"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


def shows(message: str, value: Any) -> bool:
    """Whether ``message`` shows ``value``: its repr or str, or for a real number any spelling of it
    (``1`` for ``1.0``, Rust's positional ``0.0001`` for ``1e-4``, ``NaN``, ``inf``)."""
    if repr(value) in message or str(value) in message:
        return True
    if isinstance(value, (float, np.floating)) and not isinstance(value, bool):
        if not math.isfinite(value):
            lowered = message.lower()
            return "nan" in lowered or "inf" in lowered
        return any(math.isclose(float(token), value, rel_tol=1e-12) for token in _NUMBER.findall(message))
    return False


def is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, (bool, int, float, complex, str, bytes, np.generic))


_UNSHOWN = object()


def refused(call: Callable[[], object], name: str, value: Any = _UNSHOWN) -> NeedlersError:
    """Run ``call``, require a ``NeedlersError`` naming ``name`` (and showing ``value`` if a scalar)."""
    try:
        result = call()
    except NeedlersError as error:
        message = str(error)
        assert name in message, f"the message does not name {name!r}: {message}"
        if value is not _UNSHOWN and is_scalar(value):
            assert shows(message, value), f"the message does not show the value {value!r}: {message}"
        return error
    raise AssertionError(f"{name} = {value!r} was accepted (returned {result!r})")


def all_finite(*arrays: Any) -> bool:
    return all(bool(np.all(np.isfinite(np.asarray(a, dtype=np.float64)))) for a in arrays)
