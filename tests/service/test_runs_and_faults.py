"""The daemon's record keeps runs apart (issue 13 item 1); losses, give-up and discontinuities
(issue 13 item 6): fake vehicles, no SITL, every test a few seconds at most."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fgw_service.cli import main
from fgw_service.service import report
from fgw_service.service.record import FlightRecord, RecordExistsError, read_record, split_runs
from fgw_service.service.report import load_flight, summarize
from tests.service.conftest import CONFIGS
from tests.service.test_units import _drive, _service


# --- item 1: one run per record ---------------------------------------------------------------
def _fly(tmp_path: Path, seconds: float, append: bool = False) -> str:
    """A fake flight of about ``seconds`` decisions into ``tmp_path/flight.jsonl``."""
    svc, fgw, fap, clock = _service(tmp_path, append=append)
    svc.record_start()
    _drive(svc, [fgw, fap], clock, seconds + 2.0)
    svc._shutdown("test over")
    svc.record.close()
    return svc.record.run_id


def test_a_second_run_into_the_same_record_is_refused_unless_appended(tmp_path):
    first = _fly(tmp_path, 6.0)
    size = (tmp_path / "flight.jsonl").stat().st_size
    with pytest.raises(RecordExistsError, match="already holds a flight record.*--append"):
        FlightRecord(tmp_path / "flight.jsonl")
    assert (tmp_path / "flight.jsonl").stat().st_size == size  # nothing written
    second = _fly(tmp_path, 3.0, append=True)
    assert second != first
    runs = split_runs(read_record(tmp_path))
    assert [rid for rid, _ in runs] == [first, second]
    assert all(line["run"] == rid for rid, lines in runs for line in lines)
    assert [sum(x["type"] == "start" for x in lines) for _, lines in runs] == [1, 1]


def test_run_command_refuses_an_existing_record_in_one_line(tmp_path, capsys):
    _fly(tmp_path, 2.0)
    status = main(["run", str(CONFIGS / "asymmetric.yaml"), "--log", str(tmp_path)])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert "--log" in err and "--append" in err


def test_report_reads_one_run_and_says_which(tmp_path, capsys):
    """Two runs in one record: the report summarises the last one only, names it and the
    others, and draws no line joining them; ``--run`` picks another."""
    first = _fly(tmp_path, 8.0)
    second = _fly(tmp_path, 3.0, append=True)
    flight = load_flight(tmp_path)
    n_first = flight["runs"][0]["decisions"]
    n_second = len(flight["decisions"])
    assert flight["run_id"] == second and n_first > n_second >= 3
    assert all(d["run"] == second for d in flight["decisions"])
    assert summarize(flight)["decisions"] == n_second
    status = main(["report", str(tmp_path), "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert status == 0
    assert f"run 2 of 2, {second}" in out and first in out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["decisions"] == n_second and summary["run"] == second
    assert summary["runs_in_record"] == 2
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "o1"), "--run", "1"]) == 0
    assert json.loads((tmp_path / "o1" / "summary.json").read_text())["decisions"] == n_first
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "o3"), "--run", "3"]) == 2
    assert "no run '3'" in capsys.readouterr().err


def test_a_record_from_before_run_ids_is_split_at_its_start_lines(tmp_path):
    _fly(tmp_path, 5.0)
    _fly(tmp_path, 2.0, append=True)
    path = tmp_path / "flight.jsonl"
    old = [json.loads(x) for x in path.read_text().splitlines()]
    for line in old:
        del line["run"]
    path.write_text("".join(json.dumps(x) + "\n" for x in old))
    flight = load_flight(path)
    assert [r["run"] for r in flight["runs"]] == ["run 1", "run 2"]
    assert flight["run_id"] == "run 2"
    assert len(flight["decisions"]) == flight["runs"][1]["decisions"] < flight["runs"][0][
        "decisions"
    ]


# --- item 6: give up, discontinuities ---------------------------------------------------------
def _until_end(svc, links, clock, seconds: float) -> str | None:
    """Step by hand (0.1 s a pass) until the service says the run ends; returns why."""
    for _ in range(int(round(seconds / 0.1))):
        clock.t += 0.1
        for link in links:
            link.tick(0.1)
        _busy, ended = svc.step()
        if ended is not None:
            return ended
    return None


def _obeying(link):
    """The fake FGW switches mode when told, as an autopilot does."""
    original = link.set_mode

    def set_mode(mode: int) -> None:
        original(mode)
        link.state.mode = mode

    link.set_mode = set_mode
    return link


def _events(tmp_path: Path, name: str) -> list[dict]:
    return [x for x in read_record(tmp_path) if x["type"] == "event" and x["event"] == name]


@pytest.mark.parametrize("mode_name, mode", [("LOITER", 5), ("BRAKE", 17)])
def test_a_vehicle_lost_past_give_up_leaves_the_fgw_in_a_safe_mode(tmp_path, mode_name, mode):
    svc, fgw, fap, clock = _service(tmp_path, give_up_after_s=4.0, give_up_mode=mode_name)
    _obeying(fgw)
    _drive(svc, [fgw, fap], clock, 3.0)
    fap.silent = True
    ended = _until_end(svc, [fgw, fap], clock, 20.0)
    assert ended is not None and ended.startswith("gave up: fap lost for 4 s")
    assert svc.gave_up and fgw.state.mode == mode and f"mode {mode}" in fgw.commands
    n_sent = len(fgw.sent)
    lost_t = clock.t - 4.0
    svc._shutdown(ended)
    assert len(fgw.sent) == n_sent  # no hold setpoint after giving up: nothing commands it
    (give_up,) = _events(tmp_path, "give_up")
    assert f"switched to {mode_name} (confirmed" in give_up["detail"]
    assert "service.give_up_after_s" in give_up["detail"]
    end = [x for x in read_record(tmp_path) if x["type"] == "end"][-1]
    assert end["gave_up"] is True and end["reason"] == ended
    assert clock.t - lost_t < 5.5  # gave up about on time, not after a retry cycle more


def test_a_pilots_fgw_is_left_as_it_is_and_no_give_up_without_the_setting(tmp_path):
    svc, fgw, fap, clock = _service(tmp_path, give_up_after_s=2.0)
    _drive(svc, [fgw, fap], clock, 3.0)
    fgw.state.mode = 2  # ALT_HOLD: a pilot has it
    fap.silent = True
    assert _until_end(svc, [fgw, fap], clock, 10.0).startswith("gave up")
    assert not [c for c in fgw.commands if c.startswith("mode")]
    assert "ALT_HOLD" in _events(tmp_path, "give_up")[0]["detail"]
    other = tmp_path / "forever"
    other.mkdir()
    svc, fgw, fap, clock = _service(other, give_up_after_s=None)
    _drive(svc, [fgw, fap], clock, 3.0)
    fap.silent = True
    assert _until_end(svc, [fgw, fap], clock, 30.0) is None and svc.phase.value == "holding"


def test_gave_up_is_exit_status_3(tmp_path, monkeypatch, capsys):
    from fgw_service.service import run as run_module

    def fake_run_service(*args, **kw):
        return run_module.RunResult(
            reason="gave up: fap lost for 60 s",
            decisions=5,
            refusals=0,
            record=str(tmp_path / "flight.jsonl"),
            run="x",
            gave_up=True,
            discontinuities=0,
        )

    monkeypatch.setattr(run_module, "run_service", fake_run_service)
    monkeypatch.setattr("fgw_service.policy.train.load_policy", lambda *a, **k: object())
    status = main(["run", str(CONFIGS / "asymmetric.yaml"), "--log", str(tmp_path / "log")])
    assert status == 3 and "gave up" in capsys.readouterr().out


def test_an_autopilot_back_300_m_away_with_its_clock_restarted_is_a_discontinuity(tmp_path):
    """A restarted SITL puts the FGW back at its start, its clock near 0: the daemon records a
    discontinuity, the shim starts afresh from there, and the report breaks its lines."""
    svc, fgw, fap, clock = _service(tmp_path)
    svc.record_start()
    _drive(svc, [fgw, fap], clock, 8.0)
    assert svc.phase.value == "flying"
    n_before = svc.decisions
    fgw.t_boot, fgw.pos = 2.0, np.array([800.0, 300.0, 40.0])  # 361 m away, clock restarted
    _drive(svc, [fgw, fap], clock, 6.0)
    (disc,) = _events(tmp_path, "discontinuity")
    assert disc["vehicle"] == "fgw" and set(disc["kinds"]) == {"clock", "jump"}
    assert "boot time went back" in disc["detail"] and "position jumped 361 m" in disc["detail"]
    decisions = [x for x in read_record(tmp_path) if x["type"] == "decision"]
    after = decisions[n_before:]
    assert len(after) >= 4 and after[0]["t_s"] < 5.0  # the new clock's whole intervals
    first = np.asarray(after[0]["setpoint_m"][:2])
    assert np.linalg.norm(first - [800.0, 300.0]) <= 25.0 + 1e-6  # a move from the new place
    svc._shutdown("test over")
    svc.record.close()
    flight = load_flight(tmp_path)
    segments = report.decision_segments(flight)
    assert segments == [0] * n_before + [1] * len(after)
    track = report.broken([d["positions_m"]["fgw"][:2] for d in flight["decisions"]], segments)
    assert np.isnan(track[n_before]).all() and not np.isnan(track[n_before - 1]).any()
    axis = report.flight_time_axis(flight["decisions"], segments)
    assert np.all(np.diff(axis) > 0)  # the restarted clock carried on, not drawn back
    report.draw_figures(flight, tmp_path / "fig")


def test_another_system_id_at_an_endpoint_is_a_discontinuity(tmp_path):
    svc, fgw, fap, clock = _service(tmp_path)
    _drive(svc, [fgw, fap], clock, 3.0)
    fap.state.sysid = 7
    _drive(svc, [fgw, fap], clock, 1.0)
    (disc,) = _events(tmp_path, "discontinuity")
    assert disc["vehicle"] == "fap" and disc["kinds"] == ["sysid"]
    assert "system id changed from 1 to 7" in disc["detail"]
    _drive(svc, [fgw, fap], clock, 3.0)  # a steady flight after it is no discontinuity
    assert len(_events(tmp_path, "discontinuity")) == 1


def _packets(*msgs_and_seq):
    """pymavlink messages as a vehicle (system 1, component 1) sends them, decoded again."""
    from pymavlink.dialects.v20 import ardupilotmega as mav

    out = []
    for msg, seq in msgs_and_seq:
        enc = mav.MAVLink(None, srcSystem=1, srcComponent=1)
        enc.seq = seq
        buf = msg.pack(enc)
        out.append(mav.MAVLink(None).parse_buffer(buf)[0])
    return out


def test_late_or_duplicated_datagrams_never_undo_newer_state(tmp_path):
    """Through a network that reorders: a late heartbeat cannot bring GUIDED back after a
    pilot's LOITER, a late position cannot move the FGW back; a clock far behind is a
    restart, taken."""
    from pymavlink.dialects.v20 import ardupilotmega as mav

    from fgw_service.flight.frames import GeoFrame
    from fgw_service.service.mavlink import VehicleLink

    link = VehicleLink("fgw", "udpout:127.0.0.1:9", GeoFrame(41.18, -8.59, 0.0))
    flags = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mav.MAV_MODE_FLAG_SAFETY_ARMED

    def hb(mode):
        return mav.MAVLink_heartbeat_message(
            mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, flags, mode, 4, 3
        )

    def pos(t_ms, x):
        return mav.MAVLink_local_position_ned_message(t_ms, x, 0.0, -40.0, 0, 0, 0)

    link.state.origin_offset_m = np.zeros(3)
    link._origin_source = "home"
    for msg in _packets(
        (hb(4), 10), (pos(5000, 10.0), 11), (hb(5), 30), (hb(4), 10), (pos(4000, 3.0), 12),
        (pos(5000, 10.0), 31), (hb(5), 30),
    ):
        link._apply(msg)
    assert link.state.mode == 5  # LOITER stays
    assert link.state.local_ned_m[0] == 10.0 and link.state.time_boot_s == 5.0
    assert link.state.stale == 2
    for msg in _packets((pos(60000, 20.0), 40), (pos(1000, 0.5), 2)):
        link._apply(msg)
    assert link.state.clock_restarts == 1 and link.state.time_boot_s == 1.0


def test_a_reboot_quicker_than_the_flight_is_seen_by_the_boot_epoch(tmp_path):
    """An autopilot whose new clock has already passed the old one cannot be told by the
    clock alone: SYSTEM_TIME's boot epoch (wall time minus boot time) moves, and says so."""
    svc, fgw, fap, clock = _service(tmp_path)
    fgw.state.boot_epoch_s = 1.8e9
    _drive(svc, [fgw, fap], clock, 4.0)
    fgw.state.boot_epoch_s = 1.8e9 + 0.5  # jitter: no reboot
    _drive(svc, [fgw, fap], clock, 2.0)
    assert not _events(tmp_path, "discontinuity")
    fgw.t_boot += 30.0  # the new boot's clock is ahead of the old one's
    fgw.state.boot_epoch_s = 1.8e9 + 40.0
    _drive(svc, [fgw, fap], clock, 2.0)
    (disc,) = _events(tmp_path, "discontinuity")
    assert disc["kinds"] == ["clock"]
    assert "rebooted" in disc["detail"] and "+39.5 s" in disc["detail"]


