"""The flight model flies the reference paths recorded before it was made faster (issue 15):
every vehicle within 0.1 m and 0.1 m/s of the recording, all 120 s (tests/flight/reference.py
says what the flights are and how to re-record them)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.flight import reference


@pytest.fixture(scope="module")
def recorded() -> dict:
    return reference.load()


@pytest.mark.parametrize("name", reference.FLIGHTS)
def test_reference_flight_is_reproduced_within_a_tenth_of_a_metre(name: str, recorded) -> None:
    want = {k: np.array(v) for k, v in recorded[name].items()}
    got = {k: np.array(v) for k, v in reference.fly(name).items()}
    assert got["positions_m"].shape == want["positions_m"].shape == (1200, 3)
    dev = np.linalg.norm(got["positions_m"] - want["positions_m"], axis=1)
    worst = int(np.argmax(dev))
    assert dev.max() <= 0.1, f"{name}: {dev.max():.3f} m off at t = {0.1 * (worst + 1):.1f} s"
    dv = np.linalg.norm(got["velocities_mps"] - want["velocities_mps"], axis=1)
    assert dv.max() <= 0.1, f"{name}: velocity {dv.max():.3f} m/s off"


def test_the_reference_flights_fly_somewhere(recorded) -> None:
    """The recording is of real flights (a still vehicle would pin nothing)."""
    for name in reference.FLIGHTS:
        p = np.array(recorded[name]["positions_m"])
        travelled = np.linalg.norm(np.diff(p, axis=0), axis=1).sum()
        assert travelled > 20.0, name
