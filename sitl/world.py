"""The SITL's simulation core: the scenario's vehicles and links, advanced by one clock.

:class:`SitlWorld` steps every UAV in lock-step by ``step_s`` (the SITL's control and telemetry
tick), samples the flown positions every :data:`SAMPLE_INTERVAL_S` as the shared world does,
and once per simulated second runs every link of the scenario over the distances its two ends
actually had at those samples. The vehicles and links are the shared world's
(:class:`fgw_service.world.World`: the same JSBSim models, limits and radio settings as
training); only the cadence differs, because the SITL must answer MAVLink between steps.

A vehicle whose flight model raises is marked failed: it stops advancing (frozen where it was),
the failure is returned to the caller to be reported, and every other vehicle flies on.
"""

from __future__ import annotations

import copy
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SitlWorld", "RadioSecond", "SAMPLE_INTERVAL_S", "RADIO_INTERVAL_S"]

log = logging.getLogger("sitl.world")

#: Sampling of the flown path for the links, s (the shared world's ``SAMPLE_INTERVAL_S``).
SAMPLE_INTERVAL_S = 0.1
#: The links are run, and their metrics published, once per simulated second.
RADIO_INTERVAL_S = 1.0


@dataclass(frozen=True)
class RadioSecond:
    """One second of every link: the reports and the distances they were computed from."""

    time_s: float
    reports: list[Any]  # IntervalReport per link, in the scenario's order
    distances_m: list[np.ndarray] = field(repr=False)  # per link, one value per sample
    #: per FAP vehicle index, the throughput its flow received: its own link's with per-link
    #: traffic, the relay composition of both hops with relayed traffic (as the shared world)
    flows_mbps: dict[int, float] = field(default_factory=dict)


