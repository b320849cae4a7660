"""Several vehicles on one clock, advanced in lock-step, with the flown path sampled."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from fgw_service.flight.vehicle import Multirotor

__all__ = ["Fleet", "Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """Positions sampled along the flown paths.

    Attributes:
        times_s: sample times, shape (n_samples,): the end of each sample interval.
        positions_m: venue ENU positions, shape (n_samples, n_vehicles, 3).
    """

    times_s: np.ndarray
    positions_m: np.ndarray

    def __iter__(self) -> Iterator[np.ndarray]:
        """Unpack as ``times_s, positions_m = fleet.advance(...)``."""
        return iter((self.times_s, self.positions_m))

    def distances_m(self, i: int, j: int) -> np.ndarray:
        """Distance between vehicles ``i`` and ``j`` at every sample, shape (n_samples,)."""
        return np.linalg.norm(self.positions_m[:, i] - self.positions_m[:, j], axis=-1)


class Fleet:
    """Vehicles that share one simulation clock.

    Args:
        vehicles: the vehicles, all at the same simulation time and the same JSBSim rate.
    """

    def __init__(self, vehicles: Sequence[Multirotor]) -> None:
        vehicles = list(vehicles)
        if not vehicles:
            raise ValueError("vehicles must not be empty")
        for i, v in enumerate(vehicles):
            if not isinstance(v, Multirotor):
                raise TypeError(f"vehicles[{i}] must be a Multirotor, got {type(v).__name__}")
        rates = {v.sim_rate_hz for v in vehicles}
        if len(rates) != 1:
            raise ValueError(f"vehicles must share one sim_rate_hz, got {sorted(rates)}")
        times = {round(v.time_s, 9) for v in vehicles}
        if len(times) != 1:
            raise ValueError(f"vehicles must start at one simulation time, got {sorted(times)}")
        if len({id(v) for v in vehicles}) != len(vehicles):
            raise ValueError("vehicles must be distinct objects")
        self.vehicles = vehicles
        self._sim_rate_hz = vehicles[0].sim_rate_hz

    def __len__(self) -> int:
        return len(self.vehicles)

    def __iter__(self) -> Iterator[Multirotor]:
        return iter(self.vehicles)

    def __getitem__(self, i: int) -> Multirotor:
        return self.vehicles[i]

    @property
    def time_s(self) -> float:
        """The fleet's clock."""
        return self.vehicles[0].time_s

    def positions_m(self) -> np.ndarray:
        """Every vehicle's true ENU position now, shape (n_vehicles, 3)."""
        return np.array([v.position_m() for v in self.vehicles])

    def advance(self, duration_s: float, sample_interval_s: float | None = None) -> Trajectory:
        """Advance every vehicle by ``duration_s`` in lock-step and sample the flown paths.

        Each vehicle is stepped one sample interval at a time (the vehicles do not interact, so
        this is lock-step to the sample); ``sample_interval_s`` defaults to ``duration_s`` and
        must divide it into whole JSBSim steps. Samples are taken at the end of every interval.
        """
        for name, value in (("duration_s", duration_s), ("sample_interval_s", sample_interval_s)):
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise TypeError(f"{name} must be a number, got {value!r}")
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")
        if sample_interval_s is None:
            sample_interval_s = duration_s
        steps_per_sample = round(sample_interval_s * self._sim_rate_hz)
        n_samples = round(duration_s / sample_interval_s)
        exact = sample_interval_s * self._sim_rate_hz
        if steps_per_sample < 1 or abs(steps_per_sample - exact) > 1e-6:
            raise ValueError(
                f"sample_interval_s ({sample_interval_s:g}) must be a whole number of JSBSim "
                f"steps (1/{self._sim_rate_hz:g} s)"
            )
        if n_samples < 1 or abs(n_samples * sample_interval_s - duration_s) > 1e-9 * max(
            1.0, duration_s
        ):
            raise ValueError(
                f"duration_s ({duration_s:g}) must be a whole number of sample intervals "
                f"({sample_interval_s:g} s)"
            )
        times0 = {round(v.time_s * self._sim_rate_hz) for v in self.vehicles}
        if len(times0) != 1:
            raise ValueError(
                "the fleet's vehicles are no longer on one clock (one was advanced alone): "
                f"times {[v.time_s for v in self.vehicles]}"
            )
        positions = np.empty((n_samples, len(self.vehicles), 3))
        times = np.empty(n_samples)
        for k in range(n_samples):
            for j, v in enumerate(self.vehicles):
                v._steps(steps_per_sample)
                positions[k, j] = v.position_m()
            times[k] = self.vehicles[0].time_s
        return Trajectory(times_s=times, positions_m=positions)
