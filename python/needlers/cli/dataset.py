"""``needlers dataset``: inspect and check a dataset folder."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.console import Console
from rich.table import Table

from needlers.cli._errors import exit_on_error
from needlers.dataset import info as column_info
from needlers.dataset import load_manifest
from needlers.dataset import validate as find_problems

app = typer.Typer(
    help="Inspect and check dataset folders.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,
)

_Folder = Annotated[Path, typer.Argument(metavar="FOLDER", help="Dataset folder (holding _manifest.json).")]


def _number(value: float | None) -> str:
    return "" if value is None else f"{value:.4g}"


@app.command()
def info(folder: _Folder) -> None:
    """Print the dataset's configuration and per-column summary statistics."""
    with exit_on_error():
        manifest = load_manifest(folder)
        summary = column_info(folder)
    configuration = manifest["configuration"]
    rows = sum(int(s["rows"]) for s in manifest["shards"])
    done, wanted = len(manifest["shards"]), len(configuration["trajectories"])
    console = Console()
    console.print(
        f"{folder}: {rows} rows, {done}/{wanted} trajectories, "
        f"{len(manifest['failures'])} failed; seed {configuration['seed']}, "
        f"noise {configuration['noise_m'] * 1e3:g} mm, controller {configuration['controller']}, "
        f"schema v{manifest['schema_version']}, needlers {manifest.get('package_version', '?')}",
        highlight=False,
    )
    # Units are part of the column names; row count and dtypes are in the header and the schema.
    table = Table(box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("column", no_wrap=True)
    for name in ("nulls", "distinct", "min", "max", "mean", "std"):
        table.add_column(name, justify="right", no_wrap=True)
    for row in summary.iter_rows(named=True):
        table.add_row(
            row["column"],
            str(row["nulls"]),
            str(row["distinct"]),
            *(_number(row[k]) for k in ("min", "max", "mean", "std")),
        )
    console.print(table)


@app.command()
def validate(folder: _Folder) -> None:
    """Check the manifest, schema, checksums and row counts; exit with status 1 on any problem."""
    problems = find_problems(folder)
    for problem in problems:
        typer.echo(f"problem: {problem}", err=True)
    if problems:
        typer.echo(f"{folder}: {len(problems)} problem(s)", err=True)
        raise typer.Exit(code=1)
    typer.echo(f"{folder}: ok")
