"""802.11n link model: Friis/noise/SNR, HT PHY and error models, EDCA/A-MPDU MAC, Minstrel-HT.

Public API (used by the world, the env and the SITL)::

    from fgw_service.radio import LinkParams, Link, IntervalReport
    link = Link(LinkParams(), rate_manager="minstrel-ht", error_model="table", seed=7)
    report = link.advance(distances_m, sample_interval_s)

See ``docs/radio.md`` for the model, its ns-3 sources and the calibration.
"""

from .link import ERROR_MODELS, RATE_MANAGERS, IntervalReport, Link, LinkParams
from .relay import RelayReport, relay_throughput

__all__ = [
    "ERROR_MODELS",
    "RATE_MANAGERS",
    "IntervalReport",
    "Link",
    "LinkParams",
    "RelayReport",
    "relay_throughput",
]
