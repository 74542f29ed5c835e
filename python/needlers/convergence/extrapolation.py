"""Richardson extrapolation of a quantity measured on three meshes.

With ``f(h) = f0 + C h^p`` on sizes ``h1 > h2 > h3``, the observed order ``p`` solves
``(f1 - f2) / (f2 - f3) = (h1^p - h2^p) / (h2^p - h3^p)`` (for a constant ratio ``q = h1/h2 = h2/h3`` this
is ``q^p``; the levels here need not have one, since cell counts are rounded), and
``f0 = f3 - (f2 - f3) h3^p / (h2^p - h3^p)``.

The extrapolation is only trusted when the sequence is monotone (both differences of one sign) and the
order is in ``[MIN_ORDER, MAX_ORDER]``; otherwise the finest value stands as the reference. A sequence
with no change over the last two levels is converged: the reference is that value.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["MAX_ORDER", "MIN_ORDER", "Extrapolation", "extrapolate"]

# Below order 0.5 the extrapolated correction is more than ~2.4x the last difference and rests on noise;
# above 8 the three values cannot tell the order from a converged sequence.
MIN_ORDER = 0.5
MAX_ORDER = 8.0


@dataclass(frozen=True)
class Extrapolation:
    """Reference value of a quantity: ``value`` (the extrapolated one when ``order`` is set, else the
    finest), ``order`` (observed order ``p``, or ``None``) and ``note`` (why there is no order)."""

    value: float
    order: float | None
    note: str


def _ratio(p: float, h: Sequence[float]) -> float:
    a, b, c = (math.pow(x, p) for x in h)
    return (a - b) / (b - c)


def _order(r: float, h: Sequence[float]) -> float | None:
    """``p`` in ``[MIN_ORDER, MAX_ORDER]`` with ``_ratio(p, h) = r``, by bisection (the ratio grows with
    ``p`` for ``h1 > h2 > h3``), or ``None`` outside that range."""
    lo, hi = MIN_ORDER, MAX_ORDER
    if not _ratio(lo, h) <= r <= _ratio(hi, h):
        return None
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _ratio(mid, h) < r:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def extrapolate(sizes: Sequence[float], values: Sequence[float]) -> Extrapolation:
    """The reference value of ``values`` measured at mesh ``sizes`` (any unit, coarse to fine); uses the
    three finest levels. Fewer than three levels, or non-finite values, give the finest value."""
    if len(values) != len(sizes) or not values:
        raise ValueError("sizes and values must be non-empty and of one length")
    finest = float(values[-1])
    if len(values) < 3:
        return Extrapolation(finest, None, "two levels")
    h = [float(s) for s in sizes[-3:]]
    f = [float(v) for v in values[-3:]]
    if not all(math.isfinite(v) for v in f):
        return Extrapolation(finest, None, "non-finite value")
    if not h[0] > h[1] > h[2] > 0.0:
        raise ValueError(f"sizes must decrease from coarse to fine, got {list(sizes)}")
    d12, d23 = f[0] - f[1], f[1] - f[2]
    if d23 == 0.0:
        return Extrapolation(finest, None, "unchanged on the finest two")
    if d12 * d23 <= 0.0:
        return Extrapolation(finest, None, "not monotone")
    p = _order(d12 / d23, h)
    if p is None:
        return Extrapolation(finest, None, "order out of range")
    return Extrapolation(f[2] - d23 * h[2] ** p / (h[1] ** p - h[2] ** p), p, "")
