"""Wiring the daemon: endpoints, signing, policy, logging, signals (``fgw-service run``).

Owns that wiring; the vehicles and their order (the FGW, then each FAP) are the topology's.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

from fgw_service.config import Scenario
from fgw_service.flight.frames import GeoFrame
from fgw_service.service.daemon import Service
from fgw_service.service.live import LiveView
from fgw_service.service.mavlink import VehicleLink, parse_endpoint, signing_key_from_text
from fgw_service.service.record import FlightRecord, check_record_free
from fgw_service.topology import Topology

__all__ = [
    "endpoints_for",
    "signing_key_for",
    "build_service",
    "run_service",
    "setup_logging",
    "log_events_once",
    "RunResult",
]

RECORD_NAME = "flight.jsonl"
LOG_NAME = "service.log"


def endpoints_for(
    scenario: Scenario, fgw: str | None = None, faps: Sequence[str] | None = None
) -> list[str]:
    """The FGW's then each FAP's connection string: the flags, else ``service.endpoints``, else
    the SITL's numbering (``udpout:127.0.0.1:5760 + 10 i``). ValueError naming the flag."""
    n = len(Topology.from_scenario(scenario).uavs)
    configured = list(scenario.service.endpoints)
    if configured and len(configured) != n:
        raise ValueError(
            f"service.endpoints: need {n} (the FGW, then each FAP), got {len(configured)}"
        )
    default = configured or [f"udpout:127.0.0.1:{5760 + 10 * i}" for i in range(n)]
    out = [parse_endpoint(fgw, "--fgw") if fgw is not None else default[0]]
    if faps:
        if len(faps) != n - 1:
            raise ValueError(
                f"--fap: scenario {scenario.name!r} has {n - 1} FAP(s), got {len(faps)} --fap"
            )
        out += [parse_endpoint(u, "--fap") for u in faps]
    else:
        out += default[1:]
    for i, url in enumerate(out):
        parse_endpoint(url, f"service.endpoints[{i}]")
    return out


def signing_key_for(scenario: Scenario) -> bytes | None:
    """The MAVLink 2 signing key named by ``service.signing_key_file`` / ``_env``, or None."""
    cfg = scenario.service
    if cfg.signing_key_file:
        try:
            text = Path(cfg.signing_key_file).read_text(encoding="utf-8")
        except OSError as exc:
            raise ValueError(
                f"service.signing_key_file: cannot read {cfg.signing_key_file} ({exc.strerror})"
            ) from None
        return signing_key_from_text(text)
    if cfg.signing_key_env:
        text = os.environ.get(cfg.signing_key_env)
        if not text:
            raise ValueError(
                f"service.signing_key_env: environment variable {cfg.signing_key_env} is not set"
            )
        return signing_key_from_text(text)
    return None


def setup_logging(log_dir: Path, verbose: bool = False) -> None:
    """INFO (DEBUG with ``verbose``) to ``LOG_DIR/service.log``, warnings to stderr."""
    log_dir.mkdir(parents=True, exist_ok=True)
    root = logging.getLogger("fgw_service")
    for h in list(root.handlers):
        if getattr(h, "_fgw_service", False):
            root.removeHandler(h)
            h.close()
    fmt = logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s")
    fh = logging.FileHandler(log_dir / LOG_NAME, encoding="utf-8")
    fh.setFormatter(fmt)
    fh.setLevel(logging.DEBUG if verbose else logging.INFO)
    sh = logging.StreamHandler(sys.stderr)
    sh.setFormatter(fmt)
    sh.setLevel(logging.DEBUG if verbose else logging.WARNING)
    for h in (fh, sh):
        h._fgw_service = True  # type: ignore[attr-defined]
        root.addHandler(h)
    root.setLevel(logging.DEBUG if verbose else logging.INFO)


class _ShownLive(logging.Filter):
    """Drops the daemon's event records that the live view prints already (the daemon marks
    them ``fgw_event``), so that the console shows each event once; the log file keeps all."""

    def __init__(self, view: LiveView) -> None:
        super().__init__()
        self.view = view

    def filter(self, record: logging.LogRecord) -> bool:
        event = getattr(record, "fgw_event", None)
        return event is None or not self.view.shows(event)


