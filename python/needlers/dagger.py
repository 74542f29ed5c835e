"""Data aggregation (DAgger, Ross, Gordon and Bagnell 2011): train the ELM on the states it visits itself.

A model fitted on the teacher's insertions meets, in closed loop, states the teacher never produced (its
own errors compound), and its command error there is several times that on the teacher's states. Each
round here

1. rolls the current model out in the simulator on the dataset's training trajectories (the test
   trajectories are never used; ``trajectories`` keeps an evenly spaced subset) and on ``curves`` random
   curved paths around them (:func:`needlers.trajectories.exploration_curves`, new ones each round), with
   the dataset's target noise, on a seed of its own per round and trajectory;
2. labels every visited state with the inverse controller's command there
   (:func:`needlers.rollout.run_insertion` with ``teacher_labels``);
3. adds those rows to the training rows and refits the recipe's chosen ``(hidden, ridge)``.

A rollout that stops (the simulation fails, for example on inverted elements) keeps the rows made until
then: those are the states the learner most needs labels for.

The curves are a departure from the paper, which trained on straight insertions only: a learner fitted on
straight lines meets, on curves, lateral errors and effector positions its straight data never showed the
teacher's answer for, and rolling it out on curves (never the evaluation's) asks the teacher exactly there.
Rollouts run in ``workers`` processes (or on Ray, :mod:`needlers.backend`); results are gathered in a fixed
order, so any worker count and either backend give the same model.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from needlers._arrays import integer
from needlers._pool import as_finished
from needlers.backend import Backend, as_backend
from needlers.dataset.schema import COLUMNS, INPUT_COLUMNS
from needlers.elm import ELMRegressor
from needlers.errors import InvalidParameterError, NeedlersError, SceneMismatchError
from needlers.metrics import trajectory_metrics
from needlers.provenance import scene_sha256
from needlers.recipes import Recipe, check_settings, fit_recipe, split_data
from needlers.rollout import ElmController, run_insertion
from needlers.scenes import resolve_scene
from needlers.training import TrainingData, TrainResult, fit_elm, frame_rmse, load_training_data
from needlers.trajectories import MAX_TRAJECTORIES, Trajectory, exploration_curves

__all__ = ["MAX_ROUNDS", "DaggerRound", "rollout_seed", "train_with_dagger"]

#: Most rounds of data aggregation one training runs (each simulates every chosen trajectory again; the
#: recipes use one).
MAX_ROUNDS = 100


@dataclass(frozen=True)
class DaggerRound:
    """What one round did: its rollouts, the rows they added and the refitted model's test RMSE."""

    round: int
    rollouts: int
    completed: int
    rows_added: int
    training_rows: int
    # The learner's command error against the teacher's labels on the states it visited (before refit), mm.
    learner_command_rmse_mm: float
    # Mean tip RMSE of the rollouts against the clean target (um), over those that punctured.
    rollout_tip_rmse_um: float
    test_rmse_mm: float
    stopped: tuple[tuple[int, str], ...]

    def to_dict(self) -> dict[str, Any]:
        """As JSON: NaN (no rows, or no punctured rollout) becomes ``None``."""
        record = {
            k: None if isinstance(v, float) and not math.isfinite(v) else v for k, v in asdict(self).items()
        }
        record["stopped"] = [{"trajectory_id": i, "error": e} for i, e in self.stopped]
        return record


def rollout_seed(seed: int, round_index: int, trajectory_id: int) -> int:
    """Target-noise seed of one rollout, keyed by round and trajectory (independent of the dataset's)."""
    sequence = np.random.SeedSequence(entropy=seed, spawn_key=(round_index, trajectory_id, 1))
    return int(sequence.generate_state(1, np.uint64)[0])


def _pick(trajectories: list[Trajectory], count: int | None) -> list[Trajectory]:
    if count is None or count >= len(trajectories):
        return trajectories
    indices = np.unique(np.linspace(0, len(trajectories) - 1, count).round().astype(int))
    return [trajectories[i] for i in indices]


def curve_seed(seed: int, round_index: int) -> int:
    """Seed of a round's exploration curves."""
    sequence = np.random.SeedSequence(entropy=seed, spawn_key=(round_index, 2))
    return int(sequence.generate_state(1, np.uint64)[0])


