"""Mesh convergence of a scene (``needlers convergence``): fixed cases at several resolutions.

Every level (:mod:`needlers.convergence.levels`) runs the cases of :mod:`needlers.convergence.cases`:
an open-loop pivot, the lateral sensitivities along a straight inverse insertion, and the tip RMSE of a
curved closed-loop insertion. Per quantity the study gives each level's value, its difference to the
finest level and a Richardson-extrapolated reference (:mod:`needlers.convergence.extrapolation`), and
writes ``table.md``, ``convergence.png``, ``convergence.parquet`` and ``scene.toml`` (the scene's own
resolved configuration) into the output folder (:mod:`needlers.convergence.report`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from needlers.convergence.cases import CASES, CaseSet, Quantity, run_case
from needlers.convergence.extrapolation import Extrapolation, extrapolate
from needlers.convergence.levels import Level, parse_levels, plan_levels, refined_scene
from needlers.convergence.report import TOLERANCE, LevelResult, frame, markdown_table, plot
from needlers.runs import prepare_folder

__all__ = [
    "CASES",
    "DEFAULT_LEVELS",
    "OUTPUT_FILES",
    "TOLERANCE",
    "CaseSet",
    "ConvergenceSummary",
    "Extrapolation",
    "Level",
    "LevelResult",
    "Quantity",
    "extrapolate",
    "parse_levels",
    "plan_levels",
    "refined_scene",
    "run_convergence",
]

# 1, 1.5, 2: the coarsest is the scene's own mesh and the finest has 8x its cells, which keeps the default
# scene's finest level at ~7 200 nodes and its cells above the coupling's calibration limit.
DEFAULT_LEVELS: tuple[float, ...] = (1.0, 1.5, 2.0)
OUTPUT_FILES: tuple[str, ...] = ("table.md", "convergence.png", "convergence.parquet", "scene.toml")

CaseCallback = Callable[[Level, str], None]
StepCallback = Callable[[int, int], None]
LevelCallback = Callable[[LevelResult], None]


@dataclass(frozen=True)
class ConvergenceSummary:
    """What a study did: its folder, the levels' results (coarse to fine), the markdown table and the
    study's wall time (s)."""

    out: Path
    scene: str
    results: tuple[LevelResult, ...]
    quantities: tuple[Quantity, ...]
    table: str
    wall_time_s: float


def run_convergence(
    out: str | Path,
    *,
    scene_toml: str | None = None,
    scene: str = "default",
    levels: str | Sequence[float] = DEFAULT_LEVELS,
    quick: bool = False,
    overwrite: bool = False,
    on_case: CaseCallback | None = None,
    on_step: StepCallback | None = None,
    on_level: LevelCallback | None = None,
) -> ConvergenceSummary:
    """Runs the cases on every level of ``scene_toml`` (merged over the built-in default; ``scene`` names
    it in the outputs) and writes the study into ``out``.

    ``levels``: resolution factors (``"1,1.5,2"`` or numbers); ``quick``: the cheap
    :meth:`CaseSet.quick` cases. Every level's mesh is built and checked before the folder is touched;
    errors are :class:`~needlers.errors.InvalidParameterError` naming ``levels`` or ``out``.
    ``on_case(level, case)`` is called as each case starts, ``on_step(done, total)`` after each of its
    steps and ``on_level(result)`` when a level is done.
    """
    started = time.perf_counter()
    factors = parse_levels(levels)
    planned = plan_levels(scene_toml, factors)
    folder = Path(out)
    prepare_folder(folder, overwrite)
    cases = (CaseSet.quick() if quick else CaseSet()).resolved(planned[0].scene_toml)
    quantities = cases.quantities()
    results: list[LevelResult] = []
    for level in planned:
        values: dict[str, float] = {}
        walls: dict[str, float] = {}
        status = ""
        for case in CASES:
            if on_case is not None:
                on_case(level, case)
            measured, walls[case] = run_case(case, level.scene_toml, cases, on_step)
            status = str(measured.pop("curve_status", status))
            values.update(measured)
        result = LevelResult(level=level, values=values, curve_status=status, case_wall_s=walls)
        results.append(result)
        if on_level is not None:
            on_level(result)
    table = markdown_table(scene, results, quantities)
    (folder / "table.md").write_text(table, encoding="utf-8")
    plot(scene, results, quantities, folder / "convergence.png")
    frame(scene, results, quantities).write_parquet(folder / "convergence.parquet")
    own = refined_scene(scene_toml, 1.0)
    (folder / "scene.toml").write_text(own, encoding="utf-8")
    return ConvergenceSummary(
        out=folder,
        scene=scene,
        results=tuple(results),
        quantities=quantities,
        table=table,
        wall_time_s=time.perf_counter() - started,
    )
