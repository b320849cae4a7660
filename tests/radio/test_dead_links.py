"""Links that die at marginal SNR and stay dead, as in ns-3 3.44 (issue 18; docs/radio.md,
"Links that die").

ns-3 never gives up a BlockAckReq (nor does the model: ``bar_retry_limit=0``, its default
since issue 18), and sends it at the BlockAck rate of Minstrel-HT's current
data rate; a rate that froze high (no report ever picks another while only BlockAckReqs fail)
puts it at 24 Mbit/s, which cannot get through at 1,000-1,400 m of the paper's settings. The
references (``tests/data/ns3/static_yans_16dbm_5150_nopd_*m_20runs.csv``, ``path_1379_500_*``,
``sweep_yans_16dbm_5150_nopd_20runs.csv``; commands in their headers and in
``tools/ns3/run_reference.py``) ran ns-3 20 times per point; these tests run the model only.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from fgw_service.radio import Link
from fgw_service.radio.calibration import (
    DEAD_MBPS,
    StaticAgreement,
    compare_static,
    read_reference,
    tolerance_mbps,
    wilson_interval,
)

DATA = Path(__file__).resolve().parent.parent / "data" / "ns3"
STATICS = sorted(DATA.glob("static_yans_16dbm_5150_nopd_*m_20runs.csv"),
                 key=lambda p: int(p.stem.split("_")[-2][:-1]))  # by distance
APPROACH = DATA / "path_1379_500_yans_nopd.csv"
#: model runs per static distance
MODEL_RUNS = 100


def test_static_references_cover_950_to_1400_m():
    assert [_distance(p) for p in STATICS] == list(range(950, 1401, 50))
    for path in STATICS:
        ref = read_reference(path)
        assert ref.kind == "static" and ref.error_model == "yans"
        assert ref.params.min_rssi_dbm is None and ref.params.friis_frequency_hz == 5.15e9
        assert sum(k.startswith("mbps_run") for k in ref.rows[0]) >= 20


#: Distances where the model's dead share misses ns-3's interval (docs/radio.md, "Links that
#: die": the measured gap). Strict: the test fails as soon as the model meets the target there.
DEAD_SHARE_GAPS = {
    1050: "model dies in 1 % of runs, ns-3 in 5 of 20 (all within the first second); with the "
          "Block Ack agreement set up as ns-3 does (addba_setup=True) 23 %: within",
    1250: "model dies in 26 % of runs, ns-3 in 1 of 20; with addba_setup=True 16 %: within",
}


@cache
def _static(path: Path) -> StaticAgreement:
    """ns-3's runs and the model's (MODEL_RUNS seeds) at one static reference."""
    return compare_static(read_reference(path), runs=MODEL_RUNS)


def _distance(path: Path) -> int:
    return int(path.stem.split("_")[-2][:-1])


def test_mean_static_throughput_within_target_at_each_distance():
    for path in STATICS:
        sa = _static(path)
        assert abs(sa.model_mean_mbps - sa.ns3_mean_mbps) <= tolerance_mbps(
            sa.ns3_mean_mbps), (sa.distance_m, sa.ns3_mean_mbps, sa.model_mean_mbps)


@pytest.mark.parametrize("path", [
    pytest.param(p, marks=pytest.mark.xfail(strict=True, reason=DEAD_SHARE_GAPS[_distance(p)]))
    if _distance(p) in DEAD_SHARE_GAPS else p for p in STATICS], ids=[p.stem for p in STATICS])
def test_dead_share_within_ns3s_95_percent_interval(path):
    sa = _static(path)
    ns3_dead = sum(v < DEAD_MBPS for v in sa.ns3_levels_mbps)
    lo, hi = wilson_interval(ns3_dead, len(sa.ns3_levels_mbps))
    model_dead = float(np.mean([v < DEAD_MBPS for v in sa.model_levels_mbps]))
    assert lo <= model_dead <= hi, (f"{sa.distance_m:g} m: model dead {model_dead:.2f}, ns-3 "
                                    f"{ns3_dead}/{len(sa.ns3_levels_mbps)} (95 %: {lo:.2f}-"
                                    f"{hi:.2f})")


@pytest.mark.parametrize("distance", sorted(DEAD_SHARE_GAPS))
def test_the_addba_setup_closes_the_dead_share_gaps(distance):
    """What the gaps come from: the first milliseconds. ns-3 sets the Block Ack agreement up
    before the first A-MPDU and books the ADDBA Request's Ack on the sample rate Minstrel-HT has
    just picked (``LinkParams(addba_setup=True)``, docs/radio.md "Steps"): a phantom success
    from t = 0, which step 1 of "what kills a link" needs. With it the model's dead share at
    1,050 m and 1,250 m is inside ns-3's interval (the default, agreement at t = 0, misses)."""
    ref = read_reference(DATA / f"static_yans_16dbm_5150_nopd_{distance}m_20runs.csv")
    sa = compare_static(replace(ref, params=ref.params.replace(addba_setup=True)),
                        runs=MODEL_RUNS)
    ns3_dead = sum(v < DEAD_MBPS for v in sa.ns3_levels_mbps)
    lo, hi = wilson_interval(ns3_dead, len(sa.ns3_levels_mbps))
    model_dead = float(np.mean([v < DEAD_MBPS for v in sa.model_levels_mbps]))
    assert lo <= model_dead <= hi, (distance, model_dead, lo, hi)
    assert abs(sa.model_mean_mbps - sa.ns3_mean_mbps) <= tolerance_mbps(sa.ns3_mean_mbps)