class SitlWorld:
    """Vehicles and links advanced in lock-step, the radio run once a second.

    Args:
        vehicles: the UAVs (FGW first, then the FAPs), objects like ``Multirotor``.
        names: their node names.
        links: one ``Link``-like object per scenario link (``advance(distances, dt)``).
        link_ends: per link, the (source, sink) vehicle indices; ``None`` is the Backhaul.
        backhaul_m: the Backhaul's fixed position, venue ENU metres.
        step_s: the clock's tick, s; must divide :data:`SAMPLE_INTERVAL_S`.
    """

    def __init__(
        self,
        vehicles: Sequence[Any],
        names: Sequence[str],
        links: Sequence[Any],
        link_ends: Sequence[tuple[int | None, int | None]],
        backhaul_m: Sequence[float],
        step_s: float = 0.05,
        relayed: bool = False,
    ) -> None:
        if len(vehicles) != len(names) or not vehicles:
            raise ValueError("vehicles and names must be non-empty and of equal length")
        if len(links) != len(link_ends):
            raise ValueError("links and link_ends must have equal length")
        if not (isinstance(step_s, int | float) and math.isfinite(step_s) and step_s > 0):
            raise ValueError(f"step_s must be a positive number, got {step_s!r}")
        per = SAMPLE_INTERVAL_S / step_s
        if abs(per - round(per)) > 1e-9 or round(per) < 1:
            raise ValueError(f"step_s ({step_s}) must divide {SAMPLE_INTERVAL_S} s")
        self.vehicles = list(vehicles)
        self.names = list(names)
        self.links = list(links)
        self.link_ends = list(link_ends)
        self.backhaul_m = np.asarray(backhaul_m, dtype=float)
        self.step_s = float(step_s)
        self.relayed = bool(relayed)
        self._steps_per_sample = int(round(per))
        self._samples_per_radio = int(round(RADIO_INTERVAL_S / SAMPLE_INTERVAL_S))
        self._step_count = 0
        self._samples: list[np.ndarray] = []
        self.failed: dict[int, str] = {}
        self.time_s = float(self.vehicles[0].state.time_s)
        self._t0 = self.time_s

    @classmethod
    def from_scenario(
        cls, scenario: Any, seed: int = 0, airborne: bool = False, step_s: float = 0.05
    ) -> SitlWorld:
        """Build the scenario's vehicles and links with the shared world."""
        from fgw_service.world import World  # the shared simulation core

        world = World(scenario, seed=seed, airborne=airborne)
        names = [n.name for n in world.uavs]
        ends = []
        for s in scenario.links:
            ends.append(tuple(names.index(e) if e in names else None for e in (s.source, s.sink)))
        self = cls(
            world.vehicles,
            names,
            world.links,
            ends,
            scenario.position3_m(scenario.backhaul),
            step_s=step_s,
            relayed=scenario.traffic.mode == "relayed",
        )
        self.world = world
        return self

    def warm_up(self) -> None:
        """Run a throw-away copy of every link once, so that the radio kernel's just-in-time
        compilation (seconds) happens before the vehicles are served, not in the middle of the
        first simulated second, when it would silence every heartbeat."""
        for link in self.links:
            copy.deepcopy(link).advance(np.full(self._samples_per_radio, 100.0),
                                        SAMPLE_INTERVAL_S)

    def positions_m(self) -> np.ndarray:
        """Every UAV's position now, shape (n, 3), venue ENU metres."""
        return np.array([_position(v) for v in self.vehicles])

    def step(self) -> tuple[RadioSecond | None, dict[int, str]]:
        """Advance one tick; returns the radio second that ended (or None) and new failures."""
        new_failures: dict[int, str] = {}
        for i, v in enumerate(self.vehicles):
            if i in self.failed:
                continue
            try:
                v.advance(self.step_s)
                p = _position(v)
                if not np.all(np.isfinite(p)):
                    raise FloatingPointError(f"non-finite position {p}")
            except Exception as exc:  # one vehicle's failure must not stop the others
                log.exception("vehicle %s failed", self.names[i])
                self.failed[i] = f"{type(exc).__name__}: {exc}"
                new_failures[i] = self.failed[i]
        self._step_count += 1
        self.time_s = self._t0 + self._step_count * self.step_s
        if self._step_count % self._steps_per_sample:
            return None, new_failures
        self._samples.append(self.positions_m())
        if len(self._samples) < self._samples_per_radio:
            return None, new_failures
        path = np.stack(self._samples)  # (samples, vehicles, 3)
        self._samples = []
        reports, distances = [], []
        for link, (src, dst) in zip(self.links, self.link_ends, strict=True):
            a = self.backhaul_m if src is None else path[:, src, :]
            b = self.backhaul_m if dst is None else path[:, dst, :]
            d = np.linalg.norm(a - b, axis=-1)
            distances.append(d)
            reports.append(link.advance(d, SAMPLE_INTERVAL_S))
        return RadioSecond(self.time_s, reports, distances, self._flows(reports)), new_failures

    def _flows(self, reports: list[Any]) -> dict[int, float]:
        """Each FAP flow's received throughput (FAP vehicle index -> Mbit/s)."""
        fap_links = [(k, dst) for k, (src, dst) in enumerate(self.link_ends)
                     if src is not None and dst is not None]
        if not self.relayed:
            return {dst: float(reports[k].throughput_mbps) for k, dst in fap_links}
        from fgw_service.radio import relay_throughput

        backhaul = next(k for k, (src, _dst) in enumerate(self.link_ends) if src is None)
        relay = relay_throughput(
            float(reports[backhaul].throughput_mbps),
            [float(reports[k].throughput_mbps) for k, _ in fap_links],
            [float(self.links[k].offered_load_mbps) for k, _ in fap_links],
        )
        return {dst: float(f) for (_, dst), f in zip(fap_links, relay.flow_mbps, strict=True)}


def _position(vehicle: Any) -> np.ndarray:
    """A vehicle's position; ``Multirotor.position_m()`` is cheaper than building its state."""
    fast = getattr(vehicle, "position_m", None)
    if callable(fast):
        return np.asarray(fast(), dtype=float)
    return np.asarray(vehicle.state.position_m, dtype=float)
