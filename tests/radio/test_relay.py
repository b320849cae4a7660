"""Relay composition: the backhaul's share per flow, bounded by each FAP hop."""

from __future__ import annotations

import numpy as np
import pytest

from fgw_service.radio import Link, LinkParams, relay_throughput
from fgw_service.radio.relay import RelayChain


def test_equal_flows_share_a_saturated_backhaul():
    rep = relay_throughput(22.7, [40.0, 40.0])
    assert rep.flow_mbps == pytest.approx((11.35, 11.35))
    assert rep.bottleneck == ("backhaul", "backhaul")


def test_slow_fap_hop_bounds_its_flow_and_frees_nothing():
    rep = relay_throughput(40.0, [5.0, 60.0])
    assert rep.flow_mbps == pytest.approx((5.0, 20.0))
    assert rep.bottleneck == ("fap", "backhaul")


def test_offered_loads_below_capacity_pass_through():
    rep = relay_throughput(50.0, [30.0, 30.0], offered_mbps=[10.0, 20.0])
    assert rep.flow_mbps == pytest.approx((10.0, 20.0))


def test_bad_inputs():
    with pytest.raises(ValueError, match="fap_mbps"):
        relay_throughput(10.0, [])
    with pytest.raises(ValueError, match="backhaul_mbps"):
        relay_throughput(float("nan"), [1.0])
    with pytest.raises(ValueError, match="offered_mbps"):
        relay_throughput(10.0, [1.0, 2.0], offered_mbps=[1.0])


def test_relay_chain_two_faps_paper_settings():
    # The paper's two-FAP geometry with the recommended settings (docs/radio.md): a 350 m
    # backhaul carrying both flows, FAP hops at 770 and 920 m.
    p = LinkParams(tx_power_dbm=16.0206, friis_frequency_hz=5.15e9, min_rssi_dbm=None)
    chain = RelayChain(Link(p, error_model="yans", seed=1, offered_load_mbps=140.0),
                       [Link(p, error_model="yans", seed=2), Link(p, error_model="yans", seed=3)])
    chain.advance(np.full(20, 350.0), [np.full(20, 770.0), np.full(20, 920.0)], 0.1)
    rep = chain.advance(np.full(50, 350.0), [np.full(50, 770.0), np.full(50, 920.0)], 0.1)
    assert rep.backhaul is not None
    assert rep.backhaul.throughput_mbps == pytest.approx(23.0, abs=1.5)
    for flow in rep.flow_mbps:
        assert flow == pytest.approx(11.0, abs=1.5)
    assert rep.total_mbps <= rep.backhaul.throughput_mbps + 1e-9