# (position in the round, path, model, scene TOML, noise (m), noise seed)
_Rollout = tuple[int, Trajectory, ELMRegressor, str, float, int]


def _labelled_rollout(task: _Rollout) -> tuple[int, pl.DataFrame, str | None]:
    """One labelled rollout: its position, its rows (up to where it stopped) and the error that stopped it."""
    index, trajectory, model, scene_toml, noise_m, seed = task
    rows: list[dict[str, Any]] = []
    error: str | None = None
    try:
        run_insertion(
            trajectory,
            scene_toml=scene_toml,
            controller=ElmController(model),
            noise_m=noise_m,
            seed=seed,
            teacher_labels=True,
            on_report=lambda sim, report, row: rows.append(row),
        )
    except NeedlersError as failure:
        error = f"{type(failure).__name__}: {failure}"
    schema = {c.name: c.dtype for c in COLUMNS}
    return index, pl.DataFrame(rows, schema=schema) if rows else pl.DataFrame(schema=schema), error


def _rollouts(
    tasks: Sequence[_Rollout], workers: int | Backend, on_done: Callable[[int], None]
) -> list[tuple[pl.DataFrame, str | None]]:
    """Every task's outcome, in task order (so the model does not depend on ``workers``)."""
    outcomes: dict[int, tuple[pl.DataFrame, str | None]] = {}
    finished = as_finished(
        _labelled_rollout, tasks, workers, on_loss="no round is kept, so rerun the training"
    )
    for done, (index, frame, error) in enumerate(finished, start=1):
        outcomes[index] = (frame, error)
        on_done(done)
    return [outcomes[i] for i in range(len(tasks))]


def _scene(data: TrainingData, scene_toml: str | None) -> str:
    """The dataset's scene; a given ``scene_toml`` must resolve to the same one."""
    if data.scene_toml is None and scene_toml is None:
        raise InvalidParameterError(
            f"{str(data.folder)!r} does not record its scene; pass the scene it was generated on"
        )
    if scene_toml is None:
        return str(data.scene_toml)
    resolved = resolve_scene(scene_toml).scene_toml
    if data.scene_toml is not None and scene_sha256(resolved) != scene_sha256(data.scene_toml):
        raise SceneMismatchError(
            f"the DAgger scene (sha256 {scene_sha256(resolved)[:12]}) is not the scene dataset "
            f"{str(data.folder)!r} was generated on (sha256 {scene_sha256(data.scene_toml)[:12]}); "
            "the teacher must label states of the scene its demonstrations come from"
        )
    return resolved


