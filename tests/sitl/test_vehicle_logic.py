"""The autopilot logic of one vehicle, driven in-process (no sockets) on the real flight model."""

from __future__ import annotations

import pytest

from fgw_service.config import load_scenario
from sitl.cli import build_server
from sitl.codec import MavParser, mavlink2
from tests.sitl.conftest import ASYMMETRIC

pytestmark = pytest.mark.timeout(60)
MAV = mavlink2
GUIDED, RTL, LAND, AUTO = 4, 6, 9, 3


class Harness:
    """The SITL's tick without its sockets: what the vehicles send is collected per vehicle."""

    def __init__(self, airborne: bool = False) -> None:
        self.server = build_server(load_scenario(ASYMMETRIC), speedup=1e9, base_port=1,
                                   airborne=airborne)
        self.sent: list[list] = [[] for _ in self.server.vehicles]
        self.server._flush = self._collect  # capture instead of sending
        self.enc = MAV.MAVLink(None, 255, 190)
        self.v = self.server.vehicles[0]

    def _collect(self) -> None:
        for i, v in enumerate(self.server.vehicles):
            for pkt in v.take_outbox():
                self.sent[i].extend(MavParser().parse(pkt).messages)

    def send(self, name: str, *args, vehicle: int = 0) -> None:
        msg = getattr(self.enc, f"{name}_encode")(*args)
        (decoded,) = MavParser().parse(msg.pack(self.enc)).messages
        self.server.vehicles[vehicle].handle(decoded, "test")
        self._collect()

    def command(self, cmd: int, *p: float, vehicle: int = 0) -> int:
        p = list(p) + [0.0] * (7 - len(p))
        self.send("command_long", vehicle + 1, 1, cmd, 0, *p, vehicle=vehicle)
        acks = [m for m in self.sent[vehicle] if m.get_type() == "COMMAND_ACK"
                and m.command == cmd]
        return acks[-1].result

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds / self.server.world.step_s))):
            self.server.tick()

    def texts(self, vehicle: int = 0) -> list[str]:
        return [m.text for m in self.sent[vehicle] if m.get_type() == "STATUSTEXT"]

    def pos(self, vehicle: int = 0):
        return self.server.vehicles[vehicle]._pos()

    def fly(self, alt_m: float = 20.0) -> None:
        assert self.command(176, 1, GUIDED) == 0
        assert self.command(400, 1) == 0
        assert self.command(22, 0, 0, 0, 0, 0, 0, alt_m) == 0
        self.run(alt_m / 2.5 + 4)
        assert self.pos()[2] == pytest.approx(alt_m, abs=1.0)


def test_auto_disarm_after_disarm_delay_without_takeoff(monkeypatch):
    import sitl.vehicle as vehicle_module

    monkeypatch.setattr(vehicle_module, "_MIN_WALL_DISARM_S", 0.0)
    h = Harness()
    assert h.command(176, 1, GUIDED) == 0
    assert h.command(400, 1) == 0
    h.run(9.0)
    assert h.v.armed
    h.run(1.5)
    assert not h.v.armed
    assert any("Auto disarmed" in t for t in h.texts())


def test_velocity_target_leaving_the_fence_breaches_and_returns_home():
    h = Harness()
    h.fly(20.0)
    home = h.v.home_enu.copy()
    # fly east at 10 m/s by velocity (type_mask: position, acceleration, yaw ignored); the FGW
    # starts at x = 500 of a 1000 m venue, so it crosses the fence after ~50 s
    for _ in range(70):
        h.send("set_position_target_local_ned", 0, 1, 1, MAV.MAV_FRAME_LOCAL_NED, 0b110111000111,
               0, 0, 0, 0, 10.0, 0, 0, 0, 0, 0, 0)
        h.run(1.0)
        if h.v.mode == RTL:
            break
    assert "Fence Breach" in h.texts()
    assert h.v.mode == RTL and h.v.fence_breach_count == 1
    h.command(512, MAV.MAVLINK_MSG_ID_SYS_STATUS)  # while still outside
    sys_status = [m for m in h.sent[0] if m.get_type() == "SYS_STATUS"][-1]
    assert not sys_status.onboard_control_sensors_health & MAV.MAV_SYS_STATUS_GEOFENCE
    h.run(150.0)  # back home and down
    assert not h.v.armed and h.v.landed
    p = h.pos()
    assert abs(p[0] - home[0]) < 3.0 and abs(p[1] - home[1]) < 3.0


