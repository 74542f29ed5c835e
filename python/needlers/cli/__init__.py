"""The ``needlers`` command line: one sub-command per file in this package."""

from __future__ import annotations

from typing import Annotated

import typer

from needlers import __version__
from needlers.cli import _errors
from needlers.cli.convergence import convergence
from needlers.cli.dataset import app as dataset_app
from needlers.cli.evaluate import evaluate
from needlers.cli.generate import generate
from needlers.cli.press import press
from needlers.cli.reproduce import reproduce
from needlers.cli.simulate import simulate
from needlers.cli.study import study
from needlers.cli.train import train

app = typer.Typer(
    name="needlers",
    help="Finite-element robotic needle steering in soft tissue.",
    no_args_is_help=True,
    pretty_exceptions_show_locals=False,
    add_completion=False,
    cls=_errors.NeedlersGroup,
    rich_markup_mode=None,  # plain help: switches without a type, choices and metavars as declared
)
app.command(name="simulate")(simulate)
app.command(name="press")(press)
app.command(name="generate")(generate)
app.add_typer(dataset_app, name="dataset")
app.command(name="train")(train)
app.command(name="evaluate")(evaluate)
app.command(name="reproduce")(reproduce)
app.command(name="convergence")(convergence)
app.command(name="study")(study)


def _show_version(value: bool) -> None:
    if value:
        typer.echo(f"needlers {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_show_version, is_eager=True, help="Print the version and exit."),
    ] = False,
    debug: Annotated[
        bool,
        typer.Option("--debug", help="Show the traceback of any error instead of a one-line message."),
    ] = False,
) -> None:
    """Finite-element robotic needle steering in soft tissue."""
    _errors.debug = debug


def main() -> None:
    """Console-script entry point."""
    app()
