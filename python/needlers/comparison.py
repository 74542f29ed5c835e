"""The paper's table as ``needlers reproduce`` reports it: the published values, the inverse controller, the
paper's ELM configuration and the default recipe side by side, with completion counts and command times."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import polars as pl

from needlers.elm import ELMRegressor
from needlers.evaluate import PAPER, SETS, EvaluationSummary, model_description
from needlers.metrics import plus_minus

__all__ = ["Entry", "comparison_markdown"]


@dataclass(frozen=True)
class Entry:
    """One controller's row: its label, the evaluation it comes from and the controller's name there."""

    label: str
    evaluation: EvaluationSummary
    controller: str


def _cells(entry: Entry) -> list[str]:
    cells = []
    for set_name in SETS:
        rows = entry.evaluation.summary.filter(
            (pl.col("set") == set_name) & (pl.col("controller") == entry.controller)
        )
        planned = entry.evaluation.planned.get((entry.controller, set_name), 0)
        if rows.height:
            row = rows.row(0, named=True)
            cells += [
                f"{row['trajectories']}/{planned}",
                plus_minus(row["tip_rmse_mean_um"], row["tip_rmse_std_um"]),
            ]
        else:
            cells += [f"0/{planned}", "-"]
    times = entry.evaluation.command_times.filter(pl.col("controller") == entry.controller)
    if times.height:
        t = times.row(0, named=True)
        cells += [
            f"{t['median_ms']:.3f}",
            f"{t['q25_ms']:.3f}-{t['q75_ms']:.3f}",
            plus_minus(t["mean_ms"], t["std_ms"], 3),
        ]
    else:
        cells += ["-", "-", "-"]
    return cells


def comparison_markdown(
    entries: Sequence[Entry], models: dict[str, ELMRegressor], *, wall_time_s: float, header: str
) -> str:
    """The comparison table (``models`` maps an entry's label to its ELM, described under the table)."""
    lines = [
        "# The paper's table, reproduced",
        "",
        header,
        "",
        "Tip RMSE per trajectory over the punctured steps against the clean target, mean ± std over the "
        "completed runs; completed counts them against the runs planned (a run that stops counts against its "
        "controller). Command time per control step: the inverse controller's sensitivities and QP (native), "
        "the ELM's inputs, network and clip inside the native step.",
        "",
        "| controller | straight completed | straight tip RMSE (um) | curved completed "
        "| curved tip RMSE (um) | command median (ms) | command IQR (ms) | command mean ± std (ms) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for controller, label in (("inverse", "paper: inverse FE controller"), ("elm", "paper: ELM")):
        straight, curved = PAPER[f"straight/{controller}"], PAPER[f"curved/{controller}"]
        command = PAPER[f"command/{controller}"]
        published = [
            f"{label} (published)",
            "-",
            plus_minus(*straight),
            "-",
            plus_minus(*curved),
            "-",
            "-",
            plus_minus(*command, 2),
        ]
        lines.append("| " + " | ".join(published) + " |")
    for entry in entries:
        lines.append("| " + " | ".join([entry.label, *_cells(entry)]) + " |")
    lines += ["", "Models:", ""]
    lines += [f"- {label}: {model_description(model)}" for label, model in models.items()]
    lines += ["", f"Wall time of this reproduction: {wall_time_s:.0f} s ({wall_time_s / 60:.1f} min)."]
    return "\n".join(lines) + "\n"
