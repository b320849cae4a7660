"""ArduPilot Copter facts the SITL reproduces, in one place, each with its source.

Sources (ArduPilot master, 4.5/4.6 era):

* ``ArduCopter/mode.h``: the ``Mode::Number`` enumeration (flight mode numbers).
* ``ArduCopter/GCS_Mavlink.cpp``: heartbeat base_mode, the stream groups (``STREAM_*`` message
  lists), command handling.
* ``libraries/AC_WPNav/AC_WPNav.cpp``: ``WPNAV_SPEED`` 1000 cm/s, ``WPNAV_SPEED_UP`` 250,
  ``WPNAV_SPEED_DN`` 150, ``WPNAV_ACCEL`` 250 cm/s/s, ``WPNAV_RADIUS`` 200 cm.
* ``ArduCopter/Parameters.cpp``: ``ANGLE_MAX`` 3000 cdeg, ``LAND_SPEED`` 50 cm/s, ``RTL_ALT``
  1500 cm, ``DISARM_DELAY`` 10 s, ``GUID_TIMEOUT`` 3 s.
* ``libraries/AC_Fence/AC_Fence.cpp``: ``FENCE_ENABLE``, ``FENCE_TYPE`` bits (1 max altitude,
  2 circle, 4 polygon), ``FENCE_ALT_MAX`` 100 m, ``FENCE_ACTION`` 1 (RTL or land),
  ``FENCE_MARGIN`` 2 m.
* MAVLink common.xml: MAV_CMD numbers, MAV_RESULT, type_mask bits.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

__all__ = [
    "CopterMode",
    "MODE_NAMES",
    "ARMABLE_MODES",
    "GUIDED_LIKE_MODES",
    "HOLD_MODES",
    "Cmd",
    "ParamSpec",
    "PARAM_SPECS",
    "STREAM_GROUPS",
    "TYPE_MASK_POSITION_ONLY",
    "TYPE_MASK_MAVSDK_OFFBOARD",
    "FORCE_ARM_MAGIC",
    "COPTER_VERSION",
]


class CopterMode(IntEnum):
    """Copter flight mode numbers (``ArduCopter/mode.h``, ``enum class Number``)."""

    STABILIZE = 0
    ACRO = 1
    ALT_HOLD = 2
    AUTO = 3
    GUIDED = 4
    LOITER = 5
    RTL = 6
    CIRCLE = 7
    LAND = 9
    DRIFT = 11
    SPORT = 13
    POSHOLD = 16
    BRAKE = 17
    SMART_RTL = 21


#: Modes this SITL flies; others are refused like an unknown mode.
MODE_NAMES: dict[int, str] = {
    int(m): m.name
    for m in (
        CopterMode.STABILIZE,
        CopterMode.ALT_HOLD,
        CopterMode.AUTO,
        CopterMode.GUIDED,
        CopterMode.LOITER,
        CopterMode.RTL,
        CopterMode.LAND,
        CopterMode.POSHOLD,
        CopterMode.BRAKE,
    )
}

#: Modes that allow arming from a ground station. ArduCopter: ``Mode::allows_arming`` is true by
#: default; RTL, LAND, BRAKE (and SMART_RTL, CIRCLE, ...) override it to false; AUTO only with
#: ``AUTO_OPTIONS`` bit 0, off by default (mode.h, mode_auto.cpp).
ARMABLE_MODES = frozenset(
    {CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.GUIDED, CopterMode.LOITER,
     CopterMode.POSHOLD}
)

#: Modes whose heartbeat carries MAV_MODE_FLAG_GUIDED_ENABLED (GCS_Mavlink.cpp ``base_mode``).
GUIDED_LIKE_MODES = frozenset(
    {CopterMode.AUTO, CopterMode.RTL, CopterMode.LOITER, CopterMode.GUIDED, CopterMode.CIRCLE,
     CopterMode.POSHOLD, CopterMode.BRAKE, CopterMode.SMART_RTL}
)

#: Pilot modes: with no RC transmitter in the SITL (sticks centred, throttle at mid) they hold
#: the current position and altitude, as LOITER/POSHOLD do with centred sticks.
HOLD_MODES = frozenset(
    {CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.LOITER, CopterMode.POSHOLD}
)


class Cmd(IntEnum):
    """MAV_CMD numbers the SITL handles (MAVLink common.xml / ardupilotmega.xml)."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_SET_MODE = 176
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179
    DO_REPOSITION = 192
    DO_FENCE_ENABLE = 207
    DO_SET_MISSION_CURRENT = 224
    MISSION_START = 300
    COMPONENT_ARM_DISARM = 400
    GET_HOME_POSITION = 410
    GET_MESSAGE_INTERVAL = 510
    SET_MESSAGE_INTERVAL = 511
    REQUEST_MESSAGE = 512
    REQUEST_AUTOPILOT_CAPABILITIES = 520
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001


