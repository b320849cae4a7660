"""Frames: venue ENU <-> MAVLink NED <-> geodetic, and the flight loop's fast path."""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest

from fgw_service.flight import GeoFrame, enu_to_ned, ned_to_enu

HOME = GeoFrame(41.1780, -8.5980, 120.0)


def test_enu_ned_axes_and_round_trip() -> None:
    # 10 m east, 20 m north, 30 m up is north 20, east 10, down -30 in MAVLink's local NED.
    np.testing.assert_allclose(enu_to_ned([10.0, 20.0, 30.0]), [20.0, 10.0, -30.0])
    pts = np.random.default_rng(0).uniform(-1000, 1000, size=(50, 3))
    np.testing.assert_allclose(ned_to_enu(enu_to_ned(pts)), pts)


def test_geodetic_round_trip_over_the_venue() -> None:
    pts = np.random.default_rng(1).uniform([0, 0, 0], [1000, 1000, 120], size=(100, 3))
    lla = HOME.enu_to_geodetic(pts)
    back = HOME.geodetic_to_enu(lla[:, 0], lla[:, 1], lla[:, 2])
    np.testing.assert_allclose(back, pts, atol=1e-6)
    ned = enu_to_ned(pts)
    np.testing.assert_allclose(HOME.geodetic_to_ned(*HOME.ned_to_geodetic(ned).T), ned, atol=1e-6)


def test_geodetic_magnitudes() -> None:
    # The origin is home itself; 1000 m north is about 0.009 deg of latitude (111 km per deg).
    lat, lon, alt = HOME.enu_to_geodetic([0.0, 0.0, 0.0])
    assert (lat, lon, alt) == pytest.approx((41.1780, -8.5980, 120.0))
    lat_n, lon_n, _ = HOME.enu_to_geodetic([0.0, 1000.0, 0.0])
    assert (lat_n - 41.1780) * 111_050 == pytest.approx(1000.0, rel=2e-3)
    assert lon_n == pytest.approx(-8.5980, abs=1e-9)
    _, lon_e, _ = HOME.enu_to_geodetic([1000.0, 0.0, 0.0])
    assert (lon_e + 8.5980) * 111_320 * math.cos(math.radians(41.178)) == pytest.approx(
        1000.0, rel=3e-3
    )


def test_fast_path_matches_pymap3d_within_a_millimetre() -> None:
    rng = np.random.default_rng(2)
    for x, y, z in rng.uniform([-200, -200, 0], [1200, 1200, 150], size=(200, 3)):
        lat, lon, alt = pymap3d.enu2geodetic(x, y, z, HOME.lat_deg, HOME.lon_deg, HOME.alt_m)
        e, n, u = HOME.geodetic_rad_to_enu(math.radians(lat), math.radians(lon), alt)
        assert abs(e - x) < 1e-3 and abs(n - y) < 1e-3 and abs(u - z) < 1e-3


@pytest.mark.parametrize("bad", [[float("nan"), 0, 0], [0, float("inf"), 0], [1, 2]])
def test_bad_vectors_are_rejected(bad: list[float]) -> None:
    with pytest.raises(ValueError, match="enu_m"):
        HOME.enu_to_geodetic(bad)
    with pytest.raises(ValueError, match="ned_m"):
        ned_to_enu(bad)


def test_bad_home_is_rejected() -> None:
    with pytest.raises(ValueError, match="lat_deg"):
        GeoFrame(91.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="alt_m"):
        GeoFrame(0.0, 0.0, float("nan"))
    with pytest.raises(TypeError, match="home"):
        GeoFrame.from_home(object())
