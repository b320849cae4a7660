"""The live view: one status line per decision, events on their own lines.

A decision line: the FGW's clock, its flown position, its new setpoint, the action and what the
shim did with it (``NOT SENT`` when a safety rule refused it), each link's throughput over the
last interval, the distances to the Backhaul and each FAP, the FAPs' positions, the env's reward
and the inference time (``stale`` when a link's metrics were missing). The daemon's state shows
as events: ``[pilot_takeover]``, ``[vehicle_lost]``, ``[hold]``, ``[resumed]`` ...

On a terminal the status line is rewritten in place; into a pipe or file every decision gets
its own line (so a demo's output can be read afterwards). ``quiet`` silences decisions and
keeps the events that need a person: pilot takeover, loss, refusals, stop.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

__all__ = ["LiveView", "format_decision"]

_LOUD_EVENTS = frozenset(
    {
        "pilot_takeover",
        "vehicle_lost",
        "reconnected",
        "refused",
        "connect_failed",
        "stop",
        "waiting_operator",
        "resumed",
    }
)


def format_decision(line: dict[str, Any], names: list[str]) -> str:
    """The status line of one decision record."""
    pos = line["positions_m"]
    fgw = pos[names[0]]
    sp = line["setpoint_m"]
    tput = " ".join(f"{t:5.1f}" for t in line["link_throughputs_mbps"])
    dist = " ".join(f"{d:4.0f}" for d in line.get("distances_m", []))
    reward = line.get("reward")
    r = "  n/a" if reward is None else f"{reward:6.1f}"
    flag = " stale" if line.get("metrics_stale") else ""
    sent = "" if line.get("sent") else " NOT SENT"
    faps = " ".join(f"{n} ({pos[n][0]:.0f}, {pos[n][1]:.0f})" for n in names[1:] if n in pos)
    return (
        f"t {line['t_s']:6.1f} s | FGW ({fgw[0]:6.1f}, {fgw[1]:6.1f}, {fgw[2]:4.1f}) m -> "
        f"({sp[0]:4.0f}, {sp[1]:4.0f}) {line['action']:<5} {line['move']:<7}{sent} | "
        f"links {tput} Mbit/s | dist {dist} m | {faps} | reward {r} | "
        f"{line['inference_ms']:.1f} ms{flag}"
    )


class LiveView:
    """Prints decisions and events as they happen.

    Args:
        stream: where to print (stdout by default).
        quiet: no decision lines, only the events a person must see.
    """

    def __init__(self, stream: TextIO | None = None, quiet: bool = False) -> None:
        self.stream = stream or sys.stdout
        self.quiet = quiet
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._open_line = False

    def _print(self, text: str) -> None:
        if self._open_line:
            self.stream.write("\n")
            self._open_line = False
        self.stream.write(text + "\n")
        self.stream.flush()

    def decision(self, line: dict[str, Any], names: list[str]) -> None:
        """Show one decision (rewritten in place on a terminal)."""
        if self.quiet:
            return
        text = format_decision(line, names)
        if self._tty:
            self.stream.write("\r\x1b[2K" + text)
            self.stream.flush()
            self._open_line = True
        else:
            self._print(text)

    def shows(self, event: str) -> bool:
        """Whether :meth:`event` prints ``event`` (quiet mode keeps only the loud ones)."""
        return not self.quiet or event in _LOUD_EVENTS

    def event(self, event: str, detail: str) -> None:
        """Show an event on its own line (in quiet mode only those a person must see)."""
        if not self.shows(event):
            return
        self._print(f"[{event}] {detail}")
