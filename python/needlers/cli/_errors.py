"""How every command reports an expected failure (bad input, a failed simulation, an unreadable file): one
line on stderr and exit code 1, without a traceback; an unexpected exception (a bug) the same, naming it and
pointing at ``--debug``, which raises every error with its traceback; an interruption (Ctrl-C): one line and
exit code 130; and a needlers warning: ``warning: <message>`` on stderr, as it is raised."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TextIO

import typer

from needlers.errors import NeedlersError, NeedlersWarning

# Set by ``needlers --debug``: errors are raised with their traceback instead of reported in one line.
debug = False


@contextmanager
def exit_on_error(cleanup: Callable[[], None] | None = None) -> Iterator[None]:
    """Turns a :class:`NeedlersError` or :class:`OSError` raised in the block into ``error: <message>`` and
    exit code 1, and Ctrl-C into one line and exit code 130; ``cleanup`` runs first (for example to stop a
    progress display). A
    :class:`NeedlersWarning` in the block is printed as ``warning: <message>``."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", NeedlersWarning)
            shown = warnings.showwarning

            def show(
                message: Warning | str,
                category: type[Warning],
                filename: str,
                lineno: int,
                file: TextIO | None = None,
                line: str | None = None,
            ) -> Any:
                if issubclass(category, NeedlersWarning):
                    typer.echo(f"warning: {message}", err=True)
                else:
                    shown(message, category, filename, lineno, file, line)

            warnings.showwarning = show
            yield
    except (NeedlersError, OSError) as error:
        if cleanup is not None:
            cleanup()
        if debug:
            raise
        typer.echo(f"error: {error}", err=True)
        raise typer.Exit(code=1) from None
    except KeyboardInterrupt:
        if cleanup is not None:
            cleanup()
        typer.echo(
            "error: interrupted (Ctrl-C); what was finished is kept: a run folder holds the steps so far, "
            "a dataset or evaluation resumes when the command is run again",
            err=True,
        )
        raise typer.Exit(code=130) from None
    except (typer.Exit, typer.Abort, typer.TyperException):
        raise  # the command line's own exits and usage errors (a bad option value names its flag)
    except Exception as error:
        if cleanup is not None:
            cleanup()
        if debug:
            raise
        typer.echo(
            f"error: internal error ({type(error).__name__}: {error}); this is a bug in needlers: please "
            "report it with the output of the same command run as `needlers --debug ...`, which shows the "
            "traceback",
            err=True,
        )
        raise typer.Exit(code=1) from None