def test_a_gap_without_decisions_breaks_the_lines_too(tmp_path):
    """A hold through a loss (or a pilot's flight) leaves a gap: no line drawn across it."""
    svc, fgw, fap, clock = _service(tmp_path)
    svc.record_start()
    _drive(svc, [fgw, fap], clock, 5.0)
    n = svc.decisions
    fap.silent = True
    _drive(svc, [fgw, fap], clock, 4.0)
    fap.silent = False
    _drive(svc, [fgw, fap], clock, 5.0)
    svc._shutdown("test over")
    svc.record.close()
    flight = load_flight(tmp_path)
    segments = report.decision_segments(flight)
    assert segments[:n] == [0] * n and sorted(set(segments)) == [0, 1]
    k = segments.index(1)
    t = [d["t_s"] for d in flight["decisions"]]
    assert t[k] - t[k - 1] > 2.0 and np.all(np.diff(t[:k]) <= 1.0 + 1e-9)
    assert len(segments) - k >= 3


def test_stream_requests_left_unacknowledged_are_repeated_a_few_times(tmp_path):
    """A lost SET_MESSAGE_INTERVAL (or its ack) may leave a stream off for good: the request is
    repeated, every two seconds, at most three times a connection."""
    svc, fgw, fap, clock = _service(tmp_path)
    fgw.streams_unconfirmed = lambda: True
    fap.streams_unconfirmed = lambda: False
    _drive(svc, [fgw, fap], clock, 12.0)
    assert fgw.commands.count("streams") == 1 + 3
    assert fap.commands.count("streams") == 1


