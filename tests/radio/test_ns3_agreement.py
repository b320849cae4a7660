"""The model against the committed ns-3 3.44 reference runs (no ns-3 needed).

Targets (issue 3, item 7):

* static curves, 25 m to the edge of coverage: the model's mean throughput (5 seeds) within
  max(10 %, 1.5 Mbit/s) of ns-3's at every distance, for each committed transmit power,
  propagation frequency and preamble-detection setting (Minstrel-HT; also the error models).
  ns-3 ran once per distance: where Minstrel-HT can lock into either of two MCSs, a point also
  agrees when one of up to 40 model runs falls within the tolerance (the same mode as ns-3's
  run); points where the ns-3 run itself stalled are not judged (see docs/radio.md). Both
  exceptions are counted and must stay rare;
* steps: the time to reach 90 % of the new steady level within a factor 1.5 of ns-3's;
* relay (two FAP flows through the FGW with IP forwarding): each flow within the same tolerance.

Each reference file's ``#`` header gives the settings it ran with; the model runs the same.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest

from fgw_service.radio import Link
from fgw_service.radio.calibration import (
    STEP_TIME_FACTOR,
    compare_curve,
    compare_step,
    find_references,
    read_reference,
    tolerance_mbps,
)
from fgw_service.radio.relay import RelayChain

DATA = Path(__file__).resolve().parent.parent / "data" / "ns3"
REFS = find_references(DATA)
# ns-3's IdealWifiManager picks the fastest MCS whose SNR threshold (BER 1e-6) is met, which is
# not the same rule as our `ideal` (best expected goodput); those curves are compared in
# docs/radio.md but not held to the target.
CURVES = [r for r in REFS if r.kind == "curve" and r.rate_manager == "minstrel-ht"]
STEPS = [r for r in REFS if r.kind == "step" and r.rate_manager == "minstrel-ht"]


def test_reference_data_present():
    assert CURVES, f"no ns-3 curve references under {DATA}"


@pytest.mark.parametrize("ref", CURVES, ids=[r.path.stem for r in CURVES])
def test_static_curve_within_target(ref):
    ag = compare_curve(ref)
    assert len(ag.distances_m) >= 3
    # ns-3 runs that stalled (seconds without delivery) are not judged; they must stay rare.
    assert len(ag.stalled) <= max(1, len(ag.distances_m) // 20), ag.stalled
    bad = [(dd, round(n, 2), round(m, 2), round(tolerance_mbps(n), 2))
           for dd, n, m in zip(ag.distances_m, ag.ns3_mbps, ag.model_mbps, strict=True)
           if dd in ag.failures]
    assert not bad, f"{ref.path.name}: (distance, ns-3, model, tolerance) outside target: {bad}"
    # Agreement through a rare Minstrel-HT mode only (not the mean) must stay the exception.
    assert len(ag.mode_matches) <= max(1, len(ag.distances_m) // 20), ag.mode_matches


@pytest.mark.parametrize("ref", STEPS, ids=[r.path.stem for r in STEPS])
def test_step_response_time_within_factor(ref):
    st = compare_step(ref)
    assert st.ok, (f"{ref.path.name}: time to 90 % ns-3 {st.ns3_time_s:.2f} s, model "
                   f"{st.model_time_s:.2f} s (ratio {st.ratio:.2f}, target x{STEP_TIME_FACTOR})")
    assert abs(st.model_level_mbps - st.ns3_level_mbps) <= tolerance_mbps(st.ns3_level_mbps)


RELAYS = sorted(DATA.glob("relay_*.csv"))


def _relay_rows(path: Path) -> tuple[str, list[dict[str, float]]]:
    lines = path.read_text().splitlines()
    header = "\n".join(ln for ln in lines if ln.startswith("#"))
    body = [ln for ln in lines if ln and not ln.startswith("#")]
    rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(body)]
    return header, rows


@pytest.mark.parametrize("path", RELAYS, ids=[p.stem for p in RELAYS])
def test_relay_flows_within_target(path):
    """Two FAP flows through the FGW (IP forwarding): model's sharing rule against ns-3."""
    header, rows = _relay_rows(path)
    ref = read_reference(path)
    m = re.search(r"backhaul tx power ([-\d.]+) dBm", header)
    p_fap = ref.params
    p_bh = p_fap.replace(tx_power_dbm=float(m.group(1))) if m else p_fap
    positions = sorted({(r["fgw_x_m"], r["fgw_y_m"]) for r in rows})
    assert positions
    for pos in positions:
        rs = [r for r in rows if (r["fgw_x_m"], r["fgw_y_m"]) == pos]
        d = rs[0]
        n = len(rs)
        chain = RelayChain(
            Link(p_bh, ref.rate_manager, ref.error_model, seed=1, offered_load_mbps=140.0),
            [Link(p_fap, ref.rate_manager, ref.error_model, seed=2),
             Link(p_fap, ref.rate_manager, ref.error_model, seed=3)])
        chain.advance([d["d_backhaul_m"]] * 2, [[d["d_fap1_m"]] * 2, [d["d_fap2_m"]] * 2], 1.0)
        rep = chain.advance([d["d_backhaul_m"]] * n,
                            [[d["d_fap1_m"]] * n, [d["d_fap2_m"]] * n], 1.0)
        for k, key in enumerate(("fap1_mbps", "fap2_mbps")):
            ns3 = sum(r[key] for r in rs) / n
            assert abs(rep.flow_mbps[k] - ns3) <= tolerance_mbps(ns3), (pos, key, ns3,
                                                                       rep.flow_mbps[k])


MAC_CURVES = [r for r in CURVES if r.rows and "tx_per_mpdu" in r.rows[0]]


@pytest.mark.parametrize("ref", MAC_CURVES, ids=[r.path.stem for r in MAC_CURVES])
def test_mac_counters_match_ns3(ref):
    """Transmissions per MPDU and MPDUs per A-MPDU (ns-3's sender-side counters) at the
    distances where ns-3 delivers traffic steadily: within 5 % (every fourth distance)."""
    checked = 0
    for i, row in enumerate(ref.rows):
        if i % 4 or row["mean_mbps"] <= 1.0 or row["min_mbps"] < 0.5 * row["max_mbps"]:
            continue
        link = Link(ref.params, ref.rate_manager, ref.error_model, seed=1)
        link.advance([row["distance_m"]] * 2, 1.0)
        rep = link.advance([row["distance_m"]] * 10, 1.0)
        if (abs(rep.throughput_mbps - row["mean_mbps"]) > tolerance_mbps(row["mean_mbps"])
                or rep.dominant_mcs != int(row["top_mcs"])):
            continue  # a bimodal point: another MCS than ns-3's run (the curve test counts them)
        assert rep.mpdus_sent / rep.mpdus_delivered == pytest.approx(row["tx_per_mpdu"],
                                                                    rel=0.05), row
        assert rep.mpdus_sent / rep.data_ppdus == pytest.approx(row["mpdus_per_psdu"],
                                                               rel=0.05), row
        checked += 1
    assert checked >= 2
