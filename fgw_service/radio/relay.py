"""Two-hop relay composition: Backhaul -> FGW -> each FAP, on independent channels.

The sharing rule. The Backhaul sends every FAP flow through one Wi-Fi device, one MAC queue
(drop-tail FIFO, 500 packets) and one rate manager; the FGW forwards each flow (IP forwarding)
on its own FGW -> FAP link, each on its own channel (the paper's independent channels), so the
hops do not contend for air time. With every flow offered more than the backhaul can carry, the
backhaul queue is always full and admits packets in proportion to their arrival rates, so flow
``i`` receives the fraction ``offered_i / sum(offered)`` of the backhaul's delivered
throughput, whatever happens downstream (nothing tells the Backhaul that a FAP hop is slower).
A flow then gets the smaller of its backhaul share and what its own FGW -> FAP hop can carry:

    flow_i = min(share_i * C_backhaul, C_fap_i),   share_i = offered_i / sum_j offered_j

Backhaul capacity left unused by a slow FAP hop is not redistributed (it is spent carrying
packets that the FGW then drops). When the offered loads are below the backhaul capacity,
each flow's backhaul share is its offered load.

``RelayChain`` runs the links: the backhaul saturated with the sum of the offered loads, each
FAP hop with its own flow's load, and applies the rule per interval.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .link import IntervalReport, Link


@dataclass(frozen=True)
class RelayReport:
    """Per-flow result of one relay interval.

    Attributes:
        flow_mbps: end-to-end throughput of each FAP flow, Mbit/s.
        backhaul_share_mbps: each flow's share of the backhaul's delivered throughput, Mbit/s.
        fap_capacity_mbps: what each FGW -> FAP hop delivered (its capacity), Mbit/s.
        bottleneck: per flow, ``"backhaul"`` or ``"fap"``.
        backhaul: the backhaul link's interval report (``None`` when given as numbers).
        faps: the FAP links' interval reports (empty when given as numbers).
    """

    flow_mbps: tuple[float, ...]
    backhaul_share_mbps: tuple[float, ...]
    fap_capacity_mbps: tuple[float, ...]
    bottleneck: tuple[str, ...]
    backhaul: IntervalReport | None = None
    faps: tuple[IntervalReport, ...] = ()

    @property
    def total_mbps(self) -> float:
        """Sum of the flows' throughputs, Mbit/s."""
        return float(sum(self.flow_mbps))


def relay_throughput(
    backhaul_mbps: float,
    fap_mbps: Sequence[float],
    offered_mbps: Sequence[float] | None = None,
) -> RelayReport:
    """Apply the sharing rule to measured hop throughputs.

    Args:
        backhaul_mbps: throughput the Backhaul -> FGW link delivered, Mbit/s.
        fap_mbps: throughput each FGW -> FAP hop can deliver, Mbit/s.
        offered_mbps: load offered by each flow (default: equal loads).
    """
    caps = [float(x) for x in fap_mbps]
    if not caps:
        raise ValueError("fap_mbps: at least one FAP flow is needed")
    if not np.isfinite(backhaul_mbps) or backhaul_mbps < 0:
        raise ValueError(f"backhaul_mbps: must be finite and >= 0, got {backhaul_mbps}")
    if any((not np.isfinite(c)) or c < 0 for c in caps):
        raise ValueError("fap_mbps: throughputs must be finite and >= 0")
    offered = [1.0] * len(caps) if offered_mbps is None else [float(x) for x in offered_mbps]
    if len(offered) != len(caps):
        raise ValueError("offered_mbps: needs one value per FAP flow")
    if any((not np.isfinite(o)) or o <= 0 for o in offered):
        raise ValueError("offered_mbps: loads must be finite and > 0")
    total = sum(offered)
    if offered_mbps is not None and total <= backhaul_mbps:
        shares = list(offered)
    else:
        shares = [backhaul_mbps * o / total for o in offered]
    flows = [min(s, c) for s, c in zip(shares, caps, strict=True)]
    neck = ["backhaul" if s <= c else "fap" for s, c in zip(shares, caps, strict=True)]
    return RelayReport(tuple(flows), tuple(shares), tuple(caps), tuple(neck))


class RelayChain:
    """A Backhaul -> FGW link and one FGW -> FAP link per flow, advanced together.

    Args:
        backhaul: the Backhaul -> FGW link; build it with the sum of the flows' offered loads.
        faps: one FGW -> FAP link per flow, each with its flow's offered load.
    """

    def __init__(self, backhaul: Link, faps: Sequence[Link]) -> None:
        if not isinstance(backhaul, Link):
            raise TypeError("backhaul: expected a Link")
        if not faps or not all(isinstance(f, Link) for f in faps):
            raise TypeError("faps: expected a non-empty sequence of Link")
        self.backhaul = backhaul
        self.faps = list(faps)

    def advance(self, backhaul_distances_m: ArrayLike, fap_distances_m: Sequence[ArrayLike],
                sample_interval_s: float) -> RelayReport:
        """Advance every hop over the same interval and compose the flows."""
        if len(fap_distances_m) != len(self.faps):
            raise ValueError("fap_distances_m: needs one distance sequence per FAP link")
        b = self.backhaul.advance(backhaul_distances_m, sample_interval_s)
        reps = [f.advance(dd, sample_interval_s)
                for f, dd in zip(self.faps, fap_distances_m, strict=True)]
        offered = [f.offered_load_mbps for f in self.faps]
        rule = relay_throughput(b.throughput_mbps, [r.throughput_mbps for r in reps], offered)
        return RelayReport(rule.flow_mbps, rule.backhaul_share_mbps, rule.fap_capacity_mbps,
                           rule.bottleneck, b, tuple(reps))
