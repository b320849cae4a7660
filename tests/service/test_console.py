"""What ``fgw-service run`` puts on the console: each daemon event once (the live view's line),
not a second time as a log line on stderr; the log file keeps every event, and warnings that
are no event still reach stderr."""

from __future__ import annotations

import io
import logging

from fgw_service.service.live import LiveView
from fgw_service.service.run import LOG_NAME, log_events_once, setup_logging
from tests.service.test_units import _service


def test_an_event_is_printed_once(tmp_path, capsys) -> None:
    svc, _fgw, _fap, _clock = _service(tmp_path)
    screen = io.StringIO()
    svc.view = LiveView(stream=screen)
    setup_logging(tmp_path / "log")
    undo = log_events_once(svc.view)
    try:
        svc._event("vehicle_lost", "fap: no heartbeat for 1.0 s", logging.WARNING)
        logging.getLogger("fgw_service.service.daemon").warning("fell 3 decisions behind")
    finally:
        undo()
    console = screen.getvalue() + capsys.readouterr().err
    assert console.count("no heartbeat for 1.0 s") == 1, console
    assert "[vehicle_lost] fap: no heartbeat" in screen.getvalue()
    assert "fell 3 decisions behind" in console  # not an event: still logged to stderr
    for h in logging.getLogger("fgw_service").handlers:
        h.flush()
    assert "vehicle_lost: fap: no heartbeat" in (tmp_path / "log" / LOG_NAME).read_text()


def test_quiet_keeps_stderr_for_events_the_view_does_not_show(tmp_path, capsys) -> None:
    svc, _fgw, _fap, _clock = _service(tmp_path)
    svc.view = LiveView(stream=io.StringIO(), quiet=True)
    setup_logging(tmp_path / "log")
    undo = log_events_once(svc.view)
    try:
        svc._event("late_datagram", "fgw: an old position", logging.WARNING)
    finally:
        undo()
    assert "late_datagram" not in svc.view.stream.getvalue()
    assert capsys.readouterr().err.count("an old position") == 1
