"""A study's report: the table (Parquet), the figures (PNG) and a markdown summary, from the cells' results.

One table row per (group, cell): a cell asked for by several sections (the baseline in every sweep) has a
row in each. Closed-loop tip RMSE is summarised by its median and quartiles over a cell's planned runs, a
run that failed or never punctured counting as +inf (so it counts against the network and is never
dropped), beside the completion counts and the mean and standard deviation over the completed runs that
punctured.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import polars as pl
from matplotlib.figure import Figure

from needlers.evaluate import SETS

if TYPE_CHECKING:
    from needlers.study.grid import StudyGrid

__all__ = ["REPORT_FILES", "write_report"]

TABLE_NAME, SUMMARY_NAME, SWEEPS_PLOT, TRANSFER_PLOT = (
    "study.parquet",
    "study.md",
    "sweeps.png",
    "transfer.png",
)
REPORT_FILES = (TABLE_NAME, SUMMARY_NAME, SWEEPS_PLOT, TRANSFER_PLOT)
_SWEEP_PANELS = (
    ("hidden", "hidden neurons", True),
    ("noise_mm", "target noise half-width (mm)", False),
    ("trajectories", "training trajectories", True),
    ("dagger_rounds", "DAgger rounds", False),
    ("activation", "activation", False),
)
_SET_COLOURS = {"straight": "tab:blue", "curved": "tab:orange"}


def _replace(path: Path, write: Any) -> None:
    """``write(temporary)`` then rename over ``path``: a report file is complete or absent."""
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp{path.suffix}")
    try:
        write(temporary)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def _um(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return "failed" if math.isinf(value) else f"{value:.0f}"


def _tip(row: dict[str, Any], set_name: str) -> str:
    """``median [q25, q75] (completed/planned)`` of one set."""
    quartiles = ", ".join(_um(row[f"{set_name}_tip_rmse_{q}_um"]) for q in ("q25", "q75"))
    done = f"{row[f'{set_name}_runs_completed']}/{row[f'{set_name}_runs_planned']}"
    return f"{_um(row[f'{set_name}_tip_rmse_median_um'])} [{quartiles}] ({done})"


def _markdown_table(rows: Sequence[dict[str, Any]], varied: Sequence[str]) -> list[str]:
    head = [*varied, "command RMSE (mm)", *(f"{s} tip RMSE um: median [q25, q75] (done)" for s in SETS)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        cells = [_value(row[c]) for c in varied]
        cells.append(f"{row['command_rmse_mm']:.4f}")
        cells += [_tip(row, s) for s in SETS]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _value(value: Any) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:g}"
    return str(value)


_GROUP_TITLES = {
    "baseline": ("Baseline", ()),
    "hidden": ("Hidden neurons", ("hidden",)),
    "activation": ("Activation", ("activation",)),
    "noise_mm": ("Target noise", ("noise_mm",)),
    "trajectories": ("Training-set size", ("trajectories",)),
    "dagger_rounds": ("Aggregation (DAgger) rounds", ("dagger_rounds",)),
    "transfer": (
        "Elasticity transfer: trained on one Young's modulus",
        ("train_young_kpa", "test_young_kpa"),
    ),
    "range": ("Trained on a randomised range", ("inputs", "test_young_kpa")),
}


def summary_markdown(table: pl.DataFrame, grid: StudyGrid) -> str:
    b = grid.baseline
    cells = table.unique("cell") if table.height else table
    cell_time_s = float(cells["wall_time_s"].sum()) if cells.height else 0.0
    lines = [
        f"# Sensitivity study `{Path(grid.source).name}`",
        "",
        f"{cells.height} cells; their own wall times (training, scoring, rollouts; the datasets not "
        f"included) add up to {cell_time_s:.0f} s.",
        "",
        f"Baseline: {b.hidden} {b.activation} neurons, ridge {b.ridge:g}, inputs clipped: {b.clip_inputs}, "
        f"target noise {b.noise_mm:g} mm, {b.trajectories} training trajectories, {b.dagger_rounds} DAgger "
        f"rounds, scene `{grid.settings.scene}`. Each section varies what its columns show. Command RMSE: "
        "on the held-out trajectories of the test scene's dataset. Tip RMSE: closed-loop runs on the test "
        "scene, a failed or never punctured run counted as +inf (`failed`); `done`: runs completed of "
        "those planned.",
        "",
    ]
    for group, (title, varied) in _GROUP_TITLES.items():
        chosen = table.filter(pl.col("group") == group) if table.height else table
        rows = chosen.sort(list(varied)).to_dicts() if varied and chosen.height else chosen.to_dicts()
        if not rows:
            continue
        lines += [f"## {title}", ""]
        if group == "range" and grid.randomisation is not None:
            ranges = ", ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in grid.randomisation.ranges)
            lines += [f"Training dataset randomised per trajectory: {ranges}.", ""]
        lines += [*_markdown_table(rows, varied or ("hidden",)), ""]
        if any("command_time_median_ms" in r for r in rows):
            times = [r["command_time_median_ms"] for r in rows if not math.isnan(r["command_time_median_ms"])]
            if times:
                lines += [f"Median command time (network in the native step): {np.median(times):.4f} ms.", ""]
    return "\n".join(lines)


def _sweeps_figure(table: pl.DataFrame) -> Figure | None:
    panels = [p for p in _SWEEP_PANELS if table.filter(pl.col("group") == p[0]).height]
    if not panels:
        return None
    figure = Figure(figsize=(4.0 * len(panels), 6.5), layout="constrained")
    axes = figure.subplots(2, len(panels), squeeze=False)
    for column, (axis, label, log) in enumerate(panels):
        rows = table.filter(pl.col("group") == axis).sort(axis)
        positions = np.arange(rows.height) if axis == "activation" else rows[axis].to_numpy().astype(float)
        top, bottom = axes[0][column], axes[1][column]
        for set_name in SETS:
            median = rows[f"{set_name}_tip_rmse_median_um"].to_numpy()
            low = rows[f"{set_name}_tip_rmse_q25_um"].to_numpy()
            high = rows[f"{set_name}_tip_rmse_q75_um"].to_numpy()
            shown = np.isfinite(median)
            spread = np.vstack([median - low, np.where(np.isfinite(high), high, median) - median])
            top.errorbar(
                positions[shown],
                median[shown],
                yerr=spread[:, shown],
                marker="o",
                capsize=3,
                color=_SET_COLOURS[set_name],
                label=f"{set_name} (median, quartiles)",
            )
            for x in positions[~shown]:  # most runs failed: no median to draw
                top.annotate(
                    "failed",
                    (x, 0.95),
                    xycoords=("data", "axes fraction"),
                    ha="center",
                    color=_SET_COLOURS[set_name],
                    fontsize="small",
                )
        bottom.plot(positions, rows["command_rmse_mm"].to_numpy(), marker="o", color="black")
        for ax in (top, bottom):
            if axis == "activation":
                ax.set_xticks(positions, rows[axis].to_list())
            else:
                if log:
                    ax.set_xscale("log")
                    ax.minorticks_off()
                ax.set_xticks(positions, [f"{v:g}" for v in positions])
            ax.grid(True, alpha=0.3)
            ax.set_xlabel(label)
        top.set_ylabel("closed-loop tip RMSE (um)")
        bottom.set_ylabel("held-out command RMSE (mm)")
        if column == 0:
            top.legend(fontsize="small")
    return figure


def _transfer_figure(table: pl.DataFrame) -> Figure | None:
    transfer = table.filter(pl.col("group") == "transfer")
    ranged = table.filter(pl.col("group") == "range")
    if not (transfer.height or ranged.height):
        return None
    tests = sorted(set(transfer["test_young_kpa"].to_list()) | set(ranged["test_young_kpa"].to_list()))
    labels: list[str] = []
    matrices: dict[str, list[list[float]]] = {s: [] for s in SETS}
    for train in sorted(set(transfer["train_young_kpa"].to_list())):
        rows = transfer.filter(pl.col("train_young_kpa") == train)
        labels.append(f"train {train:g} kPa")
        for s in SETS:
            matrices[s].append(_row_values(rows, tests, s))
    for inputs in sorted(set(ranged["inputs"].to_list())) if ranged.height else []:
        rows = ranged.filter(pl.col("inputs") == inputs)
        labels.append(f"range, {inputs}")
        for s in SETS:
            matrices[s].append(_row_values(rows, tests, s))
    figure = Figure(figsize=(5.5 * len(SETS), 1.2 + 0.6 * len(labels)), layout="constrained")
    axes = figure.subplots(1, len(SETS), squeeze=False)[0]
    for ax, s in zip(axes, SETS, strict=True):
        values = np.array(matrices[s], dtype=float)
        shown = np.where(np.isfinite(values), values, np.nan)
        image = ax.imshow(shown, cmap="viridis", aspect="auto")
        for (i, j), value in np.ndenumerate(values):
            bright = np.isfinite(value) and float(image.norm(value)) > 0.6
            colour = "black" if bright else "white"
            ax.text(j, i, _um(float(value)), ha="center", va="center", color=colour, fontsize="small")
        ax.set_xticks(range(len(tests)), [f"{t:g}" for t in tests])
        ax.set_yticks(range(len(labels)), labels)
        ax.set_xlabel("test Young's modulus (kPa)")
        ax.set_title(f"{s}: median tip RMSE (um)")
        figure.colorbar(image, ax=ax)
    return figure


def _row_values(rows: pl.DataFrame, tests: Sequence[float], set_name: str) -> list[float]:
    by_test = {r["test_young_kpa"]: r[f"{set_name}_tip_rmse_median_um"] for r in rows.to_dicts()}
    return [float(by_test.get(t, float("nan"))) for t in tests]


def write_report(table: pl.DataFrame, folder: Path, grid: StudyGrid) -> None:
    """Write the table and the markdown summary into ``folder``, and the figures that have something to
    show: ``sweeps.png`` with a ``[sweeps]`` section, ``transfer.png`` with a ``[tissue]`` one."""
    _replace(folder / TABLE_NAME, table.write_parquet)
    text = summary_markdown(table, grid)
    _replace(folder / SUMMARY_NAME, lambda path: path.write_text(text + "\n", encoding="utf-8"))
    sweeps = _sweeps_figure(table) if table.height else None
    if sweeps is not None:
        _replace(folder / SWEEPS_PLOT, lambda path: sweeps.savefig(path, dpi=110, format="png"))
    transfer = _transfer_figure(table) if table.height else None
    if transfer is not None:
        _replace(folder / TRANSFER_PLOT, lambda path: transfer.savefig(path, dpi=110, format="png"))
