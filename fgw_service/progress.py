"""Progress of the long jobs (evaluation, sweep): what they report and how it is shown.

A job reports *stages* (``progress("oracle: searching the grid")``, a step of unknown length)
and *counted work* (``start(total, unit)``, then ``advance()`` per unit done). :class:`Bar` shows
that as training shows its steps: a bar on stderr with the count, the rate, the time spent and
the time left (tqdm), stage messages on their own lines above it. :class:`Messages` turns it into
plain lines for a ``say(str)`` callback; :class:`Progress` itself shows nothing (``--quiet``).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, TextIO

__all__ = ["Bar", "Messages", "Progress", "as_progress"]


class Progress:
    """A job's progress reporter that shows nothing; callable with a stage message, so it can
    stand wherever a ``say(str)`` callback is expected."""

    def __call__(self, message: str) -> None:
        self.stage(message)

    def stage(self, message: str) -> None:
        """A step of unknown length begins (or a note worth a line)."""

    def start(self, total: int, unit: str, label: str = "") -> None:
        """Counted work begins: ``total`` units of ``unit`` (``label`` names the job)."""

    def advance(self, n: int = 1, note: str = "") -> None:
        """``n`` units done; ``note`` says which (shown beside the count)."""

    def close(self) -> None:
        """The job has ended (or failed): release the display."""


class Messages(Progress):
    """Progress as lines through ``say``: each stage, and each unit done with its count."""

    def __init__(self, say: Callable[[str], None]) -> None:
        self._say = say
        self._total = 0
        self._done = 0
        self._unit = ""

    def stage(self, message: str) -> None:
        self._say(message)

    def start(self, total: int, unit: str, label: str = "") -> None:
        self._total, self._done, self._unit = int(total), 0, unit

    def advance(self, n: int = 1, note: str = "") -> None:
        self._done += n
        self._say(f"{self._unit} {self._done}/{self._total}" + (f": {note}" if note else ""))


class Bar(Progress):
    """A tqdm bar on ``stream`` (stderr by default), stage messages printed above it."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream
        self._bar: Any = None

    @property
    def stream(self) -> TextIO:
        return self._stream if self._stream is not None else sys.stderr

    def stage(self, message: str) -> None:
        if self._bar is not None:
            self._bar.write(message, file=self.stream)
        else:
            print(message, file=self.stream, flush=True)

    def start(self, total: int, unit: str, label: str = "") -> None:
        from tqdm import tqdm

        self.close()
        self._bar = tqdm(
            total=int(total), unit=f" {unit}", desc=label or None, file=self.stream,
            dynamic_ncols=True, leave=True,
        )

    def advance(self, n: int = 1, note: str = "") -> None:
        if self._bar is None:
            return
        if note:
            self._bar.set_postfix_str(note, refresh=False)
        self._bar.update(n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def as_progress(progress: Progress | Callable[[str], None] | None) -> Progress:
    """A :class:`Progress` for what a caller passed: itself, a ``say(str)`` callback as
    :class:`Messages`, or nothing (``None``) as the silent one."""
    if progress is None:
        return Progress()
    if isinstance(progress, Progress):
        return progress
    return Messages(progress)
