"""The study TOML file: its sections and keys, checked, as a :class:`StudyGrid`.

Every bad key or value is an :class:`~needlers.errors.InvalidParameterError` naming the file, the key
(``sweeps.hidden[2]``), the value and what was expected; nothing runs before the whole file is checked.
The format is documented in ``docs/study.md`` and in the shipped ``needlers/studies/default.toml``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import polars as pl

from needlers.dataset.randomisation import Randomisation
from needlers.dataset.split import split_rows
from needlers.elm import ACTIVATIONS
from needlers.errors import ConfigError, InvalidParameterError
from needlers.pipeline import QUICK_SCENE
from needlers.scenes import BUILTIN_SCENES, builtin_scene_text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "SWEEP_AXES",
    "TRANSFER_PARAMETER",
    "Settings",
    "StudyGrid",
    "TrainingPoint",
    "held_out_ids",
    "load_grid",
    "parse_grid",
]

# Base scenes by name besides the packaged ones: the default scene, and the quick scene of
# ``needlers reproduce --quick``.
_NAMED_SCENES: dict[str, str | None] = {"default": None, "quick": QUICK_SCENE}
# The axes a sweep may vary (keys of [baseline] and [sweeps]).
SWEEP_AXES: tuple[str, ...] = ("hidden", "activation", "noise_mm", "trajectories", "dagger_rounds")
# The scene parameter the transfer matrix varies ([tissue] young_kpa).
TRANSFER_PARAMETER = "tissue_young_pa"
# Network inputs of the range-trained cells: the kinematic ones alone, or followed by the ranged parameters.
INPUT_CHOICES: tuple[str, ...] = ("kinematic", "scene")


@dataclass(frozen=True)
class Settings:
    """The ``[study]`` section: what every cell shares."""

    scene: str = "default"
    seed: int = 0
    held_out_fraction: float = 0.1
    closed_loop_straight: tuple[int, int] = (2, 2)
    closed_loop_curves: int = 2
    dagger_trajectories: int = 30
    dagger_curves: int = 30


@dataclass(frozen=True)
class TrainingPoint:
    """One network configuration trained on one dataset: the baseline with some values changed."""

    hidden: int = 100
    activation: str = "sigmoid"
    ridge: float = 0.01
    clip_inputs: bool = True
    noise_mm: float = 0.25
    # A file without baseline.trajectories gets all that the held-out ones leave (95 of the default's 105).
    trajectories: int = 95
    dagger_rounds: int = 0


@dataclass(frozen=True)
class StudyGrid:
    """A checked study file: settings, baseline, sweeps, tissue transfer and range training."""

    source: str
    settings: Settings
    # The base scene's TOML overrides (None: the default scene), with the file's [scene] table applied.
    scene_toml: str | None
    baseline: TrainingPoint
    sweeps: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    # Young's moduli (Pa) trained on one at a time and tested on (the transfer matrix).
    young_pa: tuple[float, ...] = ()
    # Ranges of the range-trained cells, and their input choices.
    randomisation: Randomisation | None = None
    range_inputs: tuple[str, ...] = ()

    def point(self, axis: str, value: Any) -> TrainingPoint:
        """The baseline with ``axis`` set to ``value``."""
        return replace(self.baseline, **{axis: value})


# ---------------------------------------------------------------------------------------------------------
# value checks: each returns the checked value or raises naming the key


class _Checker:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, value: Any, expected: str) -> InvalidParameterError:
        return InvalidParameterError(f"{self.source}: `{key}` = {value!r}: expected {expected}")

    def integer(self, key: str, value: Any, low: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise self.fail(key, value, f"an integer >= {low}")
        return value

    def number(
        self, key: str, value: Any, low: float, high: float = math.inf, *, open_low: bool = False
    ) -> float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not ok or not ((value > low) if open_low else (value >= low)) or value > high:
            bound = f"> {low:g}" if open_low else f">= {low:g}"
            upper = f" and <= {high:g}" if math.isfinite(high) else ""
            raise self.fail(key, value, f"a finite number {bound}{upper}")
        return float(value)

    def choice(self, key: str, value: Any, choices: tuple[str, ...]) -> str:
        if not isinstance(value, str) or value not in choices:
            raise self.fail(key, value, f"one of {list(choices)}")
        return value

    def boolean(self, key: str, value: Any) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, value, "true or false")
        return value

    def table(self, key: str, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, value, "a table")
        return value

    def keys(self, key: str, table: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
        for name in table:
            if name not in allowed:
                where = f"{key}.{name}" if key else name
                raise self.fail(where, table[name], f"a key among {list(allowed)} (unknown key)")

    def values(self, key: str, value: Any, check: Callable[[str, Any], Any]) -> tuple[Any, ...]:
        """A non-empty list without repeats, each entry checked."""
        if not isinstance(value, list) or not value:
            raise self.fail(key, value, "a non-empty list")
        checked = tuple(check(f"{key}[{i}]", v) for i, v in enumerate(value))
        if len(set(checked)) != len(checked):
            raise self.fail(key, value, "distinct values")
        return checked


def _axis_check(checker: _Checker, axis: str) -> Callable[[str, Any], Any]:
    if axis == "hidden":
        return lambda key, v: checker.integer(key, v, 1)
    if axis == "activation":
        return lambda key, v: checker.choice(key, v, tuple(ACTIVATIONS))
    if axis == "noise_mm":
        return lambda key, v: checker.number(key, v, 0.0, 5.0)
    if axis == "trajectories":
        return lambda key, v: checker.integer(key, v, 2)
    return lambda key, v: checker.integer(key, v, 0)  # dagger_rounds


def _settings(checker: _Checker, table: dict[str, Any]) -> Settings:
    checker.keys("study", table, tuple(Settings.__dataclass_fields__))
    default = Settings()
    scenes = (*_NAMED_SCENES, *BUILTIN_SCENES)
    straight = table.get("closed_loop_straight", list(default.closed_loop_straight))
    if not (
        isinstance(straight, list)
        and len(straight) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in straight)
    ):
        raise checker.fail("study.closed_loop_straight", straight, "a grid [nx, ny] of two integers >= 1")
    curves = table.get("closed_loop_curves", default.closed_loop_curves)
    if isinstance(curves, bool) or not isinstance(curves, int) or curves < 2 or curves % 2:
        raise checker.fail("study.closed_loop_curves", curves, "an even integer >= 2 (half along x, half y)")
    return Settings(
        scene=checker.choice("study.scene", table.get("scene", default.scene), scenes),
        seed=checker.integer("study.seed", table.get("seed", default.seed), 0),
        held_out_fraction=checker.number(
            "study.held_out_fraction",
            table.get("held_out_fraction", default.held_out_fraction),
            0.0,
            0.5,
            open_low=True,
        ),
        closed_loop_straight=(int(straight[0]), int(straight[1])),
        closed_loop_curves=curves,
        dagger_trajectories=checker.integer(
            "study.dagger_trajectories", table.get("dagger_trajectories", default.dagger_trajectories), 1
        ),
        dagger_curves=checker.integer(
            "study.dagger_curves", table.get("dagger_curves", default.dagger_curves), 0
        ),
    )


def _baseline(checker: _Checker, table: dict[str, Any]) -> TrainingPoint:
    checker.keys("baseline", table, tuple(TrainingPoint.__dataclass_fields__))
    default = TrainingPoint()
    values: dict[str, Any] = {}
    for axis in SWEEP_AXES:
        if axis in table:
            values[axis] = _axis_check(checker, axis)(f"baseline.{axis}", table[axis])
    if "ridge" in table:
        values["ridge"] = checker.number("baseline.ridge", table["ridge"], 0.0)
    if "clip_inputs" in table:
        values["clip_inputs"] = checker.boolean("baseline.clip_inputs", table["clip_inputs"])
    return replace(default, **values)


def _scene_text(checker: _Checker, settings: Settings, table: dict[str, Any] | None) -> str | None:
    """The base scene's overrides with the file's [scene] table merged over them, checked by the core."""
    from needlers.dataset.randomisation import merge_scene, toml_text
    from needlers.scenes import resolve_scene

    named = settings.scene
    base = _NAMED_SCENES[named] if named in _NAMED_SCENES else builtin_scene_text(named)
    if not table:
        return base
    document = merge_scene(tomllib.loads(base) if base else {}, table)
    text = toml_text(document)
    try:
        resolve_scene(text)
    except ConfigError as error:
        raise InvalidParameterError(f"{checker.source}: `scene`: {error}") from None
    return text


def _tissue(
    checker: _Checker, table: dict[str, Any], baseline: TrainingPoint
) -> tuple[tuple[float, ...], Randomisation | None, tuple[str, ...]]:
    checker.keys("tissue", table, ("young_kpa", "randomise", "range_inputs"))
    young: tuple[float, ...] = ()
    if "young_kpa" in table:
        kpa = checker.values(
            "tissue.young_kpa", table["young_kpa"], lambda k, v: checker.number(k, v, 0.0, open_low=True)
        )
        young = tuple(v * 1e3 for v in kpa)
    randomisation = None
    inputs: tuple[str, ...] = ()
    if "randomise" in table:
        ranges = checker.table("tissue.randomise", table["randomise"])
        try:
            randomisation = Randomisation.from_mapping(ranges, where="tissue.randomise")
        except InvalidParameterError as error:
            raise InvalidParameterError(f"{checker.source}: {error}") from None
        inputs = checker.values(
            "tissue.range_inputs",
            table.get("range_inputs", ["kinematic"]),
            lambda k, v: checker.choice(k, v, INPUT_CHOICES),
        )
        if "scene" in inputs and baseline.dagger_rounds:
            raise checker.fail(
                "tissue.range_inputs",
                list(inputs),
                f"no 'scene' inputs with baseline.dagger_rounds = {baseline.dagger_rounds} (aggregation "
                "rolls the network out natively, on the effector and error only); set it to 0",
            )
    elif "range_inputs" in table:
        raise checker.fail("tissue.range_inputs", table["range_inputs"], "a tissue.randomise table beside it")
    return young, randomisation, inputs


def parse_grid(text: str, *, source: str = "study file") -> StudyGrid:
    """A study from TOML text; ``source`` names it in messages."""
    checker = _Checker(source)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InvalidParameterError(f"{source}: not valid TOML ({error})") from None
    checker.keys("", document, ("study", "scene", "baseline", "sweeps", "tissue"))
    settings = _settings(checker, checker.table("study", document.get("study", {})))
    scene_table = checker.table("scene", document["scene"]) if "scene" in document else None
    baseline = _baseline(checker, checker.table("baseline", document.get("baseline", {})))
    sweeps_table = checker.table("sweeps", document.get("sweeps", {}))
    checker.keys("sweeps", sweeps_table, SWEEP_AXES)
    sweeps = {
        axis: checker.values(f"sweeps.{axis}", sweeps_table[axis], _axis_check(checker, axis))
        for axis in SWEEP_AXES
        if axis in sweeps_table
    }
    young, randomisation, inputs = _tissue(
        checker, checker.table("tissue", document.get("tissue", {})), baseline
    )
    grid = StudyGrid(
        source=source,
        settings=settings,
        scene_toml=_scene_text(checker, settings, scene_table),
        baseline=baseline,
        sweeps=sweeps,
        young_pa=young,
        randomisation=randomisation,
        range_inputs=inputs,
    )
    return _fit_trajectory_counts(checker, grid, given="trajectories" in document.get("baseline", {}))


def held_out_ids(trajectory_ids: Sequence[int], fraction: float, seed: int) -> tuple[int, ...]:
    """The trajectories a study holds out of every dataset (the same ids in all, as they share a grid)."""
    ids = pl.DataFrame({"trajectory_id": sorted(int(i) for i in trajectory_ids)})
    _, test = split_rows(ids, test_fraction=fraction, seed=seed, by="trajectory")
    return tuple(int(i) for i in test["trajectory_id"])


def _fit_trajectory_counts(checker: _Checker, grid: StudyGrid, *, given: bool) -> StudyGrid:
    """Training sizes must fit in the trajectories the held-out ones leave; the baseline's, when the file
    does not give it, is all of them."""
    from needlers.scenes import resolve_scene

    counts = resolve_scene(grid.scene_toml).trajectory.grid_counts
    total = int(counts[0]) * int(counts[1])
    try:
        held_out = len(held_out_ids(range(total), grid.settings.held_out_fraction, grid.settings.seed))
    except InvalidParameterError:
        raise checker.fail(
            "study.held_out_fraction",
            grid.settings.held_out_fraction,
            f"a share of the scene's {total} trajectories that holds out at least one and leaves one",
        ) from None
    available = total - held_out
    if not given:
        grid = replace(grid, baseline=replace(grid.baseline, trajectories=available))
    sizes = [("baseline.trajectories", grid.baseline.trajectories)]
    sizes += [(f"sweeps.trajectories[{i}]", v) for i, v in enumerate(grid.sweeps.get("trajectories", ()))]
    for key, value in sizes:
        if value > available:
            raise checker.fail(
                key,
                value,
                f"at most {available} (the scene's {counts[0]} x {counts[1]} grid less {held_out} held out)",
            )
    return grid


def load_grid(path: str | Path) -> StudyGrid:
    """A study from its TOML file; an unreadable file is refused naming it."""
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InvalidParameterError(f"`study_file`: cannot read {str(file)!r}: {error}") from None
    return parse_grid(text, source=str(file))
