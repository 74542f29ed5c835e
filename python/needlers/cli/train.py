"""``needlers train``: fit the ELM on a dataset folder with a recipe, optionally aggregate data (DAgger),
save it and compare its RMSE with the paper."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from needlers.cli._applies import refuse_unused
from needlers.cli._backend import ADDRESS_HELP, BACKEND_HELP, WORKERS_HELP, BackendName, chosen_backend
from needlers.cli._errors import exit_on_error
from needlers.cli._options import SCENE_HELP
from needlers.dagger import DaggerRound, train_with_dagger
from needlers.dataset.schema import SCENE_PARAMETER_NAMES
from needlers.dataset.split import SplitBy
from needlers.elm import Activation
from needlers.recipes import PresetName, resolve_recipe, train_recipe
from needlers.simulation import read_scene_file
from needlers.training import PAPER_TEST_RMSE_MM, TrainResult


def _print_rmse(console: Console, result: TrainResult) -> None:
    model = result.model
    table = Table(
        title="ELM command RMSE",
        caption=f"{model.hidden} {model.activation} neurons, ridge {model.ridge:g}, seed {model.seed}, "
        f"inputs {'clipped' if model.clip_inputs else 'not clipped'}; {result.train_rows} train / "
        f"{result.test_rows} test rows split by {result.split_by}",
    )
    table.add_column("axis")
    table.add_column("train RMSE (mm)", justify="right")
    table.add_column("test RMSE (mm)", justify="right")
    table.add_column("paper test RMSE (mm)", justify="right")
    train_rmse, test_rmse = result.train_rmse, result.test_rmse
    for axis, train_value, test_value in (
        ("x", train_rmse.x_mm, test_rmse.x_mm),
        ("y", train_rmse.y_mm, test_rmse.y_mm),
        ("z", train_rmse.z_mm, test_rmse.z_mm),
    ):
        table.add_row(axis, f"{train_value:.4f}", f"{test_value:.4f}", "")
    table.add_row(
        "overall", f"{train_rmse.overall_mm:.4f}", f"{test_rmse.overall_mm:.4f}", f"{PAPER_TEST_RMSE_MM:.3f}"
    )
    console.print(table)


def _print_validation(console: Console, result: TrainResult) -> None:
    selection = result.recipe.get("selection") or {}
    rows = selection.get("validation_table") or []
    if not rows:
        return
    table = Table(
        title="validation on held-out trajectories",
        caption=f"trajectories {selection['validation_trajectories']}; * = chosen",
    )
    for name in ("hidden", "ridge", "validation RMSE (mm)", ""):
        table.add_column(name, justify="right")
    for row in rows:
        chosen = row["hidden"] == selection["hidden"] and row["ridge"] == selection["ridge"]
        table.add_row(
            str(row["hidden"]), f"{row['ridge']:g}", f"{row['validation_rmse_mm']:.4f}", "*" if chosen else ""
        )
    console.print(table)


def train(
    ctx: typer.Context,
    dataset_folder: Annotated[
        Path,
        typer.Argument(
            metavar="FOLDER",
            help="Dataset folder (shards + manifest).",
            exists=True,
            file_okay=False,
            dir_okay=True,
        ),
    ],
    out: Annotated[
        Path, typer.Option(help="Model path without suffix; writes <out>.npz and <out>.json.")
    ] = Path("models/elm"),
    preset: Annotated[
        PresetName,
        typer.Option(
            help="paper: 25 sigmoid neurons, straight rows, one fit; steer: hidden size and ridge "
            "chosen on held-out trajectories, inputs clipped to the training range."
        ),
    ] = "paper",
    hidden: Annotated[
        int | None, typer.Option(help="Hidden neurons (overrides the preset; no search).", min=1)
    ] = None,
    activation: Annotated[
        Activation | None, typer.Option(help="Hidden activation (overrides the preset).")
    ] = None,
    ridge: Annotated[
        float | None,
        typer.Option(help="Ridge alpha, 0 = plain least squares (overrides the preset; no search).", min=0.0),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the hidden layer and of the splits.", min=0)] = 0,
    test_fraction: Annotated[float, typer.Option(help="Share held out for testing.")] = 0.1,
    split: Annotated[
        SplitBy | None,
        typer.Option(help="Test split by row (as the paper) or by trajectory (overrides the preset)."),
    ] = None,
    clip_inputs: Annotated[
        bool | None,
        typer.Option(
            "--clip-inputs/--no-clip-inputs",
            help="Clamp inputs to the training range (overrides the preset).",
        ),
    ] = None,
    dagger_rounds: Annotated[
        int, typer.Option(help="Rounds of data aggregation: roll out, label with the teacher, refit.", min=0)
    ] = 0,
    dagger_trajectories: Annotated[
        int | None,
        typer.Option(help="Straight rollouts per DAgger round (default: every training trajectory).", min=1),
    ] = None,
    dagger_curves: Annotated[
        int,
        typer.Option(
            help="Exploration curves per DAgger round: random curved paths around the training lines "
            "(not the evaluation's); a departure from the paper's straight-only data.",
            min=0,
        ),
    ] = 0,
    workers: Annotated[int, typer.Option(help=f"DAgger rollouts: {WORKERS_HELP}", min=1)] = 2,
    backend: Annotated[BackendName, typer.Option(help=f"DAgger rollouts: {BACKEND_HELP}")] = "local",
    address: Annotated[
        str | None, typer.Option(metavar="ADDRESS", help=f"DAgger rollouts: {ADDRESS_HELP}")
    ] = None,
    scene: Annotated[
        Path | None,
        typer.Option(help=f"DAgger rollouts: {SCENE_HELP} Must be the dataset's scene (the default)."),
    ] = None,
    scene_inputs: Annotated[
        list[str] | None,
        typer.Option(
            "--scene-input",
            metavar="NAME",
            help="A scene parameter as a further network input (repeatable: "
            f"{', '.join(SCENE_PARAMETER_NAMES)}): a randomised dataset's column, else the scene's value.",
        ),
    ] = None,
) -> None:
    """Train the ELM command predictor and report train/test RMSE per axis."""
    if dagger_rounds == 0:
        why = "without --dagger-rounds N > 0 (no DAgger rollouts)"
        unused = ("dagger_trajectories", "dagger_curves", "workers", "backend", "address", "scene")
        refuse_unused(ctx, dict.fromkeys(unused, why))
    console = Console()

    def on_round(outcome: DaggerRound) -> None:
        console.print(
            f"DAgger round {outcome.round}: {outcome.completed} of {outcome.rollouts} rollouts completed, "
            f"{outcome.rows_added} rows added ({outcome.training_rows} in all); learner vs teacher on its "
            f"states {outcome.learner_command_rmse_mm:.4f} mm; rollout tip RMSE "
            f"{outcome.rollout_tip_rmse_um:.0f} um; test RMSE after refit {outcome.test_rmse_mm:.4f} mm",
            highlight=False,
        )
        for trajectory_id, error in outcome.stopped:
            console.print(f"  trajectory {trajectory_id} stopped: {error}", highlight=False)

    def on_rollout(round_index: int, done: int, total: int) -> None:
        console.print(f"  round {round_index}: rollout {done} of {total} done", highlight=False)

    with exit_on_error():  # bad input or unreadable files: a message, not a trace
        recipe = resolve_recipe(
            preset,
            hidden=hidden,
            ridge=ridge,
            activation=activation,
            split_by=split,
            clip_inputs=clip_inputs,
            scene_inputs=tuple(scene_inputs) if scene_inputs else None,
        )
        chosen = chosen_backend(ctx, backend, address, workers) if dagger_rounds else workers
        if dagger_rounds == 0:
            result = train_recipe(dataset_folder, recipe, seed=seed, test_fraction=test_fraction)
        else:
            result = train_with_dagger(
                dataset_folder,
                recipe,
                rounds=dagger_rounds,
                trajectories=dagger_trajectories,
                curves=dagger_curves,
                workers=chosen,
                scene_toml=None if scene is None else read_scene_file(scene),
                seed=seed,
                test_fraction=test_fraction,
                on_round=on_round,
                on_rollout=on_rollout,
            )
        npz_path, json_path = result.save(out)

    _print_validation(console, result)
    _print_rmse(console, result)
    console.print(f"saved {npz_path} and {json_path}")
