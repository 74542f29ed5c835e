"""The insertion simulator: tissue, needle, robot base and their constraints, stepped from Python.

SI units, world frame with ``z`` into the tissue; the entry point (the remote centre of motion) is the origin.
The physics runs in Rust (``needlers._core.Simulator``); this module checks inputs and returns typed results.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from needlers import _core
from needlers._arrays import FloatArray, shown, vector3
from needlers.errors import ConfigError, InvalidParameterError
from needlers.scenes import BUILTIN_SCENES, ResolvedScene, builtin_scene_text

__all__ = ["Command", "Simulator", "StageTimings", "StepReport", "read_scene_file"]


# Typed results of the native step, frozen, one attribute per field (vectors and matrices as new NumPy
# arrays on each access):
#
# - ``Command``: one inverse-controller command. ``displacement_m``: base translation for the step (m);
#   ``status``: ``"solved"``, ``"fallback_scaled"`` or ``"fallback_hold"``; ``time_s``: sensitivities plus
#   QP (s), ``qp_s`` and ``sensitivity_s`` its parts; ``tip_jacobian`` (3, 3, m/m: ``dP_tip/dq``),
#   ``tip_direction_jacobian`` (3, 3, 1/m: ``dt_tip/dq``, the turn of the tip's unit direction),
#   ``entry_jacobian`` (2, 3, m/m) and ``entry_gap_m`` (2,): the linearisation used, the gap being the
#   needle wall's lateral offset at the entry point; ``tip_error_m``: target minus the predicted tip (m);
#   ``predicted_tip_m``; ``active_rows``.
# - ``StepReport``: what one step did: state at its end, active constraints, forces (N), largest
#   bilateral residual (m), ``timings`` (a ``StageTimings``: seconds per stage, ``to_dict()``).
#   ``lateral_force_n`` (3,): the tissue's net lateral force on the needle (N, world), the signed sum of
#   the forces whose magnitudes ``tip_lateral_force_n`` and ``shaft_lateral_force_n`` add up.
Command = _core.Command
StepReport = _core.StepReport
StageTimings = _core.StageTimings


def read_scene_file(scene: str | Path) -> str:
    """Text of the scene TOML file ``scene``, or of a packaged scene by name (``"thin-needle"``) when no such
    file exists.

    A missing or unreadable file (or one that is not UTF-8 text) is a :class:`ConfigError` naming it and the
    packaged scenes; a ``scene`` that is no path is an :class:`InvalidParameterError`.
    """
    if not isinstance(scene, (str, os.PathLike)):
        raise InvalidParameterError(
            f"`scene` must be a scene file's path or a packaged scene's name, got {shown(scene)}"
        )
    file = Path(scene)
    if not file.exists():
        builtin = builtin_scene_text(str(scene))
        if builtin is not None:
            return builtin
    try:
        return file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        names = ", ".join(BUILTIN_SCENES)
        reason = error.strerror if isinstance(error, OSError) else None
        raise ConfigError(
            f"`scene`: cannot read scene file {str(scene)!r}: {reason or error} (packaged scenes: {names})"
        ) from error


class Simulator:
    """A needle-insertion scene with its inverse controller.

    ``scene_toml`` is a TOML document merged over the built-in default scene (``None``: the default). Unknown
    keys, wrong types and out-of-range values raise :class:`~needlers.errors.ConfigError` naming the key.
    """

    def __init__(self, scene_toml: str | None = None) -> None:
        if scene_toml is not None and not isinstance(scene_toml, str):
            raise InvalidParameterError(
                f"`scene_toml` must be TOML text (str) or None, got {shown(scene_toml)}"
            )
        self._core = _core.Simulator(scene_toml)

    @property
    def scene(self) -> ResolvedScene:
        """The resolved scene's facts (:class:`~needlers.scenes.ResolvedScene`: foam size, trajectory
        section, ...)."""
        return self._core.scene

    @property
    def scene_toml(self) -> str:
        """The exact resolved configuration (every key) as TOML."""
        return self._core.scene_toml

    @property
    def dt_s(self) -> float:
        return self._core.dt_s

    @property
    def step_limit_m(self) -> float:
        """Largest base translation per step and axis (m)."""
        return self._core.step_limit_m

    @property
    def insertion_speed_m_s(self) -> float:
        return self._core.insertion_speed_m_s

    @property
    def step_index(self) -> int:
        return self._core.step_index

    @property
    def time_s(self) -> float:
        return self._core.time_s

    @property
    def punctured(self) -> bool:
        return self._core.punctured

    @property
    def coupling_points(self) -> int:
        return self._core.coupling_points

    @property
    def tip_position_m(self) -> FloatArray:
        return self._core.tip_position_m

    @property
    def tip_direction(self) -> FloatArray:
        return self._core.tip_direction

    @property
    def base_position_m(self) -> FloatArray:
        return self._core.base_position_m

    @property
    def entry_point_m(self) -> FloatArray | None:
        """Current tissue position of the entry point (m), ``None`` before puncture."""
        return self._core.entry_point_m

    def reset(self) -> None:
        """Back to the initial state (straight needle along ``+z``, tip just above the entry point)."""
        self._core.reset()

    def align_needle(self, direction: Any) -> None:
        """Before the first step: place the needle at rest along ``direction`` (into the tissue) through
        the entry point."""
        self._core.align_needle(vector3("direction", direction))

    def tissue_positions(self) -> FloatArray:
        """Tissue node positions (N, 3) [m]."""
        return self._core.tissue_positions()

    def tissue_tets(self) -> np.ndarray[Any, np.dtype[np.int64]]:
        """Tissue tetrahedra (M, 4) as node indices."""
        return self._core.tissue_tets()

    def needle_positions(self) -> FloatArray:
        """Needle node positions (elements + 1, 3) [m], base first, tip last."""
        return self._core.needle_positions()

    def needle_internal_forces(self) -> FloatArray:
        """Needle internal elastic loads (elements + 1, 6) at the current state: per node the force [N]
        then the moment [N m], world frame, base first (the base row is minus the robot's reaction)."""
        return self._core.needle_internal_forces()

    @property
    def targets_follow_tissue(self) -> bool:
        """Whether the targets are material points of the foam (``[trajectory] targets_follow_tissue``)."""
        return self._core.targets_follow_tissue

    @property
    def support_displacement_m(self) -> FloatArray:
        """Displacement of the foam's fixed faces from their rest place now [m] (``[tissue.motion]``; zero
        without it)."""
        return self._core.support_displacement_m

    def locate_rest_points(self, points_m: Any) -> tuple[np.ndarray[Any, np.dtype[np.int64]], FloatArray]:
        """The foam's material points at the rest positions ``points_m`` (K, 3) [m]: their tetrahedra (K,),
        ``-1`` for a point outside the foam, and barycentric weights (K, 4)."""
        points = np.ascontiguousarray(np.asarray(points_m, dtype=np.float64).reshape(-1, 3))
        return self._core.locate_rest_points(points)

    def material_positions_m(self, tets: Any, weights: Any, ahead_s: float = 0.0) -> FloatArray:
        """Current positions (K, 3) [m] of material points (from :meth:`locate_rest_points`), each moved on by
        ``ahead_s`` seconds at its current velocity."""
        return self._core.material_positions_m(
            np.ascontiguousarray(tets, dtype=np.int64),
            np.ascontiguousarray(weights, dtype=np.float64),
            float(ahead_s),
        )

    @property
    def lookahead_m(self) -> float:
        """Look-ahead distance of the inverse controller [m] (``[controller] lookahead_m``; 0: off)."""
        return self._core.lookahead_m

    def inverse_command(self, target_m: Any, ahead_m: Any = None) -> Command:
        """The inverse controller's command toward ``target_m`` (m) for the next step (does not step).

        ``ahead_m`` (m), the trajectory's point :attr:`lookahead_m` further along, enables the look-ahead
        term; without it the command uses the tip error alone."""
        ahead = None if ahead_m is None else vector3("ahead_m", ahead_m)
        return self._core.inverse_command(vector3("target_m", target_m), ahead)

    def step_command(self, displacement_m: Any) -> StepReport:
        """One step with the base translated by ``displacement_m`` (m, within the speed limit per axis)."""
        return self._core.step_command(vector3("displacement_m", displacement_m))

    def step_elm(self, policy: Any, target_m: Any) -> tuple[StepReport, FloatArray, float]:
        """One step commanded by a learned controller toward ``target_m`` (m), the network evaluated in the
        native step: ``policy`` (:meth:`needlers.elm.ELMRegressor.native_policy`) maps the base position and
        the target minus the tip (mm) to a displacement (mm), clipped to the speed limit per axis (the
        paper's rollout rule). Finishes a step begun by :meth:`inverse_command`. Returns the report, the
        displacement applied (m) and the command's time (s)."""
        if not isinstance(policy, _core.ElmPolicy):
            raise InvalidParameterError(
                f"`policy` must be a native ELM policy (ELMRegressor.native_policy()), got {shown(policy)}"
            )
        return self._core.step_elm(policy, vector3("target_m", target_m))

    def step_toward(self, base_target_m: Any) -> StepReport:
        """One step moving the base straight toward ``base_target_m`` (m), at most the speed limit per
        axis."""
        target = np.asarray(vector3("base_target_m", base_target_m))
        limit = self.step_limit_m
        displacement = np.clip(target - self.base_position_m, -limit, limit)
        return self.step_command(displacement)

    def step_inverse(self, target_m: Any, ahead_m: Any = None) -> tuple[StepReport, Command]:
        """Inverse command toward ``target_m`` (m) and the step it commands, in one native call
        (``ahead_m`` as for :meth:`inverse_command`)."""
        ahead = None if ahead_m is None else vector3("ahead_m", ahead_m)
        return self._core.step_inverse(vector3("target_m", target_m), ahead)
