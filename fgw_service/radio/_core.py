"""The TXOP loop of one link and ns-3's Minstrel-HT, compiled with numba.

This module is private: ``link.Link`` prepares the arrays and calls :func:`run_link`. It is
written against numba's nopython subset (flat numpy arrays, scalar helpers) because the training
environment needs thousands of link-seconds per wall-second and the per-TXOP logic (rate
control, aggregation, per-MPDU losses, backoff) does not vectorise.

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

import numpy as np
from numba import njit

#: Uniform numbers the kernel keeps in reserve (one TXOP uses at most 64 + 5).
RNG_RESERVE = 80

# Manager kinds.
MGR_MINSTREL = 0
MGR_IDEAL = 1
MGR_CONSTANT = 2

# Minstrel integer station state (index into ``mi``).
MAX_TP = 0
MAX_TP2 = 1
MAX_PROB = 2
TXRATE = 3
LONG_RETRY = 4
IS_SAMPLING = 5
SAMPLE_RATE = 6
SAMPLE_WAIT = 7
SAMPLE_TRIES = 8
SAMPLE_COUNT = 9
NUM_SAMPLES_SLOW = 10
AVG_AMPDU_LEN = 11
AMPDU_LEN = 12
AMPDU_PKT_COUNT = 13
TOTAL_PKTS = 14
SAMPLE_PKTS = 15
SAMPLE_GROUP = 16
N_MI = 17

# Minstrel per-rate integer arrays (rows of ``ri``).
R_ATT = 0
R_SUCC = 1
R_SUCC_HIST = 2
R_ATT_HIST = 3
R_SKIPPED = 4
R_RETRY = 5
R_RETRY_UPDATED = 6
N_RI = 7

# Minstrel per-rate float arrays (rows of ``rf``).
F_EWMA = 0
F_PROB = 1
F_EWMSD = 2
F_THR = 3
F_PERFECT = 4
F_MIDDLE = 5
N_RF = 6

# Group arrays (rows of ``gi``).
G_INDEX = 0
G_COL = 1
G_MAX_TP = 2
G_MAX_TP2 = 3
G_MAX_PROB = 4
G_STREAMS = 5
N_GI = 6

# MAC integer state.
M_CW = 0
M_QUEUE = 1
M_BAR_PENDING = 2
M_BACKOFF = 3
M_RNG_POS = 4
M_BAR_RETRIES = 5
M_BAR_N = 6  # MPDUs of the A-MPDU whose BlockAck was missed
M_BAR_NOK = 7  # of which the receiver got
M_NPEND = 8  # MPDUs awaiting retransmission (their sequence numbers are in ``pend``)
M_NEXT_SEQ = 9  # sequence number of the next new MPDU
M_QHEAD = 10  # ring index of the oldest new (never sent) packet in ``qt``
# While a BlockAckReq answers a missed BlockAck, the failed MPDUs of that A-MPDU are still in
# flight in ns-3 (no lifetime check until the BlockAck to the BlockAckReq): the first
# ``M_INFL_HEAD`` entries of ``pend`` (its retransmissions) and the last ``M_INFL_TAIL`` (its
# first transmissions).
M_INFL_HEAD = 11
M_INFL_TAIL = 12
N_MS = 13

#: HT Block Ack window (originator buffer size), MPDUs.
BA_WINDOW = 64

# MAC float state.
T_NEXT = 0  # end of the previous exchange (the medium is idle from here)
T_ARRIVAL = 1  # time of the next application packet
N_TS = 2

# Minstrel configuration (``mcfg``).
C_UPDATE_S = 0
C_EWMA = 1
C_SLOT_S = 2
C_ACK_TIME_S = 3
N_MCFG = 4

N_RATES = 8  # rates per Minstrel group (HT MCS 0-7 of the group's stream count)


# ------------------------------------------------------------------------------------------
# Minstrel-HT
# ------------------------------------------------------------------------------------------
@njit(cache=True)
def _calc_retransmits(ri, rf, mi, mcfg, idx):
    """CalculateRetransmits: how many tries of this rate fit in 6 ms (at least 2, at most 7)."""
    if rf[F_EWMA, idx] < 1.0:
        ri[R_RETRY, idx] = 1
        return
    ri[R_RETRY, idx] = 2
    ri[R_RETRY_UPDATED, idx] = 1
    slot = mcfg[C_SLOT_S]
    ack_time = mcfg[C_ACK_TIME_S]
    data_tx = rf[F_PERFECT, idx] + rf[F_MIDDLE, idx] * (mi[AVG_AMPDU_LEN] - 1)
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
        ri[R_RETRY, idx] += 1
        if not ri[R_RETRY, idx] < 7:
            break


@njit(cache=True)
def _set_best_tp(ri, rf, mi, gi, idx):
    """SetBestStationThRates: keep the two highest-throughput rates, station-wide and per group."""
    g = idx // N_RATES
    prob = rf[F_EWMA, idx]
    th = rf[F_THR, idx]
    a = mi[MAX_TP]
    b = mi[MAX_TP2]
    if th > rf[F_THR, a] or (th == rf[F_THR, a] and prob > rf[F_EWMA, a]):
        mi[MAX_TP2] = a
        mi[MAX_TP] = idx
    elif th > rf[F_THR, b] or (th == rf[F_THR, b] and prob > rf[F_EWMA, b]):
        mi[MAX_TP2] = idx
    a = gi[G_MAX_TP, g]
    b = gi[G_MAX_TP2, g]
    if th > rf[F_THR, a] or (th == rf[F_THR, a] and prob > rf[F_EWMA, a]):
        gi[G_MAX_TP2, g] = a
        gi[G_MAX_TP, g] = idx
    elif th > rf[F_THR, b] or (th == rf[F_THR, b] and prob > rf[F_EWMA, b]):
        gi[G_MAX_TP2, g] = idx


@njit(cache=True)
def _set_best_prob(rf, mi, gi, idx):
    """SetBestProbabilityRate: above 75 % prefer throughput, below prefer probability."""
    g = idx // N_RATES
    p = mi[MAX_PROB]
    if rf[F_EWMA, idx] > 75.0:
        cur = rf[F_THR, idx]
        if cur > rf[F_THR, p]:
            mi[MAX_PROB] = idx
        if cur > rf[F_THR, gi[G_MAX_PROB, g]]:
            gi[G_MAX_PROB, g] = idx
    else:
        if rf[F_EWMA, idx] > rf[F_EWMA, p]:
            mi[MAX_PROB] = idx
        if rf[F_EWMA, idx] > rf[F_EWMA, gi[G_MAX_PROB, g]]:
            gi[G_MAX_PROB, g] = idx


@njit(cache=True)
def _update_stats(ri, rf, mi, mf, gi, mcfg, now):
    """UpdateStats: fold the interval's counters into the EWMA and re-rank the rates."""
    mf[0] = now + mcfg[C_UPDATE_S]
    mi[NUM_SAMPLES_SLOW] = 0
    mi[SAMPLE_COUNT] = 0
    ewma = mcfg[C_EWMA]
    if mi[AMPDU_PKT_COUNT] > 0:
        new_len = mi[AMPDU_LEN] // mi[AMPDU_PKT_COUNT]
        mi[AVG_AMPDU_LEN] = (new_len * (100 - int(ewma)) + mi[AVG_AMPDU_LEN] * int(ewma)) // 100
        mi[AMPDU_LEN] = 0
        mi[AMPDU_PKT_COUNT] = 0
    mi[MAX_TP] = 0
    mi[MAX_TP2] = 0
    mi[MAX_PROB] = 0
    n_groups = gi.shape[1]
    for g in range(n_groups):
        mi[SAMPLE_COUNT] += 1
        low = g * N_RATES
        gi[G_MAX_TP, g] = low
        gi[G_MAX_TP2, g] = low
        gi[G_MAX_PROB, g] = low
        for i in range(N_RATES):
            idx = low + i
            ri[R_RETRY_UPDATED, idx] = 0
            att = ri[R_ATT, idx]
            if att > 0:
                ri[R_SKIPPED, idx] = 0
                temp = float((100 * ri[R_SUCC, idx]) // att)
                rf[F_PROB, idx] = temp
                if ri[R_SUCC_HIST, idx] == 0:
                    rf[F_EWMA, idx] = temp
                else:
                    diff = temp - rf[F_EWMA, idx]
                    incr = (100.0 - ewma) * diff / 100.0
                    var = ewma * (rf[F_EWMSD, idx] ** 2 + diff * incr) / 100.0
                    rf[F_EWMSD, idx] = np.sqrt(var)
                    temp = (temp * (100.0 - ewma) + rf[F_EWMA, idx] * ewma) / 100.0
                    rf[F_EWMA, idx] = temp
                if temp < 10.0:
                    rf[F_THR, idx] = 0.0
                elif temp > 90.0:
                    rf[F_THR, idx] = 90.0 / rf[F_PERFECT, idx]
                else:
                    rf[F_THR, idx] = temp / rf[F_PERFECT, idx]
                ri[R_SUCC_HIST, idx] += ri[R_SUCC, idx]
                ri[R_ATT_HIST, idx] += att
            else:
                ri[R_SKIPPED, idx] += 1
            ri[R_SUCC, idx] = 0
            ri[R_ATT, idx] = 0
            if rf[F_THR, idx] != 0.0:
                _set_best_tp(ri, rf, mi, gi, idx)
                _set_best_prob(rf, mi, gi, idx)
    mi[SAMPLE_COUNT] *= 8
    for k in (mi[MAX_TP], mi[MAX_TP2], mi[MAX_PROB]):
        if ri[R_RETRY_UPDATED, k] == 0:
            _calc_retransmits(ri, rf, mi, mcfg, k)


@njit(cache=True)
def _set_next_sample_cols(mi, gi, n_cols):
    n_groups = gi.shape[1]
    sg = (mi[SAMPLE_GROUP] + 1) % n_groups
    mi[SAMPLE_GROUP] = sg
    gi[G_INDEX, sg] += 1
    if gi[G_INDEX, sg] >= N_RATES:
        gi[G_INDEX, sg] = 0
        gi[G_COL, sg] += 1
        if gi[G_COL, sg] >= n_cols:
            gi[G_COL, sg] = 0


@njit(cache=True)
def _find_rate(ri, rf, mi, gi, sample_table):
    """FindRate: the max-throughput rate, or a sample rate when the sampling budget allows."""
    if mi[SAMPLE_PKTS] + mi[TOTAL_PKTS] == 0:
        return mi[MAX_TP]
    if mi[SAMPLE_WAIT] == 0 and mi[SAMPLE_TRIES] != 0:
        g = mi[SAMPLE_GROUP]
        idx = g * N_RATES + sample_table[gi[G_INDEX, g], gi[G_COL, g]]
        _set_next_sample_cols(mi, gi, sample_table.shape[1])
        if (
            idx != mi[MAX_TP]
            and idx != mi[MAX_TP2]
            and idx != mi[MAX_PROB]
            and rf[F_EWMA, idx] <= 95.0
        ):
            g_tp = mi[MAX_TP] // N_RATES
            dur = rf[F_PERFECT, idx]
            if dur < rf[F_PERFECT, mi[MAX_TP2]] or (
                gi[G_STREAMS, g] < gi[G_STREAMS, g_tp] and dur < rf[F_PERFECT, mi[MAX_PROB]]
            ):
                mi[IS_SAMPLING] = 1
                mi[SAMPLE_RATE] = idx
                mi[SAMPLE_TRIES] -= 1
                return idx
            mi[NUM_SAMPLES_SLOW] += 1
            if ri[R_SKIPPED, idx] >= 20 and mi[NUM_SAMPLES_SLOW] <= 2:
                mi[IS_SAMPLING] = 1
                mi[SAMPLE_RATE] = idx
                mi[SAMPLE_TRIES] -= 1
                return idx
    if mi[SAMPLE_WAIT] > 0:
        mi[SAMPLE_WAIT] -= 1
    return mi[MAX_TP]


@njit(cache=True)
def _chain_idx(mi):
    """ns-3 indexes the sampling chain's second entry as (group of MaxTp, rate of MaxTp2)."""
    return (mi[MAX_TP] // N_RATES) * N_RATES + mi[MAX_TP2] % N_RATES


@njit(cache=True)
def _count_retries(ri, mi):
    if mi[IS_SAMPLING] == 0:
        return ri[R_RETRY, mi[MAX_TP]] + ri[R_RETRY, mi[MAX_TP2]] + ri[R_RETRY, mi[MAX_PROB]]
    return 1 + ri[R_RETRY, _chain_idx(mi)] + ri[R_RETRY, mi[MAX_PROB]]


@njit(cache=True)
def _update_rate(ri, mi):
    """UpdateRate: one more long retry, next rate of the multi-rate retry chain."""
    mi[LONG_RETRY] += 1
    lr = mi[LONG_RETRY]
    if mi[IS_SAMPLING] == 0:
        r_tp = ri[R_RETRY, mi[MAX_TP]]
        r_tp2 = ri[R_RETRY, mi[MAX_TP2]]
        if lr < r_tp:
            mi[TXRATE] = mi[MAX_TP]
        elif lr < r_tp + r_tp2:
            mi[TXRATE] = mi[MAX_TP2]
        else:
            mi[TXRATE] = mi[MAX_PROB]
    else:
        if lr < 1 + ri[R_RETRY, _chain_idx(mi)]:
            mi[TXRATE] = mi[MAX_TP2]
        else:
            mi[TXRATE] = mi[MAX_PROB]


@njit(cache=True)
def _packet_counters(mi, n_ok, n_fail):
    mi[TOTAL_PKTS] += n_ok + n_fail
    if mi[IS_SAMPLING] != 0:
        mi[SAMPLE_PKTS] += n_ok + n_fail
    if mi[SAMPLE_WAIT] == 0 and mi[SAMPLE_TRIES] == 0 and mi[SAMPLE_COUNT] > 0:
        mi[SAMPLE_WAIT] = 16 + 2 * mi[AVG_AMPDU_LEN]
        mi[SAMPLE_TRIES] = 1
        mi[SAMPLE_COUNT] -= 1


@njit(cache=True)
def _settle(ri, rf, mi, mf, gi, mcfg, sample_table, now):
    """Common tail of the success reports: clear retries, update stats if due, pick a rate."""
    mi[IS_SAMPLING] = 0
    mi[LONG_RETRY] = 0
    if now >= mf[0]:
        _update_stats(ri, rf, mi, mf, gi, mcfg, now)
    mi[TXRATE] = _find_rate(ri, rf, mi, gi, sample_table)


@njit(cache=True)
def _report_data_failed(ri, mi):
    if mi[LONG_RETRY] < _count_retries(ri, mi):
        ri[R_ATT, mi[TXRATE]] += 1
        _update_rate(ri, mi)


@njit(cache=True)
def _report_data_ok(ri, rf, mi, mf, gi, mcfg, sample_table, now):
    ri[R_SUCC, mi[TXRATE]] += 1
    ri[R_ATT, mi[TXRATE]] += 1
    _packet_counters(mi, 1, 0)
    _settle(ri, rf, mi, mf, gi, mcfg, sample_table, now)


@njit(cache=True)
def _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, now):
    _packet_counters(mi, 0, 1)
    _settle(ri, rf, mi, mf, gi, mcfg, sample_table, now)


@njit(cache=True)
def _report_ampdu(ri, rf, mi, mf, gi, mcfg, sample_table, n_ok, n_fail, now):
    mi[AMPDU_PKT_COUNT] += 1
    mi[AMPDU_LEN] += n_ok + n_fail
    _packet_counters(mi, n_ok, n_fail)
    ri[R_SUCC, mi[TXRATE]] += n_ok
    ri[R_ATT, mi[TXRATE]] += n_ok + n_fail
    if n_ok == 0 and mi[LONG_RETRY] < _count_retries(ri, mi):
        _update_rate(ri, mi)
    else:
        _settle(ri, rf, mi, mf, gi, mcfg, sample_table, now)


@njit(cache=True)
def minstrel_init(ri, rf, mi, mf, gi, mcfg, sample_table, now):
    """RateInit: zero statistics, first sample position, first UpdateStats and FindRate."""
    for idx in range(ri.shape[1]):
        _calc_retransmits(ri, rf, mi, mcfg, idx)
    _set_next_sample_cols(mi, gi, sample_table.shape[1])
    _update_stats(ri, rf, mi, mf, gi, mcfg, now)
    mi[TXRATE] = _find_rate(ri, rf, mi, gi, sample_table)


# ------------------------------------------------------------------------------------------
# Per-sample channel state
# ------------------------------------------------------------------------------------------
@njit(cache=True)
def prepare_samples(
    dist,
    link_cfg,
    hdr_grid,
    mpdu_grid,
    ctrl_grid,
    ideal_num,
    ideal_den,
    want_ideal,
    det,
    p_hdr,
    p_mpdu,
    p_ctrl,
    ideal,
):
    """Fill the per-sample arrays from the distances; returns the sum of the SNRs (dB).

    ``link_cfg``: EIRP + rx gain (dBm), Friis constant (dB, loss = 20 log10 d + const), Friis
    minimum loss (dB), noise (dBm), preamble detection on (1/0), MinimumRssi (dBm), preamble
    SNR threshold (dB), SNR of grid index 0 (dB).  The grids are on 0.01 dB steps; the SNR is
    rounded to 0.01 dB as ns-3's TableBasedErrorRateModel does.
    """
    eirp = link_cfg[0]
    const = link_cfg[1]
    min_loss = link_cfg[2]
    noise = link_cfg[3]
    use_pd = link_cfg[4] != 0.0
    min_rssi = link_cfg[5]
    pd_thr = link_cfg[6]
    grid0 = int(round(link_cfg[7] * 100.0))
    n_grid = hdr_grid.shape[0]
    n_rates = mpdu_grid.shape[1]
    n_ctrl = ctrl_grid.shape[1]
    total = 0.0
    for i in range(dist.shape[0]):
        d = dist[i]
        if d > 0.0:
            loss = 20.0 * np.log10(d) + const
            if loss < min_loss:
                loss = min_loss
        else:
            loss = min_loss
        rssi = eirp - loss
        snr = rssi - noise
        total += snr
        if use_pd:
            det[i] = 1 if (rssi >= min_rssi and snr >= pd_thr) else 0
        else:
            det[i] = 1
        g = int(np.floor(snr * 100.0 + 0.5)) - grid0
        if g < 0:
            g = 0
        elif g >= n_grid:
            g = n_grid - 1
        p_hdr[i] = hdr_grid[g]
        best = 0
        best_v = -1.0
        for r in range(n_rates):
            p_mpdu[i, r] = mpdu_grid[g, r]
            if want_ideal:
                v = mpdu_grid[g, r] * ideal_num[r] / ideal_den[r]
                if v > best_v:
                    best_v = v
                    best = r
        ideal[i] = best
        for k in range(n_ctrl):
            p_ctrl[i, k] = ctrl_grid[g, k]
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
    ms[M_NPEND] = n_unsent


@njit(cache=True)
def _expire_range(pend, pend_t, ms, lo, hi, now, max_delay):
    """Drop the entries of ``pend[lo:hi]`` queued longer than ``max_delay``; returns how many.

    ``WifiMacQueue::TtlExceeded`` / ``WipeAllExpiredMpdus``: the MPDU leaves the queue. The
    order of the remaining entries is kept.
    """
    n_pend = ms[M_NPEND]
    m = lo
    n = 0
    for k in range(lo, n_pend):
        if k < hi and now - pend_t[k] > max_delay:
            n += 1
        else:
            pend[m] = pend[k]
            pend_t[m] = pend_t[k]
            m += 1
    ms[M_NPEND] = m
    ms[M_QUEUE] -= n
    return n


@njit(cache=True)
def _expire_not_in_flight(pend, pend_t, ms, now, max_delay):
    """Expire the queued retransmissions that are not in flight; returns how many."""
    return _expire_range(pend, pend_t, ms, ms[M_INFL_HEAD], ms[M_NPEND] - ms[M_INFL_TAIL], now,
                         max_delay)


@njit(cache=True)
def _schedule_bar(ms):
    """A discarded MPDU that had been sent moves the Block Ack window: a BlockAckReq follows
    (``BlockAckManager::HandleDiscardedMpdu``)."""
    if ms[M_BAR_PENDING] == 0:
        ms[M_BAR_PENDING] = 1
        ms[M_BAR_RETRIES] = 0
        ms[M_BAR_N] = 0
        ms[M_BAR_NOK] = 0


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
def run_link(
    t_start,
    t_end,
    sample_dt,
    n_samples,
    det,
    p_hdr_ok,
    p_mpdu_ok,
    p_ctrl_ok,
    ideal_rate,
    ampdu_dur,
    single_dur,
    max_n,
    ctrl_idx,
    ba_dur,
    ack_dur,
    bar_dur,
    mac_cfg,
    manager,
    constant_rate,
    sample_aggregation,
    ri,
    rf,
    mi,
    mf,
    gi,
    mcfg,
    sample_table,
    ms,
    ts,
    pend,
    pend_t,
    qt,
    uniforms,
    out,
    hist,
):
    """Advance the link from its current time to ``t_end``; returns 1 when done, 0 for refill.

    ``mac_cfg``: slot, sifs, aifs, ack timeout extra, payload bytes, arrival interval (s; 0 for
    no traffic), queue capacity, cw_min, cw_max. ``sample_aggregation``: Minstrel-HT's sample
    frames are A-MPDUs like any other (what ns-3 3.44 transmits) instead of single MPDUs.
    ``out``: delivered bytes, delivered MPDUs, transmitted MPDUs, exchanges, data PPDUs,
    MPDUs dropped by the queue's MaxDelay. ``mac_cfg[9]``: MaxDelay, s (0: none).
    ``hist``: MPDUs transmitted per rate index.
    """
    slot = mac_cfg[0]
    sifs = mac_cfg[1]
    aifs = mac_cfg[2]
    timeout_extra = mac_cfg[3]
    payload = mac_cfg[4]
    arrival_dt = mac_cfg[5]
    queue_cap = int(mac_cfg[6])
    cw_min = int(mac_cfg[7])
    cw_max = int(mac_cfg[8])
    n_u = uniforms.shape[0]
    max_delay = mac_cfg[9]
    tmp = np.empty(2 * BA_WINDOW, dtype=np.int64)
    tmp_t = np.empty(2 * BA_WINDOW)
    while True:
        if n_u - ms[M_RNG_POS] < RNG_RESERVE:
            return 0
        access = ts[T_NEXT] + aifs + ms[M_BACKOFF] * slot
        # Application packets that arrived by the time the backoff ends.
        if arrival_dt > 0.0 and access >= ts[T_ARRIVAL]:
            n_arr = int((access - ts[T_ARRIVAL]) / arrival_dt) + 1
            n_adm = min(n_arr, queue_cap - ms[M_QUEUE])  # drop-tail: the rest is lost
            n_q = ms[M_QUEUE] - ms[M_NPEND]
            for k in range(n_adm):
                qt[(ms[M_QHEAD] + n_q + k) % queue_cap] = ts[T_ARRIVAL] + k * arrival_dt
            ms[M_QUEUE] += n_adm
            ts[T_ARRIVAL] += n_arr * arrival_dt
        if ms[M_QUEUE] == 0 and ms[M_BAR_PENDING] == 0:
            if arrival_dt <= 0.0 or ts[T_ARRIVAL] >= t_end:
                return 1
            access = ts[T_ARRIVAL]
            qt[ms[M_QHEAD] % queue_cap] = ts[T_ARRIVAL]
            ts[T_ARRIVAL] += arrival_dt
            ms[M_QUEUE] = 1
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
            out[5] += n_expired
            n_q = ms[M_QUEUE] - ms[M_NPEND]
            while n_q > 0 and access - qt[ms[M_QHEAD] % queue_cap] > max_delay:
                ms[M_QHEAD] = (ms[M_QHEAD] + 1) % queue_cap
                n_q -= 1
                ms[M_QUEUE] -= 1
                out[5] += 1
            if ms[M_QUEUE] == 0 and ms[M_BAR_PENDING] == 0:
                if manager == MGR_MINSTREL:
                    for _ in range(n_expired):
                        _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, access)
                if n_expired > 0:
                    _schedule_bar(ms)
                ts[T_NEXT] = access - aifs
                ms[M_BACKOFF] = 0
                continue
        s = int((access - t_start) / sample_dt)
        if s < 0:
            s = 0
        elif s >= n_samples:
            s = n_samples - 1
        if manager == MGR_MINSTREL:
            rate = mi[TXRATE]
            aggregate = mi[IS_SAMPLING] == 0 or sample_aggregation
        elif manager == MGR_IDEAL:
            rate = ideal_rate[s]
            aggregate = True
        else:
            rate = constant_rate
            aggregate = True
        if manager == MGR_MINSTREL:
            # The expired retransmissions of this access, reported now that the rate of this
            # transmission is set: FindRate may pick another rate (or a sample), and the
            # outcome of this transmission is then booked against that rate, as in ns-3.
            for _ in range(n_expired):
                _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, access)
        u = uniforms
        pos = ms[M_RNG_POS]
        c = ctrl_idx[rate]
        out[3] += 1
        if ms[M_BAR_PENDING] != 0:
            # BlockAckReq after a missed BlockAck (QosTxop UseExplicitBarAfterMissedBlockAck).
            ok = det[s] != 0 and u[pos] < p_ctrl_ok[s, c] and u[pos + 1] < p_ctrl_ok[s, c]
            pos += 2
            if ok:
                end = access + bar_dur[rate] + sifs + ba_dur[rate]
                ms[M_CW] = cw_min
                ms[M_BAR_PENDING] = 0
                ms[M_BAR_RETRIES] = 0
                # The BlockAck marks the MPDUs still in flight that the receiver missed for
                # retransmission, after a lifetime check (BlockAckManager::HandleInFlightMpdu):
                # an expired one is dropped, and one that was already a retransmission (Retry
                # flag) is reported to Minstrel-HT at once, before the BlockAck's own report.
                n_fin = 0
                n_tail_exp = 0
                if max_delay > 0.0:
                    tail = ms[M_INFL_TAIL]
                    n_fin = _expire_range(pend, pend_t, ms, 0, ms[M_INFL_HEAD], end, max_delay)
                    n_tail_exp = _expire_range(pend, pend_t, ms, ms[M_NPEND] - tail,
                                               ms[M_NPEND], end, max_delay)
                    out[5] += n_fin + n_tail_exp
                ms[M_INFL_HEAD] = 0
                ms[M_INFL_TAIL] = 0
                if manager == MGR_MINSTREL:
                    for _ in range(n_fin):
                        _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, end)
                    # The BlockAck answering the BlockAckReq reports the in-flight MPDUs
                    # (HtFrameExchangeManager::ReceiveMpdu -> ReportAmpduTxStatus).
                    _report_ampdu(
                        ri,
                        rf,
                        mi,
                        mf,
                        gi,
                        mcfg,
                        sample_table,
                        ms[M_BAR_NOK],
                        ms[M_BAR_N] - ms[M_BAR_NOK],
                        end,
                    )
                if n_fin + n_tail_exp > 0:
                    _schedule_bar(ms)
            else:
                end = access + bar_dur[rate] + sifs + slot + timeout_extra
                ms[M_CW] = min(2 * (ms[M_CW] + 1) - 1, cw_max)
                ms[M_BAR_RETRIES] += 1
                if manager == MGR_MINSTREL:
                    _report_data_failed(ri, mi)  # BlockAckTimeout of the BlockAckReq
                if ms[M_BAR_RETRIES] >= 7:
                    ms[M_BAR_PENDING] = 0
                    ms[M_BAR_RETRIES] = 0
                    ms[M_INFL_HEAD] = 0
                    ms[M_INFL_TAIL] = 0
        else:
            out[4] += 1
            # Compose the PSDU: retransmissions first, then new MPDUs, all inside the Block
            # Ack window that starts at the oldest unacknowledged sequence number.
            n_pend = ms[M_NPEND]
            next_seq = ms[M_NEXT_SEQ]
            w_start = pend[0] if n_pend > 0 else next_seq
            cap = max_n[rate] if aggregate else 1
            n_retx = min(n_pend, cap)
            n_new = min(ms[M_QUEUE] - n_pend, w_start + BA_WINDOW - next_seq, cap - n_retx)
            if n_new < 0:
                n_new = 0
            n = n_retx + n_new
            dur = ampdu_dur[rate, n] if aggregate else single_dur[rate]
            n_ok = 0
            n_fail = 0
            if det[s] != 0 and u[pos] < p_hdr_ok[s]:
                p = p_mpdu_ok[s, rate]
                if p >= 1.0:
                    n_ok = n
                elif p > 0.0:
                    for k in range(n):
                        if u[pos + 1 + k] < p:
                            n_ok += 1
                        else:
                            _record_fail(tmp, tmp_t, n_fail, k, n_retx, pend, pend_t,
                                         next_seq, qt, ms[M_QHEAD], queue_cap)
                            n_fail += 1
                    pos += n
                else:
                    for k in range(n):
                        _record_fail(tmp, tmp_t, n_fail, k, n_retx, pend, pend_t, next_seq,
                                     qt, ms[M_QHEAD], queue_cap)
                        n_fail += 1
            else:
                for k in range(n):
                    _record_fail(tmp, tmp_t, n_fail, k, n_retx, pend, pend_t, next_seq, qt,
                                 ms[M_QHEAD], queue_cap)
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
            ms[M_NPEND] = m
            ms[M_NEXT_SEQ] = next_seq + n_new
            ms[M_QHEAD] = (ms[M_QHEAD] + n_new) % queue_cap
            resp_ok = n_ok > 0 and det[s] != 0 and u[pos] < p_ctrl_ok[s, c]
            pos += 1
            hist[rate] += n
            out[0] += n_ok * payload
            out[1] += n_ok
            out[2] += n
            ms[M_QUEUE] -= n_ok
            if resp_ok:
                end = access + dur + sifs + (ba_dur[rate] if aggregate else ack_dur[rate])
                ms[M_CW] = cw_min
            else:
                end = access + dur + sifs + slot + timeout_extra
                ms[M_CW] = min(2 * (ms[M_CW] + 1) - 1, cw_max)
                if aggregate:
                    ms[M_BAR_PENDING] = 1
                    ms[M_BAR_RETRIES] = 0
                    ms[M_BAR_N] = n
                    ms[M_BAR_NOK] = n_ok
                    ms[M_INFL_HEAD] = n_fail_retx
                    ms[M_INFL_TAIL] = n_fail - n_fail_retx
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
                n_new_exp = _expire_range(pend, pend_t, ms, lo, ms[M_NPEND], end, max_delay)
                out[5] += n_fin + n_new_exp
                if n_fin + n_new_exp > 0:
                    _schedule_bar(ms)
            if manager == MGR_MINSTREL:
                if aggregate:
                    if resp_ok:
                        for _ in range(n_fin):
                            _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, end)
                        _report_ampdu(ri, rf, mi, mf, gi, mcfg, sample_table, n_ok, n - n_ok, end)
                    else:
                        _report_data_failed(ri, mi)
                        _report_ampdu(ri, rf, mi, mf, gi, mcfg, sample_table, 0, n, end)
                        if not mi[LONG_RETRY] < _count_retries(ri, mi):
                            # Minstrel refuses further retransmission: the MPDUs are dropped.
                            ms[M_QUEUE] -= n - n_ok
                            _drop_sent(pend, pend_t, ms, n_fail_retx, n_unsent, n_fail)
                            ms[M_BAR_PENDING] = 0
                            ms[M_INFL_HEAD] = 0
                            ms[M_INFL_TAIL] = 0
                            _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, end)
                else:
                    if resp_ok:
                        _report_data_ok(ri, rf, mi, mf, gi, mcfg, sample_table, end)
                    else:
                        _report_data_failed(ri, mi)
                        if not mi[LONG_RETRY] < _count_retries(ri, mi):
                            ms[M_QUEUE] -= 1 - n_ok
                            _drop_sent(pend, pend_t, ms, n_fail_retx, n_unsent, n_fail)
                            _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, end)
        if max_delay > 0.0:
            if n_expired > 0:
                _schedule_bar(ms)  # the BlockAckReq for this access's expired retransmissions
            # The queue is wiped again when the exchange ends (QosTxop::NotifyChannelReleased,
            # HasFramesToTransmit): retransmissions that expired meanwhile are reported then.
            n_fin = _expire_not_in_flight(pend, pend_t, ms, end, max_delay)
            if n_fin > 0:
                out[5] += n_fin
                if manager == MGR_MINSTREL:
                    for _ in range(n_fin):
                        _report_final_failed(ri, rf, mi, mf, gi, mcfg, sample_table, end)
                _schedule_bar(ms)
        ts[T_NEXT] = end
        ms[M_BACKOFF] = int(u[pos] * (ms[M_CW] + 1))
        pos += 1
        ms[M_RNG_POS] = pos
