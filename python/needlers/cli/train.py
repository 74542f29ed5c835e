"""``needlers train``: fit the ELM on a dataset folder, save it and compare its RMSE with the paper."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from needlers.cli._errors import exit_on_error
from needlers.elm import ACTIVATIONS, Activation
from needlers.training import PAPER_TEST_RMSE_MM, SplitBy, train_elm


def train(
    dataset_folder: Annotated[
        Path,
        typer.Argument(
            help="Dataset folder (shards + manifest).", exists=True, file_okay=False, dir_okay=True
        ),
    ],
    out: Annotated[
        Path, typer.Option(help="Model path without suffix; writes <out>.npz and <out>.json.")
    ] = Path("models/elm"),
    hidden: Annotated[int, typer.Option(help="Hidden neurons.", min=1)] = 25,
    activation: Annotated[str, typer.Option(help="'sigmoid', 'tanh' or 'relu'.")] = "sigmoid",
    ridge: Annotated[float, typer.Option(help="Ridge alpha (0 = plain least squares).", min=0.0)] = 0.0,
    seed: Annotated[int, typer.Option(help="Seed of the hidden layer and of the split.", min=0)] = 0,
    test_fraction: Annotated[float, typer.Option(help="Share of rows held out for testing.")] = 0.1,
    split: Annotated[str, typer.Option(help="Split by 'row' (as the paper) or by 'trajectory'.")] = "row",
) -> None:
    """Train the ELM command predictor and report train/test RMSE per axis."""
    if activation not in ACTIVATIONS:
        raise typer.BadParameter(
            f"expected one of {list(ACTIVATIONS)}, got {activation!r}", param_hint="--activation"
        )
    if split not in ("row", "trajectory"):
        raise typer.BadParameter(f"expected 'row' or 'trajectory', got {split!r}", param_hint="--split")
    chosen_activation: Activation = (
        "tanh" if activation == "tanh" else "relu" if activation == "relu" else "sigmoid"
    )
    chosen_split: SplitBy = "trajectory" if split == "trajectory" else "row"
    console = Console()
    with exit_on_error():  # bad input or unreadable files: a message, not a trace
        result = train_elm(
            dataset_folder,
            hidden=hidden,
            activation=chosen_activation,
            ridge=ridge,
            seed=seed,
            test_fraction=test_fraction,
            split_by=chosen_split,
        )
        npz_path, json_path = result.save(out)

    table = Table(
        title="ELM command RMSE",
        caption=f"{hidden} {activation} neurons, ridge {ridge:g}, seed {seed}; "
        f"{result.train_rows} train / {result.test_rows} test rows split by {split}",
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
    console.print(f"saved {npz_path} and {json_path}")
