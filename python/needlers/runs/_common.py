"""Names, kinds and checks shared by the run modules."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal, get_args

from needlers.errors import InvalidParameterError

ControllerName = Literal["inverse", "elm"]
OpenLoopMode = Literal["push", "offset", "pivot", "retract"]
TrajectoryKind = Literal["straight", "curved"]
LateralAxis = Literal["x", "y"]
CONTROLLERS: tuple[str, ...] = get_args(ControllerName)
OPEN_LOOP_MODES: tuple[str, ...] = get_args(OpenLoopMode)
TRAJECTORY_KINDS: tuple[str, ...] = get_args(TrajectoryKind)
LATERAL_AXES: tuple[str, ...] = get_args(LateralAxis)
MM = 1e3

StepCallback = Callable[[int, int], None]


def finite(name: str, value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(f"`{name}` must be a real number, got {value!r}") from None
    if not math.isfinite(number):
        raise InvalidParameterError(f"`{name}` must be finite, got {value!r}")
    return number
