"""Resolution levels of a scene: the refinement rule, and the meshes it gives.

A level is a resolution factor ``f`` applied to the scene's own mesh (``f = 1``):

- a uniform grid refines ``tissue.cells`` by ``f``, each count rounded to an even number (at least 2)
  so that the insertion axis ``x = y = 0`` stays on a node line, as on the packaged meshes;
- a graded grid (``[tissue.grading] enabled``) divides ``fine_spacing_m`` and ``coarse_spacing_m`` by
  ``f``; the band widths and the growth ratio stay;
- either way ``interaction.coupling_spacing_m`` is divided by ``f``: the coupling points are the
  interface's quadrature, and it must stay a fixed fraction of the element. At a fixed spacing a finer
  mesh starts to resolve the single point loads instead of a line (docs/physics.md, "Mesh convergence").

``f < 1`` coarsens. Every level is built before anything runs, so a mesh the scene refuses (elements
finer than the coupling's calibration limit, more nodes than the box limit) is an error naming
``levels`` and the factor, not a failure half-way through a study.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from needlers.errors import InvalidParameterError, NeedlersError
from needlers.scenes import resolve_scene
from needlers.simulation import Simulator

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["Level", "parse_levels", "plan_levels", "refined_scene"]

_MM = 1e3
# Factors are compared and printed to this precision: 1.5 and 1.50000001 are one level.
_FACTOR_DIGITS = 6


def parse_levels(text: str | Sequence[float]) -> tuple[float, ...]:
    """Resolution factors from ``"1,1.5,2"`` (or a sequence), sorted coarse to fine, duplicates dropped.

    Each factor must be a finite number > 0 and at least two distinct factors are needed; errors name
    ``levels``, the value and what was expected.
    """
    items = [p.strip() for p in text.split(",")] if isinstance(text, str) else list(text)
    factors: list[float] = []
    for item in items:
        try:
            factor = float(item)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"`levels`: {item!r} is not a number; expected comma-separated resolution factors > 0, "
                "e.g. 1,1.5,2"
            ) from None
        if not math.isfinite(factor) or factor <= 0.0:
            raise InvalidParameterError(
                f"`levels`: {item!r} is not a resolution factor; expected finite numbers > 0 "
                "(1 is the scene's own mesh), e.g. 1,1.5,2"
            )
        factors.append(round(factor, _FACTOR_DIGITS))
    distinct = sorted(set(factors))
    if len(distinct) < 2:
        raise InvalidParameterError(
            f"`levels`: got {text!r}; expected at least two distinct resolution factors, e.g. 1,1.5,2"
        )
    return tuple(distinct)


def _even(count: float) -> int:
    """Nearest even integer >= 2 (halves round up, not to even, so 15 gives 16)."""
    return max(2, 2 * math.floor(count / 2.0 + 0.5))


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def _toml(document: dict[str, Any], prefix: str = "") -> str:
    """A TOML document of nested tables of scalars and arrays (the resolved scene's shape)."""
    scalars = [f"{k} = {_toml_value(v)}" for k, v in document.items() if not isinstance(v, dict)]
    parts = [f"[{prefix}]\n" + "\n".join(scalars) + "\n"] if prefix and scalars else []
    if not prefix and scalars:
        parts.append("\n".join(scalars) + "\n")
    for key, value in document.items():
        if isinstance(value, dict):
            parts.append(_toml(value, f"{prefix}.{key}" if prefix else key))
    return "\n".join(parts)


def refined_scene(scene_toml: str | None, factor: float) -> str:
    """The complete scene (every key, as TOML) of ``scene_toml`` at resolution ``factor`` (see the module
    notes for the rule); ``scene_toml`` is merged over the built-in default scene as everywhere else."""
    resolved = tomllib.loads(resolve_scene(scene_toml).scene_toml)
    tissue = resolved["tissue"]
    grading = tissue.get("grading", {})
    if grading.get("enabled", False):
        grading["fine_spacing_m"] = float(grading["fine_spacing_m"]) / factor
        grading["coarse_spacing_m"] = float(grading["coarse_spacing_m"]) / factor
    else:
        tissue["cells"] = [_even(int(c) * factor) for c in tissue["cells"]]
    interaction = resolved["interaction"]
    interaction["coupling_spacing_m"] = float(interaction["coupling_spacing_m"]) / factor
    return _toml(resolved)


@dataclass(frozen=True)
class Level:
    """One resolution of a scene.

    ``factor``: resolution factor (1: the scene's own mesh); ``mesh``: the grid (``"12x12x18 cells"``, or
    the graded grid's spacings and cell counts); ``nodes`` and ``elements``: tissue mesh size;
    ``size_mm``: the mesh size ``h`` used for extrapolation (mm: the cube root of a cell's volume on a
    uniform grid, the fine spacing on a graded one); ``smallest_mm``: the smallest element's size
    ``(6 V)^(1/3)`` (mm), the quantity the scene's calibration limit applies to; ``scene_toml``: the
    complete scene.
    """

    factor: float
    mesh: str
    nodes: int
    elements: int
    size_mm: float
    smallest_mm: float
    scene_toml: str

    @property
    def label(self) -> str:
        """``"x1.5"``: the factor as the tables and plots name the level."""
        return f"x{self.factor:g}"


def _describe(scene_text: str, sim: Simulator) -> tuple[str, float, float]:
    """Mesh description, extrapolation size ``h`` (mm) and smallest element size (mm) of a built scene."""
    tissue = tomllib.loads(scene_text)["tissue"]
    positions, tets = sim.tissue_positions(), sim.tissue_tets()
    corners = positions[tets]
    edges = corners[:, 1:] - corners[:, :1]
    volumes = np.abs(np.linalg.det(edges)) / 6.0
    smallest = float(np.cbrt(6.0 * volumes.min())) * _MM
    counts = [len(np.unique(np.round(positions[:, a], 9))) - 1 for a in range(3)]
    cells = "x".join(str(c) for c in counts)
    grading = tissue.get("grading", {})
    if grading.get("enabled", False):
        fine = float(grading["fine_spacing_m"]) * _MM
        coarse = float(grading["coarse_spacing_m"]) * _MM
        return f"graded {fine:.2f}-{coarse:.2f} mm, {cells} cells", fine, smallest
    size = [float(s) for s in tissue["size_m"]]
    cell_volume = math.prod(s / c for s, c in zip(size, counts, strict=True))
    return f"{cells} cells", math.cbrt(cell_volume) * _MM, smallest


def plan_levels(scene_toml: str | None, factors: Sequence[float]) -> list[Level]:
    """Builds every level's mesh (coarse to fine) and returns them; a level the scene refuses raises
    :class:`~needlers.errors.InvalidParameterError` naming ``levels``, the factor and the scene's reason."""
    levels: list[Level] = []
    for factor in sorted(factors):
        text = refined_scene(scene_toml, factor)
        try:
            sim = Simulator(text)
        except NeedlersError as error:
            raise InvalidParameterError(
                f"`levels`: factor {factor:g} gives a mesh the scene refuses ({error}); "
                "expected factors whose meshes the scene accepts (drop or lower this level)"
            ) from None
        mesh, size_mm, smallest_mm = _describe(text, sim)
        if levels and mesh == levels[-1].mesh:
            raise InvalidParameterError(
                f"`levels`: factors {levels[-1].factor:g} and {factor:g} give the same mesh ({mesh}); "
                "expected factors far enough apart to change the cell counts"
            )
        levels.append(
            Level(
                factor=factor,
                mesh=mesh,
                nodes=int(sim.tissue_positions().shape[0]),
                elements=int(sim.tissue_tets().shape[0]),
                size_mm=size_mm,
                smallest_mm=smallest_mm,
                scene_toml=text,
            )
        )
    return levels