def log_events_once(view: LiveView) -> Callable[[], None]:
    """Keep the console's log handlers (``setup_logging``'s stderr one) from repeating what
    ``view`` shows; returns the function that undoes it."""
    shown = _ShownLive(view)
    handlers = [
        h for h in logging.getLogger("fgw_service").handlers
        if getattr(h, "_fgw_service", False) and not isinstance(h, logging.FileHandler)
    ]
    for h in handlers:
        h.addFilter(shown)

    def undo() -> None:
        for h in handlers:
            h.removeFilter(shown)

    return undo


def build_service(
    scenario: Scenario,
    policy: Any,
    endpoints: Sequence[str],
    log_dir: str | Path,
    metrics: str | None = None,
    quiet: bool = False,
    stream: TextIO | None = None,
    append: bool = False,
) -> Service:
    """A :class:`Service` with its links, record (``LOG_DIR/flight.jsonl``, refused when it
    already holds a run unless ``append``) and live view."""
    key = signing_key_for(scenario)
    geo = GeoFrame.from_home(scenario.venue.home)
    names = [n.name for n in Topology.from_scenario(scenario).uavs]
    if len(endpoints) != len(names):
        raise ValueError(
            f"endpoints: need {len(names)} (the FGW, then each FAP), got {len(endpoints)}"
        )
    links = [VehicleLink(n, u, geo, signing_key=key) for n, u in zip(names, endpoints, strict=True)]
    record = FlightRecord(Path(log_dir) / RECORD_NAME, append=append)
    view = LiveView(stream=stream, quiet=quiet)
    try:
        return Service(scenario, policy, links, record, metrics=metrics, view=view)
    except Exception:
        record.close()
        raise


def _one_torch_thread() -> None:
    """Run the policy on one CPU thread: a 64x32 MLP gains nothing from more, and on a busy
    companion computer (or a shared machine) intra-op threads turn 0.5 ms into 10 ms spikes."""
    try:
        import torch
    except ImportError:  # pragma: no cover - torch comes with stable-baselines3
        return
    torch.set_num_threads(1)


class RunResult(dict):
    """What a run did: ``reason``, ``decisions``, ``refusals``, ``record``, ``run`` (its id in
    the record), ``interrupted`` (the signal that stopped it, ``SIGINT`` or ``SIGTERM``, else
    None), inference times."""


def run_service(
    scenario: Scenario,
    policy: Any,
    endpoints: Sequence[str],
    log_dir: str | Path,
    metrics: str | None = None,
    quiet: bool = False,
    duration_s: float | None = None,
    stream: TextIO | None = None,
    verbose: bool = False,
    handle_signals: bool = True,
    append: bool = False,
) -> RunResult:
    """Run the daemon until stopped (or ``duration_s`` flown); returns a :class:`RunResult`.

    ``LOG_DIR/flight.jsonl`` must not hold a run yet unless ``append`` (then this run is added
    under its own id): a :class:`~fgw_service.service.record.RecordExistsError` otherwise,
    before anything is written."""
    log_dir = Path(log_dir)
    check_record_free(log_dir / RECORD_NAME, append)
    setup_logging(log_dir, verbose)
    _one_torch_thread()
    service = build_service(
        scenario, policy, endpoints, log_dir, metrics, quiet, stream, append=append
    )
    record = service.record
    undo_filter = log_events_once(service.view) if service.view is not None else None
    previous: dict[int, Any] = {}
    signalled: list[str] = []
    if handle_signals:

        def _stop(signum: int, _frame: Any) -> None:
            signalled.append(signal.Signals(signum).name)
            service.request_stop(f"signal {signal.Signals(signum).name}")

        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, _stop)
    try:
        reason = service.run(duration_s=duration_s)
    finally:
        record.close()
        if undo_filter is not None:
            undo_filter()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    ms = service.inference_ms
    return RunResult(
        reason=reason,
        decisions=service.decisions,
        refusals=service.refusals,
        record=str(log_dir / RECORD_NAME),
        run=record.run_id,
        interrupted=signalled[0] if signalled else ("SIGINT" if reason == "interrupted" else None),
        gave_up=service.gave_up,
        discontinuities=service.discontinuities,
        inference_ms_max=max(ms) if ms else None,
    )
