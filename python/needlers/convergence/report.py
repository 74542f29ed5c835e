"""A convergence study's results as a frame (Parquet), a markdown table and a plot.

Per quantity the reference is the Richardson-extrapolated value of the three finest levels, or the
finest value when the sequence does not allow it (:mod:`needlers.convergence.extrapolation`). A value
is *converged* when it is within :data:`TOLERANCE` of the reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import polars as pl

from needlers.convergence.cases import Quantity
from needlers.convergence.extrapolation import Extrapolation, extrapolate
from needlers.convergence.levels import Level

__all__ = ["TOLERANCE", "LevelResult", "frame", "markdown_table", "plot"]

# Relative distance to the reference within which a value counts as converged.
TOLERANCE = 0.05


@dataclass(frozen=True)
class LevelResult:
    """One level's measured quantities (units of :class:`Quantity`), the curve's completion status and
    the wall times (s) of each case and of the level."""

    level: Level
    values: dict[str, float]
    curve_status: str
    case_wall_s: dict[str, float] = field(default_factory=dict)

    @property
    def wall_s(self) -> float:
        return sum(self.case_wall_s.values())


def _relative(value: float, reference: float) -> float:
    if value == reference:
        return 0.0
    return (value - reference) / abs(reference) if reference != 0.0 else math.inf


def _within(value: float, reference: float) -> bool:
    return math.isfinite(value) and abs(_relative(value, reference)) <= TOLERANCE


def references(results: list[LevelResult], quantities: tuple[Quantity, ...]) -> dict[str, Extrapolation]:
    """Reference of every quantity over the levels (coarse to fine)."""
    sizes = [r.level.size_mm for r in results]
    return {q.key: extrapolate(sizes, [r.values[q.key] for r in results]) for q in quantities}


def frame(scene: str, results: list[LevelResult], quantities: tuple[Quantity, ...]) -> pl.DataFrame:
    """One row per level and quantity: the level (factor, mesh, nodes, elements, ``size_mm``,
    ``smallest_mm``), the quantity (case, key, name, unit, value), ``relative_to_finest``,
    ``reference`` with its ``reference_order`` and ``reference_note``, ``within_tolerance``, the wall
    times (s) and the curve's status."""
    refs = references(results, quantities)
    finest = results[-1]
    rows = []
    for r in results:
        for q in quantities:
            value, ref = r.values[q.key], refs[q.key]
            rows.append(
                {
                    "scene": scene,
                    "factor": r.level.factor,
                    "mesh": r.level.mesh,
                    "nodes": r.level.nodes,
                    "elements": r.level.elements,
                    "size_mm": r.level.size_mm,
                    "smallest_mm": r.level.smallest_mm,
                    "case": q.case,
                    "quantity": q.key,
                    "name": q.name,
                    "unit": q.unit,
                    "value": value,
                    "relative_to_finest": _relative(value, finest.values[q.key]),
                    "reference": ref.value,
                    "reference_order": ref.order,
                    "reference_note": ref.note,
                    "within_tolerance": _within(value, ref.value),
                    "case_wall_s": r.case_wall_s.get(q.case, math.nan),
                    "level_wall_s": r.wall_s,
                    "curve_status": r.curve_status,
                }
            )
    return pl.DataFrame(rows, schema_overrides={"reference_order": pl.Float64})


def _number(value: float) -> str:
    if not math.isfinite(value):
        return "n/a"
    return f"{value:.0f}" if value == int(value) and abs(value) < 1e6 else f"{value:.4g}"


def _percent(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100.0 * value:+.1f} %"


def markdown_table(scene: str, results: list[LevelResult], quantities: tuple[Quantity, ...]) -> str:
    """The study as markdown: the levels (mesh, size, wall time) and, per quantity, the value of each
    level with its difference to the finest, the reference and the observed order. A check mark flags
    the scene's own level (factor 1) when within :data:`TOLERANCE` of the reference."""
    refs = references(results, quantities)
    finest = results[-1]
    lines = [
        f"# Mesh convergence: {scene}",
        "",
        "| level | mesh | nodes | h (mm) | smallest element (mm) | "
        + " | ".join(f"{c} (s)" for c in finest.case_wall_s)
        + " | wall time (s) |",
        "|---|---|---:|---:|---:|" + "---:|" * (len(finest.case_wall_s) + 1),
    ]
    for r in results:
        cases = " | ".join(f"{s:.1f}" for s in r.case_wall_s.values())
        lines.append(
            f"| {r.level.label} | {r.level.mesh} | {r.level.nodes} | {r.level.size_mm:.2f} | "
            f"{r.level.smallest_mm:.2f} | {cases} | {r.wall_s:.1f} |"
        )
    lines += [
        "",
        "Each value is followed by its difference to the finest level. The reference is the Richardson "
        "extrapolation of the three finest levels with its observed order, or the finest value when the "
        f"sequence does not allow one. ✓: the scene's own level (x1) is within {TOLERANCE:.0%} of the "
        "reference.",
        "",
        "| quantity | unit | " + " | ".join(r.level.label for r in results) + " | reference | order |",
        "|---|---|" + "---:|" * (len(results) + 2),
    ]
    for q in quantities:
        ref = refs[q.key]
        cells = []
        for r in results:
            value = r.values[q.key]
            cell = _number(value)
            if r is not finest:
                cell += f" ({_percent(_relative(value, finest.values[q.key]))})"
            if r.level.factor == 1.0 and _within(value, ref.value):
                cell += " ✓"
            cells.append(cell)
        kind = "Richardson" if ref.order is not None else f"finest, {ref.note}"
        order = f"{ref.order:.2f}" if ref.order is not None else "-"
        lines.append(
            f"| {q.name} | {q.unit} | " + " | ".join(cells) + f" | {_number(ref.value)} ({kind}) | {order} |"
        )
    status = " | ".join(r.curve_status for r in results)
    lines.append(f"| curve: completion | - | {status} | - | - |")
    if all(r.level.factor != 1.0 for r in results):
        lines += ["", "No level has factor 1 (the scene's own mesh): nothing is flagged."]
    return "\n".join(lines) + "\n"


def plot(scene: str, results: list[LevelResult], quantities: tuple[Quantity, ...], path: str | Path) -> Path:
    """One panel per quantity: value against mesh size ``h`` (mm, fine to the right), the reference
    (dashed) and its tolerance band; the scene's own level is ringed. Writes ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    refs = references(results, quantities)
    columns = 4
    rows = math.ceil(len(quantities) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(4.0 * columns, 2.8 * rows), squeeze=False)
    sizes = [r.level.size_mm for r in results]
    for ax, q in zip(axes.flat, quantities, strict=False):
        values = [r.values[q.key] for r in results]
        ref = refs[q.key].value
        ax.plot(sizes, values, "o-", color="C0")
        if math.isfinite(ref):
            ax.axhline(ref, color="C1", linestyle="--", linewidth=1.0)
            ax.axhspan(ref - TOLERANCE * abs(ref), ref + TOLERANCE * abs(ref), color="C1", alpha=0.15)
        for r in results:
            if r.level.factor == 1.0:
                ax.plot([r.level.size_mm], [r.values[q.key]], "o", mfc="none", mec="k", ms=11)
        ax.invert_xaxis()
        ax.set_title(f"{q.name} ({q.unit})", fontsize=9)
        ax.set_xlabel("h (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(quantities) :]:
        ax.set_visible(False)
    fig.suptitle(
        f"Mesh convergence, {scene}: dashed reference, band +-{TOLERANCE:.0%}, ringed the scene's mesh"
    )
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
