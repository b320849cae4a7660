"""One source for each radio setting's default and bounds: the scenario's YAML keys, the radio
model's LinkParams and Link accept exactly the same values, and say which setting is wrong."""

from __future__ import annotations

import pytest

from fgw_service.config import RadioSettings
from fgw_service.radio import Link, LinkParams
from fgw_service.radio import settings as S
from fgw_service.world import link_params

# (setting, RadioSettings key, scale from the setting's unit to the key's unit)
SHARED = [
    (S.TX_POWER, "tx_power_dbm", 1.0),
    (S.TX_GAIN, "tx_gain_dbi", 1.0),
    (S.RX_GAIN, "rx_gain_dbi", 1.0),
    (S.NOISE_FIGURE, "noise_figure_db", 1.0),
    (S.FRIIS_FREQUENCY, "friis_frequency_ghz", 1e-9),
    (S.CHANNEL_FREQUENCY, "channel_frequency_mhz", 1e-6),
    (S.MIN_RSSI, "min_rssi_dbm", 1.0),
    (S.PREAMBLE_THRESHOLD, "preamble_threshold_db", 1.0),
    (S.MAX_AMPDU, "max_ampdu_bytes", 1.0),
    (S.QUEUE_PACKETS, "queue_packets", 1.0),
]


@pytest.mark.parametrize("setting, key, scale", SHARED, ids=[k for _, k, _ in SHARED])
def test_config_and_model_share_default_and_bounds(setting, key, scale):
    assert RadioSettings().model_dump()[key] == pytest.approx(setting.default * scale)
    assert getattr(LinkParams(), setting.name) == setting.default
    for edge in (setting.lo, setting.hi):
        value = int(edge) if setting.integer else edge * scale
        radio = RadioSettings(**{key: value})
        built = link_params(radio)  # what the world builds from the YAML value
        assert getattr(built, setting.name) == pytest.approx(edge)
    step = 1 if setting.integer else 0.5
    for outside in (setting.lo - step, setting.hi + step):
        value = int(outside) if setting.integer else outside * scale
        with pytest.raises(ValueError, match=key):
            RadioSettings(**{key: value})
        with pytest.raises(ValueError, match=setting.name):
            LinkParams(**{setting.name: int(outside) if setting.integer else outside})


def test_link_arguments_share_bounds_with_the_yaml_keys():
    for setting, key in ((S.PACKET_BYTES, "packet_bytes"), (S.FLOW_OFFERED_LOAD,
                                                             "offered_load_mbps")):
        RadioSettings(**{key: setting.hi})
        with pytest.raises(ValueError, match=key):
            RadioSettings(**{key: setting.hi + 1})
    Link(packet_bytes=S.PACKET_BYTES.lo, offered_load_mbps=S.LINK_OFFERED_LOAD.hi)
    with pytest.raises(ValueError, match="packet_bytes"):
        Link(packet_bytes=S.PACKET_BYTES.lo - 1)
    with pytest.raises(ValueError, match="offered_load_mbps"):
        Link(offered_load_mbps=S.LINK_OFFERED_LOAD.hi + 1)
    # a link's load is the sum of its flows': it may carry more than one flow's maximum
    assert S.LINK_OFFERED_LOAD.hi >= 8 * S.FLOW_OFFERED_LOAD.hi


def test_bad_types_name_the_setting():
    with pytest.raises(TypeError, match="queue_packets"):
        LinkParams(queue_packets=2.5)
    with pytest.raises(TypeError, match="tx_power_dbm"):
        LinkParams(tx_power_dbm="high")
    with pytest.raises(ValueError, match="tx_power_dbm: must be within -30..40 dBm"):
        LinkParams(tx_power_dbm=41.0)
