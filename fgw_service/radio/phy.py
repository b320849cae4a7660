"""802.11n (HT) PHY: MCS table, HT-mixed PPDU timing, control-frame timing and error models.

Timing follows IEEE 802.11-2016 clause 19 the way ns-3 3.44's ``HtPhy``/``OfdmPhy`` compute it:
HT-mixed preamble (L-STF, L-LTF, L-SIG, HT-SIG, HT-STF, one HT-LTF per stream), data symbols of
4 us (3.6 us with the short guard interval), ``ceil((16 + 8 L + 6 N_ES) / N_DBPS)`` symbols for a
PSDU of L bytes, and the 6 us signal extension of the 2.4 GHz band.

Error models (a setting, by name):

``table``
    ns-3's ``TableBasedErrorRateModel``: AWGN packet-error-rate tables for BCC at reference sizes
    1458 and 32 bytes (frames of ``SizeThreshold`` = 400 bytes or more use the large one), the SNR
    rounded to 0.01 dB, linear interpolation between table points, PER 1 below and 0 above the
    table, and the size rule of IEEE 11-14/0803r1: PER(L) = 1 - (1 - PER_ref)^(L / L_ref).
    MCS 8-15 use the curves of MCS 0-7 (as ns-3 does).
``yans``
    ns-3's ``YansErrorRateModel``: uncoded BER of the constellation from Eb/N0 = SNR * B / R_phy,
    then the first terms of the union bound of the convolutional code (free distance d_free and
    its multiplicities), chunk success (1 - P_u)^bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import defaults as d
from . import ns3_tables
from .settings import ERROR_MODELS

# Per-MCS (0-7, one stream) modulation: bits per subcarrier symbol and code rate (num, den).
_MOD_BITS = (1, 2, 2, 4, 4, 6, 6, 6)
_CODE_RATE = ((1, 2), (1, 2), (3, 4), (1, 2), (3, 4), (2, 3), (3, 4), (5, 6))
# Data subcarriers: 52 at 20 MHz, 108 at 40 MHz (IEEE 802.11-2016 Table 19-6).
_DATA_SUBCARRIERS = {20e6: 52, 40e6: 108}


@dataclass(frozen=True)
class HtMcs:
    """One HT MCS at a given width and guard interval."""

    index: int
    streams: int
    bits_per_symbol: int
    code_rate: tuple[int, int]
    n_dbps: int
    symbol_s: float

    @property
    def data_rate_bps(self) -> float:
        """PHY data rate, bit/s."""
        return self.n_dbps / self.symbol_s

    @property
    def coded_rate_bps(self) -> float:
        """Coded ("PHY") rate, data rate divided by the code rate, bit/s (ns-3 GetPhyRate)."""
        num, den = self.code_rate
        return self.data_rate_bps * den / num


def ht_mcs(index: int, width_hz: float = d.CHANNEL_WIDTH_HZ, short_gi: bool = False) -> HtMcs:
    """The HT MCS ``index`` (0-31) at ``width_hz`` (20 or 40 MHz)."""
    if not 0 <= index <= 31:
        raise ValueError(f"mcs: HT MCS index must be 0..31, got {index}")
    if width_hz not in _DATA_SUBCARRIERS:
        raise ValueError(f"bandwidth_hz: HT supports 20 MHz or 40 MHz, got {width_hz}")
    streams = index // 8 + 1
    base = index % 8
    num, den = _CODE_RATE[base]
    n_dbps = _DATA_SUBCARRIERS[width_hz] * _MOD_BITS[base] * streams * num // den
    return HtMcs(index, streams, _MOD_BITS[base], (num, den), n_dbps,
                 3.6e-6 if short_gi else 4.0e-6)


def ht_preamble_s(streams: int) -> float:
    """HT-mixed preamble and header duration: 32 us + 4 us per HT-LTF (1, 2, 4, 4 LTFs)."""
    n_ltf = {1: 1, 2: 2, 3: 4, 4: 4}[streams]
    return d.HT_MF_PREAMBLE_FIXED_S + n_ltf * d.HT_LTF_S


def ht_ppdu_duration_s(psdu_bytes: int, mcs: HtMcs) -> float:
    """Duration of an HT-mixed PPDU carrying ``psdu_bytes`` (one BCC encoder), 2.4 GHz band."""
    n_sym = math.ceil((d.SERVICE_BITS + 8 * psdu_bytes + d.TAIL_BITS) / mcs.n_dbps)
    return ht_preamble_s(mcs.streams) + n_sym * mcs.symbol_s + d.SIGNAL_EXTENSION_2_4GHZ_S


def minstrel_first_mpdu_time_s(mcs: HtMcs, length_bytes: int) -> float:
    """Minstrel-HT's per-rate "perfect" time: preamble + first-MPDU payload, no rounding.

    As ns-3's ``CalculateMpduTxDuration(..., FIRST_MPDU_IN_AGGREGATE)``: fractional symbols of
    (16 + 8 L + 6) bits, no signal extension.
    """
    n_sym = (d.SERVICE_BITS + 8 * length_bytes + d.TAIL_BITS) / mcs.n_dbps
    return ht_preamble_s(mcs.streams) + n_sym * mcs.symbol_s


def minstrel_middle_mpdu_time_s(mcs: HtMcs, length_bytes: int) -> float:
    """Duration of a middle MPDU of an A-MPDU (fractional symbols of 8 L bits)."""
    return 8 * length_bytes / mcs.n_dbps * mcs.symbol_s


def control_rate_bps(data_rate_bps: float) -> float:
    """Rate of the Ack/BlockAck answering a data frame: highest basic OFDM rate <= data rate."""
    best = d.BASIC_OFDM_RATES_BPS[0]
    for rate in d.BASIC_OFDM_RATES_BPS:
        if rate <= data_rate_bps + 1e-6:
            best = rate
    return best


def non_ht_duration_s(frame_bytes: int, rate_bps: float) -> float:
    """ERP-OFDM PPDU duration at 2.4 GHz (20 us preamble/SIGNAL, 4 us symbols, 6 us extension)."""
    n_dbps = round(rate_bps * d.OFDM_SYMBOL_S)
    n_sym = math.ceil((d.SERVICE_BITS + 8 * frame_bytes + d.TAIL_BITS) / n_dbps)
    return d.NON_HT_PREAMBLE_S + n_sym * d.OFDM_SYMBOL_S + d.SIGNAL_EXTENSION_2_4GHZ_S


def dsss_duration_s(frame_bytes: int, rate_bps: float = d.DSSS_RATE_BPS) -> float:
    """DSSS PPDU duration with the long PLCP preamble and header (192 us), s."""
    return d.DSSS_LONG_PLCP_S + 8 * frame_bytes / rate_bps


#: ERP-OFDM rates -> (MCS-equivalent for the tables, bits per symbol, code rate).
_OFDM_EQUIV = {6e6: (0, 1, (1, 2)), 12e6: (1, 2, (1, 2)), 24e6: (3, 4, (1, 2))}


# --------------------------------------------------------------------------------------------
# Error models. Both return a packet *error* rate for frames of ``size_bytes``; vectorised in
# SNR. ``mcs_base`` is the one-stream MCS 0-7 that selects the modulation and code.
# --------------------------------------------------------------------------------------------
def _table_arrays(table: tuple[tuple[tuple[float, float], ...], ...], mcs_base: int
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    pts = np.asarray(table[mcs_base], dtype=np.float64)
    return pts[:, 0], pts[:, 1]


def per_table(snr_db: ArrayLike, mcs_base: int, size_bytes: int) -> NDArray[np.float64]:
    """PER of ns-3's TableBasedErrorRateModel (BCC) for a frame of ``size_bytes``."""
    if not 0 <= mcs_base <= 7:
        raise ValueError(f"mcs_base: must be 0..7, got {mcs_base}")
    if size_bytes <= 0:
        raise ValueError(f"size_bytes: must be positive, got {size_bytes}")
    snr = np.asarray(snr_db, dtype=np.float64)
    rounded = np.floor(snr * 100.0 + 0.5) / 100.0
    if size_bytes < d.TABLE_SIZE_THRESHOLD_BYTES:
        table, ref = ns3_tables.AWGN_BCC_32, ns3_tables.BCC_SMALL_FRAME_BYTES
    else:
        table, ref = ns3_tables.AWGN_BCC_1458, ns3_tables.BCC_LARGE_FRAME_BYTES
    xs, ys = _table_arrays(table, mcs_base)
    per = np.interp(rounded, xs, ys, left=1.0, right=0.0)
    if size_bytes != ref:
        per = 1.0 - np.power(1.0 - per, size_bytes / ref)
    return np.where(per < d.TABLE_PER_FLOOR, 0.0, per)


