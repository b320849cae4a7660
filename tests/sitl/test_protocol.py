"""The SITL over loopback UDP, driven by pymavlink's mavutil as a ground station would."""

from __future__ import annotations

import time

import numpy as np
import pytest
from pymavlink import mavutil

from tests.sitl.conftest import Client, start_sitl

pytestmark = pytest.mark.timeout(60)
MAV = mavutil.mavlink

ARM = 400
TAKEOFF = 22
SET_MODE = 176
GUIDED, AUTO, LOITER, RTL, LAND, BRAKE, STABILIZE = 4, 3, 5, 6, 9, 17, 0


@pytest.fixture
def sitl():
    running = start_sitl(speedup=40.0)
    yield running
    running.stop()


@pytest.fixture
def fgw(sitl):
    c = Client(sitl.port(0))
    assert c.wait("HEARTBEAT", timeout=5) is not None
    yield c
    c.close()


def request_interval(c: Client, msg_id: int, hz: float) -> None:
    ack = c.command_ack(511, msg_id, 1e6 / hz)
    assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED


def airborne(c: Client, alt_m: float = 20.0) -> None:
    assert c.set_mode(GUIDED).result == MAV.MAV_RESULT_ACCEPTED
    assert c.command_ack(ARM, 1).result == MAV.MAV_RESULT_ACCEPTED
    assert c.command_ack(TAKEOFF, 0, 0, 0, 0, 0, 0, alt_m).result == MAV.MAV_RESULT_ACCEPTED
    request_interval(c, MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10)
    m = c.wait("GLOBAL_POSITION_INT", lambda m: m.relative_alt > (alt_m - 1.0) * 1000, 15)
    assert m is not None, "take-off did not reach its altitude"


def test_heartbeat_identity_and_rate(fgw):
    hb = fgw.wait("HEARTBEAT", lambda m: m.get_srcSystem() == 1)
    assert hb.get_srcComponent() == 1  # MAVSDK looks for component 1
    assert hb.type == MAV.MAV_TYPE_QUADROTOR
    assert hb.autopilot == MAV.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.base_mode & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED  # starts disarmed on its pad
    assert hb.custom_mode == STABILIZE
    assert hb.system_status == MAV.MAV_STATE_STANDBY
    # Heartbeats at 1 Hz of simulation time: count them against SYSTEM_TIME's clock.
    request_interval(fgw, MAV.MAVLINK_MSG_ID_SYSTEM_TIME, 4)
    fgw.drain()
    msgs = fgw.collect(["HEARTBEAT", "SYSTEM_TIME"], 1.0)
    times = [m.time_boot_ms for m in msgs if m.get_type() == "SYSTEM_TIME"]
    beats = sum(1 for m in msgs if m.get_type() == "HEARTBEAT")
    span_s = (times[-1] - times[0]) / 1000.0
    assert span_s > 10  # speedup 40 for a wall second: 40 s, 10 s even on a loaded machine
    assert abs(beats - span_s) <= 2


def test_streams_at_requested_rates(fgw):
    request_interval(fgw, MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10)
    fgw.mav.request_data_stream_send(1, 1, MAV.MAV_DATA_STREAM_EXTRA1, 4, 1)  # ATTITUDE 4 Hz
    time.sleep(0.2)
    fgw.drain()
    gpi = fgw.collect("GLOBAL_POSITION_INT", 0.6)
    att = fgw.collect("ATTITUDE", 0.6)
    d_gpi = np.diff([m.time_boot_ms for m in gpi])
    assert len(d_gpi) > 20 and abs(np.median(d_gpi) - 100) <= 1
    fgw.drain()
    att = fgw.collect("ATTITUDE", 0.6)
    d_att = np.diff([m.time_boot_ms for m in att])
    assert len(d_att) > 5 and abs(np.median(d_att) - 250) <= 1
    # stop a stream
    assert fgw.command_ack(511, MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, -1).result == 0
    time.sleep(0.1)
    fgw.drain()
    assert fgw.collect("GLOBAL_POSITION_INT", 0.3) == []