def test_the_dead_share_is_right_over_the_whole_band():
    """Pooled over 950-1,400 m, the model's dead share within ns-3's 95 % interval."""
    ns3, model = [], []
    for path in STATICS:
        sa = _static(path)
        ns3 += [v < DEAD_MBPS for v in sa.ns3_levels_mbps]
        model += [v < DEAD_MBPS for v in sa.model_levels_mbps]
    lo, hi = wilson_interval(sum(ns3), len(ns3))
    assert lo <= np.mean(model) <= hi, (sum(ns3), len(ns3), np.mean(model))


def test_giving_up_the_blockackreq_would_never_kill_the_link():
    """The mechanism, not a tuning: with the BlockAckReq dropped after 7 failures (the model
    before issue 18) no run dies at 1,400 m, where most of ns-3's do; with the default (never
    given up, as ns-3) most do."""
    ref = read_reference(DATA / "static_yans_16dbm_5150_nopd_1400m_20runs.csv")
    assert ref.params.bar_retry_limit == 0
    for limit, low, high in ((0, 0.4, 1.0), (7, 0.0, 0.05)):
        sa = compare_static(replace(ref, params=ref.params.replace(bar_retry_limit=limit)),
                            runs=40)
        assert np.mean([v < DEAD_MBPS for v in sa.ns3_levels_mbps]) >= 0.5
        dead = np.mean([v < DEAD_MBPS for v in sa.model_levels_mbps])
        assert low <= dead <= high, (limit, dead)


def _path_distance(points: list[tuple[float, float]], t_s: np.ndarray) -> np.ndarray:
    ts, ds = zip(*points, strict=True)
    return np.interp(t_s, ts, ds)


def _approach() -> tuple[list[tuple[float, float]], float, float]:
    ref = read_reference(APPROACH)
    spec = ref.command.split("--path=")[1].split()[0]
    points = [(float(a), float(b)) for a, b in (p.split(":") for p in spec.split(","))]
    seconds = float(ref.command.split("--seconds=")[1].split()[0])
    return points, points[1][0], seconds


def _revival(levels: np.ndarray, t_s: np.ndarray, hold_s: float) -> float | None:
    """Time of the first second after ``hold_s`` that carries traffic, for a run dead at
    ``hold_s`` (its last 5 s at the start carried nothing); ``None`` for a run alive then."""
    before = (t_s >= hold_s - 5.0) & (t_s < hold_s)
    if levels[before].max() >= DEAD_MBPS:
        return None
    after = np.flatnonzero((t_s >= hold_s) & (levels >= 1.0))
    return float(t_s[after[0]]) if after.size else math.inf


