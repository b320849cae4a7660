"""The world: JSBSim-flown UAVs and the Wi-Fi links between them, advanced together.

One simulation core serves the gymnasium env, the evaluator and the SITL. Each call to
:meth:`World.advance` flies the fleet for a while in lock-step, samples the flown positions every
``sample_interval_s`` and feeds every link the distance its two ends actually had at each sample,
so the links (and Minstrel-HT's memory) see every metre of the path, overshoot included.

Nodes: the Backhaul stands still at its configured position (a ground node on a mast, at the
scenario's altitude); the FGW and every FAP are :class:`~fgw_service.flight.Multirotor` vehicles.
FAPs with waypoints follow them; the FGW flies the position targets it is given.

Metrics per interval: every link's :class:`~fgw_service.radio.IntervalReport` (throughput, mean
SNR at its receiver, MCS use) and every FAP's throughput. With ``traffic.mode: per_link`` a FAP's
throughput is that of its FGW -> FAP link; with ``relayed`` it is bounded by both hops, the
Backhaul -> FGW link carrying every FAP's flow (:func:`fgw_service.radio.relay_throughput`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fgw_service.config import LinkSettings, Node, Scenario
from fgw_service.flight import Fleet, FlightLimits, GeoFrame, Multirotor, Venue, Waypoint
from fgw_service.radio import IntervalReport, Link, LinkParams, relay_throughput

__all__ = [
    "World",
    "WorldStep",
    "flight_limits",
    "link_params",
    "link_snr_db",
    "make_link",
    "offered_load_mbps",
]

#: How often the flown path is sampled for the links, s. 0.1 s is finer than Minstrel-HT's 50 ms
#: statistics would notice at UAV speeds (10 m/s: 1 m a sample, ~0.1 dB at 500 m).
SAMPLE_INTERVAL_S = 0.1


def link_params(link: LinkSettings) -> LinkParams:
    """The radio model's parameters for a configured link."""
    return LinkParams(
        tx_power_dbm=link.tx_power_dbm,
        tx_gain_db=link.tx_gain_dbi,
        rx_gain_db=link.rx_gain_dbi,
        friis_frequency_hz=link.friis_frequency_ghz * 1e9,
        channel_frequency_hz=link.channel_frequency_mhz * 1e6,
        bandwidth_hz=link.channel_width_mhz * 1e6,
        noise_figure_db=link.noise_figure_db,
        min_rssi_dbm=link.min_rssi_dbm,
        preamble_threshold_db=link.preamble_threshold_db,
        short_guard_interval=link.guard_interval_ns == 400,
        spatial_streams=link.spatial_streams,
        max_ampdu_bytes=link.max_ampdu_bytes,
        queue_packets=link.queue_packets,
    )


def offered_load_mbps(scenario: Scenario, index: int) -> float:
    """The load the scenario offers its link ``index``: its own, except that with relayed
    traffic the Backhaul -> FGW link (index 0) carries every FAP flow's load."""
    if index == 0 and scenario.traffic.mode == "relayed":
        return sum(link.offered_load_mbps for link in scenario.links[1:])
    return scenario.links[index].offered_load_mbps


def make_link(scenario: Scenario, index: int, seed: int | np.random.Generator) -> Link:
    """A fresh :class:`Link` for the scenario's link ``index``."""
    settings = scenario.links[index]
    return Link(
        link_params(settings),
        rate_manager=settings.rate_manager,
        error_model=settings.error_model,
        seed=seed,
        offered_load_mbps=offered_load_mbps(scenario, index),
        packet_bytes=settings.packet_bytes,
        constant_mcs=7 if settings.constant_mcs is None else settings.constant_mcs,
    )


def link_snr_db(settings: LinkSettings, distance_m: np.ndarray | float) -> np.ndarray:
    """The SNR (dB) at a configured link's receiver at ``distance_m``, without interference."""
    return link_params(settings).snr_db(distance_m)


def flight_limits(scenario: Scenario) -> FlightLimits:
    """The flight model's limits for a scenario."""
    return FlightLimits.from_settings(scenario.flight)


@dataclass(frozen=True)
class WorldStep:
    """What one :meth:`World.advance` produced."""

    time_s: float  # simulation time at the end of the interval
    duration_s: float
    positions_m: dict[str, np.ndarray]  # every node's position at the end, venue ENU
    links: list[IntervalReport]  # in the scenario's link order
    fap_throughputs_mbps: list[float]  # per FAP, in the scenario's order
    path_m: np.ndarray = field(repr=False)  # (n_samples, n_uavs, 3): the flown path

    @property
    def link_throughputs_mbps(self) -> list[float]:
        """Every link's throughput over the interval, in link order."""
        return [r.throughput_mbps for r in self.links]

    @property
    def receiver_snrs_db(self) -> list[float]:
        """The mean SNR at every link's receiver over the interval, in link order."""
        return [r.mean_snr_db for r in self.links]


