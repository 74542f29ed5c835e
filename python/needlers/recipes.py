"""Training recipes of the learned controller: the paper's one fit, and hyper-parameters chosen by validation.

- ``paper``: the paper's configuration. 25 sigmoid neurons, inputs ``(E_ff, e)``, straight trajectories
  only, one least-squares fit on 90 % of the rows (split by row), no input clipping.
- ``steer``: hidden size and ridge chosen on held-out *trajectories*. The test trajectories are set aside
  first (split by trajectory); of the rest, ``validation_fraction`` of the trajectories validate every
  ``(hidden, ridge)`` pair of the grid, fitted on the others; the pair with the lowest validation command
  RMSE is refitted on all non-test rows. Inputs are clipped to the training range at inference. The grid is
  small: hidden {100, 200, 400, 800} x ridge {1e-3, 1e-2, 1e-1}, around what held-out trajectories preferred
  on the default scene (25 neurons are too few to represent the teacher's depth-dependent gain).

Rows are never split inside a trajectory for validation: consecutive rows of one insertion are nearly
equal, so a row split would validate on the training data and always pick the largest model.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Collection
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Literal

import polars as pl

from needlers._arrays import flag, integer, shown
from needlers.dataset.randomisation import with_scene_parameters
from needlers.dataset.schema import INPUT_COLUMNS, SCENE_PARAMETER_NAMES
from needlers.dataset.split import split_rows
from needlers.elm import ACTIVATIONS, Activation, ELMRegressor
from needlers.errors import InvalidParameterError
from needlers.training import (
    SplitBy,
    TrainingData,
    TrainResult,
    check_fraction,
    check_split,
    fit_elm,
    frame_rmse,
    load_training_data,
)

__all__ = [
    "PRESETS",
    "Recipe",
    "Selection",
    "Training",
    "fit_recipe",
    "resolve_recipe",
    "select",
    "split_data",
    "train_recipe",
    "training_of",
]


@dataclass(frozen=True)
class Recipe:
    """How to train: candidate hyper-parameters, data kept, split and inference clipping."""

    name: str
    hidden: tuple[int, ...]
    ridge: tuple[float, ...]
    activation: Activation = "sigmoid"
    split_by: SplitBy = "row"
    clip_inputs: bool = False
    # Trajectory kinds trained on ("straight", "curved"); None keeps every row.
    kinds: tuple[str, ...] | None = None
    # Share of the non-test trajectories that validates the candidates (used only with several of them).
    validation_fraction: float = 0.2
    # The network's inputs: effector and error, optionally followed by scene parameter columns
    # (``needlers.dataset.schema.SCENE_PARAMETER_NAMES``), read from the rows or, for a dataset that was
    # not randomised, from its scene.
    input_columns: tuple[str, ...] = INPUT_COLUMNS

    @property
    def candidates(self) -> list[tuple[int, float]]:
        return list(itertools.product(self.hidden, self.ridge))

    def to_dict(self) -> dict[str, Any]:
        record = asdict(self)
        record["hidden"], record["ridge"] = list(self.hidden), list(self.ridge)
        record["kinds"] = None if self.kinds is None else list(self.kinds)
        if self.input_columns == INPUT_COLUMNS:
            del record["input_columns"]  # the default, as models made before the option recorded it
        else:
            record["input_columns"] = list(self.input_columns)
        return record


# The preset names as a type (the command line offers them as choices); a test keeps it equal to PRESETS.
PresetName = Literal["paper", "steer"]

PRESETS: dict[str, Recipe] = {
    "paper": Recipe("paper", hidden=(25,), ridge=(0.0,), kinds=("straight",)),
    "steer": Recipe(
        "steer",
        hidden=(100, 200, 400, 800),
        ridge=(1e-3, 1e-2, 1e-1),
        split_by="trajectory",
        clip_inputs=True,
    ),
}


def resolve_recipe(
    preset: str = "paper",
    *,
    hidden: int | None = None,
    ridge: float | None = None,
    activation: str | None = None,
    split_by: str | None = None,
    clip_inputs: bool | None = None,
    scene_inputs: tuple[str, ...] | None = None,
) -> Recipe:
    """The preset ``preset`` with every given value pinned (a pinned ``hidden`` or ``ridge`` is no longer
    searched); ``scene_inputs`` adds scene parameter columns to the network's inputs."""
    if not (isinstance(preset, str) and preset in PRESETS):
        raise InvalidParameterError(f"`preset` must be one of {list(PRESETS)}, got {shown(preset)}")
    recipe = PRESETS[preset]
    if hidden is not None:
        ELMRegressor(hidden=hidden)  # checks the value
        recipe = replace(recipe, hidden=(int(hidden),))
    if ridge is not None:
        ELMRegressor(ridge=ridge)
        recipe = replace(recipe, ridge=(float(ridge),))
    if activation is not None:
        if not (isinstance(activation, str) and activation in ACTIVATIONS):
            raise InvalidParameterError(
                f"`activation` must be one of {list(ACTIVATIONS)}, got {shown(activation)}"
            )
        recipe = replace(recipe, activation=activation)  # type: ignore[arg-type]
    if split_by is not None:
        if not (isinstance(split_by, str) and split_by in ("row", "trajectory")):
            raise InvalidParameterError(f"`split_by` must be 'row' or 'trajectory', got {shown(split_by)}")
        recipe = replace(recipe, split_by=split_by)  # type: ignore[arg-type]
    if clip_inputs is not None:
        recipe = replace(recipe, clip_inputs=flag("clip_inputs", clip_inputs))
    if scene_inputs is not None:
        names = list(scene_inputs) if isinstance(scene_inputs, (tuple, list)) else [scene_inputs]
        unknown = [n for n in names if not (isinstance(n, str) and n in SCENE_PARAMETER_NAMES)]
        if not isinstance(scene_inputs, (tuple, list)) or unknown or len(set(names)) != len(names):
            raise InvalidParameterError(
                f"`scene_inputs` must be distinct names among {list(SCENE_PARAMETER_NAMES)}, "
                f"got {shown(scene_inputs)}"
            )
        ordered = tuple(n for n in SCENE_PARAMETER_NAMES if n in scene_inputs)
        recipe = replace(recipe, input_columns=(*INPUT_COLUMNS, *ordered))
    return recipe


