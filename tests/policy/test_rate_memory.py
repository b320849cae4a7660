"""The Minstrel-HT memory that makes positioning rate-adaptation aware, pinned against ns-3.

At the asymmetric scenario's balance point (the Backhaul -> FGW link at 530 m: 16.0206 dBm,
Friis at 5.15 GHz, no preamble-detection cliff, Yans) a link that starts there settles at HT
MCS 2, about 17 Mbit/s; a link that arrives there from 707 m (the FGW's start) usually stays at
MCS 1, about 11.3 Mbit/s, for as long as it stays: ns-3 3.44 does the same
(``tests/data/ns3/step_707_530_yans_nopd.csv``: 4 of 5 runs stayed at 11.3 Mbit/s for 25 s).
Where the FGW comes from decides what its links deliver, not only where it ends.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from fgw_service.world import make_link
from tests.policy.conftest import scenario

NS3 = Path(__file__).resolve().parents[1] / "data" / "ns3" / "step_707_530_yans_nopd.csv"


def _ns3_final_per_run() -> list[float]:
    rows = list(csv.DictReader(ln for ln in NS3.open() if not ln.startswith("#")))
    last = rows[-10:]
    runs = [k for k in rows[0] if k.startswith("mbps_run")]
    return [float(np.mean([float(r[k]) for r in last])) for k in runs]


def test_arriving_from_afar_leaves_the_link_at_the_lower_rate_as_in_ns3() -> None:
    s = scenario("asymmetric")
    finals = []
    for seed in range(10):
        link = make_link(s, 0, seed)
        link.advance(np.full(50, 707.0), 0.1)
        per_s = [link.advance(np.full(10, 530.0), 0.1).throughput_mbps for _ in range(25)]
        finals.append(float(np.mean(per_s[-10:])))
    ns3 = _ns3_final_per_run()
    assert np.median(ns3) < 12.0 and np.median(finals) < 12.0  # MCS 1 in both
    assert abs(np.median(finals) - np.median(ns3)) <= 1.5
    fresh = make_link(s, 0, 0)
    fresh.advance(np.full(30, 530.0), 0.1)
    settled = np.mean([fresh.advance(np.full(10, 530.0), 0.1).throughput_mbps for _ in range(10)])
    assert settled > 15.5  # MCS 2: the same place, another history
