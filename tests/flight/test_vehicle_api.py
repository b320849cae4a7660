"""The vehicle API the env and the SITL use: setpoints, modes, take-off/landing, waypoints,
reset, wind, and the fleet's lock-step clock."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.flight import (
    CommandRefused,
    Fleet,
    FlightLimits,
    GeoFrame,
    Multirotor,
    Venue,
    Waypoint,
    WindSettings,
)


@pytest.fixture(scope="module")
def venue() -> Venue:
    return Venue(1000.0, 1000.0)


@pytest.mark.parametrize(
    "bad", [(float("nan"), 10.0, 40.0), (10.0, float("inf"), 40.0), (10.0, 10.0, -math.inf)]
)
def test_non_finite_setpoints_raise_and_leave_the_flight_intact(bad, venue) -> None:
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue)
    v.set_position_target((510.0, 500.0, 40.0))
    with pytest.raises(ValueError, match="position_m"):
        v.set_position_target(bad)
    with pytest.raises(ValueError, match="velocity_mps"):
        v.set_velocity_target(bad)
    v.advance(10.0)
    assert np.allclose(v.state.position_m, [510.0, 500.0, 40.0], atol=0.3)


def test_wrong_shapes_and_types_raise() -> None:
    v = Multirotor(start_m=(0.0, 0.0, 40.0))
    with pytest.raises(ValueError, match="position_m"):
        v.set_position_target((1.0, 2.0))
    with pytest.raises(TypeError, match="position_m"):
        v.set_position_target(5.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dt_s"):
        v.advance(-1.0)
    with pytest.raises(ValueError, match="out_of_venue"):
        Multirotor(out_of_venue="wrap")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="control_rate_hz"):
        Multirotor(sim_rate_hz=120.0, control_rate_hz=50.0)
    with pytest.raises(ValueError, match="max_speed_mps"):
        FlightLimits(max_speed_mps=0.0)
    with pytest.raises(ValueError, match="max_tilt_deg"):
        FlightLimits(max_tilt_deg=float("nan"))


def test_out_of_venue_setpoints_are_clamped(venue) -> None:
    v = Multirotor(start_m=(990.0, 500.0, 40.0), venue=venue, out_of_venue="clamp")
    used = v.set_position_target((1100.0, -50.0, 2.0))
    np.testing.assert_allclose(used, [1000.0, 0.0, venue.min_altitude_m])
    v.advance(120.0)
    s = v.state
    np.testing.assert_allclose(s.position_m, [1000.0, 0.0, venue.min_altitude_m], atol=0.3)
    assert s.altitude_agl_m >= venue.min_altitude_m - 0.3


def test_out_of_venue_setpoints_raise_when_configured(venue) -> None:
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue, out_of_venue="error")
    v.set_position_target((520.0, 500.0, 40.0))
    with pytest.raises(ValueError, match=r"position_m outside the venue: x = 1001"):
        v.set_position_target((1001.0, 500.0, 40.0))
    with pytest.raises(ValueError, match="z = 200"):
        v.set_position_target((500.0, 500.0, 200.0))
    v.advance(15.0)  # the earlier, valid target still flies
    assert np.allclose(v.state.position_m, [520.0, 500.0, 40.0], atol=0.3)


def test_velocity_target_is_limited_and_times_out_like_guided(venue) -> None:
    limits = FlightLimits()
    v = Multirotor(start_m=(100.0, 500.0, 40.0), venue=venue, limits=limits)
    used = v.set_velocity_target((30.0, 0.0, 5.0))
    np.testing.assert_allclose(used, [limits.max_speed_mps, 0.0, limits.climb_rate_mps])
    v.set_velocity_target((4.0, 3.0, 0.0))
    v.advance(2.9)
    s = v.state
    assert s.mode == "velocity"
    assert s.velocity_mps[:2] == pytest.approx([4.0, 3.0], abs=0.5)
    v.advance(15.0)  # no new command for > 3 s: it stops and holds
    s = v.state
    assert s.mode == "position" and s.speed_mps < 0.2
    stopped_at = s.position_m.copy()
    v.advance(5.0)
    assert np.linalg.norm(v.state.position_m - stopped_at) < 0.2


def test_velocity_target_stops_at_the_venue_edge(venue) -> None:
    v = Multirotor(start_m=(980.0, 500.0, 40.0), venue=venue)
    for _ in range(10):
        v.set_velocity_target((8.0, 0.0, 0.0))
        v.advance(1.0)
    assert v.state.position_m[0] <= 1000.0 + 1.5


def test_takeoff_hover_and_landing_from_a_pad(venue) -> None:
    v = Multirotor(start_m=(50.0, 60.0, 0.0), airborne=False, venue=venue)
    s = v.state
    assert s.landed and not s.armed and s.mode == "landed"
    assert s.position_m[2] == pytest.approx(0.15, abs=0.02)
    with pytest.raises(CommandRefused, match="not armed"):
        v.takeoff(30.0)
    with pytest.raises(CommandRefused, match="take off first"):
        v.set_position_target((60.0, 60.0, 30.0))
    v.advance(5.0)  # sitting disarmed: nothing moves, time passes
    assert v.time_s == pytest.approx(5.0) and v.state.landed
    v.arm()
    v.takeoff(30.0)
    climb = []
    for _ in range(25):
        v.advance(1.0)
        climb.append(v.state.velocity_mps[2])
    assert max(climb) <= FlightLimits().climb_rate_mps * 1.05
    s = v.state
    assert not s.landed and s.armed and s.mode == "position"
    np.testing.assert_allclose(s.position_m, [50.0, 60.0, 30.0], atol=0.3)
    with pytest.raises(CommandRefused, match="in flight"):
        v.disarm()
    v.land()
    sink = []
    for _ in range(60):
        v.advance(1.0)
        sink.append(-v.state.velocity_mps[2])
        if v.landed:
            break
    s = v.state
    assert s.landed and not s.armed and s.mode == "landed"
    assert max(sink) <= FlightLimits().descent_rate_mps * 1.05
    assert s.position_m[2] == pytest.approx(0.15, abs=0.03)
    assert np.hypot(s.position_m[0] - 50.0, s.position_m[1] - 60.0) < 0.3
    # again, from the ground
    v.arm()
    v.takeoff(10.0)
    v.advance(15.0)
    assert v.state.position_m[2] == pytest.approx(10.0, abs=0.3)


def test_waypoints_are_flown_on_time_when_the_legs_are_feasible(venue) -> None:
    v = Multirotor(start_m=(600.0, 600.0, 40.0), venue=venue)
    # hover 20 s, then 100 m east at 5 m/s, then 60 m north at 3 m/s
    wps = [
        Waypoint(20.0, (600.0, 600.0)),
        Waypoint(40.0, (700.0, 600.0)),
        Waypoint(60.0, (700.0, 660.0, 40.0)),
    ]
    v.follow(wps)
    v.advance(20.0)
    assert np.allclose(v.state.position_m, [600.0, 600.0, 40.0], atol=0.2)
    v.advance(10.0)  # mid-leg: 650 m, give or take the lag of a real vehicle
    assert abs(v.state.position_m[0] - 650.0) < 3.0
    v.advance(10.0)
    assert np.linalg.norm(v.state.position_m - [700.0, 600.0, 40.0]) < 3.0
    v.advance(30.0)  # after the last waypoint it holds there
    s = v.state
    assert np.linalg.norm(s.position_m - [700.0, 660.0, 40.0]) < 0.3 and s.speed_mps < 0.2


def test_waypoints_validation(venue) -> None:
    v = Multirotor(start_m=(600.0, 600.0, 40.0), venue=venue, out_of_venue="error")
    v.advance(5.0)
    with pytest.raises(ValueError, match=r"waypoints\[1\]\.t_s = 3 s must exceed"):
        v.follow([Waypoint(8.0, (600.0, 600.0)), Waypoint(3.0, (650.0, 600.0))])
    with pytest.raises(ValueError, match=r"waypoints\[1\]\.position_m outside"):
        v.follow([Waypoint(10.0, (600.0, 600.0)), Waypoint(20.0, (1600.0, 600.0))])
    with pytest.raises(ValueError, match="position_m"):
        Waypoint(1.0, (float("nan"), 0.0))
    with pytest.raises(ValueError, match="empty"):
        v.follow([])


def test_fast_waypoint_legs_are_flown_late_within_limits(venue) -> None:
    v = Multirotor(start_m=(100.0, 500.0, 40.0), venue=venue)
    v.follow([Waypoint(10.0, (400.0, 500.0))])  # 30 m/s asked, 10 m/s allowed
    top = 0.0
    for _ in range(50):
        v.advance(1.0)
        top = max(top, v.state.speed_mps)
    assert top <= 10.5
    assert abs(v.state.position_m[0] - 400.0) < 0.5


def test_reset_reuses_the_model_and_reproduces_the_flight(venue) -> None:
    v = Multirotor(start_m=(200.0, 200.0, 40.0), venue=venue)
    v.set_position_target((240.0, 230.0, 45.0))
    v.advance(8.0)
    first = v.state.position_m.copy()
    fdm = v._fdm
    v.reset(start_m=(200.0, 200.0, 40.0))
    assert v._fdm is fdm and v.time_s == 0.0
    np.testing.assert_allclose(v.state.position_m, [200.0, 200.0, 40.0], atol=1e-6)
    v.set_position_target((240.0, 230.0, 45.0))
    v.advance(8.0)
    np.testing.assert_array_equal(v.state.position_m, first)  # bit for bit, in still air
    v.reset(start_m=(10.0, 20.0, 0.0), airborne=False)
    assert v.state.landed and not v.armed


def test_steady_wind_is_held_against_and_turbulence_follows_the_seed(venue) -> None:
    wind = WindSettings(speed_mps=8.0, from_deg=270.0, turbulence="moderate")
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue, wind=wind, seed=11)
    v.advance(60.0)
    s = v.state
    assert np.linalg.norm(s.position_m - [500.0, 500.0, 40.0]) < 0.5
    # a west wind pushes east: the vehicle leans west (roll left with heading north)
    assert s.attitude_rad[0] < 0.0
    w = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue, wind=wind, seed=11)
    w.advance(60.0)
    np.testing.assert_array_equal(w.state.position_m, s.position_m)
    u = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue, wind=wind, seed=12)
    u.advance(60.0)
    assert not np.array_equal(u.state.position_m, s.position_m)
    with pytest.raises(ValueError, match="turbulence"):
        WindSettings(turbulence="hurricane")  # type: ignore[arg-type]


def test_state_fields_and_geodetic_position(venue) -> None:
    home = GeoFrame(41.1780, -8.5980, 50.0)
    v = Multirotor(start_m=(100.0, 200.0, 40.0), venue=venue, home=home, heading_deg=90.0)
    v.advance(2.0)
    s = v.state
    assert s.time_s == pytest.approx(2.0)
    assert s.position_m.shape == (3,) and s.velocity_mps.shape == (3,)
    assert s.attitude_rad[2] == pytest.approx(math.pi / 2, abs=0.01)  # heading east
    assert s.armed and not s.landed and s.mode == "position"
    lat, lon, alt = home.enu_to_geodetic(s.position_m)
    assert s.geodetic == pytest.approx((lat, lon, alt), abs=1e-7)
    assert s.altitude_agl_m == pytest.approx(40.0, abs=0.1)


def test_fleet_shares_one_clock_and_samples_the_flown_paths(venue) -> None:
    vs = [
        Multirotor(name=f"u{i}", start_m=(100.0 * (i + 1), 500.0, 40.0), venue=venue)
        for i in range(3)
    ]
    fleet = Fleet(vs)
    vs[0].set_position_target((125.0, 500.0, 40.0))
    traj = fleet.advance(duration_s=1.0, sample_interval_s=0.1)
    assert traj.positions_m.shape == (10, 3, 3)
    np.testing.assert_allclose(traj.times_s, np.arange(1, 11) * 0.1)
    assert fleet.time_s == pytest.approx(1.0) and all(v.time_s == pytest.approx(1.0) for v in vs)
    x0 = traj.positions_m[:, 0, 0]
    assert np.all(np.diff(x0) >= -1e-9) and 100.0 < x0[-1] < 105.0  # accelerating, not teleported
    assert traj.distances_m(0, 1).shape == (10,)
    gap = traj.positions_m[:, 0] - traj.positions_m[:, 1]
    np.testing.assert_allclose(traj.distances_m(0, 1), np.linalg.norm(gap, axis=1))
    times, positions = traj
    assert times is traj.times_s and positions is traj.positions_m
    traj = fleet.advance(duration_s=9.0, sample_interval_s=0.5)
    assert traj.positions_m.shape == (18, 3, 3)
    assert traj.positions_m[-1, 0, 0] == pytest.approx(125.0, abs=1.0)
    with pytest.raises(ValueError, match="sample_interval_s"):
        fleet.advance(1.0, sample_interval_s=0.001)
    with pytest.raises(ValueError, match="duration_s"):
        fleet.advance(1.05, sample_interval_s=0.1)
    late = Multirotor(start_m=(0.0, 0.0, 40.0))
    late.advance(1.0)
    with pytest.raises(ValueError, match="one simulation time"):
        Fleet([Multirotor(start_m=(0.0, 0.0, 40.0)), late])


def test_settings_read_from_the_project_config() -> None:
    config = pytest.importorskip("fgw_service.config")
    fs = config.FlightSettings()
    limits = FlightLimits.from_settings(fs)
    assert limits.max_speed_mps == 10.0 and limits.max_accel_mps2 == 2.5
    assert limits.max_tilt_deg == 30.0
    assert limits.climb_rate_mps == 2.5 and limits.descent_rate_mps == 1.5
    venue = Venue.from_settings(config.Venue())
    assert (venue.width_m, venue.height_m) == (1000.0, 1000.0)
    wind = WindSettings.from_settings(fs.wind)
    assert not wind.enabled
    home = GeoFrame.from_home(config.Venue().home)
    assert home.lat_deg == pytest.approx(41.178)


def test_limits_can_change_in_flight_and_heading_can_be_set(venue) -> None:
    v = Multirotor(start_m=(100.0, 500.0, 40.0), venue=venue)
    v.limits = FlightLimits(max_speed_mps=4.0)
    v.set_position_target((200.0, 500.0, 40.0))
    top = 0.0
    for _ in range(20):
        v.advance(1.0)
        top = max(top, v.state.speed_mps)
    assert 3.8 <= top <= 4.2
    with pytest.raises(TypeError, match="limits"):
        v.limits = {"max_speed_mps": 3.0}  # type: ignore[assignment]
    v.set_heading_target(-90.0)
    v.advance(5.0)
    assert v.state.attitude_rad[2] == pytest.approx(-math.pi / 2, abs=0.02)  # MAVLink's range
    with pytest.raises(ValueError, match="heading_deg"):
        v.set_heading_target(float("nan"))


def test_advance_carries_remainders_and_the_fleet_guards_its_clock(venue) -> None:
    v = Multirotor(start_m=(100.0, 100.0, 40.0), venue=venue)
    for _ in range(300):
        v.advance(1.0 / 30.0)  # not a whole number of 1/80 s steps
    assert v.time_s == pytest.approx(10.0, abs=1.0 / v.sim_rate_hz)
    a = Multirotor(start_m=(100.0, 100.0, 40.0))
    b = Multirotor(start_m=(200.0, 100.0, 40.0))
    fleet = Fleet([a, b])
    a.advance(0.5)
    with pytest.raises(ValueError, match="one clock"):
        fleet.advance(1.0)


def test_hover_throttle_and_airspeed_in_wind(venue) -> None:
    still = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue)
    still.advance(5.0)
    s = still.state
    # 1.4 kg on 4 x 8 N rotors hovers at 1.4 * 9.8 / 32 = 43 % thrust
    assert s.throttle == pytest.approx(1.4 * 9.80 / 32.0, rel=0.01)
    assert s.airspeed_mps < 0.05
    windy = Multirotor(
        start_m=(500.0, 500.0, 40.0), venue=venue, wind=WindSettings(speed_mps=6.0, from_deg=0.0)
    )
    windy.advance(10.0)
    assert windy.state.airspeed_mps == pytest.approx(6.0, abs=0.1)
    assert windy.state.speed_mps < 0.05


def test_a_broken_flight_model_is_reported_not_flown_on(venue) -> None:
    from fgw_service.flight import FlightModelError

    v = Multirotor(name="fgw", start_m=(500.0, 500.0, 40.0), venue=venue)
    v.advance(1.0)
    v._fdm["atmosphere/wind-north-fps"] = float("nan")  # poison JSBSim's air
    with pytest.raises(FlightModelError, match="fgw: JSBSim's state is no longer finite"):
        v.advance(1.0)


@pytest.mark.parametrize("turbulence", ["none", "moderate"])
def test_a_reset_vehicle_flies_bit_for_bit_as_a_fresh_one_in_wind(venue, turbulence) -> None:
    wind = WindSettings(speed_mps=5.0, from_deg=30.0, turbulence=turbulence)

    def fly(v: Multirotor) -> np.ndarray:
        v.set_position_target((240.0, 230.0, 45.0))
        v.advance(8.0)
        return v.state.position_m.copy()

    fresh = fly(Multirotor(start_m=(200.0, 200.0, 40.0), venue=venue, seed=1, wind=wind))
    used = Multirotor(start_m=(500.0, 500.0, 40.0), venue=venue, seed=99, wind=wind)
    used.set_velocity_target((8.0, 3.0, 1.0))
    used.advance(3.3)
    used.reset(start_m=(200.0, 200.0, 40.0), seed=1)
    np.testing.assert_array_equal(fly(used), fresh)
    pad = Multirotor(start_m=(500.0, 500.0, 0.0), airborne=False, venue=venue, seed=5, wind=wind)
    pad.arm()
    pad.takeoff(20.0)
    pad.advance(13.7)
    pad.reset(start_m=(200.0, 200.0, 40.0), airborne=True, seed=1)
    np.testing.assert_array_equal(fly(pad), fresh)


def test_waypoints_in_the_past_place_the_path_as_ns3_does(venue) -> None:
    # at t = 10 s the ns-3 node would be half way from (100, 100) at 0 s to (200, 100) at 20 s
    v = Multirotor(start_m=(100.0, 100.0, 40.0), venue=venue)
    v.advance(10.0)
    v.follow([Waypoint(0.0, (100.0, 100.0)), Waypoint(20.0, (200.0, 100.0))])
    assert np.allclose(v.state.target_m, [150.0, 100.0, 40.0])
    v.advance(25.0)  # it flies to the path, then on to the end at 20 s and holds
    assert np.linalg.norm(v.state.position_m - [200.0, 100.0, 40.0]) < 0.3
    w = Multirotor(start_m=(300.0, 300.0, 40.0), venue=venue)
    w.advance(1.0)
    w.follow([Waypoint(0.0, (310.0, 300.0))])  # a single waypoint already due: fly there
    w.advance(10.0)
    assert np.linalg.norm(w.state.position_m - [310.0, 300.0, 40.0]) < 0.3


def test_a_waypoint_on_the_venue_edge_is_reached_without_overshoot(venue) -> None:
    """The paper's moving FAP turns at the venue's corner: the vehicle brakes into it and never
    leaves the venue (at constant speed it overshot by 4 m, a fence breach in the SITL), and
    still keeps the schedule."""
    v = Multirotor(start_m=(600.0, 600.0, 40.0), venue=venue)
    v.follow(
        [
            Waypoint(20.0, (600.0, 600.0)),
            Waypoint(91.0, (1000.0, 1000.0)),
            Waypoint(186.0, (700.0, 300.0)),
        ]
    )
    far = np.zeros(2)
    at = {}
    for t in range(1, 201):
        v.advance(1.0)
        p = v.state.position_m
        far = np.maximum(far, p[:2])
        at[t] = p[:2].copy()
    assert far.max() <= venue.width_m + 0.5, far
    assert np.linalg.norm(at[91] - [1000.0, 1000.0]) < 1.5
    assert np.linalg.norm(at[186] - [700.0, 300.0]) < 1.5
    assert np.linalg.norm(at[55] - [800.0, 800.0]) < 8.0  # mid-leg, on schedule give or take
