"""Seeded train/test splits, by row (as the paper) or by whole trajectory."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import polars as pl

from needlers.errors import InvalidParameterError

SplitBy = Literal["row", "trajectory"]


def split_rows(
    df: pl.DataFrame, *, test_fraction: float = 0.1, seed: int = 0, by: SplitBy = "row"
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Split ``df`` into ``(train, test)``; the same ``seed`` always gives the same split.

    ``by="row"`` draws ``round(test_fraction * rows)`` random rows for the test set; ``by="trajectory"``
    draws ``round(test_fraction * trajectories)`` whole trajectories (so no trajectory is in both). Both
    parts keep the input's row order.
    """
    fraction = float(test_fraction)
    if not math.isfinite(fraction) or not 0.0 < fraction < 1.0:
        raise InvalidParameterError(f"`test_fraction` must be in (0, 1), got {test_fraction!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidParameterError(f"`seed` must be an integer >= 0, got {seed!r}")
    if by not in ("row", "trajectory"):
        raise InvalidParameterError(f"`by` must be 'row' or 'trajectory', got {by!r}")
    rng = np.random.default_rng(seed)
    if by == "row":
        count = round(fraction * df.height)
        if not 0 < count < df.height:
            raise InvalidParameterError(
                f"`test_fraction` = {fraction} of {df.height} rows leaves an empty train or test set"
            )
        is_test = np.zeros(df.height, dtype=bool)
        is_test[rng.permutation(df.height)[:count]] = True
    else:
        if "trajectory_id" not in df.columns:
            raise InvalidParameterError("`by='trajectory'` needs a `trajectory_id` column")
        ids = np.sort(df["trajectory_id"].unique().to_numpy())
        count = round(fraction * ids.size)
        if not 0 < count < ids.size:
            raise InvalidParameterError(
                f"`test_fraction` = {fraction} of {ids.size} trajectories leaves an empty train or test set"
            )
        test_ids = ids[rng.permutation(ids.size)[:count]]
        is_test = np.isin(df["trajectory_id"].to_numpy(), test_ids)
    mask = pl.Series("is_test", is_test)
    return df.filter(~mask), df.filter(mask)


__all__ = ["SplitBy", "split_rows"]