@cache
def _approach_runs() -> tuple[list[float | None], list[float | None]]:
    """Per run, ns-3's (20) and the model's (MODEL_RUNS seeds): ``None`` for a run alive at
    the end of the hold at 1379 m, else the time it first carries again."""
    ref = read_reference(APPROACH)
    points, hold_s, seconds = _approach()
    t_bins = np.array([r["t_start_s"] for r in ref.rows])
    runs = [k for k in ref.rows[0] if k.startswith("mbps_run")]
    ns3 = [_revival(np.array([r[k] for r in ref.rows]), t_bins, hold_s) for k in runs]
    model = []
    dist = _path_distance(points, np.arange(0.0, seconds, 0.1) + 0.05)
    for seed in range(MODEL_RUNS):
        link = Link(ref.params, error_model="yans", seed=seed)
        levels = np.array([link.advance(dist[i:i + 10], 0.1).throughput_mbps
                           for i in range(0, dist.size, 10)])
        model.append(_revival(levels, np.arange(levels.size, dtype=float), hold_s))
    return ns3, model


def test_a_dead_link_comes_back_where_ns3s_does_while_approaching():
    """1379 m for 10 s, then flown to 500 m at 10 m/s: the links dead at 1379 m come back, in
    both, only once the BlockAckReq's 24 Mbit/s gets through, at about 800 m."""
    points, _, seconds = _approach()
    ns3, model = _approach_runs()
    assert sum(r is not None for r in ns3) >= 5 and sum(r is not None for r in model) >= 10
    # every dead run comes back before 500 m, in both
    assert all(r < seconds for r in ns3 + model if r is not None)
    ns3_at = _path_distance(points, np.array([r for r in ns3 if r is not None]))
    model_at = _path_distance(points, np.array([r for r in model if r is not None]))
    assert abs(np.median(model_at) - np.median(ns3_at)) <= REVIVAL_TOLERANCE_M, (
        np.median(ns3_at), np.median(model_at))
    assert model_at.min() < 1000.0 - REVIVAL_TOLERANCE_M  # not back where a fresh link works


@pytest.mark.xfail(strict=True, reason="the model's links at 1379 m die later than ns-3's: 32 % "
                   "dead by 10 s against ns-3's 12 of 20 (64 % against 75 % by 30 s)")
def test_as_many_links_dead_after_10_s_at_1379_m_as_in_ns3():
    ns3, model = _approach_runs()
    lo, hi = wilson_interval(sum(r is not None for r in ns3), len(ns3))
    model_dead = float(np.mean([r is not None for r in model]))
    assert lo <= model_dead <= hi, (model_dead, lo, hi)


#: the median distance where dead runs come back, model against ns-3, m (10 m/s: 1 s bins)
REVIVAL_TOLERANCE_M = 50.0


def test_preliminary_sweep_within_2_mbps_rms_on_both_links():
    """The paper's sweep (FGW along the diagonal, 25 m a second): the model's per-position mean
    (20 seeds) against ns-3's mean over its runs."""
    path = DATA / "sweep_yans_16dbm_5150_nopd_20runs.csv"
    if not path.exists():
        path = DATA / "sweep_yans_16dbm_5150_nopd.csv"
    ref = read_reference(path)
    assert ref.kind == "sweep" and ref.error_model == "yans" and ref.params.min_rssi_dbm is None
    rows = ref.rows
    for link_name in ("backhaul", "fap"):
        dist = [float(r[f"d_{link_name}_m"]) for r in rows]
        ns3 = np.array([float(r[f"{link_name}_mbps"]) for r in rows])
        model = np.zeros(len(dist))
        for seed in range(20):
            link = Link(ref.params, error_model="yans", seed=seed)
            model += [link.advance(np.full(10, d), 0.1).throughput_mbps / 20 for d in dist]
        rms = float(np.sqrt(np.mean((model - ns3) ** 2)))
        assert rms <= 2.0, (link_name, rms)
