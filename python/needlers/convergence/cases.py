"""The cases of a convergence study and the quantities each measures on one level.

- ``pivot``: open-loop push to ``pivot_depth_m``, then the base moves ``pivot_lateral_m`` along ``+x``
  (:func:`needlers.runs.run_open_loop`, mode ``pivot``); measured after the last step. The foam's
  displacement is given twice: the largest at a node (next to the tip's point load, where it does not
  converge) and the largest at fixed material points 10-20 mm from the needle
  (:mod:`needlers.convergence.sampling`).
- ``jacobian``: a straight inverse-controlled insertion to ``straight_end_m``; the lateral sensitivities
  ``J_tip[x, x] = dP_tip,x / dq_x`` (m/m) and ``J_dir[x, x] = dt_tip,x / dq_x`` (1/m) of the commands
  issued while the tip is within half a coupling spacing of each depth in ``jacobian_depths_m``,
  averaged: a coupling point is added every spacing, and the mean over one spacing removes the saw
  tooth that this adds to a single step's value.
- ``curve``: a closed-loop inverse insertion along the x-sine curve to ``curve_end_m``, amplitude
  ``curve_amplitude_m`` (:func:`needlers.trajectories.curved`); its tip RMSE after puncture and whether
  it completed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from needlers.convergence.sampling import probe_points_m, sampled_displacements_m
from needlers.errors import NeedlersError
from needlers.metrics import trajectory_metrics
from needlers.runs import RunLog, run_closed_loop, run_open_loop
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator
from needlers.trajectories import curved, straight

__all__ = ["CASES", "QUANTITIES", "CaseSet", "Quantity", "run_case"]

_MM, _UM = 1e3, 1e6
CASES: tuple[str, ...] = ("pivot", "jacobian", "curve")

StepCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class Quantity:
    """A measured quantity: key, case, table name and unit."""

    key: str
    case: str
    name: str
    unit: str


@dataclass(frozen=True)
class CaseSet:
    """Geometry of the cases (m). ``curve_amplitude_m`` ``None``: the scene's
    ``trajectory.curve_amplitude_m``."""

    pivot_depth_m: float = 0.06
    pivot_lateral_m: float = 0.003
    straight_end_m: tuple[float, float, float] = (0.0, 0.0, 0.11)
    jacobian_depths_m: tuple[float, ...] = (0.02, 0.06, 0.10)
    curve_end_m: tuple[float, float, float] = (0.0, 0.0, 0.11)
    curve_amplitude_m: float | None = None

    @classmethod
    def quick(cls) -> CaseSet:
        """A cheap set for smoke tests: 20 mm pivot of 1 mm, Jacobians at 10 and 20 mm of a 25 mm
        insertion, a 25 mm curve whose amplitude is the scene's scaled by the squared depth ratio (the
        curvature stays alike)."""
        return cls(
            pivot_depth_m=0.02,
            pivot_lateral_m=0.001,
            straight_end_m=(0.0, 0.0, 0.025),
            jacobian_depths_m=(0.01, 0.02),
            curve_end_m=(0.0, 0.0, 0.025),
        )

    def quantities(self) -> tuple[Quantity, ...]:
        """Every quantity the set measures, in table order."""
        depths = [f"{d * _MM:g}" for d in self.jacobian_depths_m]
        return (
            Quantity("pivot_tip_x_um", "pivot", "pivot: tip deflection x", "um"),
            Quantity("pivot_lateral_force_sum_n", "pivot", "pivot: tip + shaft lateral force sum", "N"),
            Quantity("pivot_net_lateral_force_x_n", "pivot", "pivot: net lateral force x", "N"),
            Quantity(
                "pivot_max_foam_displacement_mm", "pivot", "pivot: max foam displacement at a node", "mm"
            ),
            Quantity(
                "pivot_max_probe_displacement_mm",
                "pivot",
                "pivot: max foam displacement >= 10 mm from the needle",
                "mm",
            ),
            Quantity("pivot_interface_gap_um", "pivot", "pivot: interface gap", "um"),
            Quantity("pivot_inverted_elements", "pivot", "pivot: inverted elements", "count"),
            *(Quantity(f"j_tip_xx_{d}mm", "jacobian", f"J_tip xx at {d} mm", "m/m") for d in depths),
            *(Quantity(f"j_dir_xx_{d}mm", "jacobian", f"J_dir xx at {d} mm", "1/m") for d in depths),
            Quantity("curve_tip_rmse_um", "curve", "curve: tip RMSE", "um"),
        )

    def resolved(self, scene_toml: str) -> CaseSet:
        """The set with its amplitude taken from the scene (scaled for :meth:`quick` sets)."""
        if self.curve_amplitude_m is not None:
            return self
        amplitude = resolve_scene(scene_toml).trajectory.curve_amplitude_m
        scale = (self.curve_end_m[2] / CaseSet().curve_end_m[2]) ** 2
        return replace(self, curve_amplitude_m=amplitude * scale)


QUANTITIES = CaseSet().quantities()


def _pivot(scene_toml: str, cases: CaseSet, on_step: StepCallback | None) -> dict[str, Any]:
    rest = Simulator(scene_toml).tissue_positions()
    last: dict[str, Any] = {}
    run_open_loop(
        "pivot",
        depth_m=cases.pivot_depth_m,
        lateral_m=cases.pivot_lateral_m,
        axis="x",
        scene_toml=scene_toml,
        on_step=on_step,
        on_report=lambda sim, report: last.update(sim=sim, report=report),
    )
    report, sim = last["report"], last["sim"]
    current = sim.tissue_positions()
    displacement = np.linalg.norm(current - rest, axis=1)
    probes = probe_points_m(rest)
    probed = np.linalg.norm(sampled_displacements_m(rest, current, sim.tissue_tets(), probes), axis=1)
    probed_max = float(probed.max()) if probed.size else math.nan
    return {
        "pivot_tip_x_um": float(report.tip_position_m[0]) * _UM,
        "pivot_lateral_force_sum_n": float(report.tip_lateral_force_n + report.shaft_lateral_force_n),
        "pivot_net_lateral_force_x_n": float(report.lateral_force_n[0]),
        "pivot_max_foam_displacement_mm": float(displacement.max()) * _MM,
        "pivot_max_probe_displacement_mm": probed_max * _MM,
        "pivot_interface_gap_um": float(report.interface_gap_m) * _UM,
        "pivot_inverted_elements": float(report.tissue_inverted_elements),
    }


def _jacobians(scene_toml: str, cases: CaseSet, on_step: StepCallback | None) -> dict[str, Any]:
    sim = Simulator(scene_toml)
    spacing = resolve_scene(scene_toml).coupling_spacing_m
    trajectory = straight(cases.straight_end_m)
    sim.align_needle(trajectory.point(trajectory.length_m) - trajectory.point(0.0))
    speed, dt, lookahead = sim.insertion_speed_m_s, sim.dt_s, sim.lookahead_m
    total = math.ceil(trajectory.length_m / (speed * dt) - 1e-9)
    samples: dict[float, list[tuple[float, float]]] = {d: [] for d in cases.jacobian_depths_m}
    for k in range(total):
        depth = float(sim.tip_position_m[2])  # the command linearises about the state before the step
        travelled = min((k + 1) * dt * speed, trajectory.length_m)
        _, command = sim.step_inverse(
            trajectory.target_at((k + 1) * dt, speed), trajectory.point_beyond(travelled + lookahead)
        )
        for d, values in samples.items():
            if abs(depth - d) <= spacing / 2.0:
                values.append((command.tip_jacobian[0, 0], command.tip_direction_jacobian[0, 0]))
        if on_step is not None:
            on_step(k + 1, total)
    result: dict[str, Any] = {}
    for d, values in samples.items():
        mean = np.mean(np.asarray(values), axis=0) if values else (math.nan, math.nan)
        result[f"j_tip_xx_{d * _MM:g}mm"] = float(mean[0])
        result[f"j_dir_xx_{d * _MM:g}mm"] = float(mean[1])
    return result


def _curve(scene_toml: str, cases: CaseSet, on_step: StepCallback | None) -> dict[str, Any]:
    amplitude = cases.resolved(scene_toml).curve_amplitude_m
    assert amplitude is not None
    trajectory = curved(cases.curve_end_m, amplitude_m=amplitude, axis="x")
    log = RunLog(closed_loop=True)
    try:
        run_closed_loop(trajectory, scene_toml=scene_toml, on_step=on_step, log=log)
    except NeedlersError as error:
        # A failed insertion is a result of the level, not of the study: the others still run.
        return {"curve_tip_rmse_um": math.nan, "curve_status": f"failed at step {len(log.rows)}: {error}"}
    metrics = trajectory_metrics(log.frame(), keys=(), final_tips=log.final_tips()).row(0, named=True)
    fallbacks = sum(row["command_status"] != "solved" for row in log.rows)
    status = "completed" if fallbacks == 0 else f"completed, {fallbacks} fallback commands"
    return {"curve_tip_rmse_um": float(metrics["tip_rmse_um"]), "curve_status": status}


_RUNNERS = {"pivot": _pivot, "jacobian": _jacobians, "curve": _curve}


def run_case(
    case: str, scene_toml: str, cases: CaseSet, on_step: StepCallback | None = None
) -> tuple[dict[str, Any], float]:
    """Runs ``case`` (one of :data:`CASES`) on the complete scene ``scene_toml``; returns its quantities
    (keys of :meth:`CaseSet.quantities`, plus ``curve_status`` for the curve) and its wall time (s).

    ``on_step(done, total)`` reports the steps. Failures other than a failed curve insertion raise the
    simulator's :class:`~needlers.errors.NeedlersError`."""
    started = time.perf_counter()
    values = _RUNNERS[case](scene_toml, cases, on_step)
    return values, time.perf_counter() - started
