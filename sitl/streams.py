"""What a vehicle sends unasked: the 1 Hz heartbeat, message streams, and one-shot requests.

Streams are set per message by MAV_CMD_SET_MESSAGE_INTERVAL (interval -1 stops it, 0 the
default rate) or per group by REQUEST_DATA_STREAM (:data:`sitl.ardupilot.STREAM_GROUPS`), at
most :data:`MAX_STREAM_HZ` of simulated time (one message a 0.05 s tick). Like ArduPilot Copter,
whose ``SRn_*`` defaults are 0, nothing streams until asked, except SYS_STATUS at 1 Hz from boot
(so that a client that never asks for the EXT_STAT group, MAVSDK, still sees sensor health and
the pre-arm and geofence bits). Stream rates are per vehicle, shared by every client.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sitl.ardupilot import STREAM_GROUPS
from sitl.codec import mavlink2

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = ["Streams", "MESSAGES", "MAX_STREAM_HZ"]

MAV = mavlink2
#: Streams are sent at most once per SITL tick (0.05 s of simulated time): 20 Hz.
MAX_STREAM_HZ = 20.0
#: The messages that streams and one-shots can name, by MAVLink id.
MESSAGES: dict[int, str] = {
    MAV.MAVLINK_MSG_ID_HEARTBEAT: "HEARTBEAT",
    MAV.MAVLINK_MSG_ID_SYS_STATUS: "SYS_STATUS",
    MAV.MAVLINK_MSG_ID_SYSTEM_TIME: "SYSTEM_TIME",
    MAV.MAVLINK_MSG_ID_GPS_RAW_INT: "GPS_RAW_INT",
    MAV.MAVLINK_MSG_ID_ATTITUDE: "ATTITUDE",
    MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED: "LOCAL_POSITION_NED",
    MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: "GLOBAL_POSITION_INT",
    MAV.MAVLINK_MSG_ID_MISSION_CURRENT: "MISSION_CURRENT",
    MAV.MAVLINK_MSG_ID_VFR_HUD: "VFR_HUD",
    MAV.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: "GPS_GLOBAL_ORIGIN",
    MAV.MAVLINK_MSG_ID_FENCE_STATUS: "FENCE_STATUS",
    MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION: "AUTOPILOT_VERSION",
    MAV.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: "EXTENDED_SYS_STATE",
    MAV.MAVLINK_MSG_ID_HOME_POSITION: "HOME_POSITION",
}
#: The interval SET_MESSAGE_INTERVAL's "default rate" (0) selects, simulation seconds.
_DEFAULT_INTERVAL_S: dict[str, float] = {"HEARTBEAT": 1.0, "HOME_POSITION": 1.0}


class Streams:
    """One vehicle's heartbeat, streams and one-shots; the messages come from its telemetry."""

    def __init__(self, vehicle: CopterVehicle) -> None:
        self.v = vehicle
        #: message name -> interval, simulation seconds (in the order they were asked for)
        self.intervals: dict[str, float] = {"SYS_STATUS": 1.0}
        self._next_due: dict[str, float] = {}
        self._next_heartbeat_s = vehicle.sim_time_s

    def send_due(self) -> None:
        """Queue the heartbeat and every stream due now (after every step)."""
        t = self.v.sim_time_s
        send = self.v.telemetry_messages
        if t >= self._next_heartbeat_s:
            send["HEARTBEAT"]()
            self._next_heartbeat_s += 1.0
            if self._next_heartbeat_s <= t:
                self._next_heartbeat_s = t + 1.0
        for name, interval in self.intervals.items():
            due = self._next_due.get(name, t)
            if t + 1e-9 >= due:
                send[name]()
                nxt = due + interval
                self._next_due[name] = nxt if nxt > t else t + interval

    def send_once(self, msg_id: int) -> int:
        """MAV_CMD_REQUEST_MESSAGE: a MAV_RESULT (FAILED for a message this SITL lacks)."""
        name = MESSAGES.get(msg_id)
        if name is None:
            return MAV.MAV_RESULT_FAILED
        self.v.telemetry_messages[name]()
        return MAV.MAV_RESULT_ACCEPTED

    def set_interval(self, msg_id: int, interval_us: float) -> int:
        """MAV_CMD_SET_MESSAGE_INTERVAL: a MAV_RESULT."""
        name = MESSAGES.get(msg_id)
        if name is None:
            return MAV.MAV_RESULT_FAILED
        if interval_us < 0:
            self.intervals.pop(name, None)
        elif interval_us == 0:
            self.intervals[name] = _DEFAULT_INTERVAL_S.get(name, 1.0)
        else:
            self.intervals[name] = max(interval_us * 1e-6, 1.0 / MAX_STREAM_HZ)
        self._next_due[name] = self.v.sim_time_s
        return MAV.MAV_RESULT_ACCEPTED

    def report_interval(self, msg_id: int) -> int:
        """MAV_CMD_GET_MESSAGE_INTERVAL: MESSAGE_INTERVAL (-1 when off) and a MAV_RESULT."""
        name = MESSAGES.get(msg_id)
        if name is None:
            return MAV.MAV_RESULT_FAILED
        interval = self.intervals.get(name)
        self.v.send("message_interval", msg_id, -1 if interval is None else int(interval * 1e6))
        return MAV.MAV_RESULT_ACCEPTED

    def on_request_data_stream(self, msg: Any) -> None:
        """REQUEST_DATA_STREAM: a group (or all, 0) on at a rate, or off."""
        all_groups = msg.req_stream_id == MAV.MAV_DATA_STREAM_ALL
        groups = list(STREAM_GROUPS) if all_groups else [msg.req_stream_id]
        for g in groups:
            for name in STREAM_GROUPS.get(g, ()):
                if not msg.start_stop or msg.req_message_rate <= 0:
                    self.intervals.pop(name, None)
                else:
                    self.intervals[name] = 1.0 / min(float(msg.req_message_rate), MAX_STREAM_HZ)
                    self._next_due[name] = self.v.sim_time_s