class World:
    """Flight and radio of one scenario, advanced in lock-step.

    Args:
        scenario: the validated scenario.
        seed: seeds the links' (and the flight model's) random generators.
        fgw_start_m: start the FGW here (x, y) instead of at its configured position.
        airborne: start the UAVs hovering (training, evaluation) or landed and disarmed (SITL).
    """

    def __init__(
        self,
        scenario: Scenario,
        seed: int = 0,
        fgw_start_m: tuple[float, float] | None = None,
        airborne: bool = True,
    ) -> None:
        self.scenario = scenario
        venue = scenario.venue
        self.home = GeoFrame.from_home(venue.home)
        self.uavs: list[Node] = [scenario.fgw, *scenario.faps]
        self._limits = flight_limits(scenario)
        self.vehicles: list[Multirotor] = []
        self.fleet: Fleet | None = None
        self._backhaul_m = np.asarray(scenario.position3_m(scenario.backhaul), dtype=float)
        names = [n.name for n in self.uavs]
        self._ends = [(_index(names, s.source), _index(names, s.sink)) for s in scenario.links]
        self.links: list[Link] = []
        self.reset(seed=seed, fgw_start_m=fgw_start_m, airborne=airborne)

    def reset(
        self,
        seed: int = 0,
        fgw_start_m: tuple[float, float] | None = None,
        airborne: bool = True,
    ) -> None:
        """Start over: every UAV back at its start (the FGW at ``fgw_start_m`` if given), the
        clock at 0, and fresh links whose rate managers know nothing yet."""
        s = self.scenario
        rng = np.random.default_rng(seed)
        # Fresh JSBSim models every episode (2-3 ms each, against an episode's 0.3-1 s): the
        # same seed gives the same bytes whatever ran before, by construction.
        self.vehicles = []
        for node in self.uavs:
            start = s.position3_m(node)
            if node is s.fgw and fgw_start_m is not None:
                start = (float(fgw_start_m[0]), float(fgw_start_m[1]), start[2])
            vehicle = Multirotor(
                name=node.name,
                start_m=start,
                limits=self._limits,
                airborne=airborne,
                venue=Venue.from_settings(s.venue),
                out_of_venue=s.flight.out_of_venue,
                wind=s.flight.wind,
                seed=int(rng.integers(2**31)),
                home=self.home,
            )
            if node.waypoints and airborne:
                vehicle.follow([Waypoint(w.t_s, s.point3_m(w.position_m)) for w in node.waypoints])
            self.vehicles.append(vehicle)
        self.fleet = Fleet(self.vehicles)
        self.links = [make_link(s, i, int(rng.integers(2**31))) for i in range(len(s.links))]

    @property
    def fgw(self) -> Multirotor:
        """The Flying Gateway's vehicle."""
        return self.vehicles[0]

    @property
    def time_s(self) -> float:
        """Simulation time."""
        return self.fgw.state.time_s

    def positions_m(self) -> dict[str, np.ndarray]:
        """Every node's current position, venue ENU metres."""
        out = {self.scenario.backhaul.name: self._backhaul_m.copy()}
        for node, vehicle in zip(self.uavs, self.vehicles, strict=True):
            out[node.name] = np.asarray(vehicle.state.position_m, dtype=float).copy()
        return out

    def set_fgw_target(self, xy_m: tuple[float, float]) -> None:
        """Fly the FGW to (x, y) at the scenario's altitude."""
        self.fgw.set_position_target(
            (float(xy_m[0]), float(xy_m[1]), self.scenario.venue.altitude_m)
        )

    def advance(self, duration_s: float) -> WorldStep:
        """Fly ``duration_s`` and run every link along the flown path."""
        if not (duration_s > 0 and np.isfinite(duration_s)):
            raise ValueError(f"duration_s must be positive and finite, got {duration_s!r}")
        traj = self.fleet.advance(duration_s=duration_s, sample_interval_s=SAMPLE_INTERVAL_S)
        path = np.asarray(traj.positions_m, dtype=float)  # (n_samples, n_uavs, 3)
        reports = []
        for link, (src, dst) in zip(self.links, self._ends, strict=True):
            a = self._backhaul_m if src is None else path[:, src, :]
            b = self._backhaul_m if dst is None else path[:, dst, :]
            distances = np.linalg.norm(a - b, axis=-1)
            reports.append(link.advance(distances, SAMPLE_INTERVAL_S))
        if self.scenario.traffic.mode == "relayed":
            fap_tput = list(
                relay_throughput(
                    reports[0].throughput_mbps,
                    [r.throughput_mbps for r in reports[1:]],
                    [link.offered_load_mbps for link in self.links[1:]],
                ).flow_mbps
            )
        else:
            fap_tput = [r.throughput_mbps for r in reports[1:]]
        return WorldStep(
            time_s=self.time_s,
            duration_s=duration_s,
            positions_m=self.positions_m(),
            links=reports,
            fap_throughputs_mbps=fap_tput,
            path_m=path,
        )


def _index(names: list[str], name: str) -> int | None:
    """The vehicle index of a node, ``None`` for the (static) Backhaul."""
    return names.index(name) if name in names else None
