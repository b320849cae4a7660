"""Missions: the items as the SITL stores them, a vehicle's mission and how far it has got, and
a scenario's waypoint schedule as a mission.

The mission protocol that fills a :class:`Mission` is :mod:`sitl.mission_protocol`; the mode
that flies it is :mod:`sitl.mode_auto`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

from sitl.ardupilot import Cmd
from sitl.codec import mavlink2 as _mav
from sitl.frames import MISSION_FRAME

__all__ = ["Mission", "MissionItem", "schedule_mission", "SUPPORTED_COMMANDS"]



@dataclass
class MissionItem:
    """One stored item: lat/lon in degrees (0 = "here", as ArduPilot reads it), z per frame."""

    seq: int
    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    lat_deg: float
    lon_deg: float
    z: float
    autocontinue: int = 1

    @classmethod
    def from_msg(cls, msg: object) -> MissionItem:
        """From a MISSION_ITEM_INT (degE7) or MISSION_ITEM (degrees) message."""
        is_int = msg.get_type() == "MISSION_ITEM_INT"  # type: ignore[attr-defined]
        scale = 1e-7 if is_int else 1.0
        return cls(
            seq=int(msg.seq),  # type: ignore[attr-defined]
            frame=int(msg.frame),  # type: ignore[attr-defined]
            command=int(msg.command),  # type: ignore[attr-defined]
            param1=float(msg.param1),  # type: ignore[attr-defined]
            param2=float(msg.param2),  # type: ignore[attr-defined]
            param3=float(msg.param3),  # type: ignore[attr-defined]
            param4=float(msg.param4),  # type: ignore[attr-defined]
            lat_deg=float(msg.x) * scale,  # type: ignore[attr-defined]
            lon_deg=float(msg.y) * scale,  # type: ignore[attr-defined]
            z=float(msg.z),  # type: ignore[attr-defined]
            autocontinue=int(msg.autocontinue),  # type: ignore[attr-defined]
        )

    @property
    def is_nav(self) -> bool:
        """True for navigation commands (ArduPilot: MAV_CMD below MAV_CMD_NAV_LAST)."""
        return self.command < Cmd.NAV_LAST

    def has_position(self) -> bool:
        """False when lat and lon are both 0, which ArduPilot reads as "the current position"."""
        return not (self.lat_deg == 0.0 and self.lon_deg == 0.0)


#: Commands AUTO flies; others are skipped with a STATUSTEXT.
SUPPORTED_COMMANDS = frozenset(int(c) for c in (
    Cmd.NAV_WAYPOINT, Cmd.NAV_TAKEOFF, Cmd.NAV_LAND, Cmd.NAV_RETURN_TO_LAUNCH,
    Cmd.NAV_LOITER_TIME, Cmd.NAV_LOITER_UNLIM, Cmd.DO_CHANGE_SPEED))


class Mission:
    """A vehicle's mission and how far AUTO has got (ArduPilot's ``AP_Mission``).

    ``items[0]`` is home, as ArduPilot stores it. ``current`` is the item AUTO flies (or will
    fly) next; ``running`` says AUTO is flying it, ``complete`` that it reached the end.
    """

    def __init__(self) -> None:
        self.items: list[MissionItem] = []
        self.current = 0
        self.running = False
        self.complete = False
        #: the current item has begun (its target is set)
        self.item_started = False
        #: simulation time the current item's hold ends, once it has arrived
        self.hold_until_s: float | None = None

    def __len__(self) -> int:
        return len(self.items)

    @property
    def has_items(self) -> bool:
        """True when there is something beyond home to fly."""
        return len(self.items) > 1

    def install(self, items: Sequence[MissionItem], home: MissionItem) -> None:
        """Replace the mission (item 0 becomes ``home``) and start again from item 1."""
        items = list(items)
        items[0] = home
        self.items = items
        self.current = 1 if len(items) > 1 else 0
        self.complete = False

    def clear(self) -> None:
        self.items = []
        self.current = 0
        self.running = False

    def restart_item(self) -> None:
        """The current item is to be begun afresh."""
        self.item_started = False
        self.hold_until_s = None

    def jump_to(self, seq: int) -> None:
        """Make ``seq`` the current item (DO_SET_MISSION_CURRENT, MISSION_SET_CURRENT)."""
        self.current = seq
        self.restart_item()
        self.complete = False


def renumbered(items: Sequence[MissionItem]) -> list[MissionItem]:
    """The items with ``seq`` set to their index."""
    return [dataclasses.replace(it, seq=i) for i, it in enumerate(items)]


def schedule_mission(
    waypoints: list[tuple[float, tuple[float, float, float]]],
    start_m: tuple[float, float, float],
    to_geodetic: object,
    altitude_m: float,
    max_speed_mps: float,
) -> list[MissionItem]:
    """A scenario's timed waypoint schedule as a mission a FAP can fly in AUTO.

    Args:
        waypoints: ``(t_s, (x, y, z))`` in venue ENU metres, times increasing (the scenario's
            ``waypoints`` of a node).
        start_m: where the vehicle starts (its pad, below the first leg).
        to_geodetic: a function from an ENU point to ``(lat_deg, lon_deg, alt_m)`` (the
            venue's :class:`~fgw_service.flight.frames.GeoFrame` ``enu_to_geodetic``).
        altitude_m: the take-off altitude above home.
        max_speed_mps: the speed limit (WPNAV_SPEED); faster legs are flown at it, late.

    Items: 0 home (replaced by the vehicle), 1 NAV_TAKEOFF, then per waypoint either
    NAV_LOITER_TIME where the schedule stays put (hold for the leg's duration), or
    DO_CHANGE_SPEED to the leg's speed (distance over its duration) and NAV_WAYPOINT. A mission has
    no clock: times count from the end of the take-off, not from simulation time 0.
    """
    import math

    rel = _mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    items: list[MissionItem] = []

    def add(frame: int, cmd: int, p1: float = 0.0, p2: float = 0.0, lat: float = 0.0,
            lon: float = 0.0, z: float = 0.0) -> None:
        items.append(MissionItem(len(items), frame, cmd, p1, p2, 0.0, 0.0, lat, lon, z))

    lat0, lon0, _ = (float(v) for v in to_geodetic(start_m))  # type: ignore[operator]
    add(_mav.MAV_FRAME_GLOBAL, int(Cmd.NAV_WAYPOINT), lat=lat0, lon=lon0)
    add(rel, int(Cmd.NAV_TAKEOFF), z=float(altitude_m))
    prev_t, prev = None, (float(start_m[0]), float(start_m[1]), float(altitude_m))
    for t_s, p in waypoints:
        lat, lon, _ = (float(v) for v in to_geodetic((p[0], p[1], 0.0)))  # type: ignore[operator]
        dist = math.dist(prev, p)
        dt = None if prev_t is None else t_s - prev_t
        if dist < 1.0:
            hold = dt if dt is not None else t_s
            add(rel, int(Cmd.NAV_LOITER_TIME), p1=max(hold, 0.0), lat=lat, lon=lon, z=p[2])
        else:
            if dt is not None and dt > 0:
                speed = min(max(dist / dt, 0.5), max_speed_mps)
                add(MISSION_FRAME, int(Cmd.DO_CHANGE_SPEED), p1=1.0, p2=speed)
            add(rel, int(Cmd.NAV_WAYPOINT), lat=lat, lon=lon, z=p[2])
        prev_t, prev = t_s, (float(p[0]), float(p[1]), float(p[2]))
    return items
