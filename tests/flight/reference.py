"""The reference flights: 120 s of fixed setpoints flown by three vehicles, recorded before the
flight model was made faster, so that any later change to the controller or the stepping can
show it flies the same paths (issue 15: "reproduced within 0.1 m").

The three flights, each sampled every 0.1 s (position and velocity, venue ENU):

* ``calm``: still air; a position setpoint every 10 s, anywhere in the venue box in all three
  axes (seeded), then a velocity command, timed waypoints and a hover;
* ``wind``: 6 m/s of steady wind from 300 degrees; position setpoints at the flight altitude;
* ``rest``: hovers, one 25 m step at 60 s, then hovers again (the case a vehicle at rest is in).

``tests/flight/test_reference.py`` flies them again and compares. Re-record only when a change
is *meant* to alter flight, and say why in the commit::

    .venv/bin/python -m tests.flight.reference     # rewrites tests/data/flight/reference.json.gz
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path
from typing import Any

import numpy as np

from fgw_service.flight import Multirotor, Venue, Waypoint, WindSettings

PATH = Path(__file__).resolve().parent.parent / "data" / "flight" / "reference.json.gz"
DURATION_S = 120.0
SAMPLE_S = 0.1
FLIGHTS = ("calm", "wind", "rest")


def _calm(v: Multirotor, t: float, rng: np.random.Generator) -> None:
    if t < 70.0:
        v.set_position_target(
            (rng.uniform(0.0, 1000.0), rng.uniform(0.0, 1000.0), rng.uniform(5.0, 100.0))
        )
    elif t < 80.0:
        v.set_velocity_target((4.0, -3.0, 1.0))  # times out after 3 s: a stop
    elif t < 90.0:
        x, y, _ = v.position_m()
        v.follow([Waypoint(t + 10.0, (x + 60.0, y + 40.0)), Waypoint(t + 20.0, (x, y + 40.0))])
    elif t >= 110.0:
        x, y, z = v.position_m()
        v.set_position_target((x - 30.0, y, z))


def _wind(v: Multirotor, t: float, rng: np.random.Generator) -> None:
    v.set_position_target((rng.uniform(100.0, 900.0), rng.uniform(100.0, 900.0), 40.0))


def _rest(v: Multirotor, t: float, rng: np.random.Generator) -> None:
    if t == 60.0:
        v.set_position_target((525.0, 500.0, 40.0))


def vehicles() -> dict[str, Multirotor]:
    """The three vehicles at their starts."""
    return {
        "calm": Multirotor(name="calm", start_m=(500.0, 500.0, 40.0), venue=Venue()),
        "wind": Multirotor(
            name="wind",
            start_m=(500.0, 500.0, 40.0),
            venue=Venue(),
            wind=WindSettings(speed_mps=6.0, from_deg=300.0),
        ),
        "rest": Multirotor(name="rest", start_m=(500.0, 500.0, 40.0), venue=Venue()),
    }


def fly(name: str) -> dict[str, list[list[float]]]:
    """One reference flight: setpoints every 10 s, the state every 0.1 s, at full precision."""
    v = vehicles()[name]
    script = {"calm": _calm, "wind": _wind, "rest": _rest}[name]
    rng = np.random.default_rng(FLIGHTS.index(name) + 5)
    per_setpoint = round(10.0 / SAMPLE_S)
    positions, velocities = [], []
    for k in range(round(DURATION_S / SAMPLE_S)):
        if k % per_setpoint == 0:
            script(v, k * SAMPLE_S, rng)
        v.advance(SAMPLE_S)
        s = v.state
        positions.append([float(c) for c in s.position_m])
        velocities.append([float(c) for c in s.velocity_mps])
    return {"positions_m": positions, "velocities_mps": velocities}


def record() -> dict[str, Any]:
    return {name: fly(name) for name in FLIGHTS}


def load() -> dict[str, Any]:
    with gzip.open(PATH, "rt", encoding="utf-8") as fh:
        return json.load(fh)


def main() -> None:
    PATH.parent.mkdir(parents=True, exist_ok=True)
    data = record()
    tmp = PATH.with_suffix(".tmp")
    with gzip.GzipFile(tmp, "wb", mtime=0) as fh:
        fh.write(json.dumps(data).encode("utf-8"))
    tmp.replace(PATH)
    print(f"wrote {PATH}")


if __name__ == "__main__":
    main()
