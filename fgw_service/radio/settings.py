"""Each radio setting's default, bounds, unit and help in one place.

As ns-3 registers an attribute's default, help text and range once (``TypeId::AddAttribute``),
this table is the one source for the radio settings that a scenario's YAML, the ``radio``
command and :class:`~fgw_service.radio.link.LinkParams` accept: ``LinkParams`` validates
against it, and ``fgw_service/config.py`` builds its fields from it (scaled to the unit its
YAML key speaks, e.g. GHz). The defaults themselves come from :mod:`.defaults` (ns-3 3.44's,
each with its source); the bounds are this project's (physically sensible values; ns-3 has
none for most of them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import defaults as d

#: Rate managers: ns-3's MinstrelHtWifiManager, IdealWifiManager, ConstantRateWifiManager.
RATE_MANAGERS = ("minstrel-ht", "ideal", "constant")
#: Error models: ns-3's TableBasedErrorRateModel and YansErrorRateModel.
ERROR_MODELS = ("table", "yans")


@dataclass(frozen=True)
class Setting:
    """One radio setting: its name in :class:`LinkParams`, default, closed bounds and unit.

    Attributes:
        name: the ``LinkParams`` field (or ``Link`` argument) it configures.
        default: its default (``None`` where ``None`` is a value: preamble detection off).
        lo, hi: inclusive bounds, in ``unit``.
        unit: the unit of ``default``, ``lo`` and ``hi`` (SI or dB/dBm).
        help: one line for people (what it is, where the default comes from).
        integer: the value must be an integer.
    """

    name: str
    default: float | int | None
    lo: float
    hi: float
    unit: str
    help: str
    integer: bool = False

    def check(self, value: Any, name: str | None = None) -> float | int:
        """``value`` as a number within the bounds; ``TypeError``/``ValueError`` naming it."""
        label = name or self.name
        if self.integer:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"{label}: expected an integer, got {type(value).__name__}")
            v: float | int = int(value)
        else:
            if isinstance(value, bool) or not isinstance(
                value, (int, float, np.floating, np.integer)
            ):
                raise TypeError(f"{label}: expected a number, got {type(value).__name__}")
            v = float(value)
            if not math.isfinite(v):
                raise ValueError(f"{label}: must be finite, got {value}")
        if not self.lo <= v <= self.hi:
            raise ValueError(
                f"{label}: must be within {self.lo:g}..{self.hi:g} {self.unit}, got {value}"
            )
        return v

    def field(self, scale: float = 1.0) -> dict[str, Any]:
        """Keyword arguments of a validated field (pydantic's ``Field``) in ``unit * scale``:
        ``default``, ``ge``, ``le`` and ``description``."""
        default = self.default
        if default is not None and scale != 1.0:
            default = default * scale
        return {"default": default, "ge": self.lo * scale, "le": self.hi * scale,
                "description": self.help}


TX_POWER = Setting("tx_power_dbm", d.TX_POWER_DBM, -30.0, 40.0, "dBm",
                   "transmit power of both ends (ns-3 TxPowerStart/End 16.0206 dBm)")
TX_GAIN = Setting("tx_gain_db", d.TX_GAIN_DB, -20.0, 40.0, "dB",
                  "transmit antenna gain (ns-3 TxGain 0)")
RX_GAIN = Setting("rx_gain_db", d.RX_GAIN_DB, -20.0, 40.0, "dB",
                  "receive antenna gain (ns-3 RxGain 0)")
NOISE_FIGURE = Setting("noise_figure_db", d.RX_NOISE_FIGURE_DB, 0.0, 30.0, "dB",
                       "receiver noise figure (ns-3 RxNoiseFigure 7)")
FRIIS_FREQUENCY = Setting("friis_frequency_hz", d.FRIIS_FREQUENCY_HZ, 1e8, 1e11, "Hz",
                          "frequency of the Friis loss, not the channel's (ns-3 5.15 GHz)")
CHANNEL_FREQUENCY = Setting("channel_frequency_hz", d.CHANNEL_FREQUENCY_HZ, 1e8, 1e11, "Hz",
                            "the Wi-Fi channel's centre frequency (channel 1, 2412 MHz)")
MIN_RSSI = Setting("min_rssi_dbm", d.PREAMBLE_MIN_RSSI_DBM, -150.0, 0.0, "dBm",
                   "preamble-detection RSSI floor; null/None disables preamble detection "
                   "(ns-3 ThresholdPreambleDetectionModel MinimumRssi -82)")
PREAMBLE_THRESHOLD = Setting("preamble_threshold_db", d.PREAMBLE_DETECTION_THRESHOLD_DB,
                             -50.0, 50.0, "dB",
                             "preamble-detection SNR threshold (ns-3 Threshold 4)")
MAX_AMPDU = Setting("max_ampdu_bytes", d.MAX_AMPDU_BYTES, 0, 65535, "bytes",
                    "maximum A-MPDU size, 0 disables aggregation (ns-3 BE_MaxAmpduSize)",
                    integer=True)
QUEUE_PACKETS = Setting("queue_packets", d.MAC_QUEUE_PACKETS, 1, 100_000, "packets",
                        "MAC queue capacity (ns-3 WifiMacQueue MaxSize 500p)", integer=True)
QUEUE_MAX_DELAY = Setting("queue_max_delay_s", d.MAC_QUEUE_MAX_DELAY_S, 0.0, 3600.0, "s",
                          "MPDUs queued longer are dropped, 0 disables (ns-3 MaxDelay 500 ms)")
PACKET_BYTES = Setting("packet_bytes", d.PACKET_BYTES, 64, 2200, "bytes",
                       "UDP payload per packet (the paper's 1400)", integer=True)
BAR_RETRY_LIMIT = Setting("bar_retry_limit", d.BAR_RETRY_LIMIT, 0, 1000, "BlockAckReqs",
                          "failed BlockAckReqs after which one is given up, 0 never "
                          "(ns-3 3.44 never gives up a BlockAckReq)", integer=True)
CONSTANT_MCS = Setting("constant_mcs", 7, 0, 15, "",
                       "HT MCS of the constant rate manager", integer=True)
#: The load a flow offers; a link's load is the sum of its flows' (topology), bounded by
#: :data:`LINK_OFFERED_LOAD`.
FLOW_OFFERED_LOAD = Setting("offered_load_mbps", d.OFFERED_LOAD_MBPS, 0.0, 1000.0, "Mbit/s",
                            "UDP load offered by each flow (the paper's 70)")
LINK_OFFERED_LOAD = Setting("offered_load_mbps", d.OFFERED_LOAD_MBPS, 0.0, 10_000.0, "Mbit/s",
                            "UDP load offered to one link (the sum of the flows it carries)")
