"""Golden numbers on the wire: what the daemon sends and the SITL answers, decoded by hand.

The code names these numbers by pymavlink's names (``COPTER_MODE_GUIDED``,
``POSITION_TARGET_TYPEMASK_*``, ``MAV_CMD_*``); this test reads the raw MAVLink 2 frames itself,
without pymavlink, so that a renamed or re-numbered constant cannot slip through: GUIDED is 4 and
the daemon's position-only type_mask is 3576 (MAVLink common.xml, ArduCopter/mode.h).
"""

from __future__ import annotations

import socket
import struct

import numpy as np
import pytest

from fgw_service.config import load_scenario
from fgw_service.flight.frames import GeoFrame
from fgw_service.service.mavlink import VehicleLink
from sitl.cli import build_server
from sitl.codec import mavlink2
from tests.sitl.conftest import ASYMMETRIC

pytestmark = pytest.mark.timeout(30)

GUIDED = 4
POSITION_ONLY = 3576
COMMAND_LONG, SET_POSITION_TARGET_LOCAL_NED, HEARTBEAT = 76, 84, 0
DO_SET_MODE = 176
#: full payload lengths (MAVLink 2 drops trailing zero bytes on the wire)
_PAYLOAD_LEN = {COMMAND_LONG: 33, SET_POSITION_TARGET_LOCAL_NED: 53, HEARTBEAT: 9}


def frames(data: bytes) -> list[tuple[int, bytes]]:
    """(message id, zero-padded payload) of every MAVLink 2 frame in a datagram."""
    out, i = [], 0
    while i < len(data):
        assert data[i] == 0xFD, "not a MAVLink 2 frame"
        length, incompat = data[i + 1], data[i + 2]
        msg_id = int.from_bytes(data[i + 7:i + 10], "little")
        payload = data[i + 10:i + 10 + length]
        out.append((msg_id, payload.ljust(_PAYLOAD_LEN.get(msg_id, length), b"\0")))
        i += 10 + length + 2 + (13 if incompat & 1 else 0)
    return out


def test_daemon_sends_guided_4_and_type_mask_3576():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vehicle:
        vehicle.bind(("127.0.0.1", 0))
        vehicle.settimeout(2.0)
        port = vehicle.getsockname()[1]
        link = VehicleLink("fgw", f"udpout:127.0.0.1:{port}", GeoFrame(41.18, -8.59, 0.0))
        link.open()
        try:
            link.set_mode(GUIDED)
            link.state.origin_offset_m = np.zeros(3)
            link.send_position_target(np.array([10.0, 20.0, 30.0]), time_boot_s=1.0)
            got: dict[int, bytes] = {}
            while len(got) < 2:
                for msg_id, payload in frames(vehicle.recvfrom(65535)[0]):
                    if msg_id in (COMMAND_LONG, SET_POSITION_TARGET_LOCAL_NED):
                        got[msg_id] = payload
        finally:
            link.close()
    # COMMAND_LONG: param1..7 (float), command (uint16), target system, component, confirmation
    params = struct.unpack_from("<7f", got[COMMAND_LONG])
    (command,) = struct.unpack_from("<H", got[COMMAND_LONG], 28)
    assert command == DO_SET_MODE
    assert params[0] == 1.0 and params[1] == GUIDED  # custom mode enabled, custom mode 4
    # SET_POSITION_TARGET_LOCAL_NED: time, x..yaw_rate (11 floats), type_mask, targets, frame
    x, y, z = struct.unpack_from("<3f", got[SET_POSITION_TARGET_LOCAL_NED], 4)
    type_mask, _sys, _comp, frame = struct.unpack_from("<HBBB", got[SET_POSITION_TARGET_LOCAL_NED],
                                                       48)
    assert type_mask == POSITION_ONLY
    assert frame == 1  # MAV_FRAME_LOCAL_NED
    assert (x, y, z) == (20.0, 10.0, -30.0)  # venue ENU (10, 20, 30) as NED


def test_sitl_reports_guided_as_custom_mode_4_and_flies_type_mask_3576():
    server = build_server(load_scenario(ASYMMETRIC), speedup=1e9, base_port=1)
    v = server.vehicles[0]
    enc = mavlink2.MAVLink(None, 255, 190)

    def send(msg):
        (decoded,) = mavlink2.MAVLink(None).parse_buffer(msg.pack(enc))
        v.handle(decoded, "test")

    send(mavlink2.MAVLink_command_long_message(1, 1, DO_SET_MODE, 0, 1, GUIDED, 0, 0, 0, 0, 0))
    send(mavlink2.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
    send(mavlink2.MAVLink_command_long_message(1, 1, 22, 0, 0, 0, 0, 0, 0, 0, 10))
    for _ in range(200):  # 10 s: up to 10 m
        server.tick()
    start = v.position_m().copy()
    v.take_outbox()
    v.telem.heartbeat()
    ((msg_id, payload),) = frames(b"".join(v.take_outbox()))
    (custom_mode,) = struct.unpack_from("<I", payload, 0)
    assert msg_id == HEARTBEAT and custom_mode == GUIDED
    north, east = start[1] + 15.0, start[0]
    send(mavlink2.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, 1, POSITION_ONLY, north, east, -10.0, 0, 0, 0, 0, 0, 0, 0, 0))
    for _ in range(200):
        server.tick()
    assert v.position_m()[1] == pytest.approx(north, abs=1.0)
