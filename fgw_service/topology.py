"""Who is where and who talks to whom: the one owner of a scenario's topology.

Owns the nodes' roles (:class:`Role`) and the rules a scenario's nodes and links must follow
(:func:`check_nodes`, :func:`check_links`, which the config's validation calls), and, built once
from a validated scenario, the :class:`Topology`:

* the nodes and their roles; the UAVs in vehicle order (the FGW, then every FAP in the config's
  order; the Backhaul is a static ground node, not a vehicle);
* each link's two ends (node names and vehicle indices) and the FGW's peer on it;
* link distances from node positions, one point or a flown path of samples;
* the offered load on each link: a link carries every flow routed over it, so with relayed
  traffic the Backhaul -> FGW link carries every FAP's flow;
* the flows: with ``traffic.mode: per_link`` every link is its own flow to its receiver; with
  ``relayed`` one flow per FAP from the Backhaul over the Backhaul -> FGW hop and the FAP's own
  FGW -> FAP hop, composed by the radio's sharing rule (:func:`fgw_service.radio.relay_throughput`);
* the balanced nodes of the objective (every flow's receiver) and their throughputs.

Every room (the world, the SITL's world, the daemon and its metrics, the oracle, the rewards,
the evaluation) asks a :class:`Topology`; none re-derives these. It works for one Backhaul, one
FGW and any number of FAPs in any positions, and for links listed in any order (a link keeps its
index in the scenario's ``links`` list everywhere).

Importing this module needs no config (the config imports it, for :class:`Role` and the rules);
a :class:`Topology` is built from anything shaped like a :class:`~fgw_service.config.Scenario`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from fgw_service.radio.relay import relay_throughput

if TYPE_CHECKING:
    from fgw_service.config import LinkSettings, Node, Scenario

__all__ = [
    "Flow",
    "Role",
    "Topology",
    "TopologyLink",
    "check_links",
    "check_nodes",
    "required_links",
]


class Role(StrEnum):
    """What a node does in the relay network."""

    BACKHAUL = "backhaul"
    FGW = "fgw"
    FAP = "fap"


# --- the rules (the config validates a scenario with these) ----------------------------------
def check_nodes(nodes: Sequence[tuple[str, Role]]) -> None:
    """Names are unique; exactly one Backhaul and one FGW, at least one FAP.

    ``nodes`` are (name, role) pairs; ValueError naming ``nodes`` and the problem.
    """
    names = [name for name, _ in nodes]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ValueError(f"nodes: duplicate names {duplicates}")
    for role in (Role.BACKHAUL, Role.FGW):
        count = sum(1 for _, r in nodes if r is role)
        if count != 1:
            raise ValueError(f"nodes: need exactly one node with role {role.value}, got {count}")
    if not any(r is Role.FAP for _, r in nodes):
        raise ValueError("nodes: need at least one node with role fap")


def required_links(nodes: Sequence[tuple[str, Role]]) -> list[tuple[str, str]]:
    """The (source, sink) links a relay network of these nodes has: Backhaul -> FGW, then
    FGW -> each FAP in the nodes' order."""
    backhaul = next(n for n, r in nodes if r is Role.BACKHAUL)
    fgw = next(n for n, r in nodes if r is Role.FGW)
    return [(backhaul, fgw)] + [(fgw, n) for n, r in nodes if r is Role.FAP]


def check_links(nodes: Sequence[tuple[str, Role]], links: Sequence[tuple[str, str]]) -> None:
    """Every link's ends are known nodes, and the links are exactly :func:`required_links`
    (in any order). ValueError naming ``links[i].source``/``sink`` or ``links``."""
    names = [name for name, _ in nodes]
    for i, ends in enumerate(links):
        for end, name in zip(("source", "sink"), ends, strict=True):
            if name not in names:
                raise ValueError(f"links[{i}].{end}: unknown node {name!r}; nodes are {names}")
    expected = required_links(nodes)
    got = [tuple(ends) for ends in links]
    if sorted(got) != sorted(expected):
        want = ", ".join(f"{a} -> {b}" for a, b in expected)
        have = ", ".join(f"{a} -> {b}" for a, b in got)
        raise ValueError(f"links: need exactly {want}; got {have}")


# --- the derived structure ---------------------------------------------------------------------
@dataclass(frozen=True)
class TopologyLink:
    """One directed link of the scenario and what the topology knows of it.

    Attributes:
        index: its place in the scenario's ``links`` list (and in every per-link list).
        source, sink: the node names at its ends; the sink is the receiver.
        source_vehicle, sink_vehicle: the ends' vehicle indices, ``None`` for the Backhaul.
        peer: the FGW's peer on it (the Backhaul or a FAP).
        offered_load_mbps: the load it carries, the sum of its flows' (relayed traffic puts
            every FAP's flow on the Backhaul -> FGW link).
        settings: its configured radio settings.
    """

    index: int
    source: str
    sink: str
    source_vehicle: int | None
    sink_vehicle: int | None
    peer: str
    offered_load_mbps: float
    settings: LinkSettings


