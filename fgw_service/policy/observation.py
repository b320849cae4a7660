"""The observation builder, shared by the gymnasium env and the daemon.

Owns the observation vector: its layout, normalisation and bounds. Which node is the FGW, the
Backhaul and each FAP is the topology's (:meth:`ObservationBuilder.from_positions`).

As in the paper, the policy sees the FGW's coordinates, its distance to every peer (the Backhaul,
then each FAP in the scenario's order) and, in the asymmetric and moving-FAP scenarios, the
throughput each link delivered over the last decision interval (bytes received in it). The vector
is normalised for learning; :meth:`ObservationBuilder.raw` gives the same quantities in metres and
Mbit/s for ``info`` and the flight record.

Layout (``n`` FAPs, ``k = n + 1`` links: Backhaul -> FGW, then FGW -> each FAP)::

    [x / width, y / height, d_backhaul / diag, d_fap_1 / diag, ..., d_fap_n / diag,
     T_link_1 / scale, ..., T_link_k / scale,          # the throughputs only if included
     (sx - x) / lead, (sy - y) / lead]                 # the setpoint's lead, only if included

The setpoint's lead is this project's addition to the paper's observation: the paper's FGW
reached each setpoint within the decision interval, ours flies there under JSBSim and may lag
up to the shim's ``max_lead_m``; without the lead the policy could not tell a vehicle at rest
from one still under way to a setpoint 50 m ahead (the state would not be Markov).

``diag`` is the venue's diagonal and ``scale`` the throughput scale (by default the offered load).
Positions outside the venue and throughputs above the scale give values beyond [0, 1]; the
observation space is bounded at [-1, 2] to cover the venue margin.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from fgw_service.config import Scenario
from fgw_service.policy.actions import Action
from fgw_service.policy.geometry import as_xy
from fgw_service.topology import Topology

__all__ = ["ObservationBuilder", "RawObservation", "policy_mismatch"]

LOW, HIGH = -1.0, 2.0


@dataclass(frozen=True)
class RawObservation:
    """The observation's quantities in physical units."""

    fgw_xy_m: tuple[float, float]
    distances_m: tuple[float, ...]  # to the Backhaul, then each FAP
    throughputs_mbps: tuple[float, ...] | None  # per link, or None when not observed
    setpoint_m: tuple[float, float] | None = None  # the FGW's setpoint, when observed

    def as_dict(self) -> dict:
        """A JSON-ready mapping."""
        return {
            "fgw_xy_m": list(self.fgw_xy_m),
            "distances_m": list(self.distances_m),
            "throughputs_mbps": (
                None if self.throughputs_mbps is None else list(self.throughputs_mbps)
            ),
            "setpoint_m": None if self.setpoint_m is None else list(self.setpoint_m),
        }


