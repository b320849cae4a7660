"""Baselines, the oracle and the sweep on the paper's scenarios."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fgw_service.policy.actions import Action
from fgw_service.policy.baselines import Baseline, equal_snr_point, grid_action_towards
from fgw_service.policy.oracle import oracle
from fgw_service.policy.sweep import run_sweep
from fgw_service.topology import Topology
from fgw_service.world import link_snr_db
from tests.policy.conftest import scenario


def test_grid_moves_trace_a_straight_line() -> None:
    pos, target, path = (0.0, 0.0), (250.0, 125.0), []
    for _ in range(20):
        action = grid_action_towards(pos, target, 25.0, anchor_m=(0.0, 0.0))
        if action is Action.SAME:
            break
        dx, dy = action.direction
        pos = (pos[0] + 25 * dx, pos[1] + 25 * dy)
        path.append(pos)
    assert pos == target and len(path) == 15
    # never more than one cell off the straight line from the start
    assert max(abs(x * 125 - y * 250) / math.hypot(250, 125) for x, y in path) <= 25.0


def test_equal_snr_point_balances_the_two_links() -> None:
    s = scenario("asymmetric")
    x, y = equal_snr_point(s, np.zeros(2), np.array([1000.0, 1000.0]))
    d_in, d_out = math.hypot(x, y), math.hypot(1000 - x, 1000 - y)
    assert float(link_snr_db(s.links[0], d_in)) == pytest.approx(
        float(link_snr_db(s.links[1], d_out)), abs=1e-6
    )
    assert d_in < d_out  # the Backhaul is the weaker transmitter: the point is nearer it
    # Friis at one frequency: d_in / d_out = 10^((P_bh - P_fgw) / 20), the paper's Eq. 4
    ratio = 10 ** ((s.links[0].tx_power_dbm - s.links[1].tx_power_dbm) / 20)
    assert d_in / d_out == pytest.approx(ratio, rel=1e-6)


def test_baseline_targets() -> None:
    s = scenario("two_faps")
    positions = {n.name: np.asarray(s.position3_m(n)) for n in s.nodes}
    assert Baseline("centroid", s).target_m(positions) == pytest.approx((2000 / 3, 500.0))
    m = scenario("moving_fap")
    positions = {"backhaul": np.zeros(3), "fgw": np.zeros(3), "fap": np.array([700.0, 300.0, 40])}
    assert Baseline("midpoint", m).target_m(positions) == pytest.approx((350.0, 150.0))
    with pytest.raises(ValueError, match="baseline must be one of"):
        Baseline("teleport", s)
    with pytest.raises(ValueError, match="exactly one FAP"):
        Baseline("equal_snr", s)


def test_oracle_finds_the_balanced_cell_of_the_asymmetric_scenario() -> None:
    s = scenario("asymmetric")
    best = oracle(s)
    assert best.nodes == Topology.from_scenario(s).balanced_nodes == ["fgw", "fap"]
    x, y = best.cell_m
    assert x % 25 == 0 and y % 25 == 0
    # nearer the lower-power Backhaul than the FAP, as the paper found
    assert math.hypot(x, y) < math.hypot(1000 - x, 1000 - y)
    assert best.min_throughput_mbps == pytest.approx(min(best.throughputs_mbps.values()))
    assert best.min_throughput_mbps > 5.0


def test_two_fap_oracle_sits_nearer_the_backhaul_than_the_centroid() -> None:
    s = scenario("two_faps")
    best = oracle(s)
    centroid = np.array([2000 / 3, 500.0])
    assert np.linalg.norm(np.array(best.cell_m) - [0, 500]) < np.linalg.norm(centroid - [0, 500])
    assert set(best.throughputs_mbps) == {"fap1", "fap2"}


def test_sweep_writes_the_paper_study(tmp_path) -> None:
    result = run_sweep(scenario("sweep"), tmp_path)
    rows = result["rows"]
    assert len(rows) == 39 and (rows[0]["x_m"], rows[-1]["x_m"]) == (25.0, 975.0)
    # moving away from the Backhaul its link weakens; towards the FAP its link strengthens
    assert rows[0]["fgw_snr_db"] > rows[-1]["fgw_snr_db"]
    assert rows[-1]["fap_throughput_mbps"] > rows[0]["fap_throughput_mbps"]
    assert (tmp_path / "sweep.csv").read_text().startswith("t_s,x_m,y_m")
    assert json.loads((tmp_path / "sweep.json").read_text())["scenario"] == "sweep"
    for png in ("sweep_throughput.png", "sweep_snr.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(ValueError, match="no 'sweep' block"):
        run_sweep(scenario("asymmetric"), tmp_path)