#: SET_POSITION_TARGET_* type_mask: position only (velocity, acceleration, yaw and yaw rate
#: ignored), what pymavlink examples and this project's daemon send.
TYPE_MASK_POSITION_ONLY = 3576
#: MAVSDK's offboard ``set_position_ned``: position and yaw (MAVSDK offboard_impl.cpp).
TYPE_MASK_MAVSDK_OFFBOARD = 2552

#: COMPONENT_ARM_DISARM param2 that forces arming/disarming (ArduPilot GCS_Common.cpp).
FORCE_ARM_MAGIC = 21196

#: The ArduCopter release whose behaviour is mirrored, reported in AUTOPILOT_VERSION.
COPTER_VERSION = (4, 5, 7)


@dataclass(frozen=True)
class ParamSpec:
    """One ArduPilot parameter the SITL exposes.

    ``scale``: parameter units per SI unit (cm/s per m/s is 100). ``limit``: the FlightLimits
    field (or other setting) it drives, if any. ``ptype``: MAV_PARAM_TYPE on the wire.
    """

    name: str
    default: float
    ptype: int
    minimum: float
    maximum: float
    scale: float = 1.0
    target: str | None = None
    read_only: bool = False


_REAL32 = 9  # MAV_PARAM_TYPE_REAL32
_INT8 = 2  # MAV_PARAM_TYPE_INT8
_INT16 = 4  # MAV_PARAM_TYPE_INT16

#: Defaults are ArduPilot's (module docstring); speeds and accelerations are overridden at start
#: by the scenario's flight settings. Ranges are ArduPilot's ``@Range`` metadata.
PARAM_SPECS: tuple[ParamSpec, ...] = (
    # ANGLE_MAX is read-only: the flight model fixes its tilt-derived limits when it is built.
    ParamSpec("ANGLE_MAX", 3000, _REAL32, 1000, 8000, 100.0, "max_tilt_deg", read_only=True),
    ParamSpec("ARMING_CHECK", 1, _INT16, 0, 65535),
    ParamSpec("DISARM_DELAY", 10, _INT8, 0, 127, 1.0, "disarm_delay_s"),
    # FENCE_ENABLE defaults to 0 in ArduPilot; here the venue is the fence, on by default.
    ParamSpec("FENCE_ENABLE", 1, _INT8, 0, 1, 1.0, "fence_enable"),
    ParamSpec("FENCE_TYPE", 5, _INT8, 0, 15, 1.0, "fence_type"),
    ParamSpec("FENCE_ALT_MAX", 100, _REAL32, 10, 1000, 1.0, "fence_alt_max_m"),
    ParamSpec("FENCE_ACTION", 1, _INT8, 0, 6, 1.0, "fence_action"),
    ParamSpec("FENCE_MARGIN", 2, _REAL32, 1, 10, 1.0, "fence_margin_m"),
    ParamSpec("FRAME_CLASS", 1, _INT8, 0, 17, read_only=True),
    ParamSpec("FRAME_TYPE", 1, _INT8, 0, 19, read_only=True),
    ParamSpec("GUID_TIMEOUT", 3, _REAL32, 0.1, 5, 1.0, "velocity_timeout_s"),
    ParamSpec("LAND_SPEED", 50, _REAL32, 30, 200, 100.0, "land_speed_mps"),
    ParamSpec("RTL_ALT", 1500, _REAL32, 200, 300000, 100.0, "rtl_alt_m"),
    ParamSpec("SIM_SPEEDUP", 1, _REAL32, 0, 1e9, read_only=True),
    ParamSpec("SYSID_THISMAV", 1, _INT16, 1, 255, read_only=True),
    ParamSpec("WPNAV_ACCEL", 250, _REAL32, 50, 500, 100.0, "max_accel_mps2"),
    ParamSpec("WPNAV_RADIUS", 200, _REAL32, 5, 1000, 100.0, "wp_radius_m"),
    ParamSpec("WPNAV_SPEED", 1000, _REAL32, 20, 2000, 100.0, "max_speed_mps"),
    ParamSpec("WPNAV_SPEED_DN", 150, _REAL32, 10, 500, 100.0, "descent_rate_mps"),
    ParamSpec("WPNAV_SPEED_UP", 250, _REAL32, 10, 1000, 100.0, "climb_rate_mps"),
)

#: REQUEST_DATA_STREAM groups -> the messages of each group this SITL sends
#: (ArduCopter/GCS_Mavlink.cpp ``STREAM_EXTENDED_STATUS_msgs`` etc., restricted to what exists
#: here). MAV_DATA_STREAM numbers: 1 RAW_SENSORS, 2 EXTENDED_STATUS, 3 RC_CHANNELS,
#: 6 POSITION, 10 EXTRA1, 11 EXTRA2, 12 EXTRA3.
STREAM_GROUPS: dict[int, tuple[str, ...]] = {
    2: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT", "FENCE_STATUS"),
    6: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    10: ("ATTITUDE",),
    11: ("VFR_HUD",),
    12: ("SYSTEM_TIME", "EXTENDED_SYS_STATE"),
}
