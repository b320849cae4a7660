"""The topology on one, two and three FAPs, per-link and relayed: vehicle order, link ends, the
FGW's peers, distances, offered loads, flows and their end-to-end composition, balanced nodes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.config import ConfigError, parse_scenario
from fgw_service.topology import Role, Topology, check_links, check_nodes, required_links

FAPS = [(1000.0, 1000.0), (1000.0, 0.0), (0.0, 1000.0)]
LOADS = [10.0, 20.0, 30.0]  # each FGW -> FAP link's offered load, Mbit/s


def make(n_faps: int, mode: str = "per_link", order: list[int] | None = None, **extra):
    """A scenario with ``n_faps`` FAPs; ``order`` permutes the links as listed in the config."""
    nodes = [
        {"name": "bh", "role": "backhaul", "position_m": [0, 500]},
        {"name": "gw", "role": "fgw", "position_m": [300, 400]},
    ] + [{"name": f"ap{k + 1}", "role": "fap", "position_m": list(FAPS[k])} for k in range(n_faps)]
    links = [{"source": "bh", "sink": "gw", "offered_load_mbps": 70.0}] + [
        {"source": "gw", "sink": f"ap{k + 1}", "offered_load_mbps": LOADS[k]}
        for k in range(n_faps)
    ]
    if order is not None:
        links = [links[i] for i in order]
    data = {"name": "t", "nodes": nodes, "links": links, "traffic": {"mode": mode}, **extra}
    return parse_scenario(data, source="t.yaml")


CASES = [(n, mode) for n in (1, 2, 3) for mode in ("per_link", "relayed")]


@pytest.mark.parametrize(("n", "mode"), CASES)
def test_vehicles_link_ends_and_peers(n: int, mode: str) -> None:
    t = Topology.from_scenario(make(n, mode))
    faps = [f"ap{k + 1}" for k in range(n)]
    assert [u.name for u in t.uavs] == ["gw", *faps]
    assert t.vehicle_index("bh") is None and t.vehicle_index("gw") == 0
    assert t.fap_vehicles == list(range(1, n + 1))
    assert [(lk.source, lk.sink) for lk in t.links] == [("bh", "gw")] + [("gw", f) for f in faps]
    assert [(lk.source_vehicle, lk.sink_vehicle) for lk in t.links] == [(None, 0)] + [
        (0, k + 1) for k in range(n)
    ]
    assert [t.peer(i).name for i in range(n + 1)] == ["bh", *faps]
    assert [p.name for p in t.fgw_peers] == ["bh", *faps]
    assert t.receivers == ["gw", *faps]
    assert t.backhaul_link == 0 and t.fap_links == tuple(range(1, n + 1))
    assert t.backhaul_m.tolist() == [0.0, 500.0, 40.0]  # the venue's altitude by default
    with pytest.raises(KeyError, match="no node 'nowhere'"):
        t.vehicle_index("nowhere")


@pytest.mark.parametrize(("n", "mode"), CASES)
def test_offered_loads_and_flows(n: int, mode: str) -> None:
    t = Topology.from_scenario(make(n, mode))
    faps = [f"ap{k + 1}" for k in range(n)]
    if mode == "per_link":
        # every link is its own flow, with its own load; the FGW is a balanced node too
        assert [lk.offered_load_mbps for lk in t.links] == [70.0, *LOADS[:n]]
        assert [(f.node, f.hops) for f in t.flows] == [("gw", (0,))] + [
            (faps[k], (k + 1,)) for k in range(n)
        ]
        assert t.balanced_nodes == ["gw", *faps]
    else:
        # the Backhaul -> FGW link carries every FAP's flow: the sum of their loads
        assert [lk.offered_load_mbps for lk in t.links] == [sum(LOADS[:n]), *LOADS[:n]]
        assert [(f.node, f.hops, f.offered_load_mbps) for f in t.flows] == [
            (faps[k], (0, k + 1), LOADS[k]) for k in range(n)
        ]
        assert t.balanced_nodes == faps


def test_per_link_throughputs_are_each_links_own() -> None:
    t = Topology.from_scenario(make(3))
    links = [25.0, 40.0, 5.0, 12.5]
    assert t.flow_throughputs_mbps(links) == links
    assert t.fap_throughputs_mbps(links) == [40.0, 5.0, 12.5]
    assert t.balanced_throughputs(links) == {"gw": 25.0, "ap1": 40.0, "ap2": 5.0, "ap3": 12.5}


@pytest.mark.parametrize("n", [1, 2, 3])
def test_relayed_flows_share_the_backhaul_by_offered_load(n: int) -> None:
    """A saturated backhaul (30 Mbit/s under 10 + 20 + 30 offered) gives each flow its share,
    30 x offered / total; a slower FAP hop caps its flow, and its unused share is lost."""
    t = Topology.from_scenario(make(n, "relayed"))
    caps = [40.0, 5.0, 40.0][:n]
    total = sum(LOADS[:n])
    backhaul = 30.0 if total > 30.0 else 5.0  # one FAP (10 offered): saturate below its load
    shares = [backhaul * load / total for load in LOADS[:n]]
    want = [min(s, c) for s, c in zip(shares, caps, strict=True)]
    got = t.fap_throughputs_mbps([backhaul, *caps])
    assert got == pytest.approx(want)
    assert t.balanced_throughputs([backhaul, *caps]) == pytest.approx(
        dict(zip([f"ap{k + 1}" for k in range(n)], want, strict=True))
    )
    if n == 3:
        assert got == pytest.approx([5.0, 5.0, 15.0])  # ap2's hop (5) caps its 10 Mbit/s share
    assert sum(got) <= backhaul + 1e-9


def test_relayed_flows_below_the_backhaul_capacity_get_their_offered_load() -> None:
    t = Topology.from_scenario(make(3, "relayed"))
    assert t.fap_throughputs_mbps([70.0, 40.0, 5.0, 40.0]) == pytest.approx([10.0, 5.0, 30.0])


def test_links_listed_in_any_order_keep_their_index() -> None:
    """Links listed FGW -> ap3, Backhaul -> FGW, FGW -> ap1, FGW -> ap2: every per-link list
    follows that order, and the relay still composes each FAP from the right two hops."""
    t = Topology.from_scenario(make(3, "relayed", order=[3, 0, 1, 2]))
    assert [(lk.source, lk.sink) for lk in t.links] == [
        ("gw", "ap3"), ("bh", "gw"), ("gw", "ap1"), ("gw", "ap2")
    ]
    assert t.backhaul_link == 1 and t.fap_links == (2, 3, 0)
    assert [lk.offered_load_mbps for lk in t.links] == [30.0, 60.0, 10.0, 20.0]
    # (ap3's hop, backhaul, ap1's hop, ap2's hop), the backhaul saturated at 30 Mbit/s
    assert t.fap_throughputs_mbps([40.0, 30.0, 40.0, 5.0]) == pytest.approx([5.0, 5.0, 15.0])
    assert t.receivers == ["ap3", "gw", "ap1", "ap2"]
    per_link = Topology.from_scenario(make(2, order=[2, 1, 0]))
    assert per_link.balanced_nodes == ["ap2", "ap1", "gw"]
    assert per_link.fap_throughputs_mbps([7.0, 8.0, 9.0]) == [8.0, 7.0]  # in FAP order


def test_distances_from_a_point_a_path_and_a_grid() -> None:
    t = Topology.from_scenario(make(2))
    # one point per vehicle: gw at (300, 400), ap1 at (300 + 30, 400 + 40), ap2 3 m above gw
    point = np.array([[300.0, 400.0, 40.0], [330.0, 440.0, 40.0], [300.0, 400.0, 43.0]])
    d = t.distances_along(point)
    assert [float(v) for v in d] == pytest.approx([math.hypot(300, 100), 50.0, 3.0])
    # a flown path of samples: the FGW moves 10 m east a sample, the FAPs hold
    path = np.repeat(point[None], 4, axis=0)
    path[:, 0, 0] += 10.0 * np.arange(4)
    d = t.distances_along(path)
    assert [x.shape for x in d] == [(4,)] * 3
    assert d[0] == pytest.approx([math.hypot(300 + 10 * k, 100) for k in range(4)])
    assert d[2] == pytest.approx([math.hypot(10 * k, 3.0) for k in range(4)])
    positions = t.positions_along(path)
    assert positions["bh"] is t.backhaul_m and positions["ap1"].shape == (4, 3)
    # a grid of FGW cells in 2-D against the others' (x, y)
    cells = np.array([[0.0, 500.0], [1000.0, 1000.0]])
    d = t.distances_m({"bh": [0.0, 500.0], "gw": cells, "ap1": FAPS[0], "ap2": FAPS[1]})
    assert d[0] == pytest.approx([0.0, math.hypot(1000, 500)])
    assert d[1] == pytest.approx([math.hypot(1000, 500), 0.0])
    with pytest.raises(ValueError, match="3 vehicles"):
        t.distances_along(np.zeros((5, 2, 3)))
    with pytest.raises(ValueError, match="no position for node 'ap2'"):
        t.distances_m({"bh": [0, 0], "gw": [0, 0], "ap1": [0, 0]})


def test_cell_distances_put_the_fgw_on_each_cell_and_the_others_where_they_end() -> None:
    s = make(2)
    data = s.model_dump()
    data["nodes"][2]["waypoints"] = [{"t_s": 30.0, "position_m": [600.0, 900.0]}]  # ap1 moves
    t = Topology.from_scenario(parse_scenario(data))
    d = t.cell_distances_m([[0.0, 500.0], [600.0, 500.0]])
    assert d[0] == pytest.approx([0.0, 600.0])  # to the Backhaul at (0, 500)
    assert d[1] == pytest.approx([math.hypot(600, 400), 400.0])  # to ap1's last waypoint
    assert d[2] == pytest.approx([math.hypot(1000, 500), math.hypot(400, 500)])  # ap2 hovers


def test_throughputs_need_one_value_per_link() -> None:
    with pytest.raises(ValueError, match="3 link throughputs"):
        Topology.from_scenario(make(2)).flow_throughputs_mbps([1.0, 2.0])


def test_the_rules_the_config_applies() -> None:
    nodes = [("b", Role.BACKHAUL), ("g", Role.FGW), ("a", Role.FAP), ("c", Role.FAP)]
    assert required_links(nodes) == [("b", "g"), ("g", "a"), ("g", "c")]
    check_links(nodes, [("g", "c"), ("b", "g"), ("g", "a")])  # any order
    with pytest.raises(ValueError, match=r"links: need exactly b -> g, g -> a, g -> c; got"):
        check_links(nodes, [("b", "g"), ("g", "a"), ("a", "c")])
    with pytest.raises(ValueError, match=r"links\[1\].sink: unknown node 'x'"):
        check_links(nodes, [("b", "g"), ("g", "x")])
    with pytest.raises(ValueError, match="duplicate names"):
        check_nodes([*nodes, ("a", Role.FAP)])
    with pytest.raises(ValueError, match="exactly one node with role fgw, got 2"):
        check_nodes([*nodes, ("h", Role.FGW)])
    with pytest.raises(ValueError, match="at least one node with role fap"):
        check_nodes(nodes[:2])
    # and the config reports them with the file's name
    with pytest.raises(ConfigError, match=r"t.yaml: links: need exactly"):
        make(2, order=[0, 1, 1])



@pytest.mark.parametrize("mode", ["per_link", "relayed"])
def test_flow_throughputs_on_arrays_follow_the_scalar_rule(mode):
    """The array form (the oracle's grid, the relock controller's cells) gives what the scalar
    form gives for every row, the Backhaul hop above and below the offered loads."""
    rng = np.random.default_rng(3)
    topo = Topology.from_scenario(make(3, mode))
    rows = rng.uniform(0.0, 250.0, size=(200, len(topo.links)))
    rows[:5, topo.backhaul_link] = 500.0  # more than every flow offers together
    grid = topo.flow_throughputs_array(rows.reshape(20, 10, -1))
    scalar = np.array([topo.flow_throughputs_mbps(r) for r in rows]).reshape(20, 10, -1)
    np.testing.assert_allclose(grid, scalar, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="link_mbps must hold"):
        topo.flow_throughputs_array(rows[:, :2])
