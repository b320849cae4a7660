"""What every ``fgw-service`` subcommand's parser shares: the one-line-error parser and its help
layout (defaults shown), :class:`UsageError`, the argument types, and the check that an output
directory can be made before any work starts.

``fgw_service.cli`` (the top-level command) and the rooms that register their own subcommands
(``fgw_service.service.cli``, ``fgw_service.radio.cli``) import this; it imports none of them.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

__all__ = [
    "EXIT_USAGE",
    "HelpFormatter",
    "Parser",
    "UsageError",
    "int_at_least",
    "non_negative_int",
    "out_dir",
    "remove_made",
    "positive_float",
    "positive_int",
]

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input from the command line: printed as one line, exit status 2."""


class HelpFormatter(argparse.HelpFormatter):
    """Help that shows each option's default, unless the help text already says it or there is
    none to show (no default, a flag that is off, a suppressed one)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        if (
            default is None
            or default is False
            or default is argparse.SUPPRESS
            or isinstance(action, argparse._HelpAction | argparse._VersionAction)
            or not action.option_strings
            or "default" in text.lower()
        ):
            return action.help
        return f"{text} (default: %(default)s)" if text else "(default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage dump) with exit status 2, and
    whose help shows the defaults (:class:`HelpFormatter`); its subparsers are the same kind."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def int_at_least(low: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``low``, else a one-line error naming the value."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}")
        return value

    return parse


positive_int = int_at_least(1)
non_negative_int = int_at_least(0)


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0, else a one-line error naming the value."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def out_dir(path: str | Path, flag: str = "--out", made: list[Path] | None = None) -> Path:
    """Make the output directory ``path`` (and its parents) now, before any work, and check
    that files can be written there; :class:`UsageError` naming ``flag`` and the path if not.
    The directories this call creates are appended to ``made``, deepest last (so that a
    command that then refuses its input can take them back: :func:`remove_made`)."""
    path = Path(path)
    missing = [p for p in (path, *path.parents) if not p.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise UsageError(f"{flag} {path}: exists and is not a directory") from None
    except NotADirectoryError:
        blocker = next((p for p in path.parents if p.is_file()), None)
        where = f"{blocker} is a file" if blocker is not None else "a parent is not a directory"
        raise UsageError(f"{flag} {path}: cannot create the directory ({where})") from None
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise UsageError(f"{flag} {path}: cannot create the directory ({why})") from None
    if made is not None:
        made.extend(reversed(missing))
    if not os.access(path, os.W_OK | os.X_OK):
        raise UsageError(f"{flag} {path}: the directory is not writable")
    return path


def remove_made(made: list[Path]) -> None:
    """Remove the directories :func:`out_dir` made, deepest first, as long as they are empty
    (a command that refused its input leaves nothing behind; one that wrote keeps it all)."""
    for path in reversed(made):
        try:
            path.rmdir()
        except OSError:
            return