def test_one_shots_home_version_sys_status(fgw):
    for msg_id, name in [
        (MAV.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION"),
        (MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION"),
        (MAV.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, "EXTENDED_SYS_STATE"),
        (MAV.MAVLINK_MSG_ID_SYS_STATUS, "SYS_STATUS"),
    ]:
        fgw.drain()
        fgw.command(512, msg_id)
        m = fgw.wait(name, timeout=2)
        assert m is not None, name
        if name == "HOME_POSITION":
            # the FGW's pad: (500, 500) m east/north of the venue origin at (41.178, -8.598)
            assert abs(m.latitude * 1e-7 - 41.1780) < 0.01
            assert m.x == pytest.approx(500, abs=1.0) and m.y == pytest.approx(500, abs=1.0)
        if name == "AUTOPILOT_VERSION":
            assert m.capabilities & MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2
            assert m.capabilities & MAV.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        if name == "EXTENDED_SYS_STATE":
            assert m.landed_state == MAV.MAV_LANDED_STATE_ON_GROUND
        if name == "SYS_STATUS":
            need = (MAV.MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                    | MAV.MAV_SYS_STATUS_SENSOR_3D_MAG | MAV.MAV_SYS_STATUS_SENSOR_GPS
                    | MAV.MAV_SYS_STATUS_GEOFENCE | MAV.MAV_SYS_STATUS_PREARM_CHECK)
            assert m.onboard_control_sensors_present & need == need
            assert m.onboard_control_sensors_health & need == need
    # an unknown message id is refused
    assert fgw.command_ack(512, 60000).result == MAV.MAV_RESULT_FAILED


def test_takeoff_refused_when_not_armed(fgw):
    assert fgw.set_mode(GUIDED).result == MAV.MAV_RESULT_ACCEPTED
    fgw.drain()
    fgw.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 20)
    ack = fgw.ack(TAKEOFF)
    assert ack.result == MAV.MAV_RESULT_FAILED
    text = fgw.wait("STATUSTEXT", lambda m: "Arm" in m.text, 2)
    assert text is not None and "Takeoff" in text.text


def test_ack_fast_and_idempotent_and_broadcast_component(fgw):
    t0 = time.monotonic()
    ack = fgw.command_ack(ARM, 1, target_component=0)  # target component 0: broadcast
    assert ack is not None and time.monotonic() - t0 < 0.5
    assert ack.result == MAV.MAV_RESULT_ACCEPTED
    assert ack.target_system == 255
    # MAVSDK resends a command whose ack it missed: the answer must not change
    for confirmation in (1, 2, 3):
        again = fgw.command_ack(ARM, 1, confirmation=confirmation)
        assert again.result == MAV.MAV_RESULT_ACCEPTED
    # commands for another system id are not answered
    fgw.drain()
    fgw.command(ARM, 0, target_system=7)
    assert fgw.ack(ARM, timeout=0.5) is None
    # unsupported command
    assert fgw.command_ack(31000).result == MAV.MAV_RESULT_UNSUPPORTED


def test_mode_changes(fgw):
    for mode in (GUIDED, LOITER, BRAKE, STABILIZE):
        ack = fgw.set_mode(mode)
        assert ack.result == MAV.MAV_RESULT_ACCEPTED
        hb = fgw.wait("HEARTBEAT", lambda m, mode=mode: m.custom_mode == mode, 3)
        assert hb is not None, mode
    # SET_MODE message, acknowledged as command 11 (ArduPilot)
    fgw.drain()
    fgw.mav.set_mode_send(1, MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED)
    ack = fgw.ack(MAV.MAVLINK_MSG_ID_SET_MODE)
    assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED
    assert fgw.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, 3) is not None
    # MAVSDK's DO_SET_MODE when armed: base mode 129 (custom mode | safety armed)
    assert fgw.command_ack(SET_MODE, 129, LOITER).result == MAV.MAV_RESULT_ACCEPTED
    # an unknown mode and AUTO without a mission are refused, with a reason
    assert fgw.command_ack(SET_MODE, 1, 99).result == MAV.MAV_RESULT_FAILED
    fgw.drain()
    fgw.command(SET_MODE, 1, AUTO)
    assert fgw.ack(SET_MODE).result == MAV.MAV_RESULT_FAILED
    assert fgw.wait("STATUSTEXT", lambda m: "No Mission" in m.text, 2) is not None
    # arming is refused in a mode that does not allow it (ArduPilot: LAND is not armable)
    assert fgw.set_mode(LAND).result == MAV.MAV_RESULT_ACCEPTED
    fgw.drain()
    fgw.command(ARM, 1)
    assert fgw.ack(ARM).result == MAV.MAV_RESULT_FAILED
    assert fgw.wait("STATUSTEXT", lambda m: "not armable" in m.text, 2) is not None


