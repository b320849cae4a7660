"""COMMAND_LONG, COMMAND_INT and SET_MODE: one handler per MAV_CMD, found in one table.

Every command is answered with a COMMAND_ACK at once, the ack first and whatever the command
produced (a STATUSTEXT saying why, a requested message) behind it, as ArduPilot queues them.
A command the table does not hold is UNSUPPORTED; a handler's error is FAILED with a STATUSTEXT.
NAV_TAKEOFF and MISSION_START repeated by the same sender with the same parameters within
:data:`COMMAND_REPEAT_WINDOW_S` are answered with the first answer, not executed again (MAVSDK
resends 4 times, 0.5 s apart); every other command is idempotent when simply executed again.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from sitl.ardupilot import FORCE_ARM_MAGIC, Cmd, CopterMode
from sitl.codec import mavlink2

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = ["Commands", "COMMAND_REPEAT_WINDOW_S"]

log = logging.getLogger("sitl.vehicle")

MAV = mavlink2
ACCEPTED = MAV.MAV_RESULT_ACCEPTED
DENIED = MAV.MAV_RESULT_DENIED
FAILED = MAV.MAV_RESULT_FAILED
UNSUPPORTED = MAV.MAV_RESULT_UNSUPPORTED
_WARNING = MAV.MAV_SEVERITY_WARNING
_CRITICAL = MAV.MAV_SEVERITY_CRITICAL

#: How long a repeated command (same sender, command and parameters) is answered from the
#: cache instead of being executed again (wall seconds).
COMMAND_REPEAT_WINDOW_S = 3.0
#: The commands whose second execution would answer differently (a take-off already under way
#: is "already flying").
_CACHED_COMMANDS = frozenset({int(Cmd.NAV_TAKEOFF), int(Cmd.MISSION_START)})
#: DO_CHANGE_SPEED's speed type (common.xml SPEED_TYPE) -> the parameter it sets.
_SPEED_PARAMS = {0: "WPNAV_SPEED", 1: "WPNAV_SPEED", 2: "WPNAV_SPEED_UP", 3: "WPNAV_SPEED_DN"}

#: A handler: the seven parameters (COMMAND_INT's x, y as integers) and COMMAND_INT's frame
#: (None for COMMAND_LONG) -> a MAV_RESULT.
Handler = Callable[[tuple, "int | None"], int]


class Commands:
    """One vehicle's command handling."""

    def __init__(self, vehicle: CopterVehicle) -> None:
        self.v = vehicle
        self._cache: dict[tuple, tuple[float, int]] = {}
        v = vehicle
        self.table: dict[int, Handler] = {
            Cmd.COMPONENT_ARM_DISARM: self._arm_disarm,
            Cmd.DO_SET_MODE: lambda p, _f: self._set_mode(p[0], p[1]),
            Cmd.NAV_TAKEOFF: lambda p, _f: self._takeoff(float(p[6])),
            Cmd.NAV_LAND: lambda _p, _f: v.set_mode(CopterMode.LAND),
            Cmd.NAV_RETURN_TO_LAUNCH: lambda _p, _f: v.set_mode(CopterMode.RTL),
            Cmd.DO_REPOSITION: self._reposition,
            Cmd.DO_CHANGE_SPEED: lambda p, _f: self.change_speed(p[0], p[1]),
            Cmd.MISSION_START: lambda _p, _f: v.modes[CopterMode.AUTO].start(),
            Cmd.DO_FENCE_ENABLE: self._fence_enable,
            Cmd.DO_SET_MISSION_CURRENT: self._set_mission_current,
            Cmd.DO_SET_HOME: self._set_home,
            Cmd.SET_MESSAGE_INTERVAL: lambda p, _f: v.streams.set_interval(int(p[0]), float(p[1])),
            Cmd.GET_MESSAGE_INTERVAL: lambda p, _f: v.streams.report_interval(int(p[0])),
            Cmd.REQUEST_MESSAGE: lambda p, _f: v.streams.send_once(int(p[0])),
            Cmd.REQUEST_AUTOPILOT_CAPABILITIES: lambda _p, _f: v.streams.send_once(
                MAV.MAVLINK_MSG_ID_AUTOPILOT_VERSION),
            Cmd.GET_HOME_POSITION: lambda _p, _f: v.streams.send_once(
                MAV.MAVLINK_MSG_ID_HOME_POSITION),
        }

    # ------------------------------------------------------------------ messages
    def on_command_long(self, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                  msg.param7)
        self._command(msg, params, frame=None)

    def on_command_int(self, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        self._command(msg, params, frame=int(msg.frame))

    def on_set_mode(self, msg: Any) -> None:
        v = self.v
        if msg.target_system != v.sysid:
            v.count(f"for sysid {msg.target_system}")
            return
        if not int(msg.base_mode) & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            result = UNSUPPORTED
        else:
            result = v.set_mode(int(msg.custom_mode))
        # ArduPilot acknowledges SET_MODE with a COMMAND_ACK whose command is the message id 11.
        self._ack(MAV.MAVLINK_MSG_ID_SET_MODE, result,
                  (msg.get_srcSystem(), msg.get_srcComponent()))

    def _command(self, msg: Any, params: tuple, frame: int | None) -> None:
        v = self.v
        command = int(msg.command)
        log.debug("%s: %s %d (%g, %g) from %s", v.config.name, msg.get_type(), command,
                  msg.param1, msg.param2, v.source or "?")
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        key = (src, command, frame, tuple(_finite_or_nan_key(p) for p in params))
        now = v.wall_s()
        cached = self._cache.get(key) if command in _CACHED_COMMANDS else None
        if cached is not None and now - cached[0] <= COMMAND_REPEAT_WINDOW_S:
            self._ack(command, cached[1], src)  # a repeat: same answer, not executed again
            return
        mark = len(v.outbox)
        try:
            result = self.execute(command, params, frame)
        except Exception as exc:  # a bug must not kill the vehicle: answer FAILED, say why
            log.exception("%s: command %d failed", v.config.name, command)
            v.statustext(_CRITICAL, f"Internal error in command {command}: {exc}"[:50])
            result = FAILED
        self._cache = {k: c for k, c in self._cache.items()
                       if now - c[0] <= COMMAND_REPEAT_WINDOW_S}
        if command in _CACHED_COMMANDS:
            self._cache[key] = (now, result)
        # The ack goes first; what the command produced (STATUSTEXT, a requested message)
        # follows, as ArduPilot queues those behind its immediate COMMAND_ACK.
        produced = v.outbox[mark:]
        del v.outbox[mark:]
        self._ack(command, result, src)
        v.outbox.extend(produced)

    def execute(self, command: int, params: tuple, frame: int | None) -> int:
        """Run one command; a MAV_RESULT."""
        handler = self.table.get(command)
        if handler is None:
            self.v.count(f"unsupported command {command}")
            return UNSUPPORTED
        return handler(params, frame)

    def _ack(self, command: int, result: int, src: tuple[int, int]) -> None:
        self.v.send("command_ack", command, result, 0, 0, src[0], src[1])

    # ------------------------------------------------------------------ the handlers
    def _arm_disarm(self, p: tuple, _frame: int | None) -> int:
        v = self.v
        forced = int(round(p[1])) == FORCE_ARM_MAGIC
        if p[0] >= 0.5:  # arm
            if v.armed:
                return ACCEPTED  # ArduPilot: already armed is success
            if v.failed is not None:
                v.statustext(_CRITICAL, "Arm: vehicle failure")
                return FAILED
            if not v.flightmode.allows_arming and not forced:
                v.statustext(_CRITICAL, "Arm: Mode not armable")
                return FAILED
            v.arm()
            return ACCEPTED
        if not v.armed:
            return ACCEPTED
        if not v.landed:
            # ArduPilot refuses a GCS disarm in flight unless forced; a forced one stops the
            # motors in the air, which this flight model refuses (it cannot fall).
            why = "vehicle not landed" if not forced else "flight model cannot fall"
            v.statustext(_CRITICAL, f"Disarm: {why}")
            return FAILED
        v.disarm("Disarming motors")
        return ACCEPTED

    def _set_mode(self, base_mode: float, custom_mode: float) -> int:
        # MAVSDK sends base_mode 129 (custom + armed) when armed: test the bit, not equality.
        if not int(base_mode) & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self.v.statustext(_WARNING, "Mode change needs a custom mode")
            return UNSUPPORTED
        return self.v.set_mode(int(custom_mode))

    def _takeoff(self, alt_above_home_m: float) -> int:
        """ArduCopter's ``do_user_takeoff``: a take-off mode, armed, on the ground."""
        v = self.v
        if not v.flightmode.has_user_takeoff:
            v.statustext(_WARNING, f"Takeoff: not supported in {v.mode.name}")
            return FAILED
        if not v.armed:
            v.statustext(_WARNING, "Takeoff: Arm motors first")
            return FAILED
        if not v.landed:
            v.statustext(_WARNING, "Takeoff: already flying")
            return FAILED
        alt = float(alt_above_home_m) + float(v.home_enu[2])
        p = v.position_m()
        if not math.isfinite(alt) or alt <= p[2]:
            v.statustext(_WARNING, "Takeoff: altitude must be above home")
            return FAILED
        problem = v.fence.problem(np.array([p[0], p[1], alt]))
        if problem:
            v.statustext(_WARNING, f"Takeoff: {problem}"[:50])
            return FAILED
        v.do_takeoff(alt)
        return ACCEPTED

    def _reposition(self, p: tuple, frame: int | None) -> int:
        """MAVSDK's goto: COMMAND_INT only, as ArduPilot."""
        v = self.v
        if frame is None:
            return UNSUPPORTED
        change_mode = int(p[1]) & MAV.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
        if v.mode != CopterMode.GUIDED and not change_mode:
            v.statustext(_WARNING, "Reposition: not in GUIDED")
            return DENIED
        if not v.armed or v.landed:
            v.statustext(_WARNING, "Reposition: not flying")
            return FAILED
        try:
            enu = v.global_to_enu(int(p[4]) * 1e-7, int(p[5]) * 1e-7, float(p[6]), frame)
        except ValueError as exc:
            v.statustext(_WARNING, f"Reposition: {exc}"[:50])
            return DENIED
        problem = v.fence.problem(enu)
        if problem:
            v.statustext(_WARNING, f"Reposition: {problem}"[:50])
            return DENIED
        if v.mode != CopterMode.GUIDED:
            v.set_mode(CopterMode.GUIDED)
        if float(p[0]) > 0 and math.isfinite(float(p[0])):
            self.change_speed(1.0, float(p[0]))
        return ACCEPTED if v.modes[CopterMode.GUIDED].set_destination(enu) else FAILED

    def change_speed(self, speed_type: float, speed_mps: float) -> int:
        """DO_CHANGE_SPEED (a command or a mission item): a MAV_RESULT."""
        if not (math.isfinite(speed_mps) and speed_mps > 0):
            return ACCEPTED  # -1: no change
        name = _SPEED_PARAMS.get(int(speed_type))
        if name is None:
            return FAILED
        return ACCEPTED if self.v.params.set(name, speed_mps * 100.0) else FAILED

    def _fence_enable(self, p: tuple, _frame: int | None) -> int:
        if p[0] not in (0, 1):
            return FAILED
        self.v.params.set("FENCE_ENABLE", float(p[0]))
        return ACCEPTED

    def _set_mission_current(self, p: tuple, _frame: int | None) -> int:
        v = self.v
        seq = int(p[0])
        if not 1 <= seq < len(v.mission):
            v.statustext(_WARNING, f"Mission: no item {seq}")
            return FAILED
        v.mission.jump_to(seq)
        v.missions.send_current()
        return ACCEPTED

    def _set_home(self, p: tuple, frame: int | None) -> int:
        v = self.v
        if p[0] >= 0.5:
            v.home_enu = v.position_m().copy()
        else:
            lat, lon = (p[4] * 1e-7, p[5] * 1e-7) if frame is not None else (p[4], p[5])
            try:
                v.home_enu = v.geo.geodetic_to_enu(lat, lon, float(p[6]))
            except ValueError:
                return FAILED
        v.streams.send_once(MAV.MAVLINK_MSG_ID_HOME_POSITION)
        return ACCEPTED


def _finite_or_nan_key(value: float) -> float | str:
    v = float(value)
    return v if math.isfinite(v) else "nan"
