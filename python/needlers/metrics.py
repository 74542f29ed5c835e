"""Tip-tracking metrics of insertion logs (dataset-schema frames: one row per control step, mm).

Row ``k`` of a log holds the tip *before* step ``k`` and the clean target the step aims at (the trajectory
point for the end of the step). The tracking error of step ``k`` therefore pairs row ``k``'s target with
the tip *after* the step: the next row's tip, or for the last row the final tip when it is given
(``final_tips``); without it the last row has no pair and is left out. A pair counts as punctured when
the tip after the step is inside the tissue.

Per trajectory (paper, section 9):

- ``tip_rmse_um``: RMSE of the tip-to-target distance over the punctured pairs, against the clean target,
  in um (NaN when the tip never punctured);
- ``final_error_um``: the tip-to-target distance of the last pair, in um;
- ``max_error_um``: the largest distance over the punctured pairs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import polars as pl

from needlers.errors import InvalidParameterError

__all__ = [
    "FINAL_TIP_COLUMNS",
    "TRAJECTORY_KEYS",
    "aligned_errors",
    "plus_minus",
    "summarise",
    "trajectory_metrics",
]

TRAJECTORY_KEYS: tuple[str, ...] = ("trajectory_kind", "trajectory_id")
# Columns of ``final_tips`` besides the keys: the state after the last step.
FINAL_TIP_COLUMNS: tuple[str, ...] = ("tip_x_mm", "tip_y_mm", "tip_z_mm", "punctured")
_MM_TO_UM = 1e3
_NEEDED = ("step", "punctured", *(f"{p}_{a}_mm" for p in ("tip", "target") for a in "xyz"))
_AFTER = [f"after_{c}" for c in FINAL_TIP_COLUMNS]


def _keys(frame: pl.DataFrame, keys: Sequence[str]) -> list[str]:
    chosen = list(keys)
    missing = [c for c in (*chosen, *_NEEDED) if c not in frame.columns]
    if missing:
        raise InvalidParameterError(f"the log lacks the columns {missing}; it has {frame.columns}")
    return chosen


def aligned_errors(
    frame: pl.DataFrame, keys: Sequence[str] = TRAJECTORY_KEYS, final_tips: pl.DataFrame | None = None
) -> pl.DataFrame:
    """One row per (clean target, tip after the step) pair: ``keys``, ``step``, ``punctured`` (after the
    step), ``depth_mm`` (tip z after the step), ``error_x/y/z_um`` (tip minus target), ``error_um``.

    ``final_tips``: one row per trajectory with ``keys`` and :data:`FINAL_TIP_COLUMNS`, the state after
    the last step, which pairs with the last row's target.
    """
    group = _keys(frame, keys)
    ordered = frame.sort([*group, "step"])
    shifted = [
        (pl.col(c).shift(-1).over(group) if group else pl.col(c).shift(-1)).alias(a)
        for c, a in zip(FINAL_TIP_COLUMNS, _AFTER, strict=True)
    ]
    paired = ordered.with_columns(shifted)
    if final_tips is not None:
        missing = [c for c in (*group, *FINAL_TIP_COLUMNS) if c not in final_tips.columns]
        if missing:
            raise InvalidParameterError(f"`final_tips` lacks the columns {missing}")
        if group:
            final = final_tips.select(*group, *(pl.col(c).alias(f"final_{c}") for c in FINAL_TIP_COLUMNS))
            paired = paired.join(final, on=group, how="left")
        else:
            if final_tips.height != 1:
                raise InvalidParameterError(
                    f"`final_tips` must have one row for a log without keys, got {final_tips.height}"
                )
            last = final_tips.row(0, named=True)
            paired = paired.with_columns(pl.lit(last[c]).alias(f"final_{c}") for c in FINAL_TIP_COLUMNS)
        paired = paired.with_columns(
            pl.coalesce(pl.col(a), pl.col(f"final_{c}")).alias(a)
            for c, a in zip(FINAL_TIP_COLUMNS, _AFTER, strict=True)
        )
    deltas = [
        ((pl.col(f"after_tip_{a}_mm") - pl.col(f"target_{a}_mm")) * _MM_TO_UM).alias(f"error_{a}_um")
        for a in "xyz"
    ]
    return (
        paired.select(
            *group,
            "step",
            pl.col("after_punctured").alias("punctured"),
            pl.col("after_tip_z_mm").alias("depth_mm"),
            *deltas,
        )
        .drop_nulls([f"error_{a}_um" for a in "xyz"])
        .with_columns(
            (pl.col("error_x_um") ** 2 + pl.col("error_y_um") ** 2 + pl.col("error_z_um") ** 2)
            .sqrt()
            .alias("error_um")
        )
    )


def trajectory_metrics(
    frame: pl.DataFrame, keys: Sequence[str] = TRAJECTORY_KEYS, final_tips: pl.DataFrame | None = None
) -> pl.DataFrame:
    """Per trajectory (one row per distinct ``keys``): ``steps``, ``punctured_steps`` (punctured pairs),
    ``tip_rmse_um``, ``final_error_um``, ``max_error_um`` and, when the log has ``command_time_s``, the
    median command time ``median_command_ms``. Sorted by ``keys``; ``final_tips`` as in
    :func:`aligned_errors`."""
    group = _keys(frame, keys)
    if frame.height == 0:
        raise InvalidParameterError("the log has no rows")
    errors = aligned_errors(frame, group, final_tips)
    inside = pl.col("punctured")
    aggregates = [
        pl.len().alias("aligned_steps"),
        inside.sum().cast(pl.Int64).alias("punctured_steps"),
        (pl.col("error_um").filter(inside) ** 2).mean().sqrt().alias("tip_rmse_um"),
        pl.col("error_um").last().alias("final_error_um"),
        pl.col("error_um").filter(inside).max().alias("max_error_um"),
    ]
    per = errors.group_by(group, maintain_order=True).agg(aggregates) if group else errors.select(aggregates)
    counts = [pl.len().alias("steps")]
    if "command_time_s" in frame.columns:
        counts.append((pl.col("command_time_s").median() * 1e3).alias("median_command_ms"))
    totals = frame.group_by(group, maintain_order=True).agg(counts) if group else frame.select(counts)
    result = totals.join(per, on=group, how="left") if group else pl.concat([totals, per], how="horizontal")
    result = result.with_columns(
        pl.col("punctured_steps").fill_null(0),
        pl.col("tip_rmse_um").fill_null(float("nan")),
        pl.col("final_error_um").fill_null(float("nan")),
        pl.col("max_error_um").fill_null(float("nan")),
    ).drop("aligned_steps")
    return result.sort(group) if group else result


def summarise(metrics: pl.DataFrame, by: Sequence[str]) -> pl.DataFrame:
    """Mean and standard deviation over trajectories of ``tip_rmse_um`` and ``final_error_um`` per ``by``
    group, with ``trajectories`` (rows) and ``unpunctured`` (trajectories without an RMSE) counts."""
    missing = [c for c in (*by, "tip_rmse_um", "final_error_um") if c not in metrics.columns]
    if missing:
        raise InvalidParameterError(f"the metrics lack the columns {missing}; they have {metrics.columns}")
    rmse = pl.col("tip_rmse_um").filter(pl.col("tip_rmse_um").is_not_nan())
    final = pl.col("final_error_um").filter(pl.col("final_error_um").is_not_nan())
    return (
        metrics.group_by(list(by), maintain_order=True)
        .agg(
            pl.len().alias("trajectories"),
            pl.col("tip_rmse_um").is_nan().sum().cast(pl.Int64).alias("unpunctured"),
            rmse.mean().alias("tip_rmse_mean_um"),
            rmse.std().alias("tip_rmse_std_um"),
            final.mean().alias("final_error_mean_um"),
            final.std().alias("final_error_std_um"),
        )
        .sort(list(by))
    )


def plus_minus(mean: Any, std: Any, digits: int = 0) -> str:
    """``mean ± std`` for tables; ``n/a`` for a missing or NaN value."""

    def missing(value: Any) -> bool:
        return value is None or (isinstance(value, float) and math.isnan(value))

    if missing(mean):
        return "n/a"
    return f"{mean:.{digits}f} ± {'n/a' if missing(std) else f'{std:.{digits}f}'}"
