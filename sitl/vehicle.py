"""One MAVLink vehicle that behaves like ArduPilot Copter, flown by a flight-model airframe.

:class:`CopterVehicle` is the protocol and the autopilot logic of one UAV: modes, arming,
take-off and landing, GUIDED targets, RTL, AUTO missions, the geofence, parameters, streams and
one-shot messages, the mission protocol, MAVLink FTP's NAK. It never touches a socket: the
server feeds it decoded messages (:meth:`CopterVehicle.handle`), calls :meth:`control` before and
:meth:`telemetry` after every simulation step, and sends whatever :meth:`take_outbox` returns to
every peer.

The airframe is anything with the :class:`Airframe` protocol (the flight model's
``Multirotor``); positions are venue ENU metres (x east, y north, z up about the venue origin on
the ground), converted to MAVLink's frames only through :mod:`fgw_service.flight.frames`.

Differences from ArduPilot that a user could notice are listed in ``docs/sitl.md``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from fgw_service.flight.frames import GeoFrame, enu_to_ned, ned_to_enu
from sitl.ardupilot import (
    ARMABLE_MODES,
    COPTER_VERSION,
    FORCE_ARM_MAGIC,
    GUIDED_LIKE_MODES,
    HOLD_MODES,
    MODE_NAMES,
    PARAM_SPECS,
    STREAM_GROUPS,
    Cmd,
    CopterMode,
    ParamSpec,
)
from sitl.codec import MavEncoder, mavlink2
from sitl.mission import (
    GLOBAL_FRAMES,
    RELATIVE_FRAMES,
    TERRAIN_FRAMES,
    MissionItem,
    fence_items,
)

__all__ = ["Airframe", "CopterVehicle", "VehicleConfig"]

log = logging.getLogger("sitl.vehicle")

MAV = mavlink2
RESULT_ACCEPTED = MAV.MAV_RESULT_ACCEPTED
RESULT_DENIED = MAV.MAV_RESULT_DENIED
RESULT_FAILED = MAV.MAV_RESULT_FAILED
RESULT_UNSUPPORTED = MAV.MAV_RESULT_UNSUPPORTED

SEV_CRITICAL = MAV.MAV_SEVERITY_CRITICAL
SEV_WARNING = MAV.MAV_SEVERITY_WARNING
SEV_INFO = MAV.MAV_SEVERITY_INFO

# SYS_STATUS sensors reported present, enabled and healthy (ArduPilot's defaults for a copter
# with GPS and compass, GCS_Common.cpp ``update_sensor_status_flags``), plus the geofence bit
# and the pre-arm bit that MAVProxy and MAVSDK read.
_SENSORS = (
    MAV.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | MAV.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | MAV.MAV_SYS_STATUS_SENSOR_3D_MAG
    | MAV.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | MAV.MAV_SYS_STATUS_SENSOR_GPS
    | MAV.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | MAV.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | MAV.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | MAV.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | MAV.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | MAV.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | MAV.MAV_SYS_STATUS_AHRS
)
_FENCE_BIT = MAV.MAV_SYS_STATUS_GEOFENCE
_PREARM_BIT = MAV.MAV_SYS_STATUS_PREARM_CHECK

# type_mask bits of SET_POSITION_TARGET_* (common.xml POSITION_TARGET_TYPEMASK).
_POS_IGNORE = 0b111
_VEL_IGNORE = 0b111 << 3
_ACC_IGNORE = 0b111 << 6

#: How long a repeated command (same sender, command and parameters) is answered from the
#: cache instead of being executed again; MAVSDK resends 4 times 0.5 s apart (wall seconds).
COMMAND_REPEAT_WINDOW_S = 3.0
#: The commands whose second execution would answer differently (a take-off already under way
#: is "already flying"); every other command is idempotent when simply executed again (arming
#: an armed vehicle, the current mode, a message request that must be answered again).
_CACHED_COMMANDS = frozenset({int(Cmd.NAV_TAKEOFF), int(Cmd.MISSION_START)})
#: A mission upload whose next item does not come within this many wall seconds is re-requested,
#: at most ``_UPLOAD_RETRIES`` times, then cancelled (ArduPilot's MISSION_ITEM_TIMEOUT is 2 s).
_UPLOAD_TIMEOUT_S = 2.0
_UPLOAD_RETRIES = 5
#: PARAM_VALUE messages sent per simulation step while a PARAM_REQUEST_LIST is served.
_PARAMS_PER_STEP = 25
#: A sped-up SITL still leaves at least this much wall time between arming and auto-disarm,
#: so that a ground station has the time a real one has to send its take-off.
_MIN_WALL_DISARM_S = 5.0
#: Take-off is complete within this many metres of its altitude (ArduPilot's takeoff finishes
#: when the position controller's target reaches the altitude; the vehicle is then close).
_TAKEOFF_DONE_M = 1.0
#: Streams are sent at most once per SITL tick (0.05 s of simulated time): 20 Hz.
_MAX_STREAM_HZ = 20.0


class Airframe(Protocol):
    """What the vehicle needs of the flight model (``fgw_service.flight.Multirotor``)."""

    @property
    def state(self) -> Any: ...  # VehicleState

    def set_position_target(self, position_m: Sequence[float]) -> None: ...

    def set_velocity_target(self, velocity_mps: Sequence[float]) -> None: ...

    def arm(self) -> None: ...

    def disarm(self) -> None: ...

    def takeoff(self, alt_m: float) -> None: ...

    def land(self) -> None: ...


@dataclass(frozen=True)
class VehicleConfig:
    """Identity and surroundings of one vehicle.

    Args:
        name: the scenario node's name.
        sysid: MAVLink system id (vehicle index + 1).
        geo: the venue frame anchored at the scenario's home.
        venue_width_m / venue_height_m: the venue (and the geofence polygon).
        speedup: the SITL's speed-up factor (reported as SIM_SPEEDUP).
        limits: the flight model's ``FlightLimits`` (the parameters start from them).
    """

    name: str
    sysid: int
    geo: GeoFrame
    venue_width_m: float
    venue_height_m: float
    speedup: float = 1.0
    limits: Any = None


class _Params:
    """The parameter table: ArduPilot names and units on the wire, SI values inside."""

    def __init__(self, specs: Sequence[ParamSpec]) -> None:
        self.specs = list(specs)
        self.index = {s.name: i for i, s in enumerate(self.specs)}
        self.values = [float(s.default) for s in self.specs]

    def get(self, name: str) -> float:
        return self.values[self.index[name]]

    def si(self, name: str) -> float:
        spec = self.specs[self.index[name]]
        return self.values[self.index[name]] / spec.scale


class CopterVehicle:
    """An ArduPilot-Copter-like MAVLink vehicle over an airframe.

    Args:
        config: identity, home and venue.
        airframe: the flight model's vehicle (``Multirotor``).
        encoder: packs this vehicle's messages (its sysid, component 1).
        wall_clock: monotonic wall time, seconds (injectable for tests).
    """

    def __init__(
        self,
        config: VehicleConfig,
        airframe: Airframe,
        encoder: MavEncoder,
        wall_clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.config = config
        self.airframe = airframe
        self.enc = encoder
        self._wall = wall_clock
        self.sysid = config.sysid
        self.geo = config.geo
        # messages waiting to go out, encoded (and signed) only when taken, in the order they
        # stand here: a signed message's timestamp must never be older than the one before it
        self.outbox: list[tuple[str, tuple, dict]] = []
        self.mode = CopterMode.STABILIZE  # ArduPilot boots in STABILIZE
        self.failed: str | None = None
        self.params = _Params(PARAM_SPECS)
        self._init_params()
        st = airframe.state
        self.home_enu = np.array(st.position_m, dtype=float)
        self.home_enu[2] = 0.0  # home is the pad on the ground below the start position
        self.sim_time_s = float(st.time_s)
        self._unix_at_zero_s = time.time() - self.sim_time_s
        # message name -> interval, simulation seconds. ArduPilot Copter's SRn_* defaults are 0
        # (GCS_MAVLink_Parameters.cpp); SYS_STATUS is nevertheless sent at 1 Hz from boot so that
        # a client that never asks for the EXT_STAT group (MAVSDK) still sees sensor health and
        # the pre-arm and geofence bits. Clients change or stop it like any other stream.
        self._streams: dict[str, float] = {"SYS_STATUS": 1.0}
        self._next_due: dict[str, float] = {}
        self._next_heartbeat_s = self.sim_time_s
        self._param_queue: list[int] = []
        self._cmd_cache: dict[tuple, tuple[float, int]] = {}
        self._last_att: tuple[float, np.ndarray] | None = None
        self._rates = np.zeros(3)
        # Autopilot state.
        self._takeoff_alt_m: float | None = None
        self._armed_wall_s = 0.0
        self._armed_sim_s = 0.0
        self._guided_target: np.ndarray | None = None
        self._rtl_phase: str | None = None
        self._rtl_alt_m = 0.0
        self._landing = False
        self.fence_breached = False
        self.fence_breach_count = 0
        self._fence_breach_time_ms = 0
        # Missions: index 0 is home (ArduPilot stores home there).
        self.mission: list[MissionItem] = []
        self.mission_current = 0
        self._auto_running = False
        self._auto_item_started = False
        self._auto_hold_until: float | None = None
        self._auto_done = False
        self._upload: dict[str, Any] | None = None
        self.counters: dict[str, int] = {}
        self._seen_types: set[str] = set()
        self.named_values: dict[str, float] = {}

    # ------------------------------------------------------------------ parameters
    def _init_params(self) -> None:
        limits = self.config.limits
        if limits is not None:
            for spec in self.params.specs:
                if spec.target and hasattr(limits, spec.target):
                    self.params.values[self.params.index[spec.name]] = float(
                        getattr(limits, spec.target)
                    ) * spec.scale
        self.params.values[self.params.index["SYSID_THISMAV"]] = float(self.sysid)
        self.params.values[self.params.index["SIM_SPEEDUP"]] = float(self.config.speedup)

    def _apply_param(self, spec: ParamSpec, value: float) -> str | None:
        """Apply a parameter to the flight model; a reason string when it cannot be applied."""
        if spec.target is None or self.config.limits is None:
            return None
        limits = self.config.limits
        if not hasattr(limits, spec.target):
            return None
        try:
            new = dataclasses.replace(self._current_limits(), **{spec.target: value / spec.scale})
        except (TypeError, ValueError) as exc:
            return str(exc)
        setter = getattr(self.airframe, "set_limits", None)
        if setter is not None:
            setter(new)
        elif hasattr(self.airframe, "limits"):
            try:
                self.airframe.limits = new  # type: ignore[attr-defined]
            except AttributeError:
                return "the flight model's limits are read-only"
        else:
            return "the flight model takes no new limits"
        return None

    def _current_limits(self) -> Any:
        return getattr(self.airframe, "limits", self.config.limits)

    # ------------------------------------------------------------------ small helpers
    @property
    def time_boot_ms(self) -> int:
        """Simulation time in ms: the vehicle boots at simulation time 0."""
        return int(round(self.sim_time_s * 1000.0)) & 0xFFFFFFFF

    def _send(self, name: str, *args: Any, **kwargs: Any) -> None:
        self.outbox.append((name, args, kwargs))

    def statustext(self, severity: int, text: str) -> None:
        """Queue a STATUSTEXT (and log it)."""
        log.info("%s: %s", self.config.name, text)
        self._send("statustext", severity, text.encode("ascii", "replace")[:50])

    def take_outbox(self) -> list[bytes]:
        """The packed messages queued since the last call."""
        queued, self.outbox = self.outbox, []
        return [self.enc.encode(name, *args, **kwargs) for name, args, kwargs in queued]

    def _count(self, what: str) -> None:
        self.counters[what] = self.counters.get(what, 0) + 1

    @property
    def state(self) -> Any:
        """The airframe's true state."""
        return self.airframe.state

    # The airframe's cheap accessors (Multirotor's ``armed``/``landed`` properties and
    # ``position_m()``) are used when it has them: building a full state reads ~20 JSBSim
    # properties, and the autopilot asks these every tick.
    @property
    def armed(self) -> bool:
        """True when the motors are armed."""
        value = getattr(self.airframe, "armed", None)
        return value if isinstance(value, bool) else bool(self.airframe.state.armed)

    @property
    def landed(self) -> bool:
        """True when the vehicle is on the ground."""
        value = getattr(self.airframe, "landed", None)
        return value if isinstance(value, bool) else bool(self.airframe.state.landed)

    def _pos(self) -> np.ndarray:
        fast = getattr(self.airframe, "position_m", None)
        if callable(fast):
            return np.asarray(fast(), dtype=float)
        return np.asarray(self.airframe.state.position_m, dtype=float)

    def _home_amsl_m(self) -> float:
        return float(self.geo.alt_m + self.home_enu[2])

    def _fence_on(self) -> bool:
        return self.params.get("FENCE_ENABLE") >= 1

    def _fence_problem(self, p: np.ndarray) -> str | None:
        """Why the point lies outside the fence (venue polygon and maximum altitude), or None."""
        if not self._fence_on():
            return None
        ftype = int(self.params.get("FENCE_TYPE"))
        if ftype & 4:
            w, h = self.config.venue_width_m, self.config.venue_height_m
            if not (0.0 <= p[0] <= w and 0.0 <= p[1] <= h):
                return f"outside the venue fence ({p[0]:.0f}, {p[1]:.0f}) m"
        if ftype & 1 and p[2] > self.params.get("FENCE_ALT_MAX"):
            return f"above FENCE_ALT_MAX ({p[2]:.0f} m)"
        return None

    # ------------------------------------------------------------------ incoming
    def handle(self, msg: Any, source: str = "") -> None:
        """Process one decoded message from a peer (replies go to the outbox)."""
        mtype = msg.get_type()
        target = getattr(msg, "target_system", None)
        if target is not None and target not in (0, self.sysid):
            self._count(f"for sysid {target}")
            return
        tcomp = getattr(msg, "target_component", None)
        if tcomp is not None and tcomp not in (0, 1) and mtype != "FILE_TRANSFER_PROTOCOL":
            self._count(f"for component {tcomp}")
            return
        if mtype not in self._seen_types:
            self._seen_types.add(mtype)
            log.debug("%s: first %s from %s", self.config.name, mtype, source or "?")
        if mtype in ("COMMAND_LONG", "COMMAND_INT"):
            log.debug("%s: %s %d (%g, %g) from %s", self.config.name, mtype, msg.command,
                      msg.param1, msg.param2, source or "?")
        handler = getattr(self, f"_on_{mtype.lower()}", None)
        if handler is None:
            self._count(f"ignored {mtype}")
            return
        handler(msg)

    def _on_heartbeat(self, msg: Any) -> None:
        pass  # a ground station's heartbeat; GCS failsafe (FS_GCS_ENABLE) is off, as by default

    # ----- commands
    def _on_command_long(self, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6,
                  msg.param7)
        self._command(msg, int(msg.command), params, frame=None)

    def _on_command_int(self, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z)
        self._command(msg, int(msg.command), params, frame=int(msg.frame))

    def _command(self, msg: Any, command: int, params: tuple, frame: int | None) -> None:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        key = (src, command, frame, tuple(_finite_or_nan_key(p) for p in params))
        now = self._wall()
        cached = self._cmd_cache.get(key) if command in _CACHED_COMMANDS else None
        if cached is not None and now - cached[0] <= COMMAND_REPEAT_WINDOW_S:
            self._ack(command, cached[1], src)  # a repeat: same answer, not executed again
            return
        mark = len(self.outbox)
        try:
            result = self._execute(command, params, frame)
        except Exception as exc:  # a bug must not kill the vehicle: answer FAILED, say why
            log.exception("%s: command %d failed", self.config.name, command)
            self.statustext(SEV_CRITICAL, f"Internal error in command {command}: {exc}"[:50])
            result = RESULT_FAILED
        self._cmd_cache = {k: v for k, v in self._cmd_cache.items()
                           if now - v[0] <= COMMAND_REPEAT_WINDOW_S}
        if command in _CACHED_COMMANDS:
            self._cmd_cache[key] = (now, result)
        # The ack goes first; what the command produced (STATUSTEXT, a requested message)
        # follows, as ArduPilot queues those behind its immediate COMMAND_ACK.
        produced = self.outbox[mark:]
        del self.outbox[mark:]
        self._ack(command, result, src)
        self.outbox.extend(produced)

    def _ack(self, command: int, result: int, src: tuple[int, int]) -> None:
        self._send("command_ack", command, result, 0, 0, src[0], src[1])

    def _execute(self, command: int, p: tuple, frame: int | None) -> int:
        if command == Cmd.COMPONENT_ARM_DISARM:
            return self._cmd_arm(p)
        if command == Cmd.DO_SET_MODE:
            return self._cmd_set_mode(p[0], p[1])
        if command == Cmd.NAV_TAKEOFF:
            return self._cmd_takeoff(float(p[6]))
        if command == Cmd.NAV_LAND:
            return self._set_mode(CopterMode.LAND)
        if command == Cmd.NAV_RETURN_TO_LAUNCH:
            return self._set_mode(CopterMode.RTL)
        if command == Cmd.DO_REPOSITION:
            return self._cmd_reposition(p, frame)
        if command == Cmd.DO_CHANGE_SPEED:
            return self._cmd_change_speed(p[0], p[1])
        if command == Cmd.MISSION_START:
            return self._cmd_mission_start()
        if command == Cmd.DO_FENCE_ENABLE:
            if p[0] not in (0, 1):
                return RESULT_FAILED
            self._set_param_value("FENCE_ENABLE", float(p[0]))
            return RESULT_ACCEPTED
        if command == Cmd.DO_SET_MISSION_CURRENT:
            seq = int(p[0])
            if not 1 <= seq < len(self.mission):
                self.statustext(SEV_WARNING, f"Mission: no item {seq}")
                return RESULT_FAILED
            self.mission_current = seq
            self._auto_item_started = False
            self._auto_hold_until = None
            self._auto_done = False
            self._send_mission_current()
            return RESULT_ACCEPTED
        if command == Cmd.DO_SET_HOME:
            return self._cmd_set_home(p, frame)
        if command == Cmd.SET_MESSAGE_INTERVAL:
            return self._cmd_message_interval(int(p[0]), float(p[1]))
        if command == Cmd.GET_MESSAGE_INTERVAL:
            name = _MSG_NAMES.get(int(p[0]))
            if name is None:
                return RESULT_FAILED
            interval = self._streams.get(name)
            us = -1 if interval is None else int(interval * 1e6)
            self._send("message_interval", int(p[0]), us)
            return RESULT_ACCEPTED
        if command == Cmd.REQUEST_MESSAGE:
            return RESULT_ACCEPTED if self._send_one_shot(int(p[0])) else RESULT_FAILED
        if command == Cmd.REQUEST_AUTOPILOT_CAPABILITIES:
            self._send_autopilot_version()
            return RESULT_ACCEPTED
        if command == Cmd.GET_HOME_POSITION:
            self._send_home_position()
            return RESULT_ACCEPTED
        self._count(f"unsupported command {command}")
        return RESULT_UNSUPPORTED

    def _cmd_arm(self, p: tuple) -> int:
        forced = int(round(p[1])) == FORCE_ARM_MAGIC
        if p[0] >= 0.5:  # arm
            if self.armed:
                return RESULT_ACCEPTED  # ArduPilot: already armed is success
            if self.failed is not None:
                self.statustext(SEV_CRITICAL, "Arm: vehicle failure")
                return RESULT_FAILED
            if self.mode not in ARMABLE_MODES and not forced:
                self.statustext(SEV_CRITICAL, "Arm: Mode not armable")
                return RESULT_FAILED
            self.airframe.arm()
            self._armed_wall_s = self._wall()
            self._armed_sim_s = self.sim_time_s
            if self.landed:
                self.home_enu = self._pos().copy()  # ArduPilot sets home where it arms
                self.home_enu[2] = 0.0
            self.statustext(SEV_INFO, "Arming motors")
            return RESULT_ACCEPTED
        if not self.armed:
            return RESULT_ACCEPTED
        if not self.landed:
            # ArduPilot refuses a GCS disarm in flight unless forced; a forced one stops the
            # motors in the air, which this flight model refuses (it cannot fall).
            why = "vehicle not landed" if not forced else "flight model cannot fall"
            self.statustext(SEV_CRITICAL, f"Disarm: {why}")
            return RESULT_FAILED
        self._disarm("Disarming motors")
        return RESULT_ACCEPTED

    def _disarm(self, why: str) -> None:
        if self.armed:
            self.airframe.disarm()
        self._takeoff_alt_m = None
        self._landing = False
        self.statustext(SEV_INFO, why)

    def _cmd_set_mode(self, base_mode: float, custom_mode: float) -> int:
        # MAVSDK sends base_mode 129 (custom + armed) when armed: test the bit, not equality.
        if not int(base_mode) & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self.statustext(SEV_WARNING, "Mode change needs a custom mode")
            return RESULT_UNSUPPORTED
        return self._set_mode(int(custom_mode))

    def _on_set_mode(self, msg: Any) -> None:
        if msg.target_system != self.sysid:
            self._count(f"for sysid {msg.target_system}")
            return
        if not int(msg.base_mode) & MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            result = RESULT_UNSUPPORTED
        else:
            result = self._set_mode(int(msg.custom_mode))
        # ArduPilot acknowledges SET_MODE with a COMMAND_ACK whose command is the message id 11.
        self._ack(MAV.MAVLINK_MSG_ID_SET_MODE, result, (msg.get_srcSystem(),
                                                         msg.get_srcComponent()))

    def _set_mode(self, number: int) -> int:
        if number not in MODE_NAMES:
            self.statustext(SEV_WARNING, f"Flight mode change failed: mode {number} unknown")
            return RESULT_FAILED
        mode = CopterMode(number)
        if mode == self.mode:
            return RESULT_ACCEPTED
        if mode == CopterMode.AUTO and len(self.mission) <= 1:
            self.statustext(SEV_WARNING, "No Mission. Can't set AUTO.")
            return RESULT_FAILED
        if self.failed is not None:
            self.statustext(SEV_CRITICAL, "Mode change refused: vehicle failure")
            return RESULT_FAILED
        self._leave_mode()
        self.mode = mode
        self._enter_mode()
        log.info("%s: mode %s", self.config.name, mode.name)
        return RESULT_ACCEPTED

    def _leave_mode(self) -> None:
        self._rtl_phase = None
        self._auto_running = False
        self._guided_target = None
        stop = getattr(self.airframe, "stop_following", None)
        if stop is not None:
            stop()

    def _enter_mode(self) -> None:
        airborne = self.armed and not self.landed
        if self.mode in HOLD_MODES or self.mode in (CopterMode.BRAKE, CopterMode.GUIDED):
            if airborne and not self._landing:
                self._hold_here()
            elif airborne and self._landing and self.mode != CopterMode.LAND:
                self._landing = False
                self._hold_here()
        elif self.mode == CopterMode.LAND:
            if airborne:
                self._start_landing()
        elif self.mode == CopterMode.RTL:
            if airborne:
                self._rtl_alt_m = max(self.params.si("RTL_ALT"), float(self._pos()[2]))
                self._rtl_phase = "climb"
                self._landing = False
                p = self._pos()
                self._target((p[0], p[1], self._rtl_alt_m))
        elif self.mode == CopterMode.AUTO:
            self._auto_done = False
            self._auto_item_started = False
            self._auto_hold_until = None
            if self.mission_current < 1:
                self.mission_current = 1
            self._auto_running = airborne
            if airborne:
                self._landing = False

    def _hold_here(self) -> None:
        p = self._pos()
        self._target((p[0], p[1], max(p[2], 1.0)))

    def _target(self, xyz: Sequence[float]) -> None:
        self.airframe.set_position_target(tuple(float(v) for v in xyz))

    def _start_landing(self) -> None:
        self._landing = True
        self._takeoff_alt_m = None
        self.airframe.land()

    def _cmd_takeoff(self, alt_above_home_m: float) -> int:
        if self.mode not in (CopterMode.GUIDED, CopterMode.LOITER, CopterMode.POSHOLD):
            self.statustext(SEV_WARNING, f"Takeoff: not supported in {self.mode.name}")
            return RESULT_FAILED
        if not self.armed:
            self.statustext(SEV_WARNING, "Takeoff: Arm motors first")
            return RESULT_FAILED
        if not self.landed:
            # ArduPilot's do_user_takeoff refuses once flying (land_complete is false).
            self.statustext(SEV_WARNING, "Takeoff: already flying")
            return RESULT_FAILED
        alt = float(alt_above_home_m) + float(self.home_enu[2])
        if not math.isfinite(alt) or alt <= self._pos()[2]:
            self.statustext(SEV_WARNING, "Takeoff: altitude must be above home")
            return RESULT_FAILED
        problem = self._fence_problem(np.array([self._pos()[0], self._pos()[1], alt]))
        if problem:
            self.statustext(SEV_WARNING, f"Takeoff: {problem}"[:50])
            return RESULT_FAILED
        self._do_takeoff(alt)
        return RESULT_ACCEPTED

    def _do_takeoff(self, alt_m: float) -> None:
        self._takeoff_alt_m = alt_m
        self._landing = False
        self.airframe.takeoff(alt_m)
        self.statustext(SEV_INFO, f"Takeoff to {alt_m:.1f} m")

    def _cmd_reposition(self, p: tuple, frame: int | None) -> int:
        if frame is None:
            # ArduPilot handles DO_REPOSITION only as COMMAND_INT (GCS_Mavlink.cpp).
            return RESULT_UNSUPPORTED
        change_mode = int(p[1]) & MAV.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
        if self.mode != CopterMode.GUIDED and not change_mode:
            self.statustext(SEV_WARNING, "Reposition: not in GUIDED")
            return RESULT_DENIED
        if not self.armed or self.landed:
            self.statustext(SEV_WARNING, "Reposition: not flying")
            return RESULT_FAILED
        try:
            enu = self._global_to_enu(int(p[4]) * 1e-7, int(p[5]) * 1e-7, float(p[6]), frame)
        except ValueError as exc:
            self.statustext(SEV_WARNING, f"Reposition: {exc}"[:50])
            return RESULT_DENIED
        problem = self._fence_problem(enu)
        if problem:
            self.statustext(SEV_WARNING, f"Reposition: {problem}"[:50])
            return RESULT_DENIED
        if self.mode != CopterMode.GUIDED:
            self._set_mode(CopterMode.GUIDED)
        if float(p[0]) > 0 and math.isfinite(float(p[0])):
            self._cmd_change_speed(1.0, float(p[0]))
        return RESULT_ACCEPTED if self._guided_goto(enu) else RESULT_FAILED

    def _cmd_change_speed(self, speed_type: float, speed_mps: float) -> int:
        if not (math.isfinite(speed_mps) and speed_mps > 0):
            return RESULT_ACCEPTED  # -1: no change
        name = {0: "WPNAV_SPEED", 1: "WPNAV_SPEED", 2: "WPNAV_SPEED_UP", 3: "WPNAV_SPEED_DN"}.get(
            int(speed_type)
        )
        if name is None:
            return RESULT_FAILED
        return RESULT_ACCEPTED if self._set_param_value(name, speed_mps * 100.0) else RESULT_FAILED

    def _cmd_mission_start(self) -> int:
        if self.mode != CopterMode.AUTO:
            self.statustext(SEV_WARNING, "Mission start: not in AUTO")
            return RESULT_FAILED
        if not self.armed:
            self.statustext(SEV_WARNING, "Mission start: Arm motors first")
            return RESULT_FAILED
        self._auto_running = True
        self._auto_done = False
        return RESULT_ACCEPTED

    def _cmd_set_home(self, p: tuple, frame: int | None) -> int:
        if p[0] >= 0.5:
            self.home_enu = self._pos().copy()
        else:
            lat, lon = (p[4] * 1e-7, p[5] * 1e-7) if frame is not None else (p[4], p[5])
            try:
                self.home_enu = self.geo.geodetic_to_enu(lat, lon, float(p[6]))
            except ValueError:
                return RESULT_FAILED
        self._send_home_position()
        return RESULT_ACCEPTED

    def _cmd_message_interval(self, msg_id: int, interval_us: float) -> int:
        name = _MSG_NAMES.get(msg_id)
        if name is None:
            return RESULT_FAILED
        if interval_us < 0:
            self._streams.pop(name, None)
        elif interval_us == 0:
            self._streams[name] = _DEFAULT_INTERVAL_S.get(name, 1.0)
        else:
            self._streams[name] = max(interval_us * 1e-6, 1.0 / _MAX_STREAM_HZ)
        self._next_due[name] = self.sim_time_s
        return RESULT_ACCEPTED

    def _on_request_data_stream(self, msg: Any) -> None:
        groups = list(STREAM_GROUPS) if msg.req_stream_id == 0 else [msg.req_stream_id]
        for g in groups:
            for name in STREAM_GROUPS.get(g, ()):
                if not msg.start_stop or msg.req_message_rate <= 0:
                    self._streams.pop(name, None)
                else:
                    self._streams[name] = 1.0 / min(float(msg.req_message_rate), _MAX_STREAM_HZ)
                    self._next_due[name] = self.sim_time_s

    # ----- GUIDED targets
    def _on_set_position_target_local_ned(self, msg: Any) -> None:
        if self.mode != CopterMode.GUIDED:
            self._count("position target outside GUIDED")
            return
        mask = int(msg.type_mask)
        frame = int(msg.coordinate_frame)
        pos_ned = np.array([msg.x, msg.y, msg.z], dtype=float)
        vel_ned = np.array([msg.vx, msg.vy, msg.vz], dtype=float)
        p = self._pos()
        if frame == MAV.MAV_FRAME_LOCAL_NED:
            pos_enu = ned_to_enu(pos_ned) if not mask & _POS_IGNORE else None
        elif frame == MAV.MAV_FRAME_LOCAL_OFFSET_NED:
            pos_enu = p + ned_to_enu(pos_ned) if not mask & _POS_IGNORE else None
        elif frame in (MAV.MAV_FRAME_BODY_NED, MAV.MAV_FRAME_BODY_OFFSET_NED):
            yaw = float(self.state.attitude_rad[2])  # yaw from north, clockwise (NED)
            n = pos_ned[0] * math.cos(yaw) - pos_ned[1] * math.sin(yaw)
            e = pos_ned[0] * math.sin(yaw) + pos_ned[1] * math.cos(yaw)
            off = ned_to_enu(np.array([n, e, pos_ned[2]]))
            if frame == MAV.MAV_FRAME_BODY_NED:  # ArduPilot: z of BODY_NED is absolute
                off[2] = -pos_ned[2] - p[2]
            pos_enu = p + off if not mask & _POS_IGNORE else None
            vn = vel_ned[0] * math.cos(yaw) - vel_ned[1] * math.sin(yaw)
            ve = vel_ned[0] * math.sin(yaw) + vel_ned[1] * math.cos(yaw)
            vel_ned = np.array([vn, ve, vel_ned[2]])
        else:
            self.statustext(SEV_WARNING, f"Guided: frame {frame} not supported")
            return
        self._guided_from_mask(mask, pos_enu, vel_ned)

    def _on_set_position_target_global_int(self, msg: Any) -> None:
        if self.mode != CopterMode.GUIDED:
            self._count("position target outside GUIDED")
            return
        mask = int(msg.type_mask)
        pos_enu = None
        if not mask & _POS_IGNORE:
            try:
                pos_enu = self._global_to_enu(
                    msg.lat_int * 1e-7, msg.lon_int * 1e-7, float(msg.alt),
                    int(msg.coordinate_frame),
                )
            except ValueError as exc:
                self.statustext(SEV_WARNING, f"Guided: {exc}"[:50])
                return
        self._guided_from_mask(mask, pos_enu, np.array([msg.vx, msg.vy, msg.vz], dtype=float))

    def _guided_from_mask(self, mask: int, pos_enu: np.ndarray | None,
                          vel_ned: np.ndarray) -> None:
        """ArduPilot's reading of type_mask (GCS_Mavlink.cpp handle_set_position_target_*)."""
        pos_ok = pos_enu is not None
        vel_ok = not (mask & _VEL_IGNORE)
        acc_ok = not (mask & _ACC_IGNORE)
        if pos_ok:
            # position (with or without velocity/acceleration feed-forward, which the flight
            # model's position controller generates itself): fly to the position.
            self._guided_goto(pos_enu)
        elif vel_ok:
            if not np.all(np.isfinite(vel_ned)):
                self.statustext(SEV_WARNING, "Guided: velocity must be finite")
                return
            if self.armed and not self.landed:
                self.airframe.set_velocity_target(tuple(ned_to_enu(vel_ned)))
        elif acc_ok:
            self._count("acceleration-only target (unsupported by the flight model)")
            self.statustext(SEV_WARNING, "Guided: acceleration targets not supported")
        else:
            # Nothing usable: ArduPilot re-initialises GUIDED, i.e. stops and holds.
            if self.armed and not self.landed:
                self._hold_here()

    def _guided_goto(self, enu: np.ndarray) -> bool:
        enu = np.asarray(enu, dtype=float)
        if not np.all(np.isfinite(enu)):
            self.statustext(SEV_WARNING, "Guided: target must be finite")
            return False
        problem = self._fence_problem(enu)
        if problem:
            self._count("target outside the fence")
            self.statustext(SEV_WARNING, f"Guided: {problem}"[:50])
            return False
        if not self.armed or self.landed:
            self._count("position target while landed")
            return False
        try:
            self._target(enu)
        except (ValueError, RuntimeError) as exc:  # out of the venue ("error"), or landed
            self.statustext(SEV_WARNING, f"Guided: {exc}"[:50])
            return False
        self._guided_target = enu
        self._takeoff_alt_m = None
        return True

    def _global_to_enu(self, lat: float, lon: float, alt: float, frame: int) -> np.ndarray:
        if frame in GLOBAL_FRAMES:
            amsl = alt
        elif frame in RELATIVE_FRAMES:
            amsl = self._home_amsl_m() + alt
        elif frame in TERRAIN_FRAMES:
            amsl = self.geo.alt_m + alt  # the venue's ground is flat at home's altitude
        else:
            raise ValueError(f"frame {frame} not supported")
        if not (math.isfinite(lat) and math.isfinite(lon) and math.isfinite(amsl)):
            raise ValueError("position must be finite")
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise ValueError("invalid latitude/longitude")
        return np.asarray(self.geo.geodetic_to_enu(lat, lon, amsl), dtype=float)

    # ----- parameters
    def _on_param_request_list(self, msg: Any) -> None:
        self._param_queue = list(range(len(self.params.specs)))  # a repeat restarts, not adds

    def _on_param_request_read(self, msg: Any) -> None:
        if msg.param_index >= 0:
            idx = int(msg.param_index)
            if idx >= len(self.params.specs):
                return
        else:
            name = _param_name(msg.param_id)
            if name not in self.params.index:
                self._count(f"unknown parameter {name}")
                return
            idx = self.params.index[name]
        self._send_param(idx)

    def _on_param_set(self, msg: Any) -> None:
        name = _param_name(msg.param_id)
        if name not in self.params.index:
            self._count(f"unknown parameter {name}")
            self.statustext(SEV_WARNING, f"Param {name} not found"[:50])
            return
        self._set_param_value(name, float(msg.param_value))
        self._send_param(self.params.index[name])

    def _set_param_value(self, name: str, value: float) -> bool:
        idx = self.params.index[name]
        spec = self.params.specs[idx]
        if spec.read_only:
            self.statustext(SEV_WARNING, f"Param {name} is read-only")
            return False
        if not (math.isfinite(value) and spec.minimum <= value <= spec.maximum):
            self.statustext(
                SEV_WARNING, f"{name} {value:g} outside [{spec.minimum:g}, {spec.maximum:g}]"[:50]
            )
            return False
        if spec.ptype != 9:
            value = float(int(round(value)))
        problem = self._apply_param(spec, value)
        if problem:
            self.statustext(SEV_WARNING, f"{name}: {problem}"[:50])
            return False
        self.params.values[idx] = value
        return True

    def _send_param(self, idx: int) -> None:
        spec = self.params.specs[idx]
        self._send(
            "param_value",
            spec.name.encode("ascii"),
            float(self.params.values[idx]),
            spec.ptype,
            len(self.params.specs),
            idx,
        )

    def _on_timesync(self, msg: Any) -> None:
        # A request (tc1 == 0) is answered with this vehicle's clock, simulation time in ns,
        # and the request's ts1 echoed (common.xml TIMESYNC; ArduPilot answers the same way).
        if int(msg.tc1) == 0:
            self._send("timesync", int(self.sim_time_s * 1e9), int(msg.ts1))

    # ----- FTP: not implemented, answered with a NAK so that clients fall back at once
    def _on_file_transfer_protocol(self, msg: Any) -> None:
        payload = bytes(msg.payload)
        seq = int.from_bytes(payload[0:2], "little")
        session, opcode = payload[2], payload[3]
        # MAVLink FTP (mavlink.io/en/services/ftp.html): a NAK (opcode 129) whose one data byte
        # is the error: 10 FileNotFound for the open/list requests (MAVProxy's parameter
        # download then falls back to PARAM_REQUEST_LIST at once), 7 UnknownCommand otherwise.
        error = 10 if opcode in (4, 6, 11, 14) else 7
        out = bytearray(251)
        out[0:2] = ((seq + 1) & 0xFFFF).to_bytes(2, "little")
        out[2] = session
        out[3] = 129  # NAK
        out[4] = 1  # size of the data: one error byte
        out[5] = opcode  # req_opcode
        out[12] = error
        self._count("FTP request (NAK sent)")
        self._send("file_transfer_protocol", 0, msg.get_srcSystem(), msg.get_srcComponent(),
                   list(out))

    # ----- missions
    def _on_mission_count(self, msg: Any) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if mtype == MAV.MAV_MISSION_TYPE_FENCE:
            self.statustext(SEV_WARNING, "Fence upload refused: the venue is the fence")
            self._send("mission_ack", src[0], src[1], MAV.MAV_MISSION_DENIED, mtype)
            return
        if mtype == MAV.MAV_MISSION_TYPE_RALLY and msg.count > 0:
            self._send("mission_ack", src[0], src[1], MAV.MAV_MISSION_UNSUPPORTED, mtype)
            return
        if mtype != MAV.MAV_MISSION_TYPE_MISSION or msg.count == 0:
            if mtype == MAV.MAV_MISSION_TYPE_MISSION:
                self._clear_mission()
            self._send("mission_ack", src[0], src[1], MAV.MAV_MISSION_ACCEPTED, mtype)
            return
        if msg.count > 10_000:
            self._send("mission_ack", src[0], src[1], MAV.MAV_MISSION_NO_SPACE, mtype)
            return
        self._upload = {"count": int(msg.count), "next": 0, "items": [], "src": src,
                        "wall": self._wall(), "tries": 0}
        self._request_item()

    def _request_item(self) -> None:
        up = self._upload
        assert up is not None
        self._send("mission_request_int", up["src"][0], up["src"][1], up["next"], 0)
        up["wall"] = self._wall()

    def _on_mission_item_int(self, msg: Any) -> None:
        self._mission_item(msg)

    def _on_mission_item(self, msg: Any) -> None:
        self._mission_item(msg)

    def _mission_item(self, msg: Any) -> None:
        up = self._upload
        if up is None or int(getattr(msg, "mission_type", 0)) != 0:
            self._count("mission item without an upload")
            return
        if msg.seq != up["next"]:
            self._request_item()  # out of order: ask again for the one we need
            return
        item = MissionItem.from_msg(msg)
        supported = {int(c) for c in (Cmd.NAV_WAYPOINT, Cmd.NAV_TAKEOFF, Cmd.NAV_LAND,
                                      Cmd.NAV_RETURN_TO_LAUNCH, Cmd.NAV_LOITER_TIME,
                                      Cmd.NAV_LOITER_UNLIM, Cmd.DO_CHANGE_SPEED)}
        if up["next"] > 0 and item.is_nav and item.frame not in (
            GLOBAL_FRAMES | RELATIVE_FRAMES | TERRAIN_FRAMES
        ):
            self._send("mission_ack", up["src"][0], up["src"][1],
                       MAV.MAV_MISSION_UNSUPPORTED_FRAME, 0)
            self._upload = None
            return
        if up["next"] > 0 and item.command not in supported:
            self.statustext(SEV_WARNING, f"Mission: command {item.command} will be skipped")
        up["items"].append(item)
        up["next"] += 1
        up["tries"] = 0
        if up["next"] < up["count"]:
            self._request_item()
            return
        items = up["items"]
        items[0] = self._home_item()  # ArduPilot keeps home at index 0, whatever was uploaded
        self.mission = items
        self.mission_current = 1 if len(items) > 1 else 0
        self._auto_done = False
        self._send("mission_ack", up["src"][0], up["src"][1], MAV.MAV_MISSION_ACCEPTED, 0)
        self.statustext(SEV_INFO, f"Mission: {len(items) - 1} items received")
        self._upload = None

    def load_mission(self, items: Sequence[MissionItem]) -> None:
        """Install a mission as if it had been uploaded (item 0 becomes home)."""
        items = [dataclasses.replace(it, seq=i) for i, it in enumerate(items)]
        if not items:
            self._clear_mission()
            return
        items[0] = self._home_item()
        self.mission = items
        self.mission_current = 1 if len(items) > 1 else 0
        self._auto_done = False

    def _home_item(self) -> MissionItem:
        lat, lon, alt = self.geo.enu_to_geodetic(self.home_enu)
        return MissionItem(0, 0, int(Cmd.NAV_WAYPOINT), 0, 0, 0, 0, float(lat), float(lon),
                           float(alt))

    def _clear_mission(self) -> None:
        self.mission = []
        self.mission_current = 0
        self._auto_running = False

    def _on_mission_clear_all(self, msg: Any) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        result = MAV.MAV_MISSION_ACCEPTED
        if mtype in (0, 255):
            self._clear_mission()
        elif mtype == MAV.MAV_MISSION_TYPE_FENCE:
            result = MAV.MAV_MISSION_DENIED
        self._send("mission_ack", msg.get_srcSystem(), msg.get_srcComponent(), result, mtype)

    def _on_mission_request_list(self, msg: Any) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        count = len(self._items_of(mtype))
        self._send("mission_count", msg.get_srcSystem(), msg.get_srcComponent(), count, mtype)

    def _items_of(self, mtype: int) -> list[MissionItem]:
        if mtype == MAV.MAV_MISSION_TYPE_MISSION:
            return self.mission if self.mission else [self._home_item()]
        if mtype == MAV.MAV_MISSION_TYPE_FENCE:
            if not self._fence_on() or not int(self.params.get("FENCE_TYPE")) & 4:
                return []
            w, h = self.config.venue_width_m, self.config.venue_height_m
            corners = np.array([[0, 0, 0], [w, 0, 0], [w, h, 0], [0, h, 0]], dtype=float)
            geo = self.geo.enu_to_geodetic(corners)
            return fence_items([(float(g[0]), float(g[1])) for g in geo])
        return []

    def _on_mission_request_int(self, msg: Any) -> None:
        self._send_item(msg, as_int=True)

    def _on_mission_request(self, msg: Any) -> None:
        self._send_item(msg, as_int=False)

    def _send_item(self, msg: Any, as_int: bool) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        items = self._items_of(mtype)
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if not 0 <= msg.seq < len(items):
            self._send("mission_ack", src[0], src[1], MAV.MAV_MISSION_INVALID_SEQUENCE, mtype)
            return
        it = items[msg.seq]
        current = 1 if (mtype == 0 and it.seq == self.mission_current) else 0
        frame = it.frame
        if as_int:
            if frame in (0, 3, 10):  # the _INT twin of a float frame
                frame = {0: 5, 3: 6, 10: 11}[frame] if it.command < 5000 else frame
            self._send("mission_item_int", src[0], src[1], msg.seq, frame, it.command, current,
                       it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                       int(round(it.lat_deg * 1e7)), int(round(it.lon_deg * 1e7)), it.z, mtype)
        else:
            frame = {5: 0, 6: 3, 11: 10}.get(frame, frame)
            self._send("mission_item", src[0], src[1], msg.seq, frame, it.command, current,
                       it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                       it.lat_deg, it.lon_deg, it.z, mtype)

    def _on_mission_ack(self, msg: Any) -> None:
        pass  # the end of a download

    def _on_mission_set_current(self, msg: Any) -> None:
        if 0 <= msg.seq < max(len(self.mission), 1):
            self.mission_current = max(int(msg.seq), 1) if len(self.mission) > 1 else 0
            self._auto_item_started = False
            self._auto_hold_until = None
            self._auto_done = False
        self._send_mission_current()

    # ------------------------------------------------------------------ autopilot, every step
    def control(self, sim_time_s: float) -> None:
        """Run the autopilot logic before the airframe advances to the next step."""
        self.sim_time_s = float(sim_time_s)
        if self.failed is not None:
            return
        self._upload_timeouts()
        p = self._pos()
        if self.armed and self._takeoff_alt_m is not None and not self._landing:
            if p[2] >= self._takeoff_alt_m - _TAKEOFF_DONE_M:
                self._takeoff_alt_m = None
        if self.landed and self._landing:
            # Touchdown: the flight model stops the motors, as ArduPilot disarms after landing.
            self._landing = False
            self._disarm("Land complete: disarmed")
            if self.mode == CopterMode.AUTO:
                self._mission_finished()
            return
        self._auto_disarm()
        self._fence_check(p)
        if self.mode == CopterMode.RTL:
            self._rtl_step(p)
        elif self.mode == CopterMode.AUTO and self._auto_running:
            self._auto_step(p)

    def _auto_disarm(self) -> None:
        delay = self.params.get("DISARM_DELAY")
        if not (self.armed and self.landed and delay > 0) or self._takeoff_alt_m is not None:
            self._armed_sim_s = self.sim_time_s
            self._armed_wall_s = self._wall()
            return
        if (self.mode == CopterMode.AUTO and self._auto_running):
            return
        if (self.sim_time_s - self._armed_sim_s >= delay
                and self._wall() - self._armed_wall_s >= min(delay, _MIN_WALL_DISARM_S)):
            self._disarm("Auto disarmed: no take-off")

    def _fence_check(self, p: np.ndarray) -> None:
        if not self._fence_on() or not self.armed or self.landed:
            if self.fence_breached and not self._fence_on():
                self.fence_breached = False
            return
        margin = self.params.get("FENCE_MARGIN")
        w, h = self.config.venue_width_m, self.config.venue_height_m
        ftype = int(self.params.get("FENCE_TYPE"))
        outside = (
            (ftype & 4 and not (-margin <= p[0] <= w + margin and -margin <= p[1] <= h + margin))
            or (ftype & 1 and p[2] > self.params.get("FENCE_ALT_MAX") + margin)
        )
        if outside and not self.fence_breached:
            self.fence_breached = True
            self.fence_breach_count += 1
            self._fence_breach_time_ms = self.time_boot_ms
            self.statustext(SEV_CRITICAL, "Fence Breach")
            if int(self.params.get("FENCE_ACTION")) != 0 and self.mode not in (
                CopterMode.RTL, CopterMode.LAND
            ):
                if self._set_mode(CopterMode.RTL) != RESULT_ACCEPTED:
                    self._set_mode(CopterMode.LAND)
        elif not outside and self.fence_breached:
            self.fence_breached = False

    def _rtl_step(self, p: np.ndarray) -> None:
        if self._rtl_phase is None or self.landed:
            return
        home = self.home_enu
        if self._rtl_phase == "climb" and p[2] >= self._rtl_alt_m - 1.0:
            self._rtl_phase = "return"
            self._target((home[0], home[1], self._rtl_alt_m))
        elif self._rtl_phase == "return":
            if math.hypot(p[0] - home[0], p[1] - home[1]) <= self.params.si("WPNAV_RADIUS"):
                self._rtl_phase = "land"
                self._start_landing()

    # ----- AUTO
    def _auto_step(self, p: np.ndarray) -> None:
        if self._auto_done or self.mission_current >= len(self.mission):
            if not self._auto_done:
                self._mission_finished()
            return
        item = self.mission[self.mission_current]
        if not self._auto_item_started:
            self._auto_item_started = True
            self._auto_hold_until = None
            self._send_mission_current()
            if not self._start_item(item, p):
                self._next_item(reached=False)
            return
        if self._item_done(item, p):
            self._next_item(reached=item.is_nav)

    def _item_enu(self, item: MissionItem, p: np.ndarray) -> np.ndarray:
        if item.has_position():
            enu = self._global_to_enu(item.lat_deg, item.lon_deg, item.z, item.frame)
        else:
            enu = p.copy()
            if item.frame in RELATIVE_FRAMES:
                enu[2] = self._home_amsl_m() + item.z - self.geo.alt_m
            elif item.frame in GLOBAL_FRAMES:
                enu[2] = item.z - self.geo.alt_m
            else:
                enu[2] = item.z
        if item.z == 0.0 and item.command != Cmd.NAV_LAND:
            enu[2] = p[2]  # ArduPilot: altitude 0 keeps the current altitude
        return enu

    def _start_item(self, item: MissionItem, p: np.ndarray) -> bool:
        """Begin an item; False when it completes at once (DO_* commands, skipped ones)."""
        cmd = item.command
        if cmd == Cmd.NAV_TAKEOFF:
            alt = float(self.home_enu[2] + item.z) if item.frame in RELATIVE_FRAMES or \
                item.frame in TERRAIN_FRAMES else float(item.z - self.geo.alt_m)
            if self.landed:
                if not self.armed:
                    self.statustext(SEV_WARNING, "Auto: takeoff needs armed motors")
                    self._auto_running = False
                    self._auto_item_started = False
                    return True
                self._do_takeoff(alt)
            else:
                self._target((p[0], p[1], max(alt, p[2])))
                self._takeoff_alt_m = max(alt, p[2])
            return True
        if self.landed:
            self.statustext(SEV_WARNING, "Auto: Missing Takeoff Cmd")
            self._auto_running = False
            self._auto_item_started = False
            return True
        if cmd in (Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_TIME, Cmd.NAV_LOITER_UNLIM):
            self._target(self._item_enu(item, p))
            return True
        if cmd == Cmd.NAV_LAND:
            if item.has_position():
                enu = self._item_enu(item, p)
                self._target((enu[0], enu[1], p[2]))
                self._land_at = (enu[0], enu[1])
            else:
                self._land_at = None
                self._start_landing()
            return True
        if cmd == Cmd.NAV_RETURN_TO_LAUNCH:
            self._rtl_alt_m = max(self.params.si("RTL_ALT"), float(p[2]))
            self._rtl_phase = "climb"
            self._target((p[0], p[1], self._rtl_alt_m))
            return True
        if cmd == Cmd.DO_CHANGE_SPEED:
            self._cmd_change_speed(item.param1, item.param2)
            return False
        self.statustext(SEV_WARNING, f"Auto: skipping command {cmd}")
        return False

    def _item_done(self, item: MissionItem, p: np.ndarray) -> bool:
        cmd = item.command
        if cmd == Cmd.NAV_TAKEOFF:
            return self._takeoff_alt_m is None and not self.landed
        if cmd in (Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_TIME):
            if self._auto_hold_until is None:
                target = self._item_enu(item, p)
                if float(np.linalg.norm(target - p)) > self.params.si("WPNAV_RADIUS"):
                    return False
                hold = max(float(item.param1), 0.0)
                self._auto_hold_until = self.sim_time_s + hold
                self._send("mission_item_reached", item.seq)
            return self.sim_time_s >= self._auto_hold_until
        if cmd == Cmd.NAV_LOITER_UNLIM:
            return False
        if cmd == Cmd.NAV_LAND:
            land_at = getattr(self, "_land_at", None)
            if land_at is not None and not self._landing:
                if math.hypot(p[0] - land_at[0], p[1] - land_at[1]) <= self.params.si(
                    "WPNAV_RADIUS"
                ):
                    self._start_landing()
            return False  # completion is the landing (control() disarms and finishes)
        if cmd == Cmd.NAV_RETURN_TO_LAUNCH:
            self._rtl_step(p)
            return False
        return True

    def _next_item(self, reached: bool) -> None:
        if reached and self._auto_hold_until is None:
            self._send("mission_item_reached", self.mission[self.mission_current].seq)
        self.mission_current += 1
        self._auto_item_started = False
        self._auto_hold_until = None
        if self.mission_current >= len(self.mission):
            self._mission_finished()

    def _mission_finished(self) -> None:
        if self._auto_done:
            return
        self._auto_done = True
        self._auto_running = False
        self.mission_current = max(len(self.mission) - 1, 0)
        self.statustext(SEV_INFO, "Mission complete")
        if self.armed and not self.landed and not self._landing:
            self._hold_here()  # ArduPilot loiters at the end of a mission
        self._send_mission_current()

    def _upload_timeouts(self) -> None:
        up = self._upload
        if up is None or self._wall() - up["wall"] < _UPLOAD_TIMEOUT_S:
            return
        up["tries"] += 1
        if up["tries"] > _UPLOAD_RETRIES:
            self._send("mission_ack", up["src"][0], up["src"][1],
                       MAV.MAV_MISSION_OPERATION_CANCELLED, 0)
            self.statustext(SEV_WARNING, "Mission upload timed out")
            self._upload = None
        else:
            self._request_item()

    def fail(self, reason: str) -> None:
        """Mark the vehicle failed: it stops flying, says so and keeps answering."""
        if self.failed is None:
            self.failed = reason
            log.error("%s (sysid %d) FAILED: %s", self.config.name, self.sysid, reason)
            self.statustext(SEV_CRITICAL, f"Vehicle failure: {reason}"[:50])

    # ------------------------------------------------------------------ telemetry, every step
    def telemetry(self, sim_time_s: float) -> None:
        """Queue the heartbeat and every stream that is due at ``sim_time_s``."""
        self.sim_time_s = float(sim_time_s)
        self._tick_cache = None
        if self.sim_time_s >= self._next_heartbeat_s:
            self._send_heartbeat()
            self._next_heartbeat_s += 1.0
            if self._next_heartbeat_s <= self.sim_time_s:
                self._next_heartbeat_s = self.sim_time_s + 1.0
        for name, interval in self._streams.items():
            due = self._next_due.get(name, self.sim_time_s)
            if self.sim_time_s + 1e-9 >= due:
                self._send_named_message(name)
                nxt = due + interval
                self._next_due[name] = nxt if nxt > self.sim_time_s else self.sim_time_s + interval
        for _ in range(min(_PARAMS_PER_STEP, len(self._param_queue))):
            self._send_param(self._param_queue.pop(0))

    def _tick_state(self) -> Any:
        """The airframe's state, built once per telemetry tick (it reads ~20 JSBSim values)."""
        cached = getattr(self, "_tick_cache", None)
        if cached is None or cached[0] != self.sim_time_s:
            cached = (self.sim_time_s, self.airframe.state)
            self._tick_cache = cached
        return cached[1]

    def publish_named_values(self, values: dict[str, float]) -> None:
        """Send NAMED_VALUE_FLOATs now (the radio emulation's once-a-second metrics)."""
        for name, value in values.items():
            self.named_values[name] = float(value)
            self._send("named_value_float", self.time_boot_ms, name.encode("ascii")[:10],
                       float(value))

    def _update_rates(self) -> None:
        att = np.asarray(self._tick_state().attitude_rad, dtype=float)
        t = self.sim_time_s
        if self._last_att is not None and t > self._last_att[0]:
            d = att - self._last_att[1]
            d = (d + math.pi) % (2 * math.pi) - math.pi
            self._rates = d / (t - self._last_att[0])
        self._last_att = (t, att)

    def _send_named_message(self, name: str) -> None:
        sender = getattr(self, f"_send_{name.lower()}", None)
        if sender is not None:
            sender()

    def _send_one_shot(self, msg_id: int) -> bool:
        name = _MSG_NAMES.get(msg_id)
        if name is None:
            return False
        self._send_named_message(name)
        return True

    def _landed_state(self) -> int:
        if self.landed:
            return MAV.MAV_LANDED_STATE_ON_GROUND
        if self._landing:
            return MAV.MAV_LANDED_STATE_LANDING
        if self._takeoff_alt_m is not None:
            return MAV.MAV_LANDED_STATE_TAKEOFF
        return MAV.MAV_LANDED_STATE_IN_AIR

    def _send_heartbeat(self) -> None:
        base = MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV.MAV_MODE_FLAG_STABILIZE_ENABLED
        base |= MAV.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if self.mode in GUIDED_LIKE_MODES:
            base |= MAV.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.armed:
            base |= MAV.MAV_MODE_FLAG_SAFETY_ARMED
        if self.failed is not None:
            status = MAV.MAV_STATE_CRITICAL
        else:
            status = MAV.MAV_STATE_STANDBY if self.landed else MAV.MAV_STATE_ACTIVE
        self._send("heartbeat", MAV.MAV_TYPE_QUADROTOR, MAV.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                   int(self.mode), status, 3)

    def _send_sys_status(self) -> None:
        present = _SENSORS | _PREARM_BIT
        enabled = _SENSORS
        health = _SENSORS if self.failed is None else 0
        if not self.armed and self.failed is None:
            enabled |= _PREARM_BIT
            health |= _PREARM_BIT  # pre-arm checks pass
        if self._fence_on():
            present |= _FENCE_BIT
            enabled |= _FENCE_BIT
        if not self.fence_breached:
            health |= _FENCE_BIT
        # No battery model: voltage UINT16_MAX, current -1 and remaining -1 mean "unknown".
        self._send("sys_status", present, enabled, health, 0, 65535, -1, -1, 0, 0, 0, 0, 0, 0)

    def _geo_now(self) -> tuple[float, float, float]:
        """Latitude, longitude (deg) and altitude (m) now, computed once per tick.

        The flight model's own geodetic position (JSBSim integrates in WGS-84, and its venue
        position is derived from it with the same ellipsoid) is used when the state carries
        one; otherwise the venue position is converted with pymap3d (0.3 ms a call).
        """
        cached = getattr(self, "_geo_cache", None)
        if cached is not None and cached[0] == self.sim_time_s:
            return cached[1]
        geodetic = getattr(self._tick_state(), "geodetic", None)
        if geodetic is not None:
            value = (float(geodetic[0]), float(geodetic[1]), float(geodetic[2]))
        else:
            lat, lon, alt = self.geo.enu_to_geodetic(self._pos())
            value = (float(lat), float(lon), float(alt))
        self._geo_cache = (self.sim_time_s, value)
        return value

    def _vel_ned(self) -> np.ndarray:
        return enu_to_ned(np.asarray(self._tick_state().velocity_mps, dtype=float))

    def _heading_deg(self) -> float:
        return math.degrees(float(self._tick_state().attitude_rad[2])) % 360.0

    def _send_global_position_int(self) -> None:
        lat, lon, alt = self._geo_now()
        v = self._vel_ned()
        rel = self._pos()[2] - self.home_enu[2]
        self._send("global_position_int", self.time_boot_ms, int(round(lat * 1e7)),
                   int(round(lon * 1e7)), int(round(alt * 1000)), int(round(rel * 1000)),
                   _i16(v[0] * 100), _i16(v[1] * 100), _i16(v[2] * 100),
                   int(round(self._heading_deg() * 100)) % 36000)

    def _send_gps_raw_int(self) -> None:
        lat, lon, alt = self._geo_now()
        v = self._vel_ned()
        speed = math.hypot(v[0], v[1])
        cog = (math.degrees(math.atan2(v[1], v[0])) % 360.0) if speed > 0.2 else 0.0
        # 3D fix, 10 satellites, HDOP/VDOP 1.21/2.0 (ArduPilot SITL's simulated GPS figures)
        self._send("gps_raw_int", int(self.sim_time_s * 1e6), 3, int(round(lat * 1e7)),
                   int(round(lon * 1e7)), int(round(alt * 1000)), 121, 200,
                   int(round(speed * 100)), int(round(cog * 100)) % 36000, 10)

    def _send_local_position_ned(self) -> None:
        ned = enu_to_ned(self._pos())
        v = self._vel_ned()
        self._send("local_position_ned", self.time_boot_ms, float(ned[0]), float(ned[1]),
                   float(ned[2]), float(v[0]), float(v[1]), float(v[2]))

    def _send_attitude(self) -> None:
        roll, pitch, yaw = (float(a) for a in self._tick_state().attitude_rad)
        yaw = (yaw + math.pi) % (2 * math.pi) - math.pi
        rates = getattr(self._tick_state(), "angular_rate_rps", None)
        if rates is None:
            self._update_rates()  # finite differences between two ATTITUDE messages
        r = self._rates if rates is None else rates
        self._send("attitude", self.time_boot_ms, roll, pitch, yaw, float(r[0]), float(r[1]),
                   float(r[2]))

    def _send_vfr_hud(self) -> None:
        v = self._vel_ned()
        speed = float(math.hypot(v[0], v[1]))
        _, _, alt = self._geo_now()
        throttle = getattr(self._tick_state(), "throttle", None)
        thr = int(round(100 * float(throttle))) if throttle is not None else 0
        # No wind model in the airspeed: airspeed is the ground speed.
        self._send("vfr_hud", speed, speed, int(self._heading_deg()) % 360, thr, alt, -float(v[2]))

    def _send_extended_sys_state(self) -> None:
        self._send("extended_sys_state", MAV.MAV_VTOL_STATE_UNDEFINED, self._landed_state())

    def _send_system_time(self) -> None:
        unix_us = int((self._unix_at_zero_s + self.sim_time_s) * 1e6)
        self._send("system_time", unix_us, self.time_boot_ms)

    def _send_home_position(self) -> None:
        lat, lon, alt = (float(v) for v in self.geo.enu_to_geodetic(self.home_enu))
        ned = enu_to_ned(self.home_enu)
        self._send("home_position", int(round(lat * 1e7)), int(round(lon * 1e7)),
                   int(round(alt * 1000)), float(ned[0]), float(ned[1]), float(ned[2]),
                   [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(self.sim_time_s * 1e6))

    def _send_gps_global_origin(self) -> None:
        self._send("gps_global_origin", int(round(self.geo.lat_deg * 1e7)),
                   int(round(self.geo.lon_deg * 1e7)), int(round(self.geo.alt_m * 1000)),
                   int(self.sim_time_s * 1e6))

    def _send_autopilot_version(self) -> None:
        caps = (
            MAV.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
            | MAV.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | MAV.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | MAV.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | MAV.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
            | MAV.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
            | MAV.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
            | MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        )
        major, minor, patch = COPTER_VERSION
        # flight_sw_version: major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE
        sw = (major << 24) | (minor << 16) | (patch << 8) | MAV.FIRMWARE_VERSION_TYPE_OFFICIAL
        self._send("autopilot_version", caps, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
                   self.sysid)

    def _send_mission_current(self) -> None:
        n = len(self.mission)
        if n <= 1:
            state = MAV.MISSION_STATE_NO_MISSION
        elif self._auto_done:
            state = MAV.MISSION_STATE_COMPLETE
        elif self.mode == CopterMode.AUTO and self._auto_running:
            state = MAV.MISSION_STATE_ACTIVE
        else:
            state = MAV.MISSION_STATE_NOT_STARTED
        self._send("mission_current", self.mission_current, max(n - 1, 0), state)

    def _send_fence_status(self) -> None:
        if not self._fence_on():
            return
        self._send("fence_status", 1 if self.fence_breached else 0, self.fence_breach_count,
                   MAV.FENCE_BREACH_BOUNDARY if self.fence_breached else 0,
                   self._fence_breach_time_ms)


#: Messages that streams and one-shots can name, by MAVLink id.
_MSG_NAMES: dict[int, str] = {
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


def _param_name(raw: Any) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\x00", 1)[0].strip()


def _i16(value: float) -> int:
    return int(max(-32768, min(32767, round(value))))


def _finite_or_nan_key(value: float) -> float | str:
    v = float(value)
    return v if math.isfinite(v) else "nan"
