"""Coordinate frames, in one place.

Three frames meet in this project:

* **venue ENU** (the house frame of ``DESIGN.md``): x east, y north, z up, metres, about the
  scenario's origin, which sits on the ground at the configured *home* point. It is the local
  tangent plane of the WGS-84 ellipsoid at home (pymap3d's ``enu``).
* **MAVLink local NED** (``LOCAL_POSITION_NED``, ``SET_POSITION_TARGET_LOCAL_NED``): x north,
  y east, z down, about the same origin. NED and ENU differ only by an axis swap and a sign.
* **geodetic** latitude, longitude (degrees) and altitude (metres above the WGS-84 ellipsoid),
  what ``GLOBAL_POSITION_INT`` carries and what JSBSim integrates in.

The conversions use pymap3d (a well-kept geodesy library). :meth:`GeoFrame.geodetic_rad_to_enu`
is the one hand-written path: the same WGS-84 ECEF-to-ENU rotation done with ``math`` on plain
floats, because the flight loop calls it at the controller rate and pymap3d's array machinery
costs tens of microseconds a call; a test pins it to pymap3d within a millimetre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d

from fgw_service.flight.fields import Annotated, Field, Number, check_fields

__all__ = ["GeoFrame", "enu_to_ned", "ned_to_enu"]

# WGS-84 (NIMA TR8350.2): semi-major axis and first eccentricity squared; the same ellipsoid as
# pymap3d's default and JSBSim's FGLocation.
_WGS84_A_M = 6378137.0
_WGS84_F = 1.0 / 298.257223563
_WGS84_E2 = _WGS84_F * (2.0 - _WGS84_F)


def _as_vector3(value: object, name: str) -> np.ndarray:
    """Return ``value`` as a finite float array whose last axis has length 3."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a sequence of 3 numbers, got {value!r}") from exc
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have 3 components (last axis), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def enu_to_ned(enu_m: object) -> np.ndarray:
    """Venue ENU (east, north, up) to MAVLink local NED (north, east, down), shape (..., 3)."""
    v = _as_vector3(enu_m, "enu_m")
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def ned_to_enu(ned_m: object) -> np.ndarray:
    """MAVLink local NED (north, east, down) to venue ENU (east, north, up), shape (..., 3)."""
    v = _as_vector3(ned_m, "ned_m")
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