class ObservationBuilder:
    """Builds the policy's observation vector from positions and link throughputs.

    Args:
        width_m, height_m: the venue.
        n_faps: how many FAPs the scenario has (one link per FAP plus the backhaul link).
        include_throughput: whether per-link throughput is part of the observation.
        throughput_scale_mbps: divides throughputs (the offered load, 70 Mbit/s in the paper).
        setpoint_lead_m: when given, the setpoint's offset from the FGW divided by this is part
            of the observation (the action shim's ``max_lead_m``).
        topology: the scenario's topology, which :meth:`from_positions` reads the nodes'
            positions by (:meth:`for_scenario` sets it).
    """

    def __init__(
        self,
        width_m: float,
        height_m: float,
        n_faps: int,
        include_throughput: bool,
        throughput_scale_mbps: float = 70.0,
        setpoint_lead_m: float | None = None,
        topology: Topology | None = None,
    ) -> None:
        if not (width_m > 0 and height_m > 0):
            raise ValueError(f"width_m and height_m must be positive, got {width_m}, {height_m}")
        if not (isinstance(n_faps, int) and n_faps >= 1):
            raise ValueError(f"n_faps must be an integer >= 1, got {n_faps!r}")
        if not (math.isfinite(throughput_scale_mbps) and throughput_scale_mbps > 0):
            raise ValueError(f"throughput_scale_mbps must be positive, got {throughput_scale_mbps}")
        self.width_m = float(width_m)
        self.height_m = float(height_m)
        self.n_faps = n_faps
        self.include_throughput = include_throughput
        self.throughput_scale_mbps = float(throughput_scale_mbps)
        if setpoint_lead_m is not None and not (
            math.isfinite(setpoint_lead_m) and setpoint_lead_m > 0
        ):
            raise ValueError(f"setpoint_lead_m must be positive or None, got {setpoint_lead_m}")
        self.setpoint_lead_m = setpoint_lead_m
        self.diag_m = math.hypot(width_m, height_m)
        if topology is not None and len(topology.faps) != n_faps:
            raise ValueError(f"topology has {len(topology.faps)} FAPs, n_faps is {n_faps}")
        self.topology = topology

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> ObservationBuilder:
        """The builder a scenario's policy was trained with (the env and the daemon use this)."""
        s = scenario
        topology = Topology.from_scenario(s)
        lead = (
            (s.episode.max_lead_m or 2 * s.episode.step_m)
            if s.observation.include_setpoint
            else None
        )
        return cls(
            s.venue.width_m,
            s.venue.height_m,
            n_faps=len(topology.faps),
            include_throughput=s.observation.include_throughput,
            throughput_scale_mbps=s.observation.throughput_scale_mbps,
            setpoint_lead_m=lead,
            topology=topology,
        )

    @property
    def size(self) -> int:
        """Length of the observation vector."""
        links = (1 + self.n_faps) if self.include_throughput else 0
        return 2 + (1 + self.n_faps) + links + (2 if self.setpoint_lead_m is not None else 0)

    @property
    def names(self) -> list[str]:
        """A name for each entry of the vector, in order."""
        names = ["x", "y", "d_backhaul"] + [f"d_fap{i + 1}" for i in range(self.n_faps)]
        if self.include_throughput:
            names += ["t_backhaul_fgw"] + [f"t_fgw_fap{i + 1}" for i in range(self.n_faps)]
        if self.setpoint_lead_m is not None:
            names += ["lead_x", "lead_y"]
        return names

    def raw(
        self,
        fgw_xy_m: Sequence[float],
        backhaul_xy_m: Sequence[float],
        fap_xy_m: Sequence[Sequence[float]],
        throughputs_mbps: Sequence[float] | None = None,
        setpoint_m: Sequence[float] | None = None,
    ) -> RawObservation:
        """The observation in physical units; validates every input."""
        fgw = as_xy(fgw_xy_m, "fgw_xy_m")
        peers = [as_xy(backhaul_xy_m, "backhaul_xy_m")]
        if len(fap_xy_m) != self.n_faps:
            raise ValueError(f"fap_xy_m must hold {self.n_faps} positions, got {len(fap_xy_m)}")
        peers += [as_xy(p, f"fap_xy_m[{i}]") for i, p in enumerate(fap_xy_m)]
        distances = tuple(math.hypot(fgw[0] - p[0], fgw[1] - p[1]) for p in peers)
        tput = None
        if self.include_throughput:
            if throughputs_mbps is None or len(throughputs_mbps) != 1 + self.n_faps:
                raise ValueError(
                    f"throughputs_mbps must hold {1 + self.n_faps} link throughputs, "
                    f"got {throughputs_mbps!r}"
                )
            tput = tuple(float(t) for t in throughputs_mbps)
            if not all(math.isfinite(t) and t >= 0 for t in tput):
                raise ValueError(f"throughputs_mbps must be finite and >= 0, got {tput}")
        setpoint = None
        if self.setpoint_lead_m is not None:
            if setpoint_m is None:
                raise ValueError("setpoint_m is needed: the observation includes the lead")
            setpoint = as_xy(setpoint_m, "setpoint_m")
        return RawObservation(fgw, distances, tput, setpoint)

    def vector(self, raw: RawObservation) -> np.ndarray:
        """The normalised float32 observation for the policy, clipped to [LOW, HIGH]."""
        values = [raw.fgw_xy_m[0] / self.width_m, raw.fgw_xy_m[1] / self.height_m]
        values += [d / self.diag_m for d in raw.distances_m]
        if self.include_throughput:
            assert raw.throughputs_mbps is not None
            values += [t / self.throughput_scale_mbps for t in raw.throughputs_mbps]
        if self.setpoint_lead_m is not None:
            assert raw.setpoint_m is not None
            values += [(raw.setpoint_m[i] - raw.fgw_xy_m[i]) / self.setpoint_lead_m for i in (0, 1)]
        return np.clip(np.asarray(values, dtype=np.float32), LOW, HIGH)

    def build(
        self,
        fgw_xy_m: Sequence[float],
        backhaul_xy_m: Sequence[float],
        fap_xy_m: Sequence[Sequence[float]],
        throughputs_mbps: Sequence[float] | None = None,
        setpoint_m: Sequence[float] | None = None,
    ) -> tuple[np.ndarray, RawObservation]:
        """Both views at once: the normalised vector and the raw quantities."""
        raw = self.raw(fgw_xy_m, backhaul_xy_m, fap_xy_m, throughputs_mbps, setpoint_m)
        return self.vector(raw), raw

    def from_positions(
        self,
        positions_m: Mapping[str, Sequence[float]],
        throughputs_mbps: Sequence[float] | None = None,
        setpoint_m: Sequence[float] | None = None,
    ) -> tuple[np.ndarray, RawObservation]:
        """:meth:`build` from every node's position by name (x, y first), the nodes read by
        the topology; ``throughputs_mbps`` (per link) is used only when observed."""
        if self.topology is None:
            raise ValueError("from_positions needs the topology: build with for_scenario()")
        topo = self.topology
        return self.build(
            positions_m[topo.fgw.name][:2],
            positions_m[topo.backhaul.name][:2],
            [positions_m[f.name][:2] for f in topo.faps],
            throughputs_mbps if self.include_throughput else None,
            setpoint_m,
        )


def policy_mismatch(policy, scenario: Scenario, name: str = "policy") -> str | None:
    """Why a trained policy cannot fly ``scenario`` (its observation or action space differs
    from the scenario's env: a policy trained on another scenario), in one line naming it as
    ``name``; ``None`` when it fits."""
    builder = ObservationBuilder.for_scenario(scenario)
    shape = getattr(getattr(policy, "observation_space", None), "shape", None)
    if shape is not None and tuple(shape) != (builder.size,):
        return (
            f"{name}: it observes vectors of shape {tuple(shape)}, scenario {scenario.name!r} "
            f"gives {builder.size} values ({', '.join(builder.names)}): a policy trained on "
            "another scenario?"
        )
    n = getattr(getattr(policy, "action_space", None), "n", None)
    if n is not None and int(n) != len(Action):
        return (
            f"{name}: it chooses among {int(n)} actions, scenario {scenario.name!r}'s env has "
            f"{len(Action)} ({', '.join(a.name for a in Action)})"
        )
    return None
