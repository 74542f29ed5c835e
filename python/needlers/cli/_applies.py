"""Options that do not apply to the chosen mode are refused, never silently ignored."""

from __future__ import annotations

from collections.abc import Mapping

import typer
from typer._click.core import ParameterSource

from needlers.cli._errors import flag_names, usage_error

__all__ = ["given", "refuse_unused"]


def given(ctx: typer.Context, name: str) -> bool:
    """Whether the parameter ``name`` was set on the command line (or its environment variable), not left at
    its default."""
    return ctx.get_parameter_source(name) in (ParameterSource.COMMANDLINE, ParameterSource.ENVIRONMENT)


def refuse_unused(ctx: typer.Context, unused: Mapping[str, str]) -> None:
    """Exit with a usage error (code 2) naming the first given option of ``unused`` (parameter name -> why
    it does not apply, naming the flag that makes it so)."""
    flags = flag_names(ctx)
    for name, reason in unused.items():
        if given(ctx, name):
            usage_error(f"{flags.get(name, name)} does not apply {reason}")
