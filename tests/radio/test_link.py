"""Link behaviour a user would notice: goodput, rate adaptation dynamics, determinism, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.radio import IntervalReport, Link, LinkParams, phy
from fgw_service.radio.sweep import step, time_to_fraction

PARAMS_2412 = LinkParams(tx_power_dbm=20.0, friis_frequency_hz=2.412e9)


def _settle(link: Link, dist: float, seconds: int = 3) -> IntervalReport:
    link.advance(np.full(10 * seconds, dist), 0.1)
    return link.advance(np.full(20, dist), 0.1)


def test_goodput_near_09_of_phy_rate_at_mcs7_short_range():
    rep = _settle(Link(LinkParams(), "minstrel-ht", seed=3), 25.0)
    assert rep.dominant_mcs == 7
    ratio = rep.throughput_mbps / 65.0
    assert 0.85 <= ratio <= 0.93, ratio


def test_ampdu_limited_by_ppdu_duration_at_low_mcs():
    link = Link(LinkParams(), "constant", constant_mcs=0, seed=1)
    # 5.484 ms at 6.5 Mbit/s holds ~3 subframes of 1472 bytes, far below 65535 bytes.
    assert link._max_n[0] == 3
    assert phy.ht_ppdu_duration_s(3 * 1472, phy.ht_mcs(0)) <= 5.484e-3
    assert link._max_n[7] > 20


@pytest.mark.parametrize("dist, snr_mcs", [(100.0, 7), (550.0, 6), (900.0, 4)])
def test_minstrel_settles_on_best_mcs_of_static_link(dist, snr_mcs):
    ideal = _settle(Link(PARAMS_2412, "ideal", seed=5), dist)
    mh = _settle(Link(PARAMS_2412, "minstrel-ht", seed=5), dist)
    assert ideal.dominant_mcs == snr_mcs
    assert mh.dominant_mcs == ideal.dominant_mcs
    # Sampling costs a little: most MPDUs at the best MCS.
    assert mh.mcs_histogram[snr_mcs] / sum(mh.mcs_histogram) > 0.9


def test_ideal_at_least_minstrel_on_static_links_on_average():
    gaps = []
    for dist in (50, 200, 400, 600, 800, 950):
        i = _settle(Link(PARAMS_2412, "ideal", seed=11), float(dist)).throughput_mbps
        m = _settle(Link(PARAMS_2412, "minstrel-ht", seed=11), float(dist)).throughput_mbps
        gaps.append(i - m)
    assert np.mean(gaps) >= 0.0


def _step_times(from_m, to_m, mgr):
    times = []
    for seed in range(3):
        rows = step(PARAMS_2412, from_m, to_m, 5.0, 12.0, 0.05, rate_manager=mgr, seed=seed)
        times.append(time_to_fraction(rows, 5.0, settle_s=4.0))
    return float(np.mean(times)), rows


def test_minstrel_climbs_after_improvement_later_than_ideal():
    t_m, rows = _step_times(900.0, 300.0, "minstrel-ht")
    t_i, _ = _step_times(900.0, 300.0, "ideal")
    before = np.mean([v for t, v in rows if 3.0 <= t < 5.0])
    after = np.mean([v for t, v in rows if t >= 8.0])
    assert after > before + 10.0
    assert math.isfinite(t_m)
    # Minstrel must find the new rates by sampling: more than one statistics interval.
    assert t_m > t_i
    assert t_m > 0.05


def test_minstrel_falls_after_degradation_later_than_ideal():
    link_m = Link(PARAMS_2412, "minstrel-ht", seed=2)
    link_i = Link(PARAMS_2412, "ideal", seed=2)
    _settle(link_m, 300.0)
    _settle(link_i, 300.0)
    assert link_m.current_mcs == 7
    # Right after moving away, Minstrel still transmits at the old, now failing, rate.
    r_m = link_m.advance([900.0], 0.02)
    r_i = link_i.advance([900.0], 0.02)
    assert r_m.mcs_histogram[7] > 0
    assert r_i.mcs_histogram[7] == 0
    assert r_m.throughput_mbps < r_i.throughput_mbps
    # ...and steps down later, once the losses show in its statistics.
    rest = _settle(link_m, 900.0, seconds=2)
    assert rest.dominant_mcs == 4


def test_same_seed_same_bytes_and_state_persists():
    d = np.linspace(100, 900, 50)
    a = Link(PARAMS_2412, seed=42)
    b = Link(PARAMS_2412, seed=42)
    ra = [a.advance(d[i:i + 10], 0.1).delivered_bytes for i in range(0, 50, 10)]
    rb = [b.advance(d[i:i + 10], 0.1).delivered_bytes for i in range(0, 50, 10)]
    assert ra == rb
    c = Link(PARAMS_2412, seed=43)
    rc = [c.advance(d[i:i + 10], 0.1).delivered_bytes for i in range(0, 50, 10)]
    assert rc != ra
    # State persists: a warmed-up link does better in its first 0.1 s than a fresh one.
    warm = Link(LinkParams(), seed=1)
    warm.advance(np.full(20, 50.0), 0.1)
    fresh = Link(LinkParams(), seed=1)
    assert warm.advance([50.0], 0.1).delivered_bytes > fresh.advance([50.0], 0.1).delivered_bytes
    assert warm.time_s == pytest.approx(2.1)


def test_report_fields_consistent():
    link = Link(LinkParams(), seed=0)
    rep = link.advance(np.full(5, 100.0), 0.2)
    assert rep.duration_s == pytest.approx(1.0)
    assert rep.throughput_mbps == pytest.approx(rep.delivered_bytes * 8 / 1e6)
    assert rep.delivered_bytes == rep.mpdus_delivered * 1400
    assert sum(rep.mcs_histogram) == rep.mpdus_sent
    assert rep.mean_snr_db == pytest.approx(float(link.snr_db(100.0)))


def test_offered_load_caps_throughput_and_out_of_range_is_zero():
    low = _settle(Link(LinkParams(), seed=0, offered_load_mbps=10.0), 50.0)
    assert low.throughput_mbps == pytest.approx(10.0, rel=0.03)
    dead = _settle(Link(LinkParams(), seed=0), 1000.0)  # below MinimumRssi -82 dBm
    assert dead.delivered_bytes == 0
    alive = _settle(Link(LinkParams(min_rssi_dbm=None), seed=0), 1000.0)
    assert alive.delivered_bytes > 0


@pytest.mark.parametrize("kwargs, name", [
    ({"tx_power_dbm": float("nan")}, "tx_power_dbm"),
    ({"tx_power_dbm": 500.0}, "tx_power_dbm"),
    ({"bandwidth_hz": 30e6}, "bandwidth_hz"),
    ({"friis_frequency_hz": -1.0}, "friis_frequency_hz"),
    ({"noise_figure_db": -3.0}, "noise_figure_db"),
    ({"spatial_streams": 3}, "spatial_streams"),
    ({"cw_min": 31, "cw_max": 15}, "cw_max"),
])
def test_bad_params_raise_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        LinkParams(**kwargs)


def test_bad_link_inputs_raise_naming_the_parameter():
    with pytest.raises(ValueError, match="rate_manager"):
        Link(LinkParams(), rate_manager="arf")
    with pytest.raises(ValueError, match="error_model"):
        Link(LinkParams(), error_model="nist")
    with pytest.raises(ValueError, match="constant_mcs"):
        Link(LinkParams(), rate_manager="constant", constant_mcs=9)
    link = Link(LinkParams())
    with pytest.raises(ValueError, match="distances_m"):
        link.advance([10.0, -1.0], 0.1)
    with pytest.raises(ValueError, match="distances_m"):
        link.advance([float("nan")], 0.1)
    with pytest.raises(ValueError, match="distances_m"):
        link.advance([], 0.1)
    with pytest.raises(ValueError, match="sample_interval_s"):
        link.advance([10.0], 0.0)


def test_options_short_gi_and_two_streams():
    long_gi = _settle(Link(LinkParams(), "constant", constant_mcs=7, seed=1), 20.0)
    short_gi = _settle(Link(LinkParams(short_guard_interval=True), "ideal", seed=1), 20.0)
    assert short_gi.throughput_mbps > long_gi.throughput_mbps * 1.05
    # Two streams: the two-stream group's top rates (MCS 14/15, 117/130 Mbit/s); Minstrel-HT
    # reaches MCS 15 only when its sampling budget, shared with slow samples, gets there.
    two = _settle(Link(LinkParams(spatial_streams=2), "minstrel-ht", seed=1,
                       offered_load_mbps=200.0), 20.0, seconds=6)
    assert len(two.mcs_histogram) == 16 and two.dominant_mcs in (14, 15)
    assert two.throughput_mbps > 100.0


def test_queue_lifetime_drops_only_on_slow_links():
    # MCS 0 carries ~500 packets/s: the full 500-packet queue makes packets wait ~1 s > 0.5 s.
    slow = _settle(Link(LinkParams(), "constant", constant_mcs=0, seed=1), 20.0)
    assert slow.dropped_by_age > 0
    fast = _settle(Link(LinkParams(), "constant", constant_mcs=7, seed=1), 20.0)
    assert fast.dropped_by_age == 0
    off = _settle(Link(LinkParams(queue_max_delay_s=0.0), "constant", constant_mcs=0, seed=1),
                  20.0)
    assert off.dropped_by_age == 0
    assert off.throughput_mbps == pytest.approx(slow.throughput_mbps, rel=0.05)


def test_expired_retransmissions_book_phantom_successes_on_sample_rates():
    """ns-3's ReportFinalDataFailed for an expired retransmission (docs/radio.md, behaviour 5).

    At 950 m of the paper's settings (SNR 3.7 dB) MCS 2 cannot deliver anything, yet in about
    half of the runs it gains a success history: the final-failure report lets FindRate pick it
    as a sample just before an MCS 1 BlockAck is booked against it. Without the queue lifetime
    nothing expires and MCS 2 never succeeds.
    """
    def mcs2_successes(max_delay_s: float) -> list[int]:
        p = LinkParams(tx_power_dbm=16.0206, min_rssi_dbm=None, queue_max_delay_s=max_delay_s)
        out = []
        for seed in range(12):
            link = Link(p, error_model="yans", seed=seed)
            link.advance(np.full(100, 950.0), 0.1)
            out.append(int(link._minstrel.rates["success_hist"][2]))
        return out

    with_lifetime = mcs2_successes(0.5)
    assert 2 <= sum(v > 0 for v in with_lifetime) <= 10, with_lifetime
    assert mcs2_successes(0.0) == [0] * 12


def test_addba_setup_books_the_addba_ack_on_the_sample_rate():
    """``addba_setup``: ns-3's start (docs/radio.md, "Steps": the climb after 900 -> 400 m).

    At 900 m with 20 dBm at 2.412 GHz (SNR 14.8 dB) MCS 5-7 cannot deliver a 1466-byte MPDU.
    With the set-up, the first packet goes alone when it is the only one queued at the first
    access (it gets through at MCS 0), and the ADDBA Request's Ack is booked as a success on
    the sample rate FindRate then picks: a random rate, so some runs start with a success on
    MCS 5-7 and its attempt, which no frame at that rate made. Without it the first
    milliseconds book nothing there.
    """
    p = LinkParams(tx_power_dbm=20.0, friis_frequency_hz=2.412e9, min_rssi_dbm=-82.0)

    delivered = []

    def first_reports(addba: bool) -> list[tuple[int, ...]]:
        out = []
        for seed in range(24):
            link = Link(p.replace(addba_setup=addba), seed=seed)
            rep = link.advance([900.0], 0.004)  # before the first statistics update
            r = link._minstrel.rates
            out.append(tuple(int(x) for x in r["successes"] + r["success_hist"]))
            if addba:
                delivered.append(rep.mpdus_delivered)
        return out

    with_setup = first_reports(True)
    phantom = [s for s in with_setup if sum(s[5:]) > 0]
    assert 1 <= len(phantom) <= 12, with_setup
    assert all(sum(s[5:]) == 1 for s in phantom)  # one success: the ADDBA's Ack
    # the lone first packet in most runs (ns-3: 17 of 20), the ADDBA Request first in the others
    assert 12 <= sum(n >= 1 for n in delivered) < 24, delivered
    assert all(sum(s[5:]) == 0 for s in first_reports(False))
    with pytest.raises(TypeError, match="addba_setup"):
        LinkParams(addba_setup=1)  # type: ignore[arg-type]
