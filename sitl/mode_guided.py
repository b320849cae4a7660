"""GUIDED: the mode a ground station or a companion computer flies with targets.

SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED) and
SET_POSITION_TARGET_GLOBAL_INT (GLOBAL, RELATIVE_ALT, TERRAIN_ALT, float or _INT), read as
ArduCopter's ``handle_set_position_target_*`` reads type_mask: position used -> fly there
(velocity and acceleration feed-forward are the flight model's own); velocity only -> velocity
control (the flight model stops after GUID_TIMEOUT without a new one); acceleration only ->
refused; nothing usable -> stop and hold. Targets are ignored outside GUIDED; a target outside
the geofence is refused, never flown. Yaw is not controlled.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fgw_service.flight.frames import ned_to_enu
from sitl.ardupilot import ACCELERATION_IGNORE, POSITION_IGNORE, VELOCITY_IGNORE, CopterMode
from sitl.codec import mavlink2
from sitl.modes import HoldingMode

__all__ = ["ModeGuided"]

MAV = mavlink2
_WARNING = MAV.MAV_SEVERITY_WARNING


class ModeGuided(HoldingMode):
    """GUIDED: holds where it was entered until a target comes."""

    number = CopterMode.GUIDED
    has_user_takeoff = True
    guided_enabled = True

    def set_destination(self, enu: np.ndarray) -> bool:
        """Fly to a venue ENU point; False (said in a STATUSTEXT or counted) when refused."""
        v = self.v
        enu = np.asarray(enu, dtype=float)
        if not np.all(np.isfinite(enu)):
            v.statustext(_WARNING, "Guided: target must be finite")
            return False
        problem = v.fence.problem(enu)
        if problem:
            v.count("target outside the fence")
            v.statustext(_WARNING, f"Guided: {problem}"[:50])
            return False
        if not v.armed or v.landed:
            v.count("position target while landed")
            return False
        try:
            v.fly_to(enu)
        except (ValueError, RuntimeError) as exc:  # out of the venue ("error"), or landed
            v.statustext(_WARNING, f"Guided: {exc}"[:50])
            return False
        v.takeoff_alt_m = None
        return True

    # ------------------------------------------------------------------ target messages
    def _takes_targets(self) -> bool:
        """True in GUIDED; targets are ignored (and counted) in every other mode, as ArduPilot."""
        if self.v.mode != CopterMode.GUIDED:
            self.v.count("position target outside GUIDED")
            return False
        return True

    def on_set_position_target_local_ned(self, msg: Any) -> None:
        v = self.v
        if not self._takes_targets():
            return
        mask = int(msg.type_mask)
        frame = int(msg.coordinate_frame)
        pos_ned = np.array([msg.x, msg.y, msg.z], dtype=float)
        vel_ned = np.array([msg.vx, msg.vy, msg.vz], dtype=float)
        p = v.position_m()
        use_pos = not mask & POSITION_IGNORE
        if frame == MAV.MAV_FRAME_LOCAL_NED:
            pos_enu = ned_to_enu(pos_ned) if use_pos else None
        elif frame == MAV.MAV_FRAME_LOCAL_OFFSET_NED:
            pos_enu = p + ned_to_enu(pos_ned) if use_pos else None
        elif frame in (MAV.MAV_FRAME_BODY_NED, MAV.MAV_FRAME_BODY_OFFSET_NED):
            yaw = float(v.airframe.state.attitude_rad[2])  # yaw from north, clockwise (NED)
            off = ned_to_enu(np.array([*_rotate(pos_ned[0], pos_ned[1], yaw), pos_ned[2]]))
            if frame == MAV.MAV_FRAME_BODY_NED:  # ArduPilot: z of BODY_NED is absolute
                off[2] = -pos_ned[2] - p[2]
            pos_enu = p + off if use_pos else None
            vel_ned = np.array([*_rotate(vel_ned[0], vel_ned[1], yaw), vel_ned[2]])
        else:
            v.statustext(_WARNING, f"Guided: frame {frame} not supported")
            return
        self._target_from_mask(mask, pos_enu, vel_ned)

    def on_set_position_target_global_int(self, msg: Any) -> None:
        v = self.v
        if not self._takes_targets():
            return
        mask = int(msg.type_mask)
        pos_enu = None
        if not mask & POSITION_IGNORE:
            try:
                pos_enu = v.global_to_enu(msg.lat_int * 1e-7, msg.lon_int * 1e-7,
                                          float(msg.alt), int(msg.coordinate_frame))
            except ValueError as exc:
                v.statustext(_WARNING, f"Guided: {exc}"[:50])
                return
        self._target_from_mask(mask, pos_enu, np.array([msg.vx, msg.vy, msg.vz], dtype=float))

    def _target_from_mask(self, mask: int, pos_enu: np.ndarray | None,
                          vel_ned: np.ndarray) -> None:
        v = self.v
        if pos_enu is not None:
            self.set_destination(pos_enu)
        elif not mask & VELOCITY_IGNORE:
            if not np.all(np.isfinite(vel_ned)):
                v.statustext(_WARNING, "Guided: velocity must be finite")
                return
            if v.airborne:
                v.airframe.fly_at(ned_to_enu(vel_ned))
        elif not mask & ACCELERATION_IGNORE:
            v.count("acceleration-only target (unsupported by the flight model)")
            v.statustext(_WARNING, "Guided: acceleration targets not supported")
        elif v.airborne:
            v.hold_here()  # nothing usable: ArduPilot re-initialises GUIDED, i.e. stops and holds


def _rotate(north: float, east: float, yaw: float) -> tuple[float, float]:
    """A body-frame (forward, right) pair in north/east, for a heading ``yaw`` (rad)."""
    return (north * math.cos(yaw) - east * math.sin(yaw),
            north * math.sin(yaw) + east * math.cos(yaw))
