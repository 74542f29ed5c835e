"""How far the default step (factorisation kept to the scene's tangent tolerance) strays from the exact one.

Usage: ``python scripts/tangent_agreement.py [--tolerances 0.02,0.1] [--workers 2]``. Runs four insertions on
the default scene with the refactor-every-step solver (``simulation.tangent_max_rotation_rad = 0``) and with
each tolerance given (default: the scene's own): the evaluation's x-sine 37 and y-sine 137 under the inverse
controller, the shipped ELM on x-sine 37 (off the teacher's path), and a noisy straight training insertion
(target noise +-0.25 mm, seed 7) to (-6, 6, 110) mm. Prints, per insertion and tolerance, the steps that
refactorised and the largest differences to the exact run over all steps: tip position, command, the shaft's
and the tip's lateral force, and the wall time of each run (two run at a time, so compare walls within one
insertion). The newest tangent-tolerance table of docs/performance.md comes from it.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
import tomllib

from needlers.elm import ELMRegressor
from needlers.models import pretrained_model_path
from needlers.rollout import ElmController, run_insertion
from needlers.simulation import Simulator
from needlers.trajectories import Trajectory, curved_set, straight

NOISE_M = 0.25e-3


@dataclass(frozen=True)
class Case:
    label: str
    trajectory: Trajectory
    controller: str  # "inverse" or "elm"
    noise_m: float = 0.0
    seed: int = 0


def cases() -> list[Case]:
    curves = {c.trajectory_id: c for c in curved_set()}
    return [
        Case("curved (x sine, index 37), inverse controller", curves[37], "inverse"),
        Case("curved (y sine, index 137), inverse controller", curves[137], "inverse"),
        Case("curve 37, the shipped ELM (off the teacher's path)", curves[37], "elm"),
        Case(
            "noisy straight (target noise +-0.25 mm, seed 7) to (-6, 6, 110) mm",
            straight((-0.006, 0.006, 0.11)),
            "inverse",
            NOISE_M,
            7,
        ),
    ]


def run(case: Case, tolerance_rad: float) -> dict[str, Any]:
    """One insertion at ``tolerance_rad``: tip, command, lateral forces per step, refactorisations, wall."""
    scene = f"[simulation]\ntangent_max_rotation_rad = {tolerance_rad!r}\n"
    rows: dict[str, list[Any]] = {"tip": [], "shaft": [], "tip_lateral": [], "refactorised": []}

    def on_report(_sim: Simulator, report: Any, _row: dict[str, Any]) -> None:
        rows["tip"].append(np.asarray(report.tip_position_m))
        rows["shaft"].append(report.shaft_lateral_force_n)
        rows["tip_lateral"].append(report.tip_lateral_force_n)
        rows["refactorised"].append(report.tissue_refactorized)

    controller: Any = "inverse"
    if case.controller == "elm":
        controller = ElmController(ELMRegressor.load(pretrained_model_path()))
    started = time.perf_counter()
    frame = run_insertion(
        case.trajectory,
        scene_toml=scene,
        controller=controller,
        noise_m=case.noise_m,
        seed=case.seed,
        on_report=on_report,
    )
    wall = time.perf_counter() - started
    command = frame.select("command_x_mm", "command_y_mm", "command_z_mm").to_numpy() * 1e-3
    return {
        "tip": np.array(rows["tip"]),
        "command": command,
        "shaft": np.array(rows["shaft"]),
        "tip_lateral": np.array(rows["tip_lateral"]),
        "refactorised": int(np.sum(rows["refactorised"])),
        "steps": len(rows["tip"]),
        "wall_s": wall,
    }


def _run(args: tuple[Case, float]) -> dict[str, Any]:
    return run(*args)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tolerances", default=None, help="comma-separated (rad); default: the scene's")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.tolerances is None:
        scene = tomllib.loads(Simulator().scene_toml)
        tolerances = [float(scene["simulation"]["tangent_max_rotation_rad"])]
    else:
        tolerances = [float(t) for t in args.tolerances.split(",")]
    jobs = [(case, tol) for case in cases() for tol in [0.0, *tolerances]]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(_run, jobs))
    by_job = dict(zip([(c.label, t) for c, t in jobs], results, strict=True))
    print(
        "| insertion | tolerance (rad) | steps refactorised | largest tip difference to exact (um) "
        "| largest command difference (um) | largest shaft / tip lateral force difference (mN) | wall (s) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    for case in cases():
        exact = by_job[(case.label, 0.0)]
        steps, rebuilt, wall = exact["steps"], exact["refactorised"], exact["wall_s"]
        print(f"| {case.label}, {steps} steps | 0 | {rebuilt} | | | | {wall:.1f} |")
        for tol in tolerances:
            kept = by_job[(case.label, tol)]
            n = min(exact["steps"], kept["steps"])
            tip = np.linalg.norm(kept["tip"][:n] - exact["tip"][:n], axis=1)
            command = np.linalg.norm(kept["command"][:n] - exact["command"][:n], axis=1)
            shaft = np.abs(kept["shaft"][:n] - exact["shaft"][:n])
            tip_lateral = np.abs(kept["tip_lateral"][:n] - exact["tip_lateral"][:n])
            print(
                f"| | {tol:g} | {kept['refactorised']} "
                f"| {1e6 * tip.max():.3g} (at the end {1e6 * tip[-1]:.3g}) "
                f"| {1e6 * command.max():.3g} | {1e3 * shaft.max():.2g} / {1e3 * tip_lateral.max():.2g} "
                f"| {kept['wall_s']:.1f} |"
            )


if __name__ == "__main__":
    main()