@dataclass(frozen=True)
class Selection:
    """The chosen ``(hidden, ridge)`` and, when several were tried, the validation table behind it."""

    hidden: int
    ridge: float
    # One row per candidate: hidden, ridge, validation_rmse_mm; empty when nothing was searched.
    table: tuple[dict[str, float], ...] = ()
    validation_trajectories: tuple[int, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "hidden": self.hidden,
            "ridge": self.ridge,
            "selected_by": "validation" if self.table else "fixed",
            "validation_trajectories": list(self.validation_trajectories),
            "validation_table": [dict(row) for row in self.table],
        }


def check_settings(recipe: Any, *, seed: Any, test_fraction: Any) -> None:
    """Refuse a recipe that is no :class:`Recipe`, a seed that is no integer >= 0 or a fraction outside
    (0, 1), before any data is read."""
    if not isinstance(recipe, Recipe):
        raise InvalidParameterError(f"`recipe` must be a Recipe (see resolve_recipe), got {shown(recipe)}")
    integer("seed", seed, minimum=0)
    check_fraction("test_fraction", test_fraction)


def split_data(
    data: TrainingData,
    recipe: Recipe,
    *,
    seed: int,
    test_fraction: float,
    test_trajectories: Collection[int] | None = None,
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """The recipe's rows (its trajectory kinds) split into ``(train, test)`` by its ``split_by``, or, with
    ``test_trajectories``, into the other trajectories and those."""
    fraction = check_fraction("test_fraction", test_fraction)
    frame = with_scene_parameters(data.frame, data.scene_toml, recipe.input_columns)
    if recipe.kinds is not None:
        frame = frame.filter(pl.col("trajectory_kind").is_in(list(recipe.kinds)))
        if frame.height == 0:
            raise InvalidParameterError(
                f"recipe {recipe.name!r} trains on {list(recipe.kinds)} trajectories; "
                f"{str(data.folder)!r} has none"
            )
    if test_trajectories is None:
        train_df, test_df = split_rows(frame, test_fraction=fraction, seed=seed, by=recipe.split_by)
    else:
        is_test = pl.col("trajectory_id").is_in([int(i) for i in test_trajectories])
        train_df, test_df = frame.filter(~is_test), frame.filter(is_test)
    check_split(fraction, train_df, test_df)
    return train_df, test_df


def select(train_df: pl.DataFrame, recipe: Recipe, *, seed: int) -> Selection:
    """Choose ``(hidden, ridge)`` among the recipe's candidates on held-out trajectories of ``train_df``."""
    candidates = recipe.candidates
    if len(candidates) == 1:
        return Selection(*candidates[0])
    fraction = check_fraction("validation_fraction", recipe.validation_fraction)
    fit_df, validation_df = split_rows(train_df, test_fraction=fraction, seed=seed, by="trajectory")
    check_split(fraction, fit_df, validation_df, what="validation")
    table = []
    for hidden, ridge in candidates:
        model = fit_elm(
            fit_df,
            hidden=hidden,
            activation=recipe.activation,
            ridge=ridge,
            seed=seed,
            input_columns=recipe.input_columns,
        )
        rmse = frame_rmse(model, validation_df).overall_mm
        table.append({"hidden": hidden, "ridge": ridge, "validation_rmse_mm": rmse})
    best = min(table, key=lambda row: (row["validation_rmse_mm"], row["hidden"]))
    if not math.isfinite(best["validation_rmse_mm"]):
        raise InvalidParameterError("no candidate of the recipe gave a finite validation RMSE")
    ids = sorted(int(i) for i in validation_df["trajectory_id"].unique())
    return Selection(int(best["hidden"]), float(best["ridge"]), tuple(table), tuple(ids))


def fit_recipe(train_df: pl.DataFrame, recipe: Recipe, *, seed: int) -> tuple[ELMRegressor, Selection]:
    """Select the hyper-parameters on ``train_df`` and fit the chosen pair on all of it."""
    selection = select(train_df, recipe, seed=seed)
    model = fit_elm(
        train_df,
        hidden=selection.hidden,
        activation=recipe.activation,
        ridge=selection.ridge,
        seed=seed,
        clip_inputs=recipe.clip_inputs,
        input_columns=recipe.input_columns,
    )
    return model, selection


def train_recipe(
    dataset: str | Path | TrainingData, recipe: Recipe, *, seed: int = 0, test_fraction: float = 0.1
) -> TrainResult:
    """Train a model on a dataset folder (or its loaded :class:`TrainingData`) with ``recipe``."""
    check_settings(recipe, seed=seed, test_fraction=test_fraction)
    data = dataset if isinstance(dataset, TrainingData) else load_training_data(dataset)
    train_df, test_df = split_data(data, recipe, seed=seed, test_fraction=test_fraction)
    model, selection = fit_recipe(train_df, recipe, seed=seed)
    return TrainResult.measure(
        model,
        data,
        train_df,
        test_df,
        split_by=recipe.split_by,
        test_fraction=test_fraction,
        recipe={"preset": recipe.to_dict(), "selection": selection.to_dict()},
    )


@dataclass(frozen=True)
class Training:
    """A recipe run by ``reproduce``: a preset and its DAgger rounds (straight rollouts per round, None:
    all; exploration curves per round)."""

    preset: str
    dagger_rounds: int = 0
    dagger_trajectories: int | None = None
    dagger_curves: int = 0


def training_of(model: ELMRegressor) -> Training | None:
    """The ``Training`` a model's metadata records, or None."""
    extra = model.metadata.get("extra")
    recipe = extra.get("recipe") if isinstance(extra, dict) else None
    if not isinstance(recipe, dict):
        return None
    preset, dagger = recipe.get("preset"), recipe.get("dagger") or {}
    if not isinstance(preset, dict) or not isinstance(preset.get("name"), str):
        return None  # fitted directly, or by a version that did not record its recipe
    rounds = int(dagger.get("rounds") or 0)
    return Training(
        str(preset.get("name")),
        dagger_rounds=rounds,
        dagger_trajectories=len(dagger.get("trajectories") or []) if rounds else None,
        dagger_curves=int(dagger.get("curves") or 0) if rounds else 0,
    )
