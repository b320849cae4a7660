"""MAV_FRAMEs of global positions, and such a position in the venue frame.

Altitudes are above mean sea level (GLOBAL), above home (GLOBAL_RELATIVE_ALT) or above the
ground (GLOBAL_TERRAIN_ALT; the venue's ground is flat, at the home point's altitude). The
``_INT`` variants carry latitude and longitude as degE7 in MISSION_ITEM_INT and COMMAND_INT.
"""

from __future__ import annotations

import math

import numpy as np

from fgw_service.flight.frames import GeoFrame
from sitl.codec import mavlink2 as _mav

__all__ = [
    "GLOBAL_FRAMES",
    "RELATIVE_FRAMES",
    "TERRAIN_FRAMES",
    "POSITION_FRAMES",
    "INT_TWIN",
    "MISSION_FRAME",
    "global_to_enu",
]

GLOBAL_FRAMES = frozenset({_mav.MAV_FRAME_GLOBAL, _mav.MAV_FRAME_GLOBAL_INT})
RELATIVE_FRAMES = frozenset({_mav.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                             _mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
TERRAIN_FRAMES = frozenset({_mav.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                            _mav.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
POSITION_FRAMES = GLOBAL_FRAMES | RELATIVE_FRAMES | TERRAIN_FRAMES
#: Each float frame's _INT twin.
INT_TWIN = {_mav.MAV_FRAME_GLOBAL: _mav.MAV_FRAME_GLOBAL_INT,
            _mav.MAV_FRAME_GLOBAL_RELATIVE_ALT: _mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            _mav.MAV_FRAME_GLOBAL_TERRAIN_ALT: _mav.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT}
#: No position at all (DO_* commands in a mission).
MISSION_FRAME = _mav.MAV_FRAME_MISSION


def global_to_enu(geo: GeoFrame, home_amsl_m: float, lat: float, lon: float, alt: float,
                  frame: int) -> np.ndarray:
    """A global position in venue ENU metres; ValueError for another frame or a position that
    is not one (non-finite, latitude or longitude out of range)."""
    if frame in GLOBAL_FRAMES:
        amsl = alt
    elif frame in RELATIVE_FRAMES:
        amsl = home_amsl_m + alt
    elif frame in TERRAIN_FRAMES:
        amsl = geo.alt_m + alt
    else:
        raise ValueError(f"frame {frame} not supported")
    if not (math.isfinite(lat) and math.isfinite(lon) and math.isfinite(amsl)):
        raise ValueError("position must be finite")
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise ValueError("invalid latitude/longitude")
    return np.asarray(geo.geodetic_to_enu(lat, lon, amsl), dtype=float)
