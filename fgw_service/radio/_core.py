"""The TXOP loop of one link and ns-3's Minstrel-HT, compiled with numba.

This module is private: ``link.Link`` builds the state with :func:`minstrel_state`,
:func:`mac_state` and the record types below, and calls :func:`run_link`. It is written against
numba's nopython subset because the training environment needs thousands of link-seconds per
wall-second and the per-TXOP logic (rate control, aggregation, per-MPDU losses, backoff) does not
vectorise. Every piece of state has a name: scalar settings and counters are one-record
structured arrays (``cfg[0].slot_s``), per-rate and per-group state are arrays of records
(``rates[idx].ewma_prob``), and the arrays that travel together are named tuples
(:class:`Channel`, :class:`RateTable`, :class:`Mac`, :class:`Minstrel`). numba compiles a
record field as a fixed offset, so the names cost nothing at run time.

Randomness: the kernel never draws numbers itself. It consumes a block of uniform numbers in
[0, 1) produced by the caller's seeded ``numpy.random.Generator``, and returns early when fewer
than :data:`RNG_RESERVE` remain so that the caller can refill the block and call again.

Minstrel-HT follows ns-3 3.44's ``MinstrelHtWifiManager`` (minstrel-ht-wifi-manager.cc): per-rate
attempt/success counters, the EWMA of the success probability in percent (integer percentage of
the interval, weight ``EWMA`` = 75 on the old value), throughput = min(p, 90 %) / perfect time
(zero below 10 %), max-throughput, second max-throughput and max-probability rates (with the
75 % rule), the retry chain (MaxTp, MaxTp2, MaxProb; sampling: sample, MaxTp2, MaxProb) and
its per-rate retry counts fitted into 6 ms, the sample table (10 columns), the sampling budget
(sampleWait = 16 + 2 avgAmpduLen, sampleTries, sampleCount = 8 per group and interval), the
"slow sample" rule and non-aggregated sample frames, and the statistics update every 50 ms.
Also ns-3's reporting order on a missed BlockAck (ReportDataFailed, then ReportAmpduTxStatus
with zero successes), which counts the failed MPDUs against the rate chosen after the first
step down of the chain, and ns-3's ReportFinalDataFailed for every retransmission whose queue
lifetime (MaxDelay) expires, at the three moments ns-3 checks lifetimes (a BlockAck marking
MPDUs for retransmission, the end of an exchange, the start of an access after the TXVECTOR):
it resets the retry chain and may start a sample, and the next report is booked against that
rate (WifiMac::NotifyRsmOfExpiredMpdu, BlockAckManager::HandleInFlightMpdu).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

#: Uniform numbers the kernel keeps in reserve (one TXOP uses at most 64 + 5).
RNG_RESERVE = 80

# Manager kinds (``MAC_CFG.manager``).
MGR_MINSTREL = 0
MGR_IDEAL = 1
MGR_CONSTANT = 2

#: HT Block Ack window (originator buffer size), MPDUs.
BA_WINDOW = 64

N_RATES = 8  # rates per Minstrel group (HT MCS 0-7 of the group's stream count)

_I = np.int64
_F = np.float64

#: Minstrel-HT's per-rate statistics, one record per rate (ns-3's ``MinstrelHtRateInfo``).
RATE_STATS = np.dtype(
    [
        ("attempts", _I),  # this interval
        ("successes", _I),
        ("success_hist", _I),  # all intervals
        ("attempt_hist", _I),
        ("skipped", _I),  # intervals without an attempt
        ("retry_count", _I),  # tries of this rate in the retry chain
        ("retry_updated", _I),
        ("ewma_prob", _F),  # EWMA of the success probability, percent
        ("prob", _F),  # success probability of the last interval, percent
        ("ewmsd", _F),
        ("throughput", _F),  # min(p, 90 %) / perfect time; 0 below 10 %
        ("perfect_s", _F),  # first MPDU of an A-MPDU, s
        ("middle_s", _F),  # each further MPDU, s
    ]
)
#: Minstrel-HT's per-group state (ns-3's ``MinstrelHtGroupInfo`` and sample position).
GROUP_STATE = np.dtype(
    [
        ("sample_index", _I),
        ("sample_col", _I),
        ("max_tp", _I),
        ("max_tp2", _I),
        ("max_prob", _I),
        ("streams", _I),
    ]
)
#: Minstrel-HT's station state (ns-3's ``MinstrelHtWifiRemoteStation``).
STATION_STATE = np.dtype(
    [
        ("max_tp", _I),
        ("max_tp2", _I),
        ("max_prob", _I),
        ("txrate", _I),
        ("long_retry", _I),
        ("is_sampling", _I),
        ("sample_rate", _I),
        ("sample_wait", _I),
        ("sample_tries", _I),
        ("sample_count", _I),
        ("num_samples_slow", _I),
        ("avg_ampdu_len", _I),
        ("ampdu_len", _I),
        ("ampdu_pkt_count", _I),
        ("total_pkts", _I),
        ("sample_pkts", _I),
        ("sample_group", _I),
        ("next_update_s", _F),
    ]
)
#: Minstrel-HT's settings.
MINSTREL_CFG = np.dtype(
    [("update_interval_s", _F), ("ewma_level", _F), ("slot_s", _F), ("ack_time_s", _F)]
)
#: MAC settings of the link and its rate manager.
MAC_CFG = np.dtype(
    [
        ("slot_s", _F),
        ("sifs_s", _F),
        ("aifs_s", _F),
        ("timeout_extra_s", _F),  # response timeout beyond SIFS + slot
        ("payload_bytes", _I),
        ("arrival_interval_s", _F),  # 0: no traffic
        ("queue_packets", _I),
        ("cw_min", _I),
        ("cw_max", _I),
        ("max_delay_s", _F),  # WifiMacQueue MaxDelay; 0: none
        ("manager", _I),  # MGR_*
        ("constant_rate", _I),  # rate index of the constant manager
        # failed BlockAckReqs after which the BlockAckReq is given up (0: never, as ns-3)
        ("bar_retry_limit", _I),
        # Minstrel-HT's sample frames are A-MPDUs like any other (what ns-3 3.44 transmits)
        # instead of single MPDUs
        ("sample_aggregation", np.bool_),
    ]
)
#: MAC state: EDCA, the BlockAckReq in progress, the queue and the clock.
MAC_STATE = np.dtype(
    [
        ("cw", _I),
        ("queue", _I),  # packets queued, retransmissions included
        ("bar_pending", _I),
        ("backoff", _I),  # slots
        ("rng_pos", _I),  # next unused uniform number
        ("bar_retries", _I),
        ("bar_n", _I),  # MPDUs of the A-MPDU whose BlockAck was missed
        ("bar_nok", _I),  # of which the receiver got
        ("n_pend", _I),  # MPDUs awaiting retransmission (sequence numbers in ``pend``)
        ("next_seq", _I),  # sequence number of the next new MPDU
        ("qhead", _I),  # ring index of the oldest new (never sent) packet in ``arrival_t``
        # While a BlockAckReq answers a missed BlockAck, the failed MPDUs of that A-MPDU are
        # still in flight in ns-3 (no lifetime check until the BlockAck to the BlockAckReq):
        # the first ``infl_head`` entries of ``pend`` (its retransmissions) and the last
        # ``infl_tail`` (its first transmissions).
        ("infl_head", _I),
        ("infl_tail", _I),
        ("t_next", _F),  # end of the previous exchange (the medium is idle from here)
        ("t_arrival", _F),  # time of the next application packet
    ]
)
#: What the link did, summed over calls of :func:`run_link`.
COUNTERS = np.dtype(
    [
        ("delivered_bytes", _I),
        ("delivered_mpdus", _I),
        ("mpdus_sent", _I),
        ("exchanges", _I),
        ("data_ppdus", _I),
        ("dropped_by_age", _I),  # MPDUs dropped by the queue's MaxDelay
    ]
)
#: Propagation and preamble-detection settings of :func:`prepare_samples`.
CHANNEL_CFG = np.dtype(
    [
        ("eirp_dbm", _F),  # transmit power + both antenna gains
        ("friis_const_db", _F),  # loss = 20 log10 d + const
        ("min_loss_db", _F),
        ("noise_dbm", _F),
        ("preamble_detection", np.bool_),
        ("min_rssi_dbm", _F),
        ("preamble_threshold_db", _F),
        ("grid_min_db", _F),  # SNR of error-grid index 0
    ]
)


class ErrorGrids(NamedTuple):
    """Success probabilities on the 0.01 dB SNR grid."""

    header: np.ndarray  # HT PHY header, [snr]
    mpdu: np.ndarray  # one data MPDU, [snr, rate]
    control: np.ndarray  # BlockAck at each basic rate, [snr, basic rate]


class Channel(NamedTuple):
    """Per distance sample: what the receiver gets, filled by :func:`prepare_samples`."""

    detected: np.ndarray  # preamble detected (uint8), [sample]
    p_header_ok: np.ndarray  # [sample]
    p_mpdu_ok: np.ndarray  # [sample, rate]
    p_control_ok: np.ndarray  # [sample, basic rate]
    ideal_rate: np.ndarray  # the ideal manager's rate index, [sample]


class RateTable(NamedTuple):
    """Per rate index: durations and limits that do not change while the link runs."""

    ampdu_s: np.ndarray  # A-MPDU of n MPDUs, [rate, n]
    single_s: np.ndarray  # one MPDU alone
    max_mpdus: np.ndarray  # MPDUs per A-MPDU (size, PPDU duration and window limits)
    control_index: np.ndarray  # basic rate of the responses
    block_ack_s: np.ndarray
    ack_s: np.ndarray
    bar_s: np.ndarray  # BlockAckReq
    ideal_bits: np.ndarray  # bits of a full A-MPDU (ideal manager)
    ideal_exchange_s: np.ndarray  # its expected exchange time (ideal manager)


class Mac(NamedTuple):
    """The transmitter's MAC: settings, state and queue."""

    cfg: np.ndarray  # one MAC_CFG record
    state: np.ndarray  # one MAC_STATE record
    pend: np.ndarray  # sequence numbers awaiting retransmission, oldest first, [BA_WINDOW]
    pend_t: np.ndarray  # their enqueue times, s
    arrival_t: np.ndarray  # ring of enqueue times of the new packets, [queue_packets]