@dataclass(frozen=True)
class GeoFrame:
    """The venue frame anchored at a geodetic home point (the venue origin, on the ground): a
    scenario's ``venue.home``.

    Args:
        lat_deg: home latitude, degrees, in [-90, 90].
        lon_deg: home longitude, degrees, in [-180, 180].
        alt_m: home altitude above the WGS-84 ellipsoid, metres (the ground level of the venue).
    """

    lat_deg: Annotated[Number, Field(ge=-90, le=90, description="home latitude, degrees")] = 41.1780
    lon_deg: Annotated[
        Number, Field(ge=-180, le=180, description="home longitude, degrees")
    ] = -8.5980
    alt_m: Annotated[Number, Field(description="home altitude above WGS-84, metres")] = 0.0

    def __post_init__(self) -> None:
        check_fields(self)
        lat = math.radians(self.lat_deg)
        lon = math.radians(self.lon_deg)
        x0, y0, z0 = _geodetic_rad_to_ecef(lat, lon, float(self.alt_m))
        sl, cl = math.sin(lat), math.cos(lat)
        so, co = math.sin(lon), math.cos(lon)
        # ECEF -> ENU rotation rows (east, north, up) at home.
        object.__setattr__(self, "_origin_ecef", (x0, y0, z0))
        object.__setattr__(
            self, "_rot", ((-so, co, 0.0), (-sl * co, -sl * so, cl), (cl * co, cl * so, sl))
        )

    @classmethod
    def from_home(cls, home: object) -> GeoFrame:
        """The frame itself, or one built from any object with ``lat_deg``, ``lon_deg`` and
        ``alt_m``."""
        if isinstance(home, GeoFrame):
            return home
        try:
            return cls(float(home.lat_deg), float(home.lon_deg), float(home.alt_m))  # type: ignore[attr-defined]
        except AttributeError as exc:
            raise TypeError(f"home must have lat_deg, lon_deg and alt_m, got {home!r}") from exc

    # --- pymap3d conversions (any shape (..., 3) or scalars) ---------------------------------

    def enu_to_geodetic(self, enu_m: object) -> np.ndarray:
        """Venue ENU metres to ``[lat_deg, lon_deg, alt_m]`` (same leading shape)."""
        v = _as_vector3(enu_m, "enu_m")
        lat, lon, alt = pymap3d.enu2geodetic(
            v[..., 0], v[..., 1], v[..., 2], self.lat_deg, self.lon_deg, self.alt_m
        )
        return np.stack([np.asarray(lat), np.asarray(lon), np.asarray(alt)], axis=-1)

    def geodetic_to_enu(self, lat_deg: object, lon_deg: object, alt_m: object) -> np.ndarray:
        """Geodetic degrees/metres to venue ENU metres, shape ``(..., 3)``."""
        lat = np.asarray(lat_deg, dtype=float)
        lon = np.asarray(lon_deg, dtype=float)
        alt = np.asarray(alt_m, dtype=float)
        for name, arr in (("lat_deg", lat), ("lon_deg", lon), ("alt_m", alt)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite, got {arr!r}")
        if np.any(np.abs(lat) > 90.0):
            raise ValueError(f"lat_deg must lie in [-90, 90], got {lat!r}")
        e, n, u = pymap3d.geodetic2enu(lat, lon, alt, self.lat_deg, self.lon_deg, self.alt_m)
        return np.stack([np.asarray(e), np.asarray(n), np.asarray(u)], axis=-1)

    def ned_to_geodetic(self, ned_m: object) -> np.ndarray:
        """MAVLink local NED metres to ``[lat_deg, lon_deg, alt_m]``."""
        return self.enu_to_geodetic(ned_to_enu(ned_m))

    def geodetic_to_ned(self, lat_deg: object, lon_deg: object, alt_m: object) -> np.ndarray:
        """Geodetic degrees/metres to MAVLink local NED metres."""
        return enu_to_ned(self.geodetic_to_enu(lat_deg, lon_deg, alt_m))

    # --- the flight loop's fast path ----------------------------------------------------------

    def geodetic_rad_to_enu(
        self, lat_rad: float, lon_rad: float, alt_m: float
    ) -> tuple[float, float, float]:
        """One point, geodetic radians/metres to venue ENU metres, on plain floats (fast path)."""
        x, y, z = _geodetic_rad_to_ecef(lat_rad, lon_rad, alt_m)
        x0, y0, z0 = self._origin_ecef  # type: ignore[attr-defined]
        dx, dy, dz = x - x0, y - y0, z - z0
        r = self._rot  # type: ignore[attr-defined]
        return (
            r[0][0] * dx + r[0][1] * dy,
            r[1][0] * dx + r[1][1] * dy + r[1][2] * dz,
            r[2][0] * dx + r[2][1] * dy + r[2][2] * dz,
        )

    def enu_velocity_from_ned(
        self, v_north: float, v_east: float, v_down: float
    ) -> tuple[float, float, float]:
        """A local NED velocity to ENU components (the venue is small: frames are parallel)."""
        return (v_east, v_north, -v_down)


def _geodetic_rad_to_ecef(lat: float, lon: float, alt_m: float) -> tuple[float, float, float]:
    sl = math.sin(lat)
    cl = math.cos(lat)
    n = _WGS84_A_M / math.sqrt(1.0 - _WGS84_E2 * sl * sl)
    return (
        (n + alt_m) * cl * math.cos(lon),
        (n + alt_m) * cl * math.sin(lon),
        (n * (1.0 - _WGS84_E2) + alt_m) * sl,
    )