def test_body_offset_frame_and_all_ignored_mask_holds():
    h = Harness()
    h.fly(20.0)
    start = h.pos().copy()
    # BODY_OFFSET_NED 20 m forward: heading north (yaw 0), so 20 m north
    h.send("set_position_target_local_ned", 0, 1, 1, MAV.MAV_FRAME_BODY_OFFSET_NED, 3576,
           20.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    h.run(12.0)
    p = h.pos()
    assert p[1] - start[1] == pytest.approx(20.0, abs=1.0)
    assert p[0] == pytest.approx(start[0], abs=1.0)
    # a mask that ignores everything: stop and hold
    h.send("set_position_target_local_ned", 0, 1, 1, MAV.MAV_FRAME_LOCAL_NED, 0b110111111111,
           0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    here = h.pos().copy()
    h.run(5.0)
    assert abs(h.pos() - here).max() < 1.0


def test_targets_outside_guided_are_ignored_and_modes_without_custom_bit_unsupported():
    h = Harness()
    h.fly(20.0)
    assert h.command(176, 1, 5) == 0  # LOITER
    before = h.pos().copy()
    h.send("set_position_target_local_ned", 0, 1, 1, MAV.MAV_FRAME_LOCAL_NED, 3576,
           600.0, 600.0, -20.0, 0, 0, 0, 0, 0, 0, 0, 0)
    h.run(5.0)
    assert abs(h.pos() - before).max() < 1.0  # ignored outside GUIDED, as ArduPilot
    assert h.v.counters.get("position target outside GUIDED") == 1
    assert h.command(176, 0, GUIDED) == MAV.MAV_RESULT_UNSUPPORTED
    # SET_MODE for another system is not ours
    h.send("set_mode", 7, MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED)
    assert h.v.mode == 5


def test_read_only_and_unknown_parameters():
    h = Harness()
    h.send("param_set", 1, 1, b"SYSID_THISMAV", 9.0, MAV.MAV_PARAM_TYPE_INT16)
    values = [m for m in h.sent[0] if m.get_type() == "PARAM_VALUE"]
    assert values[-1].param_id == "SYSID_THISMAV" and values[-1].param_value == 1.0
    assert any("read-only" in t for t in h.texts())
    h.send("param_set", 1, 1, b"NO_SUCH_PARAM", 1.0, MAV.MAV_PARAM_TYPE_REAL32)
    assert any("not found" in t for t in h.texts())
    h.send("param_request_read", 1, 1, b"", 3)  # by index
    assert [m for m in h.sent[0] if m.get_type() == "PARAM_VALUE"][-1].param_index == 3


def test_mission_upload_is_re_requested_then_cancelled(monkeypatch):
    import sitl.vehicle as vehicle_module

    clock = [0.0]
    h = Harness()
    monkeypatch.setattr(h.v, "_wall", lambda: clock[0])
    h.send("mission_count", 1, 1, 3, 0)
    requests = [m for m in h.sent[0] if m.get_type() == "MISSION_REQUEST_INT"]
    assert [r.seq for r in requests] == [0]
    for _ in range(vehicle_module._UPLOAD_RETRIES + 1):
        clock[0] += vehicle_module._UPLOAD_TIMEOUT_S + 0.1
        h.run(0.05)
    requests = [m for m in h.sent[0] if m.get_type() == "MISSION_REQUEST_INT"]
    assert len(requests) == 1 + vehicle_module._UPLOAD_RETRIES
    acks = [m for m in h.sent[0] if m.get_type() == "MISSION_ACK"]
    assert acks[-1].type == MAV.MAV_MISSION_OPERATION_CANCELLED


def test_rtl_from_a_distance_climbs_returns_and_lands():
    h = Harness()
    h.fly(10.0)  # below RTL_ALT (15 m)
    h.send("set_position_target_local_ned", 0, 1, 1, MAV.MAV_FRAME_LOCAL_OFFSET_NED, 3576,
           40.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    h.run(15.0)
    assert h.command(176, 1, RTL) == 0
    peak = 0.0
    for _ in range(120):
        h.run(1.0)
        peak = max(peak, h.pos()[2])
        if not h.v.armed:
            break
    assert peak == pytest.approx(15.0, abs=1.0)  # RTL_ALT
    assert not h.v.armed and h.v.landed
    assert abs(h.pos()[1] - h.v.home_enu[1]) < 3.0


def test_timesync_answered_with_simulation_time_and_set_mission_current():
    h = Harness()
    h.run(2.0)
    h.send("timesync", 0, 123456789)
    reply = [m for m in h.sent[0] if m.get_type() == "TIMESYNC"][-1]
    assert reply.ts1 == 123456789 and reply.tc1 == pytest.approx(2.0e9, abs=1e8)
    assert h.command(224, 1) == MAV.MAV_RESULT_FAILED  # no mission yet
    assert any("no item" in t for t in h.texts())