class Minstrel(NamedTuple):
    """Minstrel-HT's settings and state."""

    cfg: np.ndarray  # one MINSTREL_CFG record
    station: np.ndarray  # one STATION_STATE record
    rates: np.ndarray  # RATE_STATS, [rate]
    groups: np.ndarray  # GROUP_STATE, [group]
    sample_table: np.ndarray  # [N_RATES, columns]


def plain(state: tuple) -> tuple:
    """The fields of a named tuple as a plain tuple, for calls from Python into the kernel.

    numba types a plain tuple of arrays about five times faster than a named one (measured:
    13 us against 69 us for the arguments of :func:`run_link`), which matters at one call per
    simulated second; the kernel names the fields again on entry (``Channel(*ch_t)``).
    """
    return tuple(state)


def minstrel_state(
    cfg: np.ndarray, perfect_s: np.ndarray, middle_s: np.ndarray, group_streams: np.ndarray,
    sample_table: np.ndarray,
) -> Minstrel:
    """A fresh Minstrel-HT state (ns-3's RateInit follows in :func:`minstrel_init`)."""
    station = np.zeros(1, STATION_STATE)
    station[0]["sample_count"] = 16
    station[0]["sample_tries"] = 4
    station[0]["avg_ampdu_len"] = 1
    rates = np.zeros(perfect_s.shape[0], RATE_STATS)
    rates["perfect_s"] = perfect_s
    rates["middle_s"] = middle_s
    groups = np.zeros(group_streams.shape[0], GROUP_STATE)
    groups["streams"] = group_streams
    return Minstrel(cfg, station, rates, groups, sample_table)


