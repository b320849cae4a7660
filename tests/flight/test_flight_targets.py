"""The issue's flight targets: hover, a 25 m step, the speed limit, long random flights."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.flight import FlightLimits, Multirotor, Venue


def _fly(v: Multirotor, seconds: float, dt: float = 0.05) -> np.ndarray:
    """Advance and record (t, x, y, z, speed, tilt_deg, agl) every dt."""
    rows = []
    for _ in range(int(round(seconds / dt))):
        v.advance(dt)
        s = v.state
        rows.append(
            (s.time_s, *s.position_m, s.speed_mps, math.degrees(s.tilt_rad), s.altitude_agl_m)
        )
    return np.array(rows)


def test_hover_at_40_m_holds_within_half_a_metre_for_60_s() -> None:
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue())
    rec = _fly(v, 60.0, dt=0.1)
    dev = rec[:, 1:4] - [500.0, 500.0, 40.0]
    assert np.hypot(dev[:, 0], dev[:, 1]).max() < 0.5
    assert np.abs(dev[:, 2]).max() < 0.5
    assert rec[-1, 0] == pytest.approx(60.0)


@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.0, -1.0), (math.sqrt(0.5), math.sqrt(0.5))])
def test_25_m_step_settles_within_1_m_in_6_s_with_little_overshoot(
    direction: tuple[float, float],
) -> None:
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue())
    target = np.array([500.0 + 25 * direction[0], 500.0 + 25 * direction[1], 40.0])
    v.set_position_target(target)
    rec = _fly(v, 12.0)
    err = np.linalg.norm(rec[:, 1:4] - target, axis=1)
    outside = np.nonzero(err > 1.0)[0]
    settle_s = rec[outside[-1] + 1, 0] if len(outside) else 0.0
    assert settle_s <= 6.0
    along = (rec[:, 1:3] - 500.0) @ np.array(direction)
    assert along.max() - 25.0 <= 2.0
    # it is a real vehicle: it takes seconds, not a teleport
    assert settle_s > 3.0


def test_200_m_leg_never_exceeds_the_speed_limit_by_5_percent() -> None:
    limits = FlightLimits()
    v = Multirotor(start_m=(100.0, 500.0, 40.0), venue=Venue(), limits=limits)
    v.set_position_target((300.0, 500.0, 40.0))
    rec = _fly(v, 35.0)
    assert rec[:, 4].max() <= 1.05 * limits.max_speed_mps
    # the leg is flown at (about) the limit, and arrives
    assert rec[:, 4].max() >= 0.95 * limits.max_speed_mps
    assert abs(rec[-1, 1] - 300.0) < 0.5


def test_tight_limits_bound_speed_and_tilt() -> None:
    limits = FlightLimits(max_speed_mps=5.0, max_tilt_deg=10.0, max_accel_mps2=4.0)
    v = Multirotor(start_m=(100.0, 100.0, 40.0), venue=Venue(), limits=limits)
    v.set_position_target((300.0, 250.0, 40.0))  # 250 m at 5 m/s: 50 s of cruise
    rec = _fly(v, 60.0)
    assert rec[:, 4].max() <= 1.05 * 5.0
    assert rec[:, 5].max() <= 10.0 + 0.5
    assert np.linalg.norm(rec[-1, 1:3] - [300.0, 250.0]) < 1.0


def test_600_s_of_random_setpoints_across_the_venue() -> None:
    """No divergence, never below 5 m above ground, tilt within ANGLE_MAX."""
    rng = np.random.default_rng(7)
    venue = Venue(1000.0, 1000.0)
    limits = FlightLimits()
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue, limits=limits)
    worst_agl, worst_tilt, worst_speed = math.inf, 0.0, 0.0
    for _ in range(60):
        target = (rng.uniform(0, 1000), rng.uniform(0, 1000), 40.0)
        v.set_position_target(target)
        rec = _fly(v, 10.0, dt=0.1)
        assert np.all(np.isfinite(rec))
        worst_agl = min(worst_agl, rec[:, 6].min())
        worst_tilt = max(worst_tilt, rec[:, 5].max())
        worst_speed = max(worst_speed, rec[:, 4].max())
        x, y, z = rec[-1, 1:4]
        assert -1.0 <= x <= 1001.0 and -1.0 <= y <= 1001.0 and 35.0 < z < 45.0
    assert v.time_s == pytest.approx(600.0)
    assert worst_agl >= 5.0
    assert worst_tilt <= limits.max_tilt_deg
    assert worst_speed <= 1.05 * limits.max_speed_mps


def test_random_setpoints_in_all_three_axes_keep_5_m_above_ground() -> None:
    """Targets anywhere in the venue box, down to its 5 m floor: no undershoot below it."""
    rng = np.random.default_rng(3)
    venue = Venue(1000.0, 1000.0)
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue)
    worst_agl = math.inf
    for _ in range(30):
        target = (
            rng.uniform(0, 1000),
            rng.uniform(0, 1000),
            rng.uniform(venue.min_altitude_m, venue.max_altitude_m),
        )
        v.set_position_target(target)
        rec = _fly(v, 10.0, dt=0.1)
        assert np.all(np.isfinite(rec))
        worst_agl = min(worst_agl, rec[:, 6].min())
    assert worst_agl >= 5.0


def test_600_s_of_random_setpoints_in_wind_and_turbulence() -> None:
    """8 m/s wind with moderate turbulence (MIL-F-8785C: 30 kt at 20 ft, gusts of several m/s):
    no divergence, never below 5 m, lean within ANGLE_MAX; gusts may push the ground speed past
    the path's limit (no autopilot prevents that), but not far, and the hover point is held."""
    from fgw_service.flight import WindSettings

    rng = np.random.default_rng(11)
    limits = FlightLimits()
    wind = WindSettings(speed_mps=8.0, from_deg=225.0, turbulence="moderate")
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue(), limits=limits, wind=wind, seed=4)
    worst_agl, worst_tilt, worst_speed = math.inf, 0.0, 0.0
    for _ in range(60):
        target = (rng.uniform(0, 1000), rng.uniform(0, 1000), 40.0)
        v.set_position_target(target)
        rec = _fly(v, 10.0, dt=0.1)
        assert np.all(np.isfinite(rec))
        worst_agl = min(worst_agl, rec[:, 6].min())
        worst_tilt = max(worst_tilt, rec[:, 5].max())
        worst_speed = max(worst_speed, rec[:, 4].max())
    assert worst_agl >= 5.0
    assert worst_tilt <= limits.max_tilt_deg + 0.5
    assert worst_speed <= 1.15 * limits.max_speed_mps
    v.set_position_target((500.0, 500.0, 40.0))
    v.advance(90.0)
    rec = _fly(v, 30.0, dt=0.1)
    err = np.linalg.norm(rec[:, 1:4] - [500.0, 500.0, 40.0], axis=1)
    assert err.max() < 1.0
