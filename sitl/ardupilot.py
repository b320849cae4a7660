"""ArduPilot Copter facts the SITL reproduces, in one place, each with its source.

Numbers that pymavlink defines (flight modes, commands, type-mask bits, stream groups, parameter
types) are taken from it by name; what stands here is what ArduPilot adds on top.

Sources (ArduPilot master, 4.5/4.6 era):

* ``ArduCopter/mode.h``: the ``Mode::Number`` enumeration (pymavlink's ``COPTER_MODE_*``, from
  ``ardupilotmega.xml``).
* ``ArduCopter/GCS_Mavlink.cpp``: heartbeat base_mode, the stream groups (``STREAM_*`` message
  lists), command handling.
* ``libraries/AC_WPNav/AC_WPNav.cpp``: ``WPNAV_SPEED`` 1000 cm/s, ``WPNAV_SPEED_UP`` 250,
  ``WPNAV_SPEED_DN`` 150, ``WPNAV_ACCEL`` 250 cm/s/s, ``WPNAV_RADIUS`` 200 cm.
* ``ArduCopter/Parameters.cpp``: ``ANGLE_MAX`` 3000 cdeg, ``LAND_SPEED`` 50 cm/s, ``RTL_ALT``
  1500 cm, ``DISARM_DELAY`` 10 s, ``GUID_TIMEOUT`` 3 s.
* ``libraries/AC_Fence/AC_Fence.cpp``: ``FENCE_ENABLE``, ``FENCE_TYPE`` bits (1 max altitude,
  2 circle, 4 polygon), ``FENCE_ALT_MAX`` 100 m, ``FENCE_ACTION`` 1 (RTL or land),
  ``FENCE_MARGIN`` 2 m.
* MAVLink common.xml: MAV_CMD numbers, MAV_RESULT, POSITION_TARGET_TYPEMASK bits.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from sitl.codec import mavlink2 as _mav

__all__ = [
    "CopterMode",
    "Cmd",
    "ParamSpec",
    "PARAM_SPECS",
    "STREAM_GROUPS",
    "POSITION_IGNORE",
    "VELOCITY_IGNORE",
    "ACCELERATION_IGNORE",
    "TYPE_MASK_POSITION_ONLY",
    "TYPE_MASK_MAVSDK_OFFBOARD",
    "FORCE_ARM_MAGIC",
    "COPTER_VERSION",
]


class CopterMode(IntEnum):
    """Copter flight mode numbers (``ArduCopter/mode.h``; pymavlink's ``COPTER_MODE_*``)."""

    STABILIZE = _mav.COPTER_MODE_STABILIZE
    ACRO = _mav.COPTER_MODE_ACRO
    ALT_HOLD = _mav.COPTER_MODE_ALT_HOLD
    AUTO = _mav.COPTER_MODE_AUTO
    GUIDED = _mav.COPTER_MODE_GUIDED
    LOITER = _mav.COPTER_MODE_LOITER
    RTL = _mav.COPTER_MODE_RTL
    CIRCLE = _mav.COPTER_MODE_CIRCLE
    LAND = _mav.COPTER_MODE_LAND
    DRIFT = _mav.COPTER_MODE_DRIFT
    SPORT = _mav.COPTER_MODE_SPORT
    POSHOLD = _mav.COPTER_MODE_POSHOLD
    BRAKE = _mav.COPTER_MODE_BRAKE
    SMART_RTL = _mav.COPTER_MODE_SMART_RTL


class Cmd(IntEnum):
    """The MAV_CMD numbers the SITL handles (pymavlink's ``MAV_CMD_*``)."""

    NAV_WAYPOINT = _mav.MAV_CMD_NAV_WAYPOINT
    NAV_LOITER_UNLIM = _mav.MAV_CMD_NAV_LOITER_UNLIM
    NAV_LOITER_TIME = _mav.MAV_CMD_NAV_LOITER_TIME
    NAV_RETURN_TO_LAUNCH = _mav.MAV_CMD_NAV_RETURN_TO_LAUNCH
    NAV_LAND = _mav.MAV_CMD_NAV_LAND
    NAV_TAKEOFF = _mav.MAV_CMD_NAV_TAKEOFF
    #: Commands below it navigate (ArduPilot's ``is_nav_cmd``); not a command itself.
    NAV_LAST = _mav.MAV_CMD_NAV_LAST
    DO_SET_MODE = _mav.MAV_CMD_DO_SET_MODE
    DO_CHANGE_SPEED = _mav.MAV_CMD_DO_CHANGE_SPEED
    DO_SET_HOME = _mav.MAV_CMD_DO_SET_HOME
    DO_REPOSITION = _mav.MAV_CMD_DO_REPOSITION
    DO_FENCE_ENABLE = _mav.MAV_CMD_DO_FENCE_ENABLE
    DO_SET_MISSION_CURRENT = _mav.MAV_CMD_DO_SET_MISSION_CURRENT
    MISSION_START = _mav.MAV_CMD_MISSION_START
    COMPONENT_ARM_DISARM = _mav.MAV_CMD_COMPONENT_ARM_DISARM
    GET_HOME_POSITION = _mav.MAV_CMD_GET_HOME_POSITION
    GET_MESSAGE_INTERVAL = _mav.MAV_CMD_GET_MESSAGE_INTERVAL
    SET_MESSAGE_INTERVAL = _mav.MAV_CMD_SET_MESSAGE_INTERVAL
    REQUEST_MESSAGE = _mav.MAV_CMD_REQUEST_MESSAGE
    REQUEST_AUTOPILOT_CAPABILITIES = _mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = _mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION


# SET_POSITION_TARGET_* type_mask bits (common.xml POSITION_TARGET_TYPEMASK): a set bit ignores
# the field.
POSITION_IGNORE = (_mav.POSITION_TARGET_TYPEMASK_X_IGNORE | _mav.POSITION_TARGET_TYPEMASK_Y_IGNORE
                   | _mav.POSITION_TARGET_TYPEMASK_Z_IGNORE)
VELOCITY_IGNORE = (_mav.POSITION_TARGET_TYPEMASK_VX_IGNORE
                   | _mav.POSITION_TARGET_TYPEMASK_VY_IGNORE
                   | _mav.POSITION_TARGET_TYPEMASK_VZ_IGNORE)
ACCELERATION_IGNORE = (_mav.POSITION_TARGET_TYPEMASK_AX_IGNORE
                       | _mav.POSITION_TARGET_TYPEMASK_AY_IGNORE
                       | _mav.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
#: Position and yaw used, the rest ignored: MAVSDK's offboard ``set_position_ned``
#: (MAVSDK offboard_impl.cpp), 2552.
TYPE_MASK_MAVSDK_OFFBOARD = (VELOCITY_IGNORE | ACCELERATION_IGNORE
                             | _mav.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
#: Position only (velocity, acceleration, yaw and yaw rate ignored), 3576: what pymavlink
#: examples and this project's daemon send.
TYPE_MASK_POSITION_ONLY = TYPE_MASK_MAVSDK_OFFBOARD | _mav.POSITION_TARGET_TYPEMASK_YAW_IGNORE

#: COMPONENT_ARM_DISARM param2 that forces arming/disarming (ArduPilot GCS_Common.cpp).
FORCE_ARM_MAGIC = 21196

#: The ArduCopter release whose behaviour is mirrored, reported in AUTOPILOT_VERSION.
COPTER_VERSION = (4, 5, 7)


@dataclass(frozen=True)
class ParamSpec:
    """One ArduPilot parameter the SITL exposes.

    ``scale``: parameter units per SI unit (cm/s per m/s is 100). ``target``: the FlightLimits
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


_REAL32 = _mav.MAV_PARAM_TYPE_REAL32
_INT8 = _mav.MAV_PARAM_TYPE_INT8
_INT16 = _mav.MAV_PARAM_TYPE_INT16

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
#: here).
STREAM_GROUPS: dict[int, tuple[str, ...]] = {
    _mav.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT",
                                           "FENCE_STATUS"),
    _mav.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"),
    _mav.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE",),
    _mav.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    _mav.MAV_DATA_STREAM_EXTRA3: ("SYSTEM_TIME", "EXTENDED_SYS_STATE"),
}