def train_with_dagger(
    dataset: str | Path | TrainingData,
    recipe: Recipe,
    *,
    rounds: int,
    trajectories: int | None = None,
    curves: int = 0,
    scene_toml: str | None = None,
    seed: int = 0,
    test_fraction: float = 0.1,
    workers: int | Backend = 1,
    on_round: Callable[[DaggerRound], None] | None = None,
    on_rollout: Callable[[int, int, int], None] | None = None,
    test_trajectories: Collection[int] | None = None,
) -> TrainResult:
    """Train with ``recipe`` on the dataset, then run ``rounds`` rounds of data aggregation (module notes).

    ``trajectories`` caps the straight rollouts per round, ``curves`` adds that many exploration curves
    per round (at most :data:`MAX_ROUNDS` rounds and 10 000 curves); ``workers`` processes run them (or
    the :class:`~needlers.backend.Backend` given: Ray);
    ``scene_toml`` (default: the dataset's scene) must be the dataset's scene. ``on_round(round)``
    reports each finished round, ``on_rollout(round, done, total)`` each rollout. ``test_trajectories``
    holds those trajectories out as the test rows instead of the recipe's seeded split. The result's
    ``recipe`` holds the selection and every round; its train RMSE is over the aggregated rows, its test
    RMSE over the dataset's test rows.
    """
    integer("rounds", rounds, minimum=0, maximum=MAX_ROUNDS)
    if trajectories is not None:
        integer("trajectories", trajectories, minimum=1)
    integer("curves", curves, minimum=0, maximum=MAX_TRAJECTORIES)
    as_backend(workers)
    check_settings(recipe, seed=seed, test_fraction=test_fraction)
    if rounds > 0 and recipe.input_columns != INPUT_COLUMNS:
        raise InvalidParameterError(
            f"`rounds` = {rounds}: data aggregation rolls the network out in the native step, which takes "
            f"the effector and error only; recipe {recipe.name!r} also takes "
            f"{list(recipe.input_columns[len(INPUT_COLUMNS) :])} (use rounds=0)"
        )
    data = dataset if isinstance(dataset, TrainingData) else load_training_data(dataset)
    scene = _scene(data, scene_toml) if rounds > 0 else ""
    noise_m = data.noise_m if data.noise_m is not None else 0.0
    train_df, test_df = split_data(
        data, recipe, seed=seed, test_fraction=test_fraction, test_trajectories=test_trajectories
    )
    model, selection = fit_recipe(train_df, recipe, seed=seed)

    train_ids = set(int(i) for i in train_df["trajectory_id"].unique())
    test_ids = set(int(i) for i in test_df["trajectory_id"].unique())
    # A row split leaves every trajectory in both parts; the rollouts then use all of them.
    pool = [t for t in data.trajectories if t.trajectory_id in train_ids - test_ids] or [
        t for t in data.trajectories if t.trajectory_id in train_ids
    ]
    if rounds > 0 and not pool:
        raise InvalidParameterError(f"{str(data.folder)!r} records no training trajectories to roll out")
    chosen = _pick(pool, trajectories)
    aggregated = train_df
    history: list[DaggerRound] = []
    curve_seeds: list[int] = []
    for round_index in range(1, rounds + 1):
        curve_seeds.append(curve_seed(seed, round_index))
        paths = chosen + exploration_curves(curves, curve_seeds[-1], around=pool)
        tasks = [
            (i, t, model, scene, noise_m, rollout_seed(seed, round_index, t.trajectory_id))
            for i, t in enumerate(paths)
        ]

        def done_callback(done: int, round_index: int = round_index, total: int = len(tasks)) -> None:
            if on_rollout is not None:
                on_rollout(round_index, done, total)

        frames: list[pl.DataFrame] = []
        stopped: list[tuple[int, str]] = []
        for trajectory, (frame, error) in zip(paths, _rollouts(tasks, workers, done_callback), strict=True):
            if frame.height:
                frames.append(frame)
            if error is not None:
                stopped.append((trajectory.trajectory_id, error))
        added = pl.concat(frames) if frames else aggregated.clear()
        learner = frame_rmse(model, added).overall_mm if added.height else float("nan")
        tips = (
            trajectory_metrics(added, keys=("trajectory_id",))["tip_rmse_um"].drop_nans().mean()
            if added.height
            else None
        )
        aggregated = pl.concat([aggregated, added])
        model = fit_elm(
            aggregated,
            hidden=selection.hidden,
            activation=recipe.activation,
            ridge=selection.ridge,
            seed=seed,
            clip_inputs=recipe.clip_inputs,
            input_columns=recipe.input_columns,
        )
        outcome = DaggerRound(
            round=round_index,
            rollouts=len(paths),
            completed=len(paths) - len(stopped),
            rows_added=int(added.height),
            training_rows=int(aggregated.height),
            learner_command_rmse_mm=float(learner),
            rollout_tip_rmse_um=float(tips) if isinstance(tips, (int, float)) else float("nan"),
            test_rmse_mm=frame_rmse(model, test_df).overall_mm,
            stopped=tuple(stopped),
        )
        history.append(outcome)
        if on_round is not None:
            on_round(outcome)
    return TrainResult.measure(
        model,
        data,
        aggregated,
        test_df,
        split_by=recipe.split_by,
        test_fraction=test_fraction,
        recipe={
            "preset": recipe.to_dict(),
            "selection": selection.to_dict(),
            "dagger": {
                "rounds": rounds,
                "trajectories": [t.trajectory_id for t in chosen] if rounds else [],
                "curves": curves if rounds else 0,
                "curve_seeds": curve_seeds,
                "noise_m": noise_m,
                "history": [r.to_dict() for r in history],
            },
        },
    )