class _Closed:
    """A closed-loop controller stand-in: holds (action Same), notes each decision as an
    event, and counts its resets."""

    def __init__(self) -> None:
        self.events: list[dict] = []
        self.resets = 0

    def decide(self, time_s, setpoint_m, positions_m, link_mbps) -> int:
        assert set(positions_m) == {"backhaul", "fgw", "fap"} and len(link_mbps) == 2
        self.events.append({"t_s": round(float(time_s), 3), "event": "decided"})
        return 0

    def reset(self) -> None:
        self.resets += 1
        self.events = []


def test_a_closed_loop_controller_is_recorded_and_starts_afresh_after_a_discontinuity(tmp_path):
    """``run --controller relock``'s seam: every decision the controller's, its events in the
    record as ``controller`` lines; a discontinuity resets it, and its events go on."""
    svc, fgw, fap, clock = _service(tmp_path)
    ctrl = _Closed()
    svc.policy, svc.closed_loop = ctrl, True
    svc.record_start()
    _drive(svc, [fgw, fap], clock, 8.0)
    before = len(ctrl.events)
    assert before >= 3 and ctrl.resets == 0
    fgw.t_boot, fgw.pos = 2.0, np.array([800.0, 300.0, 40.0])  # a restarted autopilot
    _drive(svc, [fgw, fap], clock, 6.0)
    assert ctrl.resets == 1 and len(ctrl.events) >= 3
    (disc,) = _events(tmp_path, "discontinuity")
    assert "the controller too" in disc["detail"]
    svc._shutdown("test over")
    svc.record.close()
    lines = [x for x in read_record(tmp_path) if x["type"] == "controller"]
    decisions = [x for x in read_record(tmp_path) if x["type"] == "decision"]
    assert len(lines) == before + len(ctrl.events) == len(decisions)
