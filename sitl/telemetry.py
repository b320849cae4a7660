"""The messages a vehicle reports about itself, built from its flight model's true state.

Positions: LOCAL_POSITION_NED is the venue frame converted to NED (origin the venue's origin on
the ground; GPS_GLOBAL_ORIGIN is that point); GLOBAL_POSITION_INT and GPS_RAW_INT carry the
flight model's geodetic position, ``relative_alt`` above home. ``time_boot_ms`` is simulation
time. The state is read once per step (:meth:`Telemetry.new_step`): it costs ~20 JSBSim reads.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from fgw_service.flight.frames import enu_to_ned
from sitl.ardupilot import COPTER_VERSION
from sitl.codec import mavlink2

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = ["Telemetry"]

MAV = mavlink2

# SYS_STATUS sensors reported present, enabled and healthy (ArduPilot's defaults for a copter
# with GPS and compass, GCS_Common.cpp ``update_sensor_status_flags``); the pre-arm bit and the
# geofence bit (:meth:`sitl.fence.Geofence.sys_status_bits`) are added as MAVProxy and MAVSDK
# read them.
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
_PREARM_BIT = MAV.MAV_SYS_STATUS_PREARM_CHECK
_CAPABILITIES = (
    MAV.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | MAV.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | MAV.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | MAV.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | MAV.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | MAV.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
    | MAV.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | MAV.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)


class Telemetry:
    """One vehicle's self-reports; :attr:`messages` maps each message's name to its sender."""

    def __init__(self, vehicle: CopterVehicle) -> None:
        self.v = vehicle
        self._unix_at_zero_s = time.time() - vehicle.sim_time_s
        self._state: tuple[float, Any] | None = None
        self._geo: tuple[float, tuple[float, float, float]] | None = None
        self._last_att: tuple[float, np.ndarray] | None = None
        self._rates = np.zeros(3)
        self.messages: dict[str, Callable[[], None]] = {
            "HEARTBEAT": self.heartbeat,
            "SYS_STATUS": self.sys_status,
            "SYSTEM_TIME": self.system_time,
            "GPS_RAW_INT": self.gps_raw_int,
            "ATTITUDE": self.attitude,
            "LOCAL_POSITION_NED": self.local_position_ned,
            "GLOBAL_POSITION_INT": self.global_position_int,
            "MISSION_CURRENT": vehicle.missions.send_current,
            "VFR_HUD": self.vfr_hud,
            "GPS_GLOBAL_ORIGIN": self.gps_global_origin,
            "FENCE_STATUS": vehicle.fence.send_status,
            "AUTOPILOT_VERSION": self.autopilot_version,
            "EXTENDED_SYS_STATE": self.extended_sys_state,
            "HOME_POSITION": self.home_position,
        }

    def new_step(self) -> None:
        """The flight model has moved: read its state afresh when next asked."""
        self._state = None

    def _tick_state(self) -> Any:
        cached = self._state
        if cached is None or cached[0] != self.v.sim_time_s:
            cached = (self.v.sim_time_s, self.v.airframe.state)
            self._state = cached
        return cached[1]

    def _geo_now(self) -> tuple[float, float, float]:
        """Latitude, longitude (deg) and altitude (m) now, computed once per step.

        The flight model's own geodetic position (JSBSim integrates in WGS-84, and its venue
        position is derived from it with the same ellipsoid) is used when the state carries
        one; otherwise the venue position is converted with pymap3d (0.3 ms a call).
        """
        cached = self._geo
        if cached is not None and cached[0] == self.v.sim_time_s:
            return cached[1]
        geodetic = getattr(self._tick_state(), "geodetic", None)
        if geodetic is not None:
            value = (float(geodetic[0]), float(geodetic[1]), float(geodetic[2]))
        else:
            lat, lon, alt = self.v.geo.enu_to_geodetic(self.v.position_m())
            value = (float(lat), float(lon), float(alt))
        self._geo = (self.v.sim_time_s, value)
        return value

    def _vel_ned(self) -> np.ndarray:
        return enu_to_ned(np.asarray(self._tick_state().velocity_mps, dtype=float))

    def _heading_deg(self) -> float:
        return math.degrees(float(self._tick_state().attitude_rad[2])) % 360.0

    def _landed_state(self) -> int:
        v = self.v
        if v.landed:
            return MAV.MAV_LANDED_STATE_ON_GROUND
        if v.landing:
            return MAV.MAV_LANDED_STATE_LANDING
        if v.takeoff_alt_m is not None:
            return MAV.MAV_LANDED_STATE_TAKEOFF
        return MAV.MAV_LANDED_STATE_IN_AIR

    # ------------------------------------------------------------------ the messages
    def heartbeat(self) -> None:
        """HEARTBEAT as ``GCS_MAVLINK_Copter::base_mode`` and ``vehicle_system_status``."""
        v = self.v
        base = MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV.MAV_MODE_FLAG_STABILIZE_ENABLED
        base |= MAV.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if v.flightmode.guided_enabled:
            base |= MAV.MAV_MODE_FLAG_GUIDED_ENABLED
        if v.armed:
            base |= MAV.MAV_MODE_FLAG_SAFETY_ARMED
        if v.failed is not None:
            status = MAV.MAV_STATE_CRITICAL
        else:
            status = MAV.MAV_STATE_STANDBY if v.landed else MAV.MAV_STATE_ACTIVE
        v.send("heartbeat", MAV.MAV_TYPE_QUADROTOR, MAV.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
               int(v.mode), status, 3)

    def sys_status(self) -> None:
        v = self.v
        fence_present, fence_enabled, fence_healthy = v.fence.sys_status_bits()
        present = _SENSORS | _PREARM_BIT | fence_present
        enabled = _SENSORS | fence_enabled
        health = (_SENSORS if v.failed is None else 0) | fence_healthy
        if not v.armed and v.failed is None:
            enabled |= _PREARM_BIT
            health |= _PREARM_BIT  # pre-arm checks pass
        # No battery model: voltage UINT16_MAX, current -1 and remaining -1 mean "unknown".
        v.send("sys_status", present, enabled, health, 0, 65535, -1, -1, 0, 0, 0, 0, 0, 0)

    def global_position_int(self) -> None:
        v = self.v
        lat, lon, alt = self._geo_now()
        vel = self._vel_ned()
        rel = v.position_m()[2] - v.home_enu[2]
        v.send("global_position_int", v.time_boot_ms, int(round(lat * 1e7)),
               int(round(lon * 1e7)), int(round(alt * 1000)), int(round(rel * 1000)),
               _i16(vel[0] * 100), _i16(vel[1] * 100), _i16(vel[2] * 100),
               int(round(self._heading_deg() * 100)) % 36000)

    def gps_raw_int(self) -> None:
        lat, lon, alt = self._geo_now()
        vel = self._vel_ned()
        speed = math.hypot(vel[0], vel[1])
        cog = (math.degrees(math.atan2(vel[1], vel[0])) % 360.0) if speed > 0.2 else 0.0
        # 3D fix, 10 satellites, HDOP/VDOP 1.21/2.0 (ArduPilot SITL's simulated GPS figures)
        self.v.send("gps_raw_int", int(self.v.sim_time_s * 1e6), 3, int(round(lat * 1e7)),
                    int(round(lon * 1e7)), int(round(alt * 1000)), 121, 200,
                    int(round(speed * 100)), int(round(cog * 100)) % 36000, 10)

    def local_position_ned(self) -> None:
        v = self.v
        ned = enu_to_ned(v.position_m())
        vel = self._vel_ned()
        v.send("local_position_ned", v.time_boot_ms, float(ned[0]), float(ned[1]),
               float(ned[2]), float(vel[0]), float(vel[1]), float(vel[2]))

    def attitude(self) -> None:
        roll, pitch, yaw = (float(a) for a in self._tick_state().attitude_rad)
        yaw = (yaw + math.pi) % (2 * math.pi) - math.pi
        rates = getattr(self._tick_state(), "angular_rate_rps", None)
        if rates is None:
            self._update_rates()  # finite differences between two ATTITUDE messages
        r = self._rates if rates is None else rates
        self.v.send("attitude", self.v.time_boot_ms, roll, pitch, yaw, float(r[0]), float(r[1]),
                    float(r[2]))

    def _update_rates(self) -> None:
        att = np.asarray(self._tick_state().attitude_rad, dtype=float)
        t = self.v.sim_time_s
        if self._last_att is not None and t > self._last_att[0]:
            d = att - self._last_att[1]
            d = (d + math.pi) % (2 * math.pi) - math.pi
            self._rates = d / (t - self._last_att[0])
        self._last_att = (t, att)

    def vfr_hud(self) -> None:
        vel = self._vel_ned()
        speed = float(math.hypot(vel[0], vel[1]))
        _, _, alt = self._geo_now()
        throttle = getattr(self._tick_state(), "throttle", None)
        thr = int(round(100 * float(throttle))) if throttle is not None else 0
        # No wind model in the airspeed: airspeed is the ground speed.
        self.v.send("vfr_hud", speed, speed, int(self._heading_deg()) % 360, thr, alt,
                    -float(vel[2]))

    def extended_sys_state(self) -> None:
        self.v.send("extended_sys_state", MAV.MAV_VTOL_STATE_UNDEFINED, self._landed_state())

    def system_time(self) -> None:
        """SYSTEM_TIME: the SITL's start time plus the simulated time."""
        unix_us = int((self._unix_at_zero_s + self.v.sim_time_s) * 1e6)
        self.v.send("system_time", unix_us, self.v.time_boot_ms)

    def home_position(self) -> None:
        v = self.v
        lat, lon, alt = (float(c) for c in v.geo.enu_to_geodetic(v.home_enu))
        ned = enu_to_ned(v.home_enu)
        v.send("home_position", int(round(lat * 1e7)), int(round(lon * 1e7)),
               int(round(alt * 1000)), float(ned[0]), float(ned[1]), float(ned[2]),
               [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(v.sim_time_s * 1e6))

    def gps_global_origin(self) -> None:
        v = self.v
        v.send("gps_global_origin", int(round(v.geo.lat_deg * 1e7)),
               int(round(v.geo.lon_deg * 1e7)), int(round(v.geo.alt_m * 1000)),
               int(v.sim_time_s * 1e6))

    def autopilot_version(self) -> None:
        major, minor, patch = COPTER_VERSION
        # flight_sw_version: major << 24 | minor << 16 | patch << 8 | FIRMWARE_VERSION_TYPE
        sw = (major << 24) | (minor << 16) | (patch << 8) | MAV.FIRMWARE_VERSION_TYPE_OFFICIAL
        self.v.send("autopilot_version", _CAPABILITIES, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8,
                    0, 0, self.v.sysid)


def _i16(value: float) -> int:
    return int(max(-32768, min(32767, round(value))))
