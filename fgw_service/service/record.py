"""The flight record: JSON lines, one per decision plus events, flushed as written.

Every line is a JSON object with a ``type``:

* ``start``: scenario name, policy, metrics source, endpoints, the service settings;
* ``decision``: ``t_s`` (the FGW's clock), ``wall_s``, ``positions_m`` (every node, venue ENU),
  ``setpoint_m``, ``action``, ``move`` (the shim's outcome), ``sent``, ``link_throughputs_mbps``,
  ``receiver_snrs_db``, ``fap_throughputs_mbps``, ``balanced_mbps``, ``reward``,
  ``inference_ms``, ``observation``;
* ``event``: ``event`` (``connected``, ``takeoff``, ``pilot_takeover``, ``vehicle_lost``,
  ``reconnected``, ``hold``, ``refused``, ``resumed``, ``stop``, ...) and ``detail``;
* ``end``: why the run ended.

Each line is flushed (and fsync'ed for events) as it is written, so a crash loses at most the
line being written; :func:`read_record` skips a torn last line.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TextIO

__all__ = ["FlightRecord", "read_record"]


def _clean(value: Any) -> Any:
    """JSON-safe: NaN and infinities become null, numpy scalars and arrays plain values."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if hasattr(value, "tolist"):
        return _clean(value.tolist())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value


class FlightRecord:
    """Appends JSON lines to ``path`` (created with its directory), flushing each."""

    def __init__(self, path: str | Path, clock: Any = time.monotonic) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh: TextIO | None = self.path.open("a", encoding="utf-8")
        self._clock = clock
        self._t0 = clock()

    def write(self, kind: str, durable: bool = False, **fields: Any) -> dict[str, Any]:
        """Write one line of type ``kind``; ``durable`` also fsyncs it. Returns the line."""
        if self._fh is None:
            raise RuntimeError(f"flight record {self.path} is closed")
        line = {"type": kind, "wall_s": round(self._clock() - self._t0, 4), **fields}
        line = _clean(line)
        self._fh.write(json.dumps(line, separators=(",", ":")) + "\n")
        self._fh.flush()
        if durable:
            os.fsync(self._fh.fileno())
        return line

    def event(self, event: str, detail: str = "", t_s: float | None = None, **extra: Any) -> None:
        """An event line, flushed and fsync'ed."""
        self.write("event", durable=True, event=event, detail=detail, t_s=t_s, **extra)

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def read_record(path: str | Path) -> Iterator[dict[str, Any]]:
    """The lines of a flight record; a torn (unparsable) line is skipped, a missing file is a
    ``ValueError`` naming it."""
    path = Path(path)
    if path.is_dir():
        path = path / "flight.jsonl"
    try:
        fh = path.open(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"flight record {path}: cannot read ({exc.strerror})") from None
    with fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                item = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(item, dict):
                yield item