def mac_state(cfg: np.ndarray, backoff_slots: int) -> Mac:
    """An idle MAC with an empty queue and this first backoff."""
    state = np.zeros(1, MAC_STATE)
    state[0]["cw"] = cfg[0]["cw_min"]
    state[0]["backoff"] = backoff_slots
    return Mac(
        cfg,
        state,
        np.zeros(BA_WINDOW, dtype=np.int64),
        np.zeros(BA_WINDOW),
        np.zeros(int(cfg[0]["queue_packets"])),
    )


# ------------------------------------------------------------------------------------------
# Minstrel-HT
# ------------------------------------------------------------------------------------------
@njit(cache=True)
def _calc_retransmits(m, idx):
    """CalculateRetransmits: how many tries of this rate fit in 6 ms (at least 2, at most 7)."""
    r = m.rates
    st = m.station[0]
    cfg = m.cfg[0]
    if r[idx].ewma_prob < 1.0:
        r[idx].retry_count = 1
        return
    r[idx].retry_count = 2
    r[idx].retry_updated = 1
    slot = cfg.slot_s
    ack_time = cfg.ack_time_s
    data_tx = r[idx].perfect_s + r[idx].middle_s * (st.avg_ampdu_len - 1)
    cw = 15
    cw_max = 1023
    cw_time = (cw // 2) * slot
    cw = min((cw + 1) * 2, cw_max)
    cw_time += (cw // 2) * slot
    cw = min((cw + 1) * 2, cw_max)
    tx_time = cw_time + 2.0 * (data_tx + ack_time)
    while True:
        cw_time = (cw // 2) * slot
        cw = min((cw + 1) * 2, cw_max)
        tx_time += cw_time + ack_time + data_tx
        if not tx_time < 6e-3:
            break
        r[idx].retry_count += 1
        if not r[idx].retry_count < 7:
            break


@njit(cache=True)
def _set_best_tp(m, idx):
    """SetBestStationThRates: keep the two highest-throughput rates, station-wide and per group."""
    r = m.rates
    st = m.station[0]
    gr = m.groups
    g = idx // N_RATES
    prob = r[idx].ewma_prob
    th = r[idx].throughput
    a = st.max_tp
    b = st.max_tp2
    if th > r[a].throughput or (th == r[a].throughput and prob > r[a].ewma_prob):
        st.max_tp2 = a
        st.max_tp = idx
    elif th > r[b].throughput or (th == r[b].throughput and prob > r[b].ewma_prob):
        st.max_tp2 = idx
    a = gr[g].max_tp
    b = gr[g].max_tp2
    if th > r[a].throughput or (th == r[a].throughput and prob > r[a].ewma_prob):
        gr[g].max_tp2 = a
        gr[g].max_tp = idx
    elif th > r[b].throughput or (th == r[b].throughput and prob > r[b].ewma_prob):
        gr[g].max_tp2 = idx


@njit(cache=True)
def _set_best_prob(m, idx):
    """SetBestProbabilityRate: above 75 % prefer throughput, below prefer probability."""
    r = m.rates
    st = m.station[0]
    gr = m.groups
    g = idx // N_RATES
    p = st.max_prob
    if r[idx].ewma_prob > 75.0:
        cur = r[idx].throughput
        if cur > r[p].throughput:
            st.max_prob = idx
        if cur > r[gr[g].max_prob].throughput:
            gr[g].max_prob = idx
    else:
        if r[idx].ewma_prob > r[p].ewma_prob:
            st.max_prob = idx
        if r[idx].ewma_prob > r[gr[g].max_prob].ewma_prob:
            gr[g].max_prob = idx


@njit(cache=True)
def _update_stats(m, now):
    """UpdateStats: fold the interval's counters into the EWMA and re-rank the rates."""
    r = m.rates
    st = m.station[0]
    gr = m.groups
    cfg = m.cfg[0]
    st.next_update_s = now + cfg.update_interval_s
    st.num_samples_slow = 0
    st.sample_count = 0
    ewma = cfg.ewma_level
    if st.ampdu_pkt_count > 0:
        new_len = st.ampdu_len // st.ampdu_pkt_count
        st.avg_ampdu_len = (new_len * (100 - int(ewma)) + st.avg_ampdu_len * int(ewma)) // 100
        st.ampdu_len = 0
        st.ampdu_pkt_count = 0
    st.max_tp = 0
    st.max_tp2 = 0
    st.max_prob = 0
    n_groups = gr.shape[0]
    for g in range(n_groups):
        st.sample_count += 1
        low = g * N_RATES
        gr[g].max_tp = low
        gr[g].max_tp2 = low
        gr[g].max_prob = low
        for i in range(N_RATES):
            idx = low + i
            r[idx].retry_updated = 0
            att = r[idx].attempts
            if att > 0:
                r[idx].skipped = 0
                temp = float((100 * r[idx].successes) // att)
                r[idx].prob = temp
                if r[idx].success_hist == 0:
                    r[idx].ewma_prob = temp
                else:
                    diff = temp - r[idx].ewma_prob
                    incr = (100.0 - ewma) * diff / 100.0
                    var = ewma * (r[idx].ewmsd ** 2 + diff * incr) / 100.0
                    r[idx].ewmsd = np.sqrt(var)
                    temp = (temp * (100.0 - ewma) + r[idx].ewma_prob * ewma) / 100.0
                    r[idx].ewma_prob = temp
                if temp < 10.0:
                    r[idx].throughput = 0.0
                elif temp > 90.0:
                    r[idx].throughput = 90.0 / r[idx].perfect_s
                else:
                    r[idx].throughput = temp / r[idx].perfect_s
                r[idx].success_hist += r[idx].successes
                r[idx].attempt_hist += att
            else:
                r[idx].skipped += 1
            r[idx].successes = 0
            r[idx].attempts = 0
            if r[idx].throughput != 0.0:
                _set_best_tp(m, idx)
                _set_best_prob(m, idx)
    st.sample_count *= 8
    for k in (st.max_tp, st.max_tp2, st.max_prob):
        if r[k].retry_updated == 0:
            _calc_retransmits(m, k)


@njit(cache=True)
def _set_next_sample_cols(m):
    st = m.station[0]
    gr = m.groups
    n_groups = gr.shape[0]
    sg = (st.sample_group + 1) % n_groups
    st.sample_group = sg
    gr[sg].sample_index += 1
    if gr[sg].sample_index >= N_RATES:
        gr[sg].sample_index = 0
        gr[sg].sample_col += 1
        if gr[sg].sample_col >= m.sample_table.shape[1]:
            gr[sg].sample_col = 0


@njit(cache=True)
def _find_rate(m):
    """FindRate: the max-throughput rate, or a sample rate when the sampling budget allows."""
    r = m.rates
    st = m.station[0]
    gr = m.groups
    if st.sample_pkts + st.total_pkts == 0:
        return st.max_tp
    if st.sample_wait == 0 and st.sample_tries != 0:
        g = st.sample_group
        idx = g * N_RATES + m.sample_table[gr[g].sample_index, gr[g].sample_col]
        _set_next_sample_cols(m)
        if (
            idx != st.max_tp
            and idx != st.max_tp2
            and idx != st.max_prob
            and r[idx].ewma_prob <= 95.0
        ):
            g_tp = st.max_tp // N_RATES
            dur = r[idx].perfect_s
            if dur < r[st.max_tp2].perfect_s or (
                gr[g].streams < gr[g_tp].streams and dur < r[st.max_prob].perfect_s
            ):
                st.is_sampling = 1
                st.sample_rate = idx
                st.sample_tries -= 1
                return idx
            st.num_samples_slow += 1
            if r[idx].skipped >= 20 and st.num_samples_slow <= 2:
                st.is_sampling = 1
                st.sample_rate = idx
                st.sample_tries -= 1
                return idx
    if st.sample_wait > 0:
        st.sample_wait -= 1
    return st.max_tp


@njit(cache=True)
def _chain_idx(st):
    """ns-3 indexes the sampling chain's second entry as (group of MaxTp, rate of MaxTp2)."""
    return (st.max_tp // N_RATES) * N_RATES + st.max_tp2 % N_RATES


@njit(cache=True)
def _count_retries(m):
    r = m.rates
    st = m.station[0]
    if st.is_sampling == 0:
        return r[st.max_tp].retry_count + r[st.max_tp2].retry_count + r[st.max_prob].retry_count
    return 1 + r[_chain_idx(st)].retry_count + r[st.max_prob].retry_count


@njit(cache=True)
def _update_rate(m):
    """UpdateRate: one more long retry, next rate of the multi-rate retry chain."""
    r = m.rates
    st = m.station[0]
    st.long_retry += 1
    lr = st.long_retry
    if st.is_sampling == 0:
        r_tp = r[st.max_tp].retry_count
        r_tp2 = r[st.max_tp2].retry_count
        if lr < r_tp:
            st.txrate = st.max_tp
        elif lr < r_tp + r_tp2:
            st.txrate = st.max_tp2
        else:
            st.txrate = st.max_prob
    else:
        if lr < 1 + r[_chain_idx(st)].retry_count:
            st.txrate = st.max_tp2
        else:
            st.txrate = st.max_prob


@njit(cache=True)
def _packet_counters(st, n_ok, n_fail):
    st.total_pkts += n_ok + n_fail
    if st.is_sampling != 0:
        st.sample_pkts += n_ok + n_fail
    if st.sample_wait == 0 and st.sample_tries == 0 and st.sample_count > 0:
        st.sample_wait = 16 + 2 * st.avg_ampdu_len
        st.sample_tries = 1
        st.sample_count -= 1


@njit(cache=True)
def _settle(m, now):
    """Common tail of the success reports: clear retries, update stats if due, pick a rate."""
    st = m.station[0]
    st.is_sampling = 0
    st.long_retry = 0
    if now >= st.next_update_s:
        _update_stats(m, now)
    st.txrate = _find_rate(m)


@njit(cache=True)
def _report_data_failed(m):
    r = m.rates
    st = m.station[0]
    if st.long_retry < _count_retries(m):
        r[st.txrate].attempts += 1
        _update_rate(m)


@njit(cache=True)
def _report_data_ok(m, now):
    r = m.rates
    st = m.station[0]
    r[st.txrate].successes += 1
    r[st.txrate].attempts += 1
    _packet_counters(st, 1, 0)
    _settle(m, now)


@njit(cache=True)
def _report_final_failed(m, now):
    st = m.station[0]
    _packet_counters(st, 0, 1)
    _settle(m, now)


@njit(cache=True)
def _report_ampdu(m, n_ok, n_fail, now):
    r = m.rates
    st = m.station[0]
    st.ampdu_pkt_count += 1
    st.ampdu_len += n_ok + n_fail
    _packet_counters(st, n_ok, n_fail)
    r[st.txrate].successes += n_ok
    r[st.txrate].attempts += n_ok + n_fail
    if n_ok == 0 and st.long_retry < _count_retries(m):
        _update_rate(m)
    else:
        _settle(m, now)


@njit(cache=True)
def minstrel_init(m, now):
    """RateInit: zero statistics, first sample position, first UpdateStats and FindRate."""
    st = m.station[0]
    for idx in range(m.rates.shape[0]):
        _calc_retransmits(m, idx)
    _set_next_sample_cols(m)
    _update_stats(m, now)
    st.txrate = _find_rate(m)


# ------------------------------------------------------------------------------------------
# Per-sample channel state
# ------------------------------------------------------------------------------------------
@njit(cache=True)
def prepare_samples(dist, cfg_arr, grids_t, tab_t, want_ideal, ch_t):
    """Fill the :class:`Channel` arrays ``ch_t`` from the distances; returns the sum of the SNRs.

    ``cfg_arr``: one :data:`CHANNEL_CFG` record; ``grids_t``: :class:`ErrorGrids` on 0.01 dB
    steps; ``tab_t``: :class:`RateTable` (each named or plain, see :func:`plain`). The SNR is
    rounded to 0.01 dB as ns-3's TableBasedErrorRateModel does.
    """
    grids = ErrorGrids(*grids_t)
    tab = RateTable(*tab_t)
    ch = Channel(*ch_t)
    cfg = cfg_arr[0]
    grid0 = int(round(cfg.grid_min_db * 100.0))
    n_grid = grids.header.shape[0]
    n_rates = grids.mpdu.shape[1]
    n_ctrl = grids.control.shape[1]
    total = 0.0
    for i in range(dist.shape[0]):
        d = dist[i]
        if d > 0.0:
            loss = 20.0 * np.log10(d) + cfg.friis_const_db
            if loss < cfg.min_loss_db:
                loss = cfg.min_loss_db
        else:
            loss = cfg.min_loss_db
        rssi = cfg.eirp_dbm - loss
        snr = rssi - cfg.noise_dbm
        total += snr
        if cfg.preamble_detection:
            heard = rssi >= cfg.min_rssi_dbm and snr >= cfg.preamble_threshold_db
            ch.detected[i] = 1 if heard else 0
        else:
            ch.detected[i] = 1
        g = int(np.floor(snr * 100.0 + 0.5)) - grid0
        if g < 0:
            g = 0
        elif g >= n_grid:
            g = n_grid - 1
        ch.p_header_ok[i] = grids.header[g]
        best = 0
        best_v = -1.0
        for r in range(n_rates):
            ch.p_mpdu_ok[i, r] = grids.mpdu[g, r]
            if want_ideal:
                v = grids.mpdu[g, r] * tab.ideal_bits[r] / tab.ideal_exchange_s[r]
                if v > best_v:
                    best_v = v
                    best = r
        ch.ideal_rate[i] = best
        for k in range(n_ctrl):
            ch.p_control_ok[i, k] = grids.control[g, k]
    return total


# ------------------------------------------------------------------------------------------
# The link: EDCA, A-MPDU, Block Ack, per-MPDU losses, offered load
# ------------------------------------------------------------------------------------------
@njit(cache=True)
def _drop_sent(pend, pend_t, ms, n_fail_retx, n_unsent, n_fail):
    """Remove the just-sent failed MPDUs from the pending list (keep the unsent ones)."""
    for k in range(n_unsent):
        pend[k] = pend[n_fail_retx + k]
        pend_t[k] = pend_t[n_fail_retx + k]
    ms.n_pend = n_unsent


@njit(cache=True)
def _expire_range(pend, pend_t, ms, lo, hi, now, max_delay):
    """Drop the entries of ``pend[lo:hi]`` queued longer than ``max_delay``; returns how many.

    ``WifiMacQueue::TtlExceeded`` / ``WipeAllExpiredMpdus``: the MPDU leaves the queue. The
    order of the remaining entries is kept.
    """
    n_pend = ms.n_pend
    m = lo
    n = 0
    for k in range(lo, n_pend):
        if k < hi and now - pend_t[k] > max_delay:
            n += 1
        else:
            pend[m] = pend[k]
            pend_t[m] = pend_t[k]
            m += 1
    ms.n_pend = m
    ms.queue -= n
    return n


@njit(cache=True)
def _expire_not_in_flight(pend, pend_t, ms, now, max_delay):
    """Expire the queued retransmissions that are not in flight; returns how many."""
    return _expire_range(pend, pend_t, ms, ms.infl_head, ms.n_pend - ms.infl_tail, now,
                         max_delay)


@njit(cache=True)
def _schedule_bar(ms):
    """A discarded MPDU that had been sent moves the Block Ack window: a BlockAckReq follows
    (``BlockAckManager::HandleDiscardedMpdu``)."""
    if ms.bar_pending == 0:
        ms.bar_pending = 1
        ms.bar_retries = 0
        ms.bar_n = 0
        ms.bar_nok = 0


@njit(cache=True)
def _record_fail(tmp, tmp_t, i, k, n_retx, pend, pend_t, next_seq, qt, qhead, queue_cap):
    """Note the k-th MPDU of the PSDU (sequence number, enqueue time) as failed, at slot i."""
    if k < n_retx:
        tmp[i] = pend[k]
        tmp_t[i] = pend_t[k]
    else:
        tmp[i] = next_seq + (k - n_retx)
        tmp_t[i] = qt[(qhead + k - n_retx) % queue_cap]


@njit(cache=True)
def run_link(t_start, t_end, sample_dt, ch_t, tab_t, mac_t, mst_t, uniforms, counters, hist):
    """Advance the link from its current time to ``t_end``; returns 1 when done, 0 for refill.

    ``ch_t``: :class:`Channel` of the samples (each ``sample_dt`` long from ``t_start``);
    ``tab_t``: :class:`RateTable`; ``mac_t``: :class:`Mac`; ``mst_t``: :class:`Minstrel` (used
    when the manager is Minstrel-HT), each a named tuple or a plain tuple of its fields (see
    :func:`plain`); ``uniforms``: the block of uniform numbers; ``counters``: one
    :data:`COUNTERS` record, added to; ``hist``: MPDUs transmitted per rate index, added to.
    """
    ch = Channel(*ch_t)
    tab = RateTable(*tab_t)
    mac = Mac(*mac_t)
    mst = Minstrel(*mst_t)
    cfg = mac.cfg[0]
    ms = mac.state[0]
    out = counters[0]
    pend = mac.pend
    pend_t = mac.pend_t
    qt = mac.arrival_t
    n_samples = ch.detected.shape[0]
    slot = cfg.slot_s
    sifs = cfg.sifs_s
    aifs = cfg.aifs_s
    timeout_extra = cfg.timeout_extra_s
    payload = cfg.payload_bytes
    arrival_dt = cfg.arrival_interval_s
    queue_cap = cfg.queue_packets
    cw_min = cfg.cw_min
    cw_max = cfg.cw_max
    max_delay = cfg.max_delay_s
    manager = cfg.manager
    constant_rate = cfg.constant_rate
    sample_aggregation = cfg.sample_aggregation
    st = mst.station[0]
    n_u = uniforms.shape[0]
    tmp = np.empty(2 * BA_WINDOW, dtype=np.int64)
    tmp_t = np.empty(2 * BA_WINDOW)
    while True:
        if n_u - ms.rng_pos < RNG_RESERVE:
            return 0
        access = ms.t_next + aifs + ms.backoff * slot
        # Application packets that arrived by the time the backoff ends.
        if arrival_dt > 0.0 and access >= ms.t_arrival:
            n_arr = int((access - ms.t_arrival) / arrival_dt) + 1
            n_adm = min(n_arr, queue_cap - ms.queue)  # drop-tail: the rest is lost
            n_q = ms.queue - ms.n_pend
            for k in range(n_adm):
                qt[(ms.qhead + n_q + k) % queue_cap] = ms.t_arrival + k * arrival_dt
            ms.queue += n_adm
            ms.t_arrival += n_arr * arrival_dt
        if ms.queue == 0 and ms.bar_pending == 0:
            if arrival_dt <= 0.0 or ms.t_arrival >= t_end:
                return 1
            access = ms.t_arrival
            qt[ms.qhead % queue_cap] = ms.t_arrival
            ms.t_arrival += arrival_dt
            ms.queue = 1
        if access >= t_end:
            return 1
        n_expired = 0
        if max_delay > 0.0:
            # WifiMacQueue MaxDelay: MPDUs queued longer are dropped when the access starts
            # (WipeAllExpiredMpdus). ns-3 fires the Expired trace for them only after this
            # transmission has been set up (Simulator::ScheduleNow), so the consequences of a
            # dropped retransmission -- ReportFinalDataFailed (WifiMac::NotifyRsmOfExpiredMpdu)
            # and the BlockAckReq -- come after the TXVECTOR has been chosen (below).
            n_expired = _expire_not_in_flight(pend, pend_t, ms, access, max_delay)
            out.dropped_by_age += n_expired
            n_q = ms.queue - ms.n_pend
            while n_q > 0 and access - qt[ms.qhead % queue_cap] > max_delay:
                ms.qhead = (ms.qhead + 1) % queue_cap
                n_q -= 1
                ms.queue -= 1
                out.dropped_by_age += 1
            if ms.queue == 0 and ms.bar_pending == 0:
                if manager == MGR_MINSTREL:
                    for _ in range(n_expired):
                        _report_final_failed(mst, access)
                if n_expired > 0:
                    _schedule_bar(ms)
                ms.t_next = access - aifs
                ms.backoff = 0
                continue
        s = int((access - t_start) / sample_dt)
        if s < 0:
            s = 0
        elif s >= n_samples:
            s = n_samples - 1
        if manager == MGR_MINSTREL:
            rate = st.txrate
            aggregate = st.is_sampling == 0 or sample_aggregation
        elif manager == MGR_IDEAL:
            rate = ch.ideal_rate[s]
            aggregate = True
        else:
            rate = constant_rate
            aggregate = True
        if manager == MGR_MINSTREL:
            # The expired retransmissions of this access, reported now that the rate of this
            # transmission is set: FindRate may pick another rate (or a sample), and the
            # outcome of this transmission is then booked against that rate, as in ns-3.
            for _ in range(n_expired):
                _report_final_failed(mst, access)
        u = uniforms
        pos = ms.rng_pos
        c = tab.control_index[rate]
        out.exchanges += 1
        if ms.bar_pending != 0:
            # BlockAckReq after a missed BlockAck (QosTxop UseExplicitBarAfterMissedBlockAck).
            p_ok = ch.p_control_ok[s, c]
            ok = ch.detected[s] != 0 and u[pos] < p_ok and u[pos + 1] < p_ok
            pos += 2
            if ok:
                end = access + tab.bar_s[rate] + sifs + tab.block_ack_s[rate]
                ms.cw = cw_min
                ms.bar_pending = 0
                ms.bar_retries = 0
                # The BlockAck marks the MPDUs still in flight that the receiver missed for
                # retransmission, after a lifetime check (BlockAckManager::HandleInFlightMpdu):
                # an expired one is dropped, and one that was already a retransmission (Retry
                # flag) is reported to Minstrel-HT at once, before the BlockAck's own report.
                n_fin = 0
                n_tail_exp = 0
                if max_delay > 0.0:
                    tail = ms.infl_tail
                    n_fin = _expire_range(pend, pend_t, ms, 0, ms.infl_head, end, max_delay)
                    n_tail_exp = _expire_range(pend, pend_t, ms, ms.n_pend - tail,
                                               ms.n_pend, end, max_delay)
                    out.dropped_by_age += n_fin + n_tail_exp
                ms.infl_head = 0
                ms.infl_tail = 0
                if manager == MGR_MINSTREL:
                    for _ in range(n_fin):
                        _report_final_failed(mst, end)
                    # The BlockAck answering the BlockAckReq reports the in-flight MPDUs
                    # (HtFrameExchangeManager::ReceiveMpdu -> ReportAmpduTxStatus).
                    _report_ampdu(mst, ms.bar_nok, ms.bar_n - ms.bar_nok, end)
                if n_fin + n_tail_exp > 0:
                    _schedule_bar(ms)
            else:
                end = access + tab.bar_s[rate] + sifs + slot + timeout_extra
                ms.cw = min(2 * (ms.cw + 1) - 1, cw_max)
                ms.bar_retries += 1
                if manager == MGR_MINSTREL:
                    _report_data_failed(mst)  # BlockAckTimeout of the BlockAckReq
                if cfg.bar_retry_limit > 0 and ms.bar_retries >= cfg.bar_retry_limit:
                    ms.bar_pending = 0
                    ms.bar_retries = 0
                    ms.infl_head = 0
                    ms.infl_tail = 0
        else:
            out.data_ppdus += 1
            # Compose the PSDU: retransmissions first, then new MPDUs, all inside the Block
            # Ack window that starts at the oldest unacknowledged sequence number.
            n_pend = ms.n_pend
            next_seq = ms.next_seq
            w_start = pend[0] if n_pend > 0 else next_seq
            cap = tab.max_mpdus[rate] if aggregate else 1
            n_retx = min(n_pend, cap)
            n_new = min(ms.queue - n_pend, w_start + BA_WINDOW - next_seq, cap - n_retx)
            if n_new < 0:
                n_new = 0
            n = n_retx + n_new
            dur = tab.ampdu_s[rate, n] if aggregate else tab.single_s[rate]
            n_ok = 0
            n_fail = 0
            if ch.detected[s] != 0 and u[pos] < ch.p_header_ok[s]:
                p = ch.p_mpdu_ok[s, rate]
                if p >= 1.0:
                    n_ok = n
                elif p > 0.0:
                    for k in range(n):
                        if u[pos + 1 + k] < p:
                            n_ok += 1
                        else:
                            _record_fail(tmp, tmp_t, n_fail, k, n_retx, pend, pend_t,
                                         next_seq, qt, ms.qhead, queue_cap)
                            n_fail += 1
                    pos += n
                else:
                    for k in range(n):
                        _record_fail(tmp, tmp_t, n_fail, k, n_retx, pend, pend_t, next_seq,
                                     qt, ms.qhead, queue_cap)
                        n_fail += 1
            else:
                for k in range(n):
                    _record_fail(tmp, tmp_t, n_fail, k, n_retx, pend, pend_t, next_seq, qt,
                                 ms.qhead, queue_cap)
                    n_fail += 1
            pos += 1
            # New pending list: failed retransmissions, unsent pending, failed new MPDUs (the
            # sequence order is kept because tmp holds the failures in transmission order).
            n_unsent = n_pend - n_retx
            n_fail_retx = 0
            while n_fail_retx < n_fail and tmp[n_fail_retx] < next_seq:
                n_fail_retx += 1
            # shift the unsent pending entries behind the failed retransmissions
            for k in range(n_unsent):
                tmp[n_fail + k] = pend[n_retx + k]
                tmp_t[n_fail + k] = pend_t[n_retx + k]
            m = 0
            for k in range(n_fail_retx):
                pend[m] = tmp[k]
                pend_t[m] = tmp_t[k]
                m += 1
            for k in range(n_unsent):
                pend[m] = tmp[n_fail + k]
                pend_t[m] = tmp_t[n_fail + k]
                m += 1
            for k in range(n_fail_retx, n_fail):
                pend[m] = tmp[k]
                pend_t[m] = tmp_t[k]
                m += 1
            ms.n_pend = m
            ms.next_seq = next_seq + n_new
            ms.qhead = (ms.qhead + n_new) % queue_cap
            resp_ok = n_ok > 0 and ch.detected[s] != 0 and u[pos] < ch.p_control_ok[s, c]
            pos += 1
            hist[rate] += n
            out.delivered_bytes += n_ok * payload
            out.delivered_mpdus += n_ok
            out.mpdus_sent += n
            ms.queue -= n_ok
            if resp_ok:
                resp = tab.block_ack_s[rate] if aggregate else tab.ack_s[rate]
                end = access + dur + sifs + resp
                ms.cw = cw_min
            else:
                end = access + dur + sifs + slot + timeout_extra
                ms.cw = min(2 * (ms.cw + 1) - 1, cw_max)
                if aggregate:
                    ms.bar_pending = 1
                    ms.bar_retries = 0
                    ms.bar_n = n
                    ms.bar_nok = n_ok
                    ms.infl_head = n_fail_retx
                    ms.infl_tail = n_fail - n_fail_retx
            n_fin = 0
            n_new_exp = 0
            if resp_ok and aggregate and max_delay > 0.0:
                # BlockAck received: the failed MPDUs go back for retransmission after a
                # lifetime check (BlockAckManager::NotifyGotBlockAck -> HandleInFlightMpdu ->
                # WifiMacQueue::TtlExceeded). Expired ones are dropped (and a BlockAckReq
                # follows); those that were retransmissions already carry the Retry flag and
                # are reported (ReportFinalDataFailed) before the BlockAck itself.
                n_fin = _expire_range(pend, pend_t, ms, 0, n_fail_retx, end, max_delay)
                lo = n_fail_retx - n_fin + n_unsent
                n_new_exp = _expire_range(pend, pend_t, ms, lo, ms.n_pend, end, max_delay)
                out.dropped_by_age += n_fin + n_new_exp
                if n_fin + n_new_exp > 0:
                    _schedule_bar(ms)
            if manager == MGR_MINSTREL:
                if aggregate:
                    if resp_ok:
                        for _ in range(n_fin):
                            _report_final_failed(mst, end)
                        _report_ampdu(mst, n_ok, n - n_ok, end)
                    else:
                        _report_data_failed(mst)
                        _report_ampdu(mst, 0, n, end)
                        if not st.long_retry < _count_retries(mst):
                            # Minstrel refuses further retransmission: the MPDUs are dropped.
                            ms.queue -= n - n_ok
                            _drop_sent(pend, pend_t, ms, n_fail_retx, n_unsent, n_fail)
                            ms.bar_pending = 0
                            ms.infl_head = 0
                            ms.infl_tail = 0
                            _report_final_failed(mst, end)
                else:
                    if resp_ok:
                        _report_data_ok(mst, end)
                    else:
                        _report_data_failed(mst)
                        if not st.long_retry < _count_retries(mst):
                            ms.queue -= 1 - n_ok
                            _drop_sent(pend, pend_t, ms, n_fail_retx, n_unsent, n_fail)
                            _report_final_failed(mst, end)
        if max_delay > 0.0:
            if n_expired > 0:
                _schedule_bar(ms)  # the BlockAckReq for this access's expired retransmissions
            # The queue is wiped again when the exchange ends (QosTxop::NotifyChannelReleased,
            # HasFramesToTransmit): retransmissions that expired meanwhile are reported then.
            n_fin = _expire_not_in_flight(pend, pend_t, ms, end, max_delay)
            if n_fin > 0:
                out.dropped_by_age += n_fin
                if manager == MGR_MINSTREL:
                    for _ in range(n_fin):
                        _report_final_failed(mst, end)
                _schedule_bar(ms)
        ms.t_next = end
        ms.backoff = int(u[pos] * (ms.cw + 1))
        pos += 1
        ms.rng_pos = pos