_ERFC = np.frompyfunc(math.erfc, 1, 1)


def _erfc_np(x: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(_ERFC(x), dtype=np.float64)


def _pd(ber: NDArray[np.float64], dist: int) -> NDArray[np.float64]:
    """Probability of choosing a wrong path at Hamming distance ``dist`` (hard decisions)."""
    pd = np.zeros_like(ber)
    if dist % 2 == 1:
        for i in range((dist + 1) // 2, dist):
            pd += math.comb(dist, i) * ber**i * (1 - ber) ** (dist - i)
    else:
        for i in range(dist // 2 + 1, dist):
            pd += math.comb(dist, i) * ber**i * (1 - ber) ** (dist - i)
        pd += 0.5 * math.comb(dist, dist // 2) * ber ** (dist // 2) * (1 - ber) ** (dist // 2)
    return pd


# (d_free, a_dfree, a_dfree+1) of the punctured 802.11 convolutional code per code rate, as
# YansErrorRateModel uses them.
_YANS_CODE = {(1, 2): (10, 11, 0), (3, 4): (5, 8, 31), (2, 3): (6, 1, 16), (5, 6): (4, 14, 69)}


def per_yans(snr_db: ArrayLike, bits_per_symbol: int, code_rate: tuple[int, int],
             coded_rate_bps: float, width_hz: float, size_bytes: int) -> NDArray[np.float64]:
    """PER of ns-3's YansErrorRateModel for a frame of ``size_bytes``."""
    snr = np.power(10.0, np.asarray(snr_db, dtype=np.float64) / 10.0)
    ebno = snr * width_hz / coded_rate_bps
    m = 2**bits_per_symbol
    if m == 2:
        ber = 0.5 * _erfc_np(np.sqrt(ebno))
    else:
        z = np.sqrt(1.5 * math.log2(m) * ebno / (m - 1.0))
        z1 = (1.0 - 1.0 / math.sqrt(m)) * _erfc_np(z)
        ber = (1.0 - (1.0 - z1) ** 2) / math.log2(m)
    dfree, adfree, adfree1 = _YANS_CODE[code_rate]
    pmu = adfree * _pd(ber, dfree)
    if m > 2:
        pmu = pmu + adfree1 * _pd(ber, dfree + 1)
    pmu = np.minimum(pmu, 1.0)
    psr = np.power(1.0 - pmu, 8 * size_bytes)
    psr = np.where(ber == 0.0, 1.0, psr)
    return 1.0 - psr


def per_mpdu(error_model: str, snr_db: ArrayLike, mcs: HtMcs, size_bytes: int,
             width_hz: float) -> NDArray[np.float64]:
    """PER of an HT data frame of ``size_bytes`` at ``mcs`` under ``error_model``."""
    base = mcs.index % 8
    if error_model == "table":
        return per_table(snr_db, base, size_bytes)
    if error_model == "yans":
        # Per stream: the one-stream coded rate of the base MCS (ns-3 passes the txVector's rate
        # for the whole PPDU; with one stream these coincide).
        base_mcs = ht_mcs(base, width_hz, mcs.symbol_s < 4e-6)
        return per_yans(snr_db, base_mcs.bits_per_symbol, base_mcs.code_rate,
                        base_mcs.coded_rate_bps, width_hz, size_bytes)
    raise ValueError(f"error_model: unknown error model {error_model!r}; choose from "
                     f"{', '.join(ERROR_MODELS)}")


def per_non_ht(error_model: str, snr_db: ArrayLike, rate_bps: float, size_bytes: int
               ) -> NDArray[np.float64]:
    """PER of an ERP-OFDM (non-HT) frame, e.g. a BlockAck, at ``rate_bps`` (6/12/24 Mbit/s)."""
    equiv, bits, code = _OFDM_EQUIV[rate_bps]
    if error_model == "table":
        return per_table(snr_db, equiv, size_bytes)
    if error_model == "yans":
        num, den = code
        return per_yans(snr_db, bits, code, rate_bps * den / num, 20e6, size_bytes)
    raise ValueError(f"error_model: unknown error model {error_model!r}; choose from "
                     f"{', '.join(ERROR_MODELS)}")


def per_ht_header(error_model: str, snr_db: ArrayLike) -> NDArray[np.float64]:
    """Error rate of the L-SIG and HT-SIG fields (24 + 48 bits at the 6 Mbit/s BPSK 1/2 mode)."""
    per_lsig = per_non_ht(error_model, snr_db, 6e6, 3)
    per_htsig = per_non_ht(error_model, snr_db, 6e6, 6)
    return 1.0 - (1.0 - per_lsig) * (1.0 - per_htsig)
