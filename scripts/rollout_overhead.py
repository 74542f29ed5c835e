"""What a closed-loop insertion costs beyond its native steps, per step.

    python scripts/rollout_overhead.py [--set curved] [--index 0] [--repeats 3]

Runs ``needlers.rollout.run_insertion`` with the inverse controller on the default scene, along one
trajectory of its evaluation sets, timing every native ``step_inverse`` call from Python, and prints per step:
the insertion's wall time, the native calls' time (what the binding returns after), the step's own
stage timings (``report.timings.total_s``), and the differences: the binding (native call minus stages:
the report and the conversion to Python objects) and the Python side (wall minus native calls: the
simulator's construction, the targets, the log). Medians over ``--repeats`` insertions.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

from needlers import simulation
from needlers.evaluate import evaluation_sets
from needlers.rollout import run_insertion
from needlers.scenes import resolve_scene


def _one(trajectory: Any) -> dict[str, float]:
    totals = {"native_s": 0.0, "stages_s": 0.0, "steps": 0.0}
    inner = simulation.Simulator.step_inverse

    def timed(self: simulation.Simulator, target_m: Any, ahead_m: Any = None) -> Any:
        started = time.perf_counter()
        result = inner(self, target_m, ahead_m)
        totals["native_s"] += time.perf_counter() - started
        totals["stages_s"] += result[0].timings.total_s
        totals["steps"] += 1
        return result

    simulation.Simulator.step_inverse = timed  # type: ignore[method-assign]
    try:
        started = time.perf_counter()
        run_insertion(trajectory)
        wall_s = time.perf_counter() - started
    finally:
        simulation.Simulator.step_inverse = inner  # type: ignore[method-assign]
    steps = totals["steps"]
    return {
        "wall": 1e3 * wall_s / steps,
        "native call": 1e3 * totals["native_s"] / steps,
        "stages": 1e3 * totals["stages_s"] / steps,
        "binding": 1e3 * (totals["native_s"] - totals["stages_s"]) / steps,
        "python": 1e3 * (wall_s - totals["native_s"]) / steps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--set", choices=("straight", "curved"), default="curved")
    parser.add_argument("--index", type=int, default=0, help="trajectory of the set (default 0)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    trajectory = evaluation_sets(resolve_scene().scene_toml)[args.set][args.index]
    runs = [_one(trajectory) for _ in range(args.repeats)]
    print(f"{args.set} trajectory {args.index}, {args.repeats} insertions, ms per step (median):")
    for key in runs[0]:
        print(f"  {key:12s} {statistics.median(r[key] for r in runs):7.3f}")


if __name__ == "__main__":
    main()
