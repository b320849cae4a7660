"""The SITL's clock over the shared world: its cadence, and the radio seconds it publishes.

Owns only the SITL's timing: :class:`SitlWorld` ticks the shared
:class:`~fgw_service.world.World` (the same JSBSim models, limits, links and topology as
training) by ``step_s`` (the SITL's control and telemetry tick: the vehicles' autopilots run
between ticks), samples the flown positions every :data:`~fgw_service.world.SAMPLE_INTERVAL_S`
and, once per simulated second (:data:`RADIO_INTERVAL_S`), runs every link along that second's
path (:meth:`World.run_links <fgw_service.world.World.run_links>`), which also composes each
FAP's flow. Nothing here re-derives the flight, the link distances or the relaying.

A vehicle whose flight model raises is marked failed: it stops advancing (frozen where it was),
the failure is returned to the caller to be reported, and every other vehicle flies on.
"""

from __future__ import annotations

import copy
import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fgw_service.world import SAMPLE_INTERVAL_S, World

__all__ = ["SitlWorld", "RadioSecond", "RADIO_INTERVAL_S"]

log = logging.getLogger("sitl.world")

#: The links are run, and their metrics published, once per simulated second.
RADIO_INTERVAL_S = 1.0


@dataclass(frozen=True)
class RadioSecond:
    """One second of every link: the reports and the distances they were computed from."""

    time_s: float
    reports: list[Any]  # IntervalReport per link, in the scenario's order
    distances_m: list[np.ndarray] = field(repr=False)  # per link, one value per sample
    #: per FAP vehicle index, the throughput its flow received: its own link's with per-link
    #: traffic, the relay composition of both hops with relayed traffic (the topology's)
    flows_mbps: dict[int, float] = field(default_factory=dict)


class SitlWorld:
    """The shared world ticked at the SITL's cadence, the radio run once a second.

    Args:
        world: the shared simulation core (vehicles in the topology's order, FGW first).
        step_s: the clock's tick, s; must divide :data:`~fgw_service.world.SAMPLE_INTERVAL_S`.
    """

    def __init__(self, world: World, step_s: float = 0.05) -> None:
        if not (isinstance(step_s, int | float) and math.isfinite(step_s) and step_s > 0):
            raise ValueError(f"step_s must be a positive number, got {step_s!r}")
        per = SAMPLE_INTERVAL_S / step_s
        if abs(per - round(per)) > 1e-9 or round(per) < 1:
            raise ValueError(f"step_s ({step_s}) must divide {SAMPLE_INTERVAL_S} s")
        self.world = world
        self.topology = world.topology
        self.vehicles = world.vehicles
        self.names = [n.name for n in world.uavs]
        self.links = world.links
        self.step_s = float(step_s)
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
        """The scenario's shared world, ticked at ``step_s``."""
        return cls(World(scenario, seed=seed, airborne=airborne), step_s=step_s)

    @property
    def link_ends(self) -> list[tuple[int | None, int | None]]:
        """Per link, the (source, sink) vehicle indices; ``None`` is the Backhaul."""
        return [(link.source_vehicle, link.sink_vehicle) for link in self.topology.links]

    def warm_up(self) -> None:
        """Run a throw-away copy of every link once, so that the radio kernel's just-in-time
        compilation (seconds) happens before the vehicles are served, not in the middle of the
        first simulated second, when it would silence every heartbeat."""
        for link in self.links:
            copy.deepcopy(link).advance(np.full(self._samples_per_radio, 100.0),
                                        SAMPLE_INTERVAL_S)

    def positions_m(self) -> np.ndarray:
        """Every UAV's position now, shape (n, 3), venue ENU metres."""
        return self.world.vehicle_positions_m()

    def step(self) -> tuple[RadioSecond | None, dict[int, str]]:
        """Advance one tick; returns the radio second that ended (or None) and new failures."""
        new_failures: dict[int, str] = {}
        for i, exc in self.world.fly(self.step_s, frozen=self.failed).items():
            log.error("vehicle %s failed", self.names[i], exc_info=exc)
            self.failed[i] = new_failures[i] = f"{type(exc).__name__}: {exc}"
        self._step_count += 1
        self.time_s = self._t0 + self._step_count * self.step_s
        if self._step_count % self._steps_per_sample:
            return None, new_failures
        self._samples.append(self.positions_m())
        if len(self._samples) < self._samples_per_radio:
            return None, new_failures
        path = np.stack(self._samples)  # (samples, vehicles, 3)
        self._samples = []
        radio = self.world.run_links(path)
        flows = {
            self.topology.vehicle_index(fap.name): float(mbps)
            for fap, mbps in zip(self.topology.faps, radio.fap_throughputs_mbps, strict=True)
        }
        return RadioSecond(self.time_s, radio.reports, radio.distances_m, flows), new_failures