def test_parameters_list_read_set(sitl, fgw):
    fgw.drain()
    fgw.mav.param_request_list_send(1, 1)
    seen = {}
    deadline = time.monotonic() + 5
    count = None
    while time.monotonic() < deadline and (count is None or len(seen) < count):
        m = fgw.wait("PARAM_VALUE", timeout=1)
        if m is None:
            continue
        count = m.param_count
        seen[m.param_index] = (m.param_id, m.param_value)
    assert count is not None and len(seen) == count and sorted(seen) == list(range(count))
    names = {v[0]: v[1] for v in seen.values()}
    assert names["WPNAV_SPEED"] == pytest.approx(1000.0)  # cm/s, scenario's 10 m/s
    assert names["SYSID_THISMAV"] == 1
    # read by name
    fgw.mav.param_request_read_send(1, 1, b"WPNAV_ACCEL", -1)
    m = fgw.wait("PARAM_VALUE", lambda m: m.param_id == "WPNAV_ACCEL", 2)
    assert m.param_value == pytest.approx(250.0)
    # set: the flight model's limit follows
    fgw.mav.param_set_send(1, 1, b"WPNAV_SPEED", 600.0, MAV.MAV_PARAM_TYPE_REAL32)
    m = fgw.wait("PARAM_VALUE", lambda m: m.param_id == "WPNAV_SPEED", 2)
    assert m.param_value == pytest.approx(600.0)
    assert sitl.server.world.vehicles[0].limits.max_speed_mps == pytest.approx(6.0)
    # out of range: refused, the old value reported, and a STATUSTEXT says why
    fgw.mav.param_set_send(1, 1, b"WPNAV_SPEED", 1e6, MAV.MAV_PARAM_TYPE_REAL32)
    m = fgw.wait("PARAM_VALUE", lambda m: m.param_id == "WPNAV_SPEED", 2)
    assert m.param_value == pytest.approx(600.0)


def test_ftp_is_refused_with_a_nak(fgw):
    payload = bytearray(251)
    payload[0:2] = (7).to_bytes(2, "little")
    payload[3] = 4  # OpenFileRO
    fgw.drain()
    fgw.mav.file_transfer_protocol_send(0, 1, 1, list(payload))
    m = fgw.wait("FILE_TRANSFER_PROTOCOL", timeout=2)
    assert m is not None
    assert m.payload[3] == 129 and m.payload[5] == 4  # NAK of OpenFileRO
    assert int.from_bytes(bytes(m.payload[0:2]), "little") == 8


