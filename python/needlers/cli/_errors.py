"""How every command reports a failure: one line on stderr, ``error: <message>``, without a traceback.

The message names the flag (as typed on the command line), the value given and what was expected. Exit
codes:

- ``2`` (:data:`USAGE_EXIT`): the input was refused before anything ran: a bad flag value, options that do
  not apply together, a scene or model that cannot be used (a :class:`~needlers.errors.NeedlersError` that is
  a ``ValueError``, or a usage error of the command line itself);
- ``1`` (:data:`FAILURE_EXIT`): a run failed (the simulation diverged, a solver failed, a file could not be
  written, some runs of a batch failed), or a bug, named as such and pointing at ``--debug``;
- ``130`` (:data:`INTERRUPT_EXIT`): interrupted (Ctrl-C).

``needlers --debug`` raises every error with its traceback instead. A needlers warning is printed as
``warning: <message>`` when it is raised.
"""

from __future__ import annotations

import re
import sys
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any, NoReturn, TextIO

import typer
from typer._click.core import Context
from typer._click.exceptions import BadParameter, ClickException, UsageError
from typer._click.globals import get_current_context
from typer.core import TyperGroup

from needlers.errors import NeedlersError, NeedlersWarning

__all__ = [
    "FAILURE_EXIT",
    "INTERRUPT_EXIT",
    "USAGE_EXIT",
    "NeedlersGroup",
    "exit_on_error",
    "flag_names",
    "usage_error",
]

USAGE_EXIT = 2
FAILURE_EXIT = 1
INTERRUPT_EXIT = 130

# Set by ``needlers --debug``: errors are raised with their traceback instead of reported in one line.
debug = False

_BACKTICKED = re.compile(r"`([A-Za-z_][A-Za-z0-9_]*)`")


def flag_names(context: Context | None = None) -> dict[str, str]:
    """Python parameter name -> how it is typed (``noise_mm`` -> ``--noise-mm``, ``folder`` -> ``FOLDER``)
    for the command being run."""
    ctx = context if context is not None else _current_context()
    if ctx is None:
        return {}
    names: dict[str, str] = {}
    for param in ctx.command.params:
        if param.name is None:
            continue
        if param.param_type_name == "argument":
            names[param.name] = param.metavar or param.name.upper()
        elif param.opts:
            names[param.name] = max(param.opts, key=len)
    return names


def _current_context() -> Context | None:
    return get_current_context(silent=True)


def name_flags(message: str, aliases: Mapping[str, str] | None = None) -> str:
    """``message`` with each backticked library parameter (`` `noise_mm` ``) replaced by the flag the user
    typed (``--noise-mm``); ``aliases`` maps library names that differ from the command's own (``path``
    of a model file -> ``--model``)."""
    names = {**flag_names(), **(aliases or {})}
    return _BACKTICKED.sub(lambda match: names.get(match[1], match[0]), message)


def usage_error(message: str) -> NoReturn:
    """Refuse the input: ``error: <message>`` on stderr and exit code 2 (the message names the flags)."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code=USAGE_EXIT)


def _report_bug(error: BaseException) -> NoReturn:
    typer.echo(
        f"error: internal error ({type(error).__name__}: {error}); this is a bug in needlers: please "
        "report it with the output of the same command run as `needlers --debug ...`, which shows the "
        "traceback",
        err=True,
    )
    raise typer.Exit(code=FAILURE_EXIT) from None


@contextmanager
def _warnings_as_lines() -> Iterator[None]:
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


@contextmanager
def exit_on_error(
    cleanup: Callable[[], None] | None = None, aliases: Mapping[str, str] | None = None
) -> Iterator[None]:
    """Report what the block raises as the module notes say; ``cleanup`` runs first (for example to stop a
    progress display); ``aliases`` name the flags of library parameters named otherwise
    (:func:`name_flags`). A :class:`NeedlersWarning` in the block is printed as ``warning: <message>``."""
    try:
        with _warnings_as_lines():
            yield
    except (NeedlersError, OSError) as error:
        if cleanup is not None:
            cleanup()
        if debug:
            raise
        typer.echo(f"error: {name_flags(str(error), aliases)}", err=True)
        refused = isinstance(error, NeedlersError) and isinstance(error, ValueError)
        raise typer.Exit(code=USAGE_EXIT if refused else FAILURE_EXIT) from None
    except KeyboardInterrupt:
        if cleanup is not None:
            cleanup()
        typer.echo(
            "error: interrupted (Ctrl-C); what was finished is kept: a run folder holds the steps so far, "
            "a dataset or evaluation resumes when the command is run again",
            err=True,
        )
        raise typer.Exit(code=INTERRUPT_EXIT) from None
    except (typer.Exit, typer.Abort, typer.TyperException):
        raise  # the command line's own exits and usage errors, reported by NeedlersGroup
    except Exception as error:
        if cleanup is not None:
            cleanup()
        if debug:
            raise
        _report_bug(error)


def _sentence(text: str) -> str:
    text = text.strip().removeprefix("Value error, ").rstrip(".")
    return text[:1].lower() + text[1:] if text[1:2].islower() else text


def _usage_message(error: ClickException) -> str:
    """A command-line usage error in one line: the flag, the value given and what was expected."""
    missing = type(error).__name__ == "MissingParameter"  # its own message names the parameter
    if missing or not isinstance(error, BadParameter) or (error.param is None and error.param_hint is None):
        return _sentence(error.format_message())
    if error.param_hint is not None:
        hint = error.param_hint
        flag = hint if isinstance(hint, str) else " / ".join(hint)
    else:
        assert error.param is not None
        opts: Sequence[str] = error.param.opts
        flag = (
            max(opts, key=len)
            if opts and error.param.param_type_name == "option"
            else (str(error.param.name).upper())
        )
    message = _sentence(error.message)
    cause = error.__cause__
    problems = getattr(cause, "errors", None)
    if callable(problems):
        found = problems()
        if found and "input" in found[0] and repr(found[0]["input"]) not in message:
            return f"{flag} {found[0]['input']!r}: {message}"
    return f"{flag}: {message}"


class NeedlersGroup(TyperGroup):
    """The ``needlers`` command group: usage errors of the command line (an unknown option, a value of the
    wrong type or out of range) in the one-line style of :func:`exit_on_error`, with exit code 2; anything
    that escapes a command is reported as a bug."""

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, windows_expand_args, **extra)
        try:
            result = super().main(args, prog_name, complete_var, False, windows_expand_args, **extra)
        except ClickException as error:
            if type(error).__name__ == "NoArgsIsHelpError":  # its message is the help
                error.show()
            else:
                context = error.ctx if isinstance(error, UsageError) else None
                command = context.command_path if context is not None else "needlers"
                typer.echo(f"error: {_usage_message(error)} (see `{command} --help`)", err=True)
            sys.exit(error.exit_code)
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            sys.exit(FAILURE_EXIT)
        except Exception as error:
            if debug:
                raise
            try:
                _report_bug(error)
            except typer.Exit as exit_:
                sys.exit(exit_.exit_code)
        sys.exit(result if isinstance(result, int) else 0)
