"""Figures of runs and evaluations (PNG, rendered off screen: no display or pyplot state needed)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import polars as pl
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from needlers.metrics import aligned_errors

__all__ = ["plot_example_paths", "plot_rmse_distributions", "plot_tip_path", "tip_path_figure"]

_CONTROLLER_ORDER = ("inverse", "elm")
_COLOURS = {"target": "black", "inverse": "tab:blue", "elm": "tab:orange", "tip": "tab:blue"}


def _path_views(axes: Sequence[Axes], frame: pl.DataFrame, prefix: str, colour: str, dashed: bool) -> None:
    for ax, lateral in zip(axes, "xy", strict=True):
        ax.plot(
            frame[f"{prefix}_{lateral}_mm"],
            frame[f"{prefix}_z_mm"],
            linestyle="--" if dashed else "-",
            color=colour,
            linewidth=1.2,
        )


# Smallest lateral span (mm) of a path view: a straight run's round-off (1e-12 mm) would otherwise be drawn
# across the whole axis, looking like millimetres of drift.
MIN_LATERAL_SPAN_MM = 2.0
# Smallest span (um) of the tip-error axis.
MIN_ERROR_SPAN_UM = 10.0


def _at_least(limits: tuple[float, float], span: float) -> tuple[float, float]:
    """``limits`` widened symmetrically about their centre to at least ``span``."""
    low, high = sorted(limits)
    if high - low >= span:
        return low, high
    centre = 0.5 * (low + high)
    return centre - 0.5 * span, centre + 0.5 * span


def _style_views(axes: Sequence[Axes]) -> None:
    for ax, lateral in zip(axes, "xy", strict=True):
        ax.set_xlim(_at_least(ax.get_xlim(), MIN_LATERAL_SPAN_MM))
        ax.set_xlabel(f"{lateral} (mm)")
        ax.set_ylabel("depth z (mm)")
        ax.invert_yaxis()
        ax.grid(True, alpha=0.3)
        ax.set_title(f"{lateral}-z view")


def plot_tip_path(
    log: pl.DataFrame,
    path: str | Path,
    *,
    closed_loop: bool = True,
    final_tips: pl.DataFrame | None = None,
) -> None:
    """Tip (and, closed loop, clean target) in x-z and y-z views, plus tip error (um) versus depth (mm);
    for an open-loop run the third panel shows the tip and shaft forces versus depth. ``final_tips``: the
    state after the last step (see :func:`needlers.metrics.aligned_errors`). The lateral axes span at least
    :data:`MIN_LATERAL_SPAN_MM`; the error axis is scaled to the punctured steps (the contact phase before
    puncture, whose error is the dimple, runs off it), at least :data:`MIN_ERROR_SPAN_UM`."""
    tip_path_figure(log, closed_loop=closed_loop, final_tips=final_tips).savefig(Path(path), dpi=110)


def tip_path_figure(
    log: pl.DataFrame, *, closed_loop: bool = True, final_tips: pl.DataFrame | None = None
) -> Figure:
    """The figure :func:`plot_tip_path` saves."""
    figure = Figure(figsize=(13, 4.2), layout="constrained")
    axes = figure.subplots(1, 3)
    views = axes[:2]
    if closed_loop:
        _path_views(views, log, "target", _COLOURS["target"], dashed=True)
    _path_views(views, log, "tip", _COLOURS["tip"], dashed=False)
    _style_views(views)
    views[0].legend(["target", "tip"] if closed_loop else ["tip"], loc="best")
    third = axes[2]
    if closed_loop:
        errors = aligned_errors(log, keys=(), final_tips=final_tips)
        inside = errors.filter(pl.col("punctured"))
        third.plot(
            errors["depth_mm"], errors["error_um"], color="0.7", linewidth=0.8, label="before puncture"
        )
        third.plot(
            inside["depth_mm"], inside["error_um"], color=_COLOURS["tip"], linewidth=1.0, label="punctured"
        )
        if inside.height:
            top = float(inside["error_um"].to_numpy().max()) * 1.1
            third.set_ylim(0.0, max(top, MIN_ERROR_SPAN_UM))
        third.set_ylabel("tip error (um)")
        third.set_title("tip-to-target distance")
    else:
        for name in ("contact_force_n", "tip_axial_force_n", "shaft_axial_force_n", "shaft_lateral_force_n"):
            third.plot(log["tip_z_mm"], log[name], linewidth=1.0, label=name.removesuffix("_n"))
        third.set_ylabel("force (N)")
        third.set_title("interaction forces")
    third.set_xlabel("tip depth z (mm)")
    third.grid(True, alpha=0.3)
    third.legend(loc="best", fontsize="small")
    return figure


def plot_rmse_distributions(metrics: pl.DataFrame, path: str | Path) -> None:
    """Box plots with the individual trajectories of tip RMSE (um) per set and controller."""
    sets = [s for s in ("straight", "curved", "paths") if s in set(metrics["set"].to_list())]
    figure = Figure(figsize=(5.5 * max(len(sets), 1), 4.2), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, max(len(sets), 1)))
    rng = np.random.default_rng(0)
    for ax, name in zip(axes, sets, strict=False):
        part = metrics.filter(pl.col("set") == name)
        present = set(part["controller"].to_list())
        controllers = [c for c in _CONTROLLER_ORDER if c in present] + sorted(
            present - set(_CONTROLLER_ORDER)
        )
        data = [
            part.filter((pl.col("controller") == c) & pl.col("tip_rmse_um").is_not_nan())[
                "tip_rmse_um"
            ].to_numpy()
            for c in controllers
        ]
        if any(v.size for v in data):
            ax.boxplot([v if v.size else [np.nan] for v in data], showfliers=False)
        ax.set_xticks(range(1, len(controllers) + 1), controllers)
        for i, (c, values) in enumerate(zip(controllers, data, strict=True)):
            jitter = rng.uniform(-0.12, 0.12, values.size)
            ax.scatter(i + 1 + jitter, values, s=9, alpha=0.6, color=_COLOURS.get(c, "tab:gray"))
        ax.set_title(f"{name} trajectories")
        ax.set_ylabel("tip RMSE (um)")
        values = np.concatenate(data) if data else np.empty(0)
        # A log axis only when the values span more than a decade and a half (e.g. a few failures).
        if values.size and np.all(values > 0) and values.max() > 30 * values.min():
            ax.set_yscale("log")
        ax.grid(True, axis="y", alpha=0.3)
    figure.savefig(Path(path), dpi=110)


def plot_example_paths(examples: Mapping[str, Mapping[str, pl.DataFrame]], path: str | Path) -> None:
    """One row per set (``examples[set][controller]`` = run log): target and each controller's tip in
    x-z and y-z views."""
    rows = [name for name in ("straight", "curved", "paths") if name in examples]
    figure = Figure(figsize=(10, 4.2 * max(len(rows), 1)), layout="constrained")
    grid = np.atleast_2d(figure.subplots(max(len(rows), 1), 2))
    for row_axes, name in zip(grid, rows, strict=False):
        logs = examples[name]
        if not logs:
            continue
        first = next(iter(logs.values()))
        _path_views(row_axes, first, "target", _COLOURS["target"], dashed=True)
        labels = ["target"]
        for controller, log in logs.items():
            _path_views(row_axes, log, "tip", _COLOURS.get(controller, "tab:gray"), dashed=False)
            labels.append(controller)
        _style_views(row_axes)
        trajectory_id = int(first["trajectory_id"][0])
        for ax in row_axes:
            ax.set_title(f"{name} #{trajectory_id}: {ax.get_title()}")
        row_axes[0].legend(labels, loc="best")
    figure.savefig(Path(path), dpi=110)
