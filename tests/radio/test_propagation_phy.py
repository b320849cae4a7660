"""Propagation, noise and PHY against hand-computed values; error models' monotonicity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.radio import defaults as d
from fgw_service.radio import phy, propagation


def test_friis_matches_hand_computed_loss():
    # lambda = c / f; loss = 20 log10(4 pi d / lambda)
    for dist, f in ((100.0, 5.15e9), (550.0, 2.412e9), (1.0, 2.4e9)):
        lam = 299_792_458.0 / f
        expected = 20 * math.log10(4 * math.pi * dist / lam)
        assert propagation.friis_loss_db(dist, f) == pytest.approx(expected, abs=1e-9)
    # 100 m at 5.15 GHz: 4 pi 100 / (c / 5.15e9) = 21587.3, 20 log10 of it = 86.684 dB
    assert float(propagation.friis_loss_db(100.0, 5.15e9)) == pytest.approx(86.684, abs=1e-3)


def test_friis_never_amplifies_at_tiny_distances():
    rx = propagation.rx_power_dbm([0.0, 1e-6, 1e-3, 0.01], tx_power_dbm=16.0206)
    assert np.all(np.isfinite(rx))
    assert np.all(rx <= 16.0206 + 1e-12)


def test_noise_floor_hand_computed():
    # -174 dBm/Hz + 10 log10(20 MHz) + 7 dB = -93.99 dBm; ns-3's k T B with k = 1.3803e-23
    # gives -93.966 dBm (the value its harness prints).
    n = propagation.noise_power_dbm(20e6, 7.0)
    assert n == pytest.approx(-174 + 10 * math.log10(20e6) + 7, abs=0.05)
    assert n == pytest.approx(-93.966, abs=1e-3)
    assert propagation.noise_power_dbm(40e6, 7.0) - n == pytest.approx(3.0103, abs=1e-4)


def test_snr_is_rx_power_minus_noise():
    s = propagation.snr_db(550.0, tx_power_dbm=20.0, frequency_hz=2.412e9)
    rx = 20.0 - 20 * math.log10(4 * math.pi * 550.0 * 2.412e9 / 299_792_458.0)
    assert float(s) == pytest.approx(rx - propagation.noise_power_dbm(), abs=1e-9)


def test_ns3_preamble_cliff_is_about_12_db_snr():
    # MinimumRssi -82 dBm over a -93.97 dBm floor.
    assert d.PREAMBLE_MIN_RSSI_DBM - propagation.noise_power_dbm() == pytest.approx(11.97,
                                                                                   abs=0.01)


def test_ht_rates_and_durations():
    rates = [phy.ht_mcs(m).data_rate_bps / 1e6 for m in range(8)]
    assert rates == pytest.approx([6.5, 13, 19.5, 26, 39, 52, 58.5, 65])
    assert phy.ht_mcs(7, short_gi=True).data_rate_bps / 1e6 == pytest.approx(72.222, abs=1e-3)
    assert phy.ht_mcs(15).data_rate_bps / 1e6 == pytest.approx(130)
    assert phy.ht_mcs(7, 40e6).data_rate_bps / 1e6 == pytest.approx(135)
    # 1500-byte PSDU at MCS 7: 36 us preamble + ceil((16+12000+6)/260)=47 symbols + 6 us.
    assert phy.ht_ppdu_duration_s(1500, phy.ht_mcs(7)) == pytest.approx(36e-6 + 47 * 4e-6 + 6e-6)
    # Compressed BlockAck (32 B) at 24 Mbit/s ERP-OFDM: 20 + 3 symbols + 6 = 38 us.
    assert phy.non_ht_duration_s(32, 24e6) == pytest.approx(38e-6)
    with pytest.raises(ValueError, match="bandwidth_hz"):
        phy.ht_mcs(0, 80e6)


def test_table_model_reproduces_ns3_table_points_and_scaling():
    # A table point of AwgnErrorTableBcc1458, MCS 7 at 19 dB: PER 0.3375 (error-rate-tables.cc).
    assert float(phy.per_table(19.0, 7, 1458)) == pytest.approx(0.3375)
    # Size rule: PER(L) = 1 - (1 - PER)^(L/1458).
    assert float(phy.per_table(19.0, 7, 2916)) == pytest.approx(1 - (1 - 0.3375) ** 2)
    # Small frames use the 32-byte table: MCS 0 at 0 dB is 0.0344.
    assert float(phy.per_table(0.0, 0, 32)) == pytest.approx(0.0344)
    # Below the table: 1; above: 0.
    assert float(phy.per_table(-10.0, 7, 1458)) == 1.0
    assert float(phy.per_table(40.0, 0, 1458)) == 0.0


@pytest.mark.parametrize("model", ["table", "yans"])
def test_per_monotone_in_snr_and_size(model):
    snr = np.linspace(-5, 40, 901)
    for m in range(8):
        mcs = phy.ht_mcs(m)
        small = phy.per_mpdu(model, snr, mcs, 500, 20e6)
        big = phy.per_mpdu(model, snr, mcs, 1500, 20e6)
        assert np.all(np.diff(big) <= 1e-12), f"MCS {m}: PER must not grow with SNR"
        assert np.all(big >= small - 1e-12), f"MCS {m}: larger frames fail at least as often"
        assert big[0] > 0.99 and big[-1] < 1e-6


@pytest.mark.parametrize("model", ["table", "yans"])
def test_higher_mcs_needs_more_snr(model):
    snr = np.linspace(-5, 40, 4501)
    thresholds = []
    for m in range(8):
        per = phy.per_mpdu(model, snr, phy.ht_mcs(m), 1458, 20e6)
        thresholds.append(snr[np.argmax(per < 0.1)])
    assert all(b > a for a, b in zip(thresholds, thresholds[1:], strict=False))
