"""The geofence: the venue's rectangle and a maximum altitude (ArduPilot's ``AC_Fence``).

Targets outside are refused (:meth:`Geofence.problem`); a breach by more than FENCE_MARGIN
(:meth:`Geofence.check`, every step) says "Fence Breach", clears the SYS_STATUS health bit and,
with FENCE_ACTION set, switches to RTL (LAND if RTL fails). The fence downloads as the venue's
four corners (mission type FENCE); it cannot be uploaded: the venue is the fence.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sitl.ardupilot import Cmd, CopterMode
from sitl.codec import mavlink2
from sitl.mission import MissionItem

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = ["Geofence", "fence_items"]

# FENCE_TYPE bits (AC_Fence.h): 1 maximum altitude, 2 circle, 4 polygon.
_ALT_MAX = 1
_POLYGON = 4


class Geofence:
    """One vehicle's fence, read from its FENCE_* parameters."""

    def __init__(self, vehicle: CopterVehicle) -> None:
        self.v = vehicle
        self.breached = False
        self.breach_count = 0
        self.breach_time_ms = 0

    @property
    def enabled(self) -> bool:
        """FENCE_ENABLE."""
        return self.v.params.get("FENCE_ENABLE") >= 1

    def _type(self) -> int:
        return int(self.v.params.get("FENCE_TYPE"))

    def problem(self, p: np.ndarray) -> str | None:
        """Why the point lies outside the fence (venue polygon and maximum altitude), or None."""
        if not self.enabled:
            return None
        ftype = self._type()
        if ftype & _POLYGON:
            w, h = self.v.config.venue_width_m, self.v.config.venue_height_m
            if not (0.0 <= p[0] <= w and 0.0 <= p[1] <= h):
                return f"outside the venue fence ({p[0]:.0f}, {p[1]:.0f}) m"
        if ftype & _ALT_MAX and p[2] > self.v.params.get("FENCE_ALT_MAX"):
            return f"above FENCE_ALT_MAX ({p[2]:.0f} m)"
        return None

    def check(self, p: np.ndarray) -> None:
        """A step's breach check of the vehicle at ``p`` (flying only), and the fence action."""
        v = self.v
        if not self.enabled or not v.armed or v.landed:
            if self.breached and not self.enabled:
                self.breached = False
            return
        margin = v.params.get("FENCE_MARGIN")
        w, h = v.config.venue_width_m, v.config.venue_height_m
        ftype = self._type()
        outside = (
            (ftype & _POLYGON
             and not (-margin <= p[0] <= w + margin and -margin <= p[1] <= h + margin))
            or (ftype & _ALT_MAX and p[2] > v.params.get("FENCE_ALT_MAX") + margin)
        )
        if outside and not self.breached:
            self.breached = True
            self.breach_count += 1
            self.breach_time_ms = v.time_boot_ms
            v.statustext(mavlink2.MAV_SEVERITY_CRITICAL, "Fence Breach")
            if int(v.params.get("FENCE_ACTION")) != 0 and v.mode not in (
                CopterMode.RTL, CopterMode.LAND
            ):
                if v.set_mode(CopterMode.RTL) != mavlink2.MAV_RESULT_ACCEPTED:
                    v.set_mode(CopterMode.LAND)
        elif not outside and self.breached:
            self.breached = False

    def items(self) -> list[MissionItem]:
        """The fence as mission items (mission type FENCE): none when off or not a polygon."""
        if not self.enabled or not self._type() & _POLYGON:
            return []
        w, h = self.v.config.venue_width_m, self.v.config.venue_height_m
        corners = np.array([[0, 0, 0], [w, 0, 0], [w, h, 0], [0, h, 0]], dtype=float)
        geo = self.v.geo.enu_to_geodetic(corners)
        return fence_items([(float(g[0]), float(g[1])) for g in geo])

    def sys_status_bits(self) -> tuple[int, int, int]:
        """SYS_STATUS's geofence bit as (present, enabled, healthy)."""
        bit = mavlink2.MAV_SYS_STATUS_GEOFENCE
        on = bit if self.enabled else 0
        return on, on, 0 if self.breached else bit

    def send_status(self) -> None:
        """FENCE_STATUS (nothing while the fence is off)."""
        if not self.enabled:
            return
        self.v.send("fence_status", 1 if self.breached else 0, self.breach_count,
                    mavlink2.FENCE_BREACH_BOUNDARY if self.breached else 0, self.breach_time_ms)


def fence_items(corners_geo: list[tuple[float, float]]) -> list[MissionItem]:
    """The venue's inclusion polygon as FENCE mission items (one vertex an item)."""
    n = len(corners_geo)
    return [
        MissionItem(
            seq=i,
            frame=mavlink2.MAV_FRAME_GLOBAL,
            command=int(Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION),
            param1=float(n),
            param2=0.0,
            param3=0.0,
            param4=0.0,
            lat_deg=lat,
            lon_deg=lon,
            z=0.0,
        )
        for i, (lat, lon) in enumerate(corners_geo)
    ]
