"""PHY and aggregation against values printed by ns-3 3.44 itself (tests/data/ns3/).

``per_tables.csv``: ns-3's ErrorRateModel::GetChunkSuccessRate for the DATA field (table and
yans models, HT MCS 0-7, 32/1200/1466 bytes, -5..35 dB). ``aggregation_constant_mcs.csv``: MPDUs
per A-MPDU, PPDU duration and goodput of a loss-free link at each constant MCS.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from fgw_service.radio import Link, LinkParams, phy

DATA = Path(__file__).resolve().parent.parent / "data" / "ns3"


def _rows(name: str) -> list[dict[str, str]]:
    path = DATA / name
    if not path.exists():
        pytest.skip(f"{name} not committed")
    return list(csv.DictReader(ln for ln in path.read_text().splitlines()
                               if ln and not ln.startswith("#")))


def test_per_matches_ns3_error_rate_models():
    rows = _rows("per_tables.csv")
    assert len(rows) > 500
    for r in rows:
        mine = float(phy.per_mpdu(r["error_model"], float(r["snr_db"]), phy.ht_mcs(int(r["mcs"])),
                                  int(r["size_bytes"]), 20e6))
        assert mine == pytest.approx(float(r["per"]), abs=1e-6), r


def test_aggregation_and_goodput_match_ns3_at_constant_mcs():
    rows = _rows("aggregation_constant_mcs.csv")
    assert len(rows) == 8
    for r in rows:
        mcs = int(r["mcs"])
        link = Link(LinkParams(), "constant", constant_mcs=mcs, seed=1)
        n = int(link._max_n[mcs])
        assert n == int(r["max_mpdus_per_ppdu"])
        assert link._ampdu_dur[mcs, n] * 1e6 == pytest.approx(float(r["mean_ppdu_us"]), abs=1.0)
        link.advance([10.0] * 10, 0.1)
        rep = link.advance([10.0] * 30, 0.1)
        assert rep.throughput_mbps == pytest.approx(float(r["goodput_mbps"]), rel=0.005)
