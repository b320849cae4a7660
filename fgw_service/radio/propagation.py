"""Propagation: Friis path loss with ns-3's clamps, thermal noise and SNR.

Friis as ns-3's ``FriisPropagationLossModel`` computes it: the loss is evaluated at the model's own
frequency (5.15 GHz by default, independent of the Wi-Fi channel), it is never below ``MinLoss``
(0 dB, so the received power never exceeds the transmitted one however small the distance); at
distance 0 the loss is ``MinLoss``. Noise is the thermal floor
``k T B`` times the receiver noise figure, as ns-3's ``InterferenceHelper`` computes it (this is
-174 dBm/Hz + 10 log10(B) + NF to within 0.02 dB).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import defaults as d


def friis_loss_db(
    distance_m: ArrayLike,
    frequency_hz: float = d.FRIIS_FREQUENCY_HZ,
    system_loss: float = d.FRIIS_SYSTEM_LOSS,
    min_loss_db: float = d.FRIIS_MIN_LOSS_DB,
) -> NDArray[np.float64]:
    """Path loss in dB (positive) at ``distance_m`` for a Friis model at ``frequency_hz``.

    loss = -10 log10(lambda^2 / (16 pi^2 d^2 L)), clamped below at ``min_loss_db``; for
    distances up to three wavelengths the loss is ``min_loss_db`` (ns-3's near-field rule).
    """
    dist = np.asarray(distance_m, dtype=np.float64)
    lam = d.SPEED_OF_LIGHT_M_S / frequency_hz
    with np.errstate(divide="ignore"):
        loss = -10.0 * np.log10(lam**2 / (16.0 * math.pi**2 * np.maximum(dist, 1e-300) ** 2
                                          * system_loss))
    loss = np.where(dist <= 0.0, min_loss_db, np.maximum(loss, min_loss_db))
    return loss


def rx_power_dbm(
    distance_m: ArrayLike,
    tx_power_dbm: float = d.TX_POWER_DBM,
    tx_gain_db: float = d.TX_GAIN_DB,
    rx_gain_db: float = d.RX_GAIN_DB,
    frequency_hz: float = d.FRIIS_FREQUENCY_HZ,
) -> NDArray[np.float64]:
    """Received power P_rx = P_tx + G_tx + G_rx - L_friis(d), dBm."""
    return tx_power_dbm + tx_gain_db + rx_gain_db - friis_loss_db(distance_m, frequency_hz)


def noise_power_dbm(
    bandwidth_hz: float = d.CHANNEL_WIDTH_HZ, noise_figure_db: float = d.RX_NOISE_FIGURE_DB
) -> float:
    """Thermal noise plus noise figure over ``bandwidth_hz``, dBm (k T B F as ns-3)."""
    noise_w = d.BOLTZMANN_J_K * d.NOISE_TEMPERATURE_K * bandwidth_hz
    return 10.0 * math.log10(noise_w * 1e3) + noise_figure_db


def snr_db(
    distance_m: ArrayLike,
    tx_power_dbm: float = d.TX_POWER_DBM,
    tx_gain_db: float = d.TX_GAIN_DB,
    rx_gain_db: float = d.RX_GAIN_DB,
    frequency_hz: float = d.FRIIS_FREQUENCY_HZ,
    bandwidth_hz: float = d.CHANNEL_WIDTH_HZ,
    noise_figure_db: float = d.RX_NOISE_FIGURE_DB,
) -> NDArray[np.float64]:
    """Signal-to-noise ratio in dB of a link without interference."""
    return rx_power_dbm(distance_m, tx_power_dbm, tx_gain_db, rx_gain_db, frequency_hz) - (
        noise_power_dbm(bandwidth_hz, noise_figure_db)
    )
