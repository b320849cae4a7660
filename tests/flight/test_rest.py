"""A vehicle at rest stops integrating (issue 15): it does so only when holding a fixed target
in still air, its state stays what integration gives within micrometres while it rests, and
its next command flies on from there as an integrated vehicle flies."""

from __future__ import annotations

import numpy as np

from fgw_service.flight import Multirotor, Venue, Waypoint, WindSettings

# what REST_M and REST_MPS leave to converge once a vehicle rests: a few micrometres
_REST_TOLERANCE_M = 3e-6


def _pair(**kwargs) -> tuple[Multirotor, Multirotor]:
    resting = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue(), **kwargs)
    flown = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue(), rest_skipping=False, **kwargs)
    return resting, flown


def _deviation_m(a: Multirotor, b: Multirotor) -> float:
    return float(np.abs(a.state.position_m - b.state.position_m).max())


def test_a_hovering_vehicle_rests_and_matches_integration() -> None:
    resting, flown = _pair()
    worst = 0.0
    for _ in range(120):
        resting.advance(0.5)
        flown.advance(0.5)
        assert resting.time_s == flown.time_s  # the same clock, bit for bit
        worst = max(worst, _deviation_m(resting, flown))
    assert resting.resting and not flown.resting
    assert worst <= _REST_TOLERANCE_M
    s, f = resting.state, flown.state
    assert np.abs(s.velocity_mps - f.velocity_mps).max() <= _REST_TOLERANCE_M
    assert abs(s.altitude_agl_m - f.altitude_agl_m) <= _REST_TOLERANCE_M
    resting.set_position_target((500.0, 500.0, 40.0))  # the target it holds: still at rest
    assert resting.resting
    # the next command wakes it, and it flies the move as the integrated vehicle does
    for v in (resting, flown):
        v.set_position_target((525.0, 490.0, 45.0))
    assert not resting.resting
    for _ in range(40):
        resting.advance(0.25)
        flown.advance(0.25)
        worst = max(worst, _deviation_m(resting, flown))
    assert worst <= 1e-5
    assert np.linalg.norm(resting.state.position_m - [525.0, 490.0, 45.0]) < 0.5


def test_a_hover_leg_rests_until_the_next_leg_is_due_and_wind_never_rests() -> None:
    resting, flown = _pair()
    for v in (resting, flown):  # hover where it is until 20 s, then a 40 m leg by 40 s
        v.follow([Waypoint(20.0, (500.0, 500.0)), Waypoint(40.0, (540.0, 500.0))])
        v.advance(19.0)
    assert resting.resting  # the target holds until the leg is due
    worst = _deviation_m(resting, flown)
    for _ in range(162):  # to 100 s
        resting.advance(0.5)
        flown.advance(0.5)
        worst = max(worst, _deviation_m(resting, flown))
        if abs(resting.time_s - 21.0) < 1e-9:
            assert not resting.resting  # woken at 20 s: flying the leg
    assert worst <= 1e-5
    assert np.linalg.norm(resting.state.position_m - [540.0, 500.0, 40.0]) < 0.3
    assert resting.resting  # past the last waypoint, settled
    windy = Multirotor(
        start_m=(500.0, 500.0, 40.0), venue=Venue(), wind=WindSettings(speed_mps=2.0)
    )
    windy.advance(60.0)
    assert not windy.resting
