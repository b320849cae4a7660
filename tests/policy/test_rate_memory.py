"""The Minstrel-HT memory that makes positioning rate-adaptation aware, pinned against ns-3.

At the asymmetric scenario's balance point (the Backhaul -> FGW link at 520-530 m: 16.0206 dBm,
Friis at 5.15 GHz, no preamble-detection cliff, Yans) a link that starts there settles at HT
MCS 2, about 17 Mbit/s; a link that arrives there from 707 m (the FGW's start) usually stays at
MCS 1, about 11.3 Mbit/s, for as long as it stays, whether it jumps there or is flown there at
10 m/s. ns-3 3.44 does the same, and both unlock about as often after an overshoot towards the
Backhaul (the ``tests/data/ns3/`` files below, 20 runs each, are compared run by run: the share
of runs that end at the lower rate). Where the FGW comes from decides what its links deliver,
not only where it ends.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fgw_service.radio.calibration import read_reference
from fgw_service.world import make_link
from tests.policy.conftest import scenario

DATA = Path(__file__).resolve().parents[1] / "data" / "ns3"
#: a run "stays locked" when its last 10 s average below this (MCS 1 gives 11.3, MCS 2 17.0)
LOCKED_BELOW_MBPS = 14.0


def _ns3(name: str) -> tuple[list[float], dict[str, str], float]:
    """Per-run final levels (mean of the last 10 one-second bins), the command's options and
    the transmit power of one reference file."""
    ref = read_reference(DATA / f"{name}.csv")
    runs = [k for k in ref.rows[0] if k.startswith("mbps_run")]
    finals = [float(np.mean([r[k] for r in ref.rows[-10:]])) for k in runs]
    flags = [a[2:] for a in ref.command.split() if a.startswith("--") and "=" in a]
    options = dict(f.split("=", 1) for f in flags)
    return finals, options, ref.params.tx_power_dbm


def _distance_at(options: dict[str, str]):
    """The harness's distance as a function of time: a step, or a piecewise-linear path."""
    if "path" in options:
        pts = [tuple(map(float, p.split(":"))) for p in options["path"].split(",")]
        ts, ds = zip(*pts, strict=True)
        return lambda t: np.interp(t, ts, ds)
    a, b, at = float(options["fromM"]), float(options["toM"]), float(options["atS"])
    return lambda t: np.where(t < at, a, b)


def _model_finals(name: str, options: dict[str, str], link_index: int, seeds: int) -> list[float]:
    s = scenario("asymmetric")
    distance = _distance_at(options)
    seconds = int(float(options["seconds"]))
    finals = []
    for seed in range(seeds):
        link = make_link(s, link_index, seed)
        per_s = []
        for sec in range(seconds):
            t = sec + np.arange(10) * 0.1  # each 0.1 s sample at the distance set at its start
            per_s.append(link.advance(distance(t), 0.1).throughput_mbps)
        finals.append(float(np.mean(per_s[-10:])))
    return finals


@pytest.mark.parametrize(
    ("name", "link_index"),
    [
        ("step_707_530_yans_nopd_20runs", 0),  # jump from the FGW's start to the balance point
        ("path_707_520_yans_nopd", 0),  # flown there at 10 m/s
        ("path_707_200_520_yans_nopd", 0),  # overshoot to 200 m and back
        ("path_707_906_yans_20.77dbm_nopd", 1),  # the FGW -> FAP link, degrading
    ],
)
def test_links_that_arrive_lock_as_often_as_in_ns3(name: str, link_index: int) -> None:
    ns3, options, tx_power_dbm = _ns3(name)
    assert tx_power_dbm == pytest.approx(scenario("asymmetric").links[link_index].tx_power_dbm)
    model = _model_finals(name, options, link_index, seeds=20)
    ns3_locked = np.mean([v < LOCKED_BELOW_MBPS for v in ns3])
    model_locked = np.mean([v < LOCKED_BELOW_MBPS for v in model])
    # 20 runs each: a binomial share's standard deviation is at most 0.11
    assert abs(model_locked - ns3_locked) <= 0.25, (name, ns3_locked, model_locked)


def test_the_same_place_with_another_history_delivers_more() -> None:
    s = scenario("asymmetric")
    arrived = make_link(s, 0, 0)
    arrived.advance(np.full(50, 707.0), 0.1)
    arrived.advance(np.full(10, 530.0), 0.1)
    locked = np.mean([arrived.advance(np.full(10, 530.0), 0.1).throughput_mbps for _ in range(20)])
    fresh = make_link(s, 0, 0)
    fresh.advance(np.full(30, 530.0), 0.1)
    settled = np.mean([fresh.advance(np.full(10, 530.0), 0.1).throughput_mbps for _ in range(10)])
    assert locked < 12.0  # MCS 1
    assert settled > 15.5  # MCS 2: the same place, a fresh link
