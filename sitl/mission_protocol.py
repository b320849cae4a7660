"""The MAVLink mission protocol (v2): upload, download, clear, set current, MISSION_CURRENT.

Uploads are asked item by item with MISSION_REQUEST_INT, re-asked after
:data:`UPLOAD_TIMEOUT_S` and given up after :data:`UPLOAD_RETRIES` tries; item 0 is home, whatever
was uploaded (as ArduPilot stores it). Downloads answer MISSION_ITEM_INT or MISSION_ITEM as
asked; the FENCE type downloads the venue (:mod:`sitl.fence`) and cannot be uploaded.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from sitl.ardupilot import Cmd, CopterMode
from sitl.codec import mavlink2
from sitl.frames import INT_TWIN, POSITION_FRAMES
from sitl.mission import SUPPORTED_COMMANDS, MissionItem, renumbered

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = ["MissionProtocol", "UPLOAD_TIMEOUT_S", "UPLOAD_RETRIES"]

MAV = mavlink2
#: A mission upload whose next item does not come within this many wall seconds is re-requested,
#: at most :data:`UPLOAD_RETRIES` times, then cancelled (ArduPilot's MISSION_ITEM_TIMEOUT is 2 s).
UPLOAD_TIMEOUT_S = 2.0
UPLOAD_RETRIES = 5
#: The most items an upload may announce.
MAX_ITEMS = 10_000
#: The float frame of each _INT frame.
_FLOAT_TWIN = {i: f for f, i in INT_TWIN.items()}


@dataclass
class _Upload:
    count: int
    src: tuple[int, int]
    wall_s: float
    next: int = 0
    tries: int = 0
    items: list[MissionItem] = field(default_factory=list)


class MissionProtocol:
    """Serves one vehicle's mission (``vehicle.mission``) over MAVLink."""

    def __init__(self, vehicle: CopterVehicle) -> None:
        self.v = vehicle
        self.upload: _Upload | None = None

    @property
    def mission(self) -> Any:
        return self.v.mission

    def _ack(self, src: tuple[int, int], result: int, mtype: int) -> None:
        self.v.send("mission_ack", src[0], src[1], result, mtype)

    # ------------------------------------------------------------------ upload
    def on_mission_count(self, msg: Any) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if mtype == MAV.MAV_MISSION_TYPE_FENCE:
            self.v.statustext(MAV.MAV_SEVERITY_WARNING,
                              "Fence upload refused: the venue is the fence")
            self._ack(src, MAV.MAV_MISSION_DENIED, mtype)
            return
        if mtype == MAV.MAV_MISSION_TYPE_RALLY and msg.count > 0:
            self._ack(src, MAV.MAV_MISSION_UNSUPPORTED, mtype)
            return
        if mtype != MAV.MAV_MISSION_TYPE_MISSION or msg.count == 0:
            if mtype == MAV.MAV_MISSION_TYPE_MISSION:
                self.mission.clear()
            self._ack(src, MAV.MAV_MISSION_ACCEPTED, mtype)
            return
        if msg.count > MAX_ITEMS:
            self._ack(src, MAV.MAV_MISSION_NO_SPACE, mtype)
            return
        self.upload = _Upload(int(msg.count), src, self.v.wall_s())
        self._request_item()

    def _request_item(self) -> None:
        up = self.upload
        assert up is not None
        self.v.send("mission_request_int", up.src[0], up.src[1], up.next,
                    MAV.MAV_MISSION_TYPE_MISSION)
        up.wall_s = self.v.wall_s()

    def on_mission_item(self, msg: Any) -> None:
        """MISSION_ITEM_INT and MISSION_ITEM alike."""
        up = self.upload
        if up is None or int(getattr(msg, "mission_type", 0)) != MAV.MAV_MISSION_TYPE_MISSION:
            self.v.count("mission item without an upload")
            return
        if msg.seq != up.next:
            self._request_item()  # out of order: ask again for the one we need
            return
        item = MissionItem.from_msg(msg)
        if up.next > 0 and item.is_nav and item.frame not in POSITION_FRAMES:
            self._ack(up.src, MAV.MAV_MISSION_UNSUPPORTED_FRAME, MAV.MAV_MISSION_TYPE_MISSION)
            self.upload = None
            return
        if up.next > 0 and item.command not in SUPPORTED_COMMANDS:
            self.v.statustext(MAV.MAV_SEVERITY_WARNING,
                              f"Mission: command {item.command} will be skipped")
        up.items.append(item)
        up.next += 1
        up.tries = 0
        if up.next < up.count:
            self._request_item()
            return
        self.mission.install(up.items, self.home_item())
        self._ack(up.src, MAV.MAV_MISSION_ACCEPTED, MAV.MAV_MISSION_TYPE_MISSION)
        self.v.statustext(MAV.MAV_SEVERITY_INFO, f"Mission: {len(up.items) - 1} items received")
        self.upload = None

    def check_upload_timeout(self) -> None:
        """Re-ask for an item that has not come, or give the upload up (every step)."""
        up = self.upload
        if up is None or self.v.wall_s() - up.wall_s < UPLOAD_TIMEOUT_S:
            return
        up.tries += 1
        if up.tries > UPLOAD_RETRIES:
            self._ack(up.src, MAV.MAV_MISSION_OPERATION_CANCELLED, MAV.MAV_MISSION_TYPE_MISSION)
            self.v.statustext(MAV.MAV_SEVERITY_WARNING, "Mission upload timed out")
            self.upload = None
        else:
            self._request_item()

    def load(self, items: Sequence[MissionItem]) -> None:
        """Install a mission as if it had been uploaded (item 0 becomes home)."""
        items = renumbered(items)
        if not items:
            self.mission.clear()
            return
        self.mission.install(items, self.home_item())

    def home_item(self) -> MissionItem:
        """Item 0: the vehicle's home."""
        lat, lon, alt = self.v.geo.enu_to_geodetic(self.v.home_enu)
        return MissionItem(0, MAV.MAV_FRAME_GLOBAL, int(Cmd.NAV_WAYPOINT), 0, 0, 0, 0,
                           float(lat), float(lon), float(alt))

    # ------------------------------------------------------------------ download, clear
    def _items_of(self, mtype: int) -> list[MissionItem]:
        if mtype == MAV.MAV_MISSION_TYPE_MISSION:
            return self.mission.items if self.mission.items else [self.home_item()]
        if mtype == MAV.MAV_MISSION_TYPE_FENCE:
            return self.v.fence.items()
        return []

    def on_mission_request_list(self, msg: Any) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        self.v.send("mission_count", msg.get_srcSystem(), msg.get_srcComponent(),
                    len(self._items_of(mtype)), mtype)

    def on_mission_request_int(self, msg: Any) -> None:
        self._send_item(msg, as_int=True)

    def on_mission_request(self, msg: Any) -> None:
        self._send_item(msg, as_int=False)

    def _send_item(self, msg: Any, as_int: bool) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        items = self._items_of(mtype)
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if not 0 <= msg.seq < len(items):
            self._ack(src, MAV.MAV_MISSION_INVALID_SEQUENCE, mtype)
            return
        it = items[msg.seq]
        current = 1 if (mtype == MAV.MAV_MISSION_TYPE_MISSION
                        and it.seq == self.mission.current) else 0
        if as_int:
            frame = it.frame
            if it.command < MAV.MAV_CMD_NAV_FENCE_RETURN_POINT:  # fence vertices stay as stored
                frame = INT_TWIN.get(frame, frame)
            self.v.send("mission_item_int", src[0], src[1], msg.seq, frame, it.command, current,
                        it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                        int(round(it.lat_deg * 1e7)), int(round(it.lon_deg * 1e7)), it.z, mtype)
        else:
            frame = _FLOAT_TWIN.get(it.frame, it.frame)
            self.v.send("mission_item", src[0], src[1], msg.seq, frame, it.command, current,
                        it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                        it.lat_deg, it.lon_deg, it.z, mtype)

    def on_mission_ack(self, msg: Any) -> None:
        pass  # the end of a download

    def on_mission_clear_all(self, msg: Any) -> None:
        mtype = int(getattr(msg, "mission_type", 0))
        result = MAV.MAV_MISSION_ACCEPTED
        if mtype in (MAV.MAV_MISSION_TYPE_MISSION, MAV.MAV_MISSION_TYPE_ALL):
            self.mission.clear()
        elif mtype == MAV.MAV_MISSION_TYPE_FENCE:
            result = MAV.MAV_MISSION_DENIED
        self._ack((msg.get_srcSystem(), msg.get_srcComponent()), result, mtype)

    # ------------------------------------------------------------------ current item
    def on_mission_set_current(self, msg: Any) -> None:
        m = self.mission
        if 0 <= msg.seq < max(len(m), 1):
            m.jump_to(max(int(msg.seq), 1) if m.has_items else 0)
        self.send_current()

    def send_current(self) -> None:
        """MISSION_CURRENT: the item and the mission's state."""
        m = self.mission
        if not m.has_items:
            state = MAV.MISSION_STATE_NO_MISSION
        elif m.complete:
            state = MAV.MISSION_STATE_COMPLETE
        elif self.v.mode == CopterMode.AUTO and m.running:
            state = MAV.MISSION_STATE_ACTIVE
        else:
            state = MAV.MISSION_STATE_NOT_STARTED
        self.v.send("mission_current", m.current, max(len(m) - 1, 0), state)
