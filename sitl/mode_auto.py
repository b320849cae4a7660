"""AUTO: flies the vehicle's mission (:class:`sitl.mission.Mission`), item by item.

NAV_TAKEOFF, NAV_WAYPOINT (hold p1 s on arrival within WPNAV_RADIUS), NAV_LOITER_TIME,
NAV_LOITER_UNLIM, NAV_LAND (fly there, land, disarm), NAV_RETURN_TO_LAUNCH and DO_CHANGE_SPEED;
other commands are skipped with a STATUSTEXT. Latitude and longitude 0 mean "here", altitude 0
"this altitude", as ArduPilot reads them. At the end it holds where it is (ArduPilot loiters).
A landed copter entered in AUTO waits for MISSION_START.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from sitl.ardupilot import Cmd, CopterMode
from sitl.codec import mavlink2
from sitl.frames import GLOBAL_FRAMES, RELATIVE_FRAMES, TERRAIN_FRAMES
from sitl.mission import Mission, MissionItem
from sitl.modes import Mode, ReturnHome

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = ["ModeAuto"]

MAV = mavlink2


class ModeAuto(Mode):
    """AUTO (ArduCopter's ``ModeAuto``)."""

    number = CopterMode.AUTO
    allows_arming = False  # ArduCopter: only with AUTO_OPTIONS bit 0, off by default
    guided_enabled = True

    def __init__(self, vehicle: CopterVehicle) -> None:
        super().__init__(vehicle)
        self.rtl = ReturnHome(vehicle)
        self._land_at: tuple[float, float] | None = None

    @property
    def mission(self) -> Mission:
        return self.v.mission

    def refuse_entry(self) -> str | None:
        return None if self.mission.has_items else "No Mission. Can't set AUTO."

    def enter(self) -> None:
        airborne = self.v.airborne
        m = self.mission
        m.complete = False
        m.restart_item()
        if m.current < 1:
            m.current = 1
        m.running = airborne  # a landed copter waits for MISSION_START
        if airborne:
            self.v.landing = False

    def exit(self) -> None:
        self.rtl.stop()
        self.mission.running = False
        super().exit()

    def start(self) -> int:
        """MISSION_START: a MAV_RESULT."""
        v = self.v
        if v.mode != CopterMode.AUTO:
            v.statustext(MAV.MAV_SEVERITY_WARNING, "Mission start: not in AUTO")
            return MAV.MAV_RESULT_FAILED
        if not v.armed:
            v.statustext(MAV.MAV_SEVERITY_WARNING, "Mission start: Arm motors first")
            return MAV.MAV_RESULT_FAILED
        self.mission.running = True
        self.mission.complete = False
        return MAV.MAV_RESULT_ACCEPTED

    def suspends_auto_disarm(self) -> bool:
        return self.mission.running

    def on_touchdown(self) -> None:
        self.finish()

    def run(self, p: np.ndarray) -> None:
        m = self.mission
        if not m.running:
            return
        if m.complete or m.current >= len(m):
            if not m.complete:
                self.finish()
            return
        item = m.items[m.current]
        if not m.item_started:
            m.item_started = True
            m.hold_until_s = None
            self.v.missions.send_current()
            if not self._start_item(item, p):
                self._next_item(reached=False)
            return
        if self._item_done(item, p):
            self._next_item(reached=item.is_nav)

    # ------------------------------------------------------------------ items
    def _item_enu(self, item: MissionItem, p: np.ndarray) -> np.ndarray:
        v = self.v
        if item.has_position():
            enu = v.global_to_enu(item.lat_deg, item.lon_deg, item.z, item.frame)
        else:
            enu = p.copy()
            if item.frame in RELATIVE_FRAMES:
                enu[2] = v.home_amsl_m() + item.z - v.geo.alt_m
            elif item.frame in GLOBAL_FRAMES:
                enu[2] = item.z - v.geo.alt_m
            else:
                enu[2] = item.z
        if item.z == 0.0 and item.command != Cmd.NAV_LAND:
            enu[2] = p[2]  # ArduPilot: altitude 0 keeps the current altitude
        return enu

    def _halt(self, text: str) -> bool:
        self.v.statustext(MAV.MAV_SEVERITY_WARNING, text)
        self.mission.running = False
        self.mission.item_started = False
        return True

    def _start_item(self, item: MissionItem, p: np.ndarray) -> bool:
        """Begin an item; False when it completes at once (DO_* commands, skipped ones)."""
        v = self.v
        cmd = item.command
        if cmd == Cmd.NAV_TAKEOFF:
            relative = item.frame in RELATIVE_FRAMES or item.frame in TERRAIN_FRAMES
            alt = float(v.home_enu[2] + item.z) if relative else float(item.z - v.geo.alt_m)
            if v.landed:
                if not v.armed:
                    return self._halt("Auto: takeoff needs armed motors")
                v.do_takeoff(alt)
            else:
                v.fly_to((p[0], p[1], max(alt, p[2])))
                v.takeoff_alt_m = max(alt, p[2])
            return True
        if v.landed:
            return self._halt("Auto: Missing Takeoff Cmd")
        if cmd in (Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_TIME, Cmd.NAV_LOITER_UNLIM):
            v.fly_to(self._item_enu(item, p))
            return True
        if cmd == Cmd.NAV_LAND:
            if item.has_position():
                enu = self._item_enu(item, p)
                v.fly_to((enu[0], enu[1], p[2]))
                self._land_at = (enu[0], enu[1])
            else:
                self._land_at = None
                v.start_landing()
            return True
        if cmd == Cmd.NAV_RETURN_TO_LAUNCH:
            self.rtl.start(p)
            return True
        if cmd == Cmd.DO_CHANGE_SPEED:
            v.commands.change_speed(item.param1, item.param2)
            return False
        v.statustext(MAV.MAV_SEVERITY_WARNING, f"Auto: skipping command {cmd}")
        return False

    def _item_done(self, item: MissionItem, p: np.ndarray) -> bool:
        v = self.v
        m = self.mission
        cmd = item.command
        if cmd == Cmd.NAV_TAKEOFF:
            return v.takeoff_alt_m is None and not v.landed
        if cmd in (Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_TIME):
            if m.hold_until_s is None:
                target = self._item_enu(item, p)
                if float(np.linalg.norm(target - p)) > v.params.si("WPNAV_RADIUS"):
                    return False
                m.hold_until_s = v.sim_time_s + max(float(item.param1), 0.0)
                v.send("mission_item_reached", item.seq)
            return v.sim_time_s >= m.hold_until_s
        if cmd == Cmd.NAV_LOITER_UNLIM:
            return False
        if cmd == Cmd.NAV_LAND:
            land_at = self._land_at
            if land_at is not None and not v.landing:
                if math.hypot(p[0] - land_at[0], p[1] - land_at[1]) <= v.params.si(
                    "WPNAV_RADIUS"
                ):
                    v.start_landing()
            return False  # completion is the landing (the touchdown finishes the mission)
        if cmd == Cmd.NAV_RETURN_TO_LAUNCH:
            self.rtl.step(p)
            return False
        return True

    def _next_item(self, reached: bool) -> None:
        m = self.mission
        if reached and m.hold_until_s is None:
            self.v.send("mission_item_reached", m.items[m.current].seq)
        m.current += 1
        m.restart_item()
        if m.current >= len(m):
            self.finish()

    def finish(self) -> None:
        """The end of the mission: hold where it is (ArduPilot loiters)."""
        m = self.mission
        if m.complete:
            return
        m.complete = True
        m.running = False
        m.current = max(len(m) - 1, 0)
        v = self.v
        v.statustext(MAV.MAV_SEVERITY_INFO, "Mission complete")
        if v.armed and not v.landed and not v.landing:
            v.hold_here()
        v.missions.send_current()