def test_arm_takeoff_and_guided_target_reached(fgw):
    airborne(fgw, 20.0)
    hb = fgw.wait("HEARTBEAT", lambda m: m.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED, 2)
    assert hb is not None and hb.system_status == MAV.MAV_STATE_ACTIVE
    # position-only target (type_mask 3576) in LOCAL_NED: 30 m north, 20 m east of the pad
    target_ned = (530.0, 520.0, -25.0)
    fgw.mav.set_position_target_local_ned_send(
        0, 1, 1, MAV.MAV_FRAME_LOCAL_NED, 3576, *target_ned, 0, 0, 0, 0, 0, 0, 0, 0
    )
    request_interval(fgw, MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 10)

    def close(m):
        return np.linalg.norm(np.array([m.x, m.y, m.z]) - target_ned) < 1.0

    m = fgw.wait("LOCAL_POSITION_NED", close, 15)
    assert m is not None, "GUIDED target not reached within 1 m"
    # offset frame with MAVSDK's offboard mask 2552: 10 m further north
    fgw.mav.set_position_target_local_ned_send(
        0, 1, 1, MAV.MAV_FRAME_LOCAL_OFFSET_NED, 2552, 10.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
    )
    m = fgw.wait("LOCAL_POSITION_NED", lambda m: abs(m.x - 540.0) < 1.0 and abs(m.y - 520) < 1.0,
                 15)
    assert m is not None
    # a target outside the venue is refused and said so; the vehicle stays inside
    fgw.drain()
    fgw.mav.set_position_target_local_ned_send(
        0, 1, 1, MAV.MAV_FRAME_LOCAL_NED, 3576, 2000.0, 500.0, -25.0, 0, 0, 0, 0, 0, 0, 0, 0
    )
    assert fgw.wait("STATUSTEXT", lambda m: "fence" in m.text, 2) is not None
    # disarm in flight is refused
    assert fgw.command_ack(ARM, 0).result == MAV.MAV_RESULT_FAILED
    # BRAKE holds, LAND lands and disarms
    assert fgw.set_mode(BRAKE).result == MAV.MAV_RESULT_ACCEPTED
    assert fgw.set_mode(LAND).result == MAV.MAV_RESULT_ACCEPTED
    hb = fgw.wait("HEARTBEAT", lambda m: not m.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED, 30)
    assert hb is not None and hb.system_status == MAV.MAV_STATE_STANDBY


def test_reposition_and_global_target(fgw):
    airborne(fgw, 15.0)
    home = fgw.wait("GLOBAL_POSITION_INT", timeout=2)
    lat0, lon0 = home.lat * 1e-7, home.lon * 1e-7
    # MAVSDK's goto: DO_REPOSITION as COMMAND_INT, change-mode flag, AMSL altitude
    dlat = 40.0 / 111_000.0
    fgw.drain()
    fgw.mav.command_int_send(1, 1, MAV.MAV_FRAME_GLOBAL_INT, 192, 0, 0, -1,
                             MAV.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, float("nan"),
                             int((lat0 + dlat) * 1e7), int(lon0 * 1e7), 30.0)
    ack = fgw.ack(192)
    assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED
    m = fgw.wait("GLOBAL_POSITION_INT",
                 lambda m: abs(m.lat * 1e-7 - lat0 - dlat) * 111_000 < 1.0
                 and abs(m.alt / 1000 - 30.0) < 1.0, 20)
    assert m is not None
    # the same as COMMAND_LONG is unsupported (ArduPilot takes it only as COMMAND_INT)
    assert fgw.command_ack(192, -1, 1, 0, 0, lat0, lon0, 30).result == \
        MAV.MAV_RESULT_UNSUPPORTED
    # SET_POSITION_TARGET_GLOBAL_INT, relative altitude
    fgw.mav.set_position_target_global_int_send(
        0, 1, 1, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 3576, int(lat0 * 1e7), int(lon0 * 1e7),
        18.0, 0, 0, 0, 0, 0, 0, 0, 0)
    m = fgw.wait("GLOBAL_POSITION_INT",
                 lambda m: abs(m.lat * 1e-7 - lat0) * 111_000 < 1.0
                 and abs(m.relative_alt / 1000 - 18.0) < 1.0, 20)
    assert m is not None


def test_vehicle_speaks_mavlink2_on_the_wire(sitl):
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.settimeout(3.0)
        enc = mavutil.mavlink.MAVLink(None, 255, 190)
        s.sendto(mavutil.mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(enc),
                 ("127.0.0.1", sitl.port(0)))
        data, _ = s.recvfrom(4096)
        assert data[0] == 0xFD  # MAVLink 2 start byte
