"""How every command reports an expected failure (bad input, a failed simulation, an unreadable file): one
line on stderr and exit code 1, without a traceback."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import typer

from needlers.errors import NeedlersError


@contextmanager
def exit_on_error(cleanup: Callable[[], None] | None = None) -> Iterator[None]:
    """Turns a :class:`NeedlersError` or :class:`OSError` raised in the block into ``error: <message>`` and
    exit code 1; ``cleanup`` runs first (for example to stop a progress display)."""
    try:
        yield
    except (NeedlersError, OSError) as error:
        if cleanup is not None:
            cleanup()
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(code=1) from None