@dataclass(frozen=True)
class Flow:
    """One traffic flow: who receives it, the links it crosses in order, what it offers."""

    node: str
    hops: tuple[int, ...]
    offered_load_mbps: float


class Topology:
    """Nodes, links and flows of one scenario; see the module docstring.

    Build it once with :meth:`from_scenario` (or :meth:`of`) and ask it.
    """

    def __init__(self, scenario: Scenario) -> None:
        s = scenario
        #: the scenario this topology was built from
        self.scenario: Scenario = s
        self.nodes: tuple[Node, ...] = tuple(s.nodes)
        self._by_name = {n.name: n for n in self.nodes}
        roles = [(n.name, n.role) for n in self.nodes]
        check_nodes(roles)
        check_links(roles, [(link.source, link.sink) for link in s.links])
        self.backhaul: Node = s.backhaul
        self.fgw: Node = s.fgw
        self.faps: tuple[Node, ...] = tuple(s.faps)
        #: the vehicles, in the order every vehicle list uses: the FGW, then each FAP
        self.uavs: tuple[Node, ...] = (self.fgw, *self.faps)
        self._vehicle = {n.name: k for k, n in enumerate(self.uavs)}
        #: the Backhaul's fixed position, venue ENU metres (read-only)
        self.backhaul_m = np.asarray(s.position3_m(self.backhaul), dtype=float)
        self.backhaul_m.flags.writeable = False
        #: where every node ends (x, y): its last waypoint, or its start
        self._final_xy = {n.name: np.asarray(s.final_position3_m(n)[:2]) for n in self.nodes}
        self.traffic: str = s.traffic.mode
        ends = {(link.source, link.sink): i for i, link in enumerate(s.links)}
        #: index of the Backhaul -> FGW link
        self.backhaul_link: int = ends[(self.backhaul.name, self.fgw.name)]
        #: per FAP (in order), the index of its FGW -> FAP link
        self.fap_links: tuple[int, ...] = tuple(ends[(self.fgw.name, f.name)] for f in self.faps)
        if self.relayed:
            flows = [
                Flow(f.name, (self.backhaul_link, k), s.links[k].offered_load_mbps)
                for f, k in zip(self.faps, self.fap_links, strict=True)
            ]
        else:
            flows = [
                Flow(link.sink, (i,), link.offered_load_mbps) for i, link in enumerate(s.links)
            ]
        self.flows: tuple[Flow, ...] = tuple(flows)
        self.links: tuple[TopologyLink, ...] = tuple(
            TopologyLink(
                index=i,
                source=link.source,
                sink=link.sink,
                source_vehicle=self.vehicle_index(link.source),
                sink_vehicle=self.vehicle_index(link.sink),
                peer=link.source if link.sink == self.fgw.name else link.sink,
                offered_load_mbps=sum(f.offered_load_mbps for f in flows if i in f.hops),
                settings=link,
            )
            for i, link in enumerate(s.links)
        )
        self._flow_to = {f.node: k for k, f in enumerate(self.flows)}

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Topology:
        """The topology of a validated scenario."""
        return cls(scenario)

    @classmethod
    def of(cls, scenario_or_topology: Scenario | Topology) -> Topology:
        """``scenario_or_topology`` itself when it is a Topology, else the scenario's."""
        if isinstance(scenario_or_topology, Topology):
            return scenario_or_topology
        return cls(scenario_or_topology)

    # --- nodes -------------------------------------------------------------------------------
    @property
    def relayed(self) -> bool:
        """Whether the Backhaul's traffic is relayed to the FAPs through the FGW."""
        return self.traffic == "relayed"

    def node(self, name: str) -> Node:
        """The node called ``name``; KeyError naming it when there is none."""
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"no node {name!r}; nodes are {list(self._by_name)}") from None

    def vehicle_index(self, name: str) -> int | None:
        """A node's index in :attr:`uavs` (and every vehicle list), ``None`` for the Backhaul."""
        self.node(name)
        return self._vehicle.get(name)

    @property
    def fap_vehicles(self) -> list[int]:
        """The FAPs' vehicle indices, in FAP order."""
        return [self._vehicle[f.name] for f in self.faps]

    @property
    def fgw_peers(self) -> tuple[Node, ...]:
        """The nodes the FGW links to: the Backhaul, then each FAP."""
        return (self.backhaul, *self.faps)

    def peer(self, index: int) -> Node:
        """The FGW's peer on link ``index`` (the Backhaul or a FAP)."""
        return self._by_name[self.links[index].peer]

    @property
    def receivers(self) -> list[str]:
        """Every link's receiving node, in link order."""
        return [link.sink for link in self.links]

    # --- positions and distances -------------------------------------------------------------
    def positions_along(self, path_m: ArrayLike) -> dict[str, np.ndarray]:
        """Every node's position from the vehicles': ``path_m[..., k, :]`` is vehicle ``k``
        (one point, shape (vehicles, 3), or a flown path, shape (samples, vehicles, 3)); the
        Backhaul stands at :attr:`backhaul_m`."""
        path = np.asarray(path_m, dtype=float)
        if path.ndim < 2 or path.shape[-2] != len(self.uavs):
            raise ValueError(
                f"path_m must hold {len(self.uavs)} vehicles on its second-last axis, "
                f"got shape {path.shape}"
            )
        out = {self.backhaul.name: self.backhaul_m}
        for k, node in enumerate(self.uavs):
            out[node.name] = path[..., k, :]
        return out

    def distances_m(self, positions_m: Mapping[str, ArrayLike]) -> list[np.ndarray]:
        """Every link's length, in link order, from each node's position (arrays that broadcast:
        one point, a path of samples, a grid of cells; 2-D or 3-D, the same for all)."""
        out = []
        for link in self.links:
            try:
                a, b = positions_m[link.source], positions_m[link.sink]
            except KeyError as exc:
                raise ValueError(f"positions_m: no position for node {exc.args[0]!r}") from None
            out.append(np.linalg.norm(np.asarray(a) - np.asarray(b), axis=-1))
        return out

    def cell_distances_m(self, cells_m: ArrayLike) -> list[np.ndarray]:
        """Every link's length, shape (cells,), with the FGW at each cell (x, y), shape
        (cells, 2), and every other node where it ends (x, y): the grid the oracle searches."""
        where = {n.name: self._final_xy[n.name] for n in self.fgw_peers}
        where[self.fgw.name] = np.asarray(cells_m, dtype=float)
        return self.distances_m(where)

    def distances_along(self, path_m: ArrayLike) -> list[np.ndarray]:
        """Every link's length along a flown path of the vehicles (:meth:`positions_along`)."""
        return self.distances_m(self.positions_along(path_m))

    # --- flows -----------------------------------------------------------------------------------
    def _link_values(self, link_mbps: Sequence[float]) -> Sequence[float]:
        if len(link_mbps) != len(self.links):
            raise ValueError(
                f"link_mbps must hold {len(self.links)} link throughputs, got {len(link_mbps)}"
            )
        return link_mbps

    def flow_throughputs_mbps(self, link_mbps: Sequence[float]) -> list[float]:
        """Each flow's end-to-end throughput, in flow order, from every link's throughput over
        one interval: a per-link flow gets its link's; relayed flows share the Backhaul -> FGW
        hop in proportion to their offered loads and get at most what their FAP hop carries
        (:func:`fgw_service.radio.relay_throughput`)."""
        t = self._link_values(link_mbps)
        if self.relayed:
            rule = relay_throughput(
                t[self.backhaul_link],
                [t[f.hops[-1]] for f in self.flows],
                [f.offered_load_mbps for f in self.flows],
            )
            return [float(v) for v in rule.flow_mbps]
        return [float(t[f.hops[0]]) for f in self.flows]

    def flow_throughputs_array(self, link_mbps: ArrayLike) -> np.ndarray:
        """:meth:`flow_throughputs_mbps` for many intervals or cells at once: ``link_mbps`` of
        shape (..., links) gives shape (..., flows), by the same rule."""
        t = np.asarray(link_mbps, dtype=float)
        if t.shape[-1:] != (len(self.links),):
            raise ValueError(
                f"link_mbps must hold {len(self.links)} link throughputs on its last axis, "
                f"got shape {t.shape}"
            )
        if not self.relayed:
            return t[..., [f.hops[0] for f in self.flows]]
        offered = np.array([f.offered_load_mbps for f in self.flows])
        backhaul = t[..., self.backhaul_link, None]
        # radio.relay_throughput: shares in proportion to the offered loads, at most the loads
        shares = np.where(backhaul >= offered.sum(), offered, backhaul * offered / offered.sum())
        return np.minimum(shares, t[..., [f.hops[-1] for f in self.flows]])

    def fap_throughputs_mbps(self, link_mbps: Sequence[float]) -> list[float]:
        """Each FAP's end-to-end throughput (the flow it receives), in FAP order."""
        flows = self.flow_throughputs_mbps(link_mbps)
        return [flows[self._flow_to[f.name]] for f in self.faps]

    @property
    def balanced_nodes(self) -> list[str]:
        """The nodes whose throughput the objective balances and the evaluation reports: every
        flow's receiver (each link's receiver with per-link traffic, each FAP when relayed)."""
        return [f.node for f in self.flows]

    def balanced_throughputs(self, link_mbps: Sequence[float]) -> dict[str, float]:
        """Each balanced node's throughput over one interval."""
        return dict(zip(self.balanced_nodes, self.flow_throughputs_mbps(link_mbps), strict=True))

