"""The paper's baselines: geometric positioning rules that ignore rate adaptation.

Each baseline picks a target point from the nodes' current positions and flies the FGW there in
a straight line on the 25 m grid, through the same action shim as the learnt policy, so every
positioning method moves under the same rules and flight limits:

* ``equal_snr`` (the paper's asymmetric baseline, its Eq. 4): the point on the Backhaul-FAP
  segment where the SNR at the FGW (from the Backhaul) equals the SNR at the FAP (from the FGW),
  computed from the links' transmit powers, gains and Friis frequencies;
* ``midpoint`` (moving FAP): follow the FAP while keeping equal distances to it and the
  Backhaul, i.e. the midpoint of the two;
* ``centroid`` (two FAPs): the geometric centre of the Backhaul and every FAP.

A straight flight on the grid is a staircase: each decision moves along the axis with more cells
still to go, so the path hugs the straight line to the target.

Owns these rules and the grid move towards a point (:func:`grid_action_towards`); which link
is which comes from the topology.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from fgw_service.config import Scenario
from fgw_service.policy.actions import Action
from fgw_service.topology import Topology
from fgw_service.world import link_snr_db

__all__ = ["BASELINES", "Baseline", "equal_snr_point", "grid_action_towards"]


def grid_action_towards(
    setpoint_m: tuple[float, float],
    target_m: tuple[float, float],
    step_m: float,
    anchor_m: tuple[float, float] | None = None,
) -> Action:
    """The grid move that brings ``setpoint_m`` one cell nearer the cell nearest ``target_m``.

    Of the (at most two) useful moves, the one whose new setpoint lies nearest the straight
    line from ``anchor_m`` (default: the setpoint) to the target is taken, so a sequence of
    moves traces that line as a staircase, as a straight flight on the grid does.
    """
    sx, sy = round(setpoint_m[0] / step_m), round(setpoint_m[1] / step_m)
    tx, ty = round(target_m[0] / step_m), round(target_m[1] / step_m)
    dx, dy = tx - sx, ty - sy
    if dx == 0 and dy == 0:
        return Action.SAME
    ax, ay = (sx, sy) if anchor_m is None else (anchor_m[0] / step_m, anchor_m[1] / step_m)
    lx, ly = tx - ax, ty - ay
    norm = math.hypot(lx, ly) or 1.0

    def off_line(cx: float, cy: float) -> float:
        return abs((cx - ax) * ly - (cy - ay) * lx) / norm

    moves = []
    if dx:
        moves.append(
            (
                off_line(sx + math.copysign(1, dx), sy),
                -abs(dx),
                Action.RIGHT if dx > 0 else Action.LEFT,
            )
        )
    if dy:
        moves.append(
            (
                off_line(sx, sy + math.copysign(1, dy)),
                -abs(dy),
                Action.UP if dy > 0 else Action.DOWN,
            )
        )
    return min(moves)[2]


def equal_snr_point(
    scenario: Scenario, backhaul_m: np.ndarray, fap_m: np.ndarray
) -> tuple[float, float]:
    """The point on the Backhaul-FAP segment where both links' SNRs are equal (paper, Eq. 4).

    With Friis at one frequency this is ``d1 / d2 = 10^((P_bh - P_fgw) / 20)``; solved here by
    bisection so that different gains and Friis frequencies per link are honoured too.
    """
    topo = Topology.from_scenario(scenario)
    if len(topo.faps) != 1:
        raise ValueError("equal_snr_point needs a scenario with exactly one FAP")
    link_in = topo.links[topo.backhaul_link].settings
    link_out = topo.links[topo.fap_links[0]].settings
    a, b = np.asarray(backhaul_m[:2], float), np.asarray(fap_m[:2], float)
    total = float(np.linalg.norm(b - a))
    if total == 0.0:
        return (float(a[0]), float(a[1]))
    lo, hi = 0.0, 1.0  # fraction of the way from the Backhaul to the FAP
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        # SNR at the FGW falls and SNR at the FAP rises as the FGW moves away from the Backhaul
        if link_snr_db(link_in, mid * total) > link_snr_db(link_out, (1 - mid) * total):
            lo = mid
        else:
            hi = mid
    p = a + 0.5 * (lo + hi) * (b - a)
    return (float(p[0]), float(p[1]))


class Baseline:
    """A geometric positioning rule flown on the grid.

    Args:
        name: one of :data:`BASELINES`.
        scenario: the scenario being flown.
    """

    def __init__(self, name: str, scenario: Scenario) -> None:
        if name not in BASELINES:
            raise ValueError(f"baseline must be one of {sorted(BASELINES)}, got {name!r}")
        if name == "equal_snr" and len(scenario.faps) != 1:
            raise ValueError("baseline 'equal_snr' needs a scenario with exactly one FAP")
        self.name = name
        self.scenario = scenario
        self._anchor: tuple[float, float] | None = None
        self._anchored_target: tuple[float, float] | None = None

    def target_m(self, positions_m: Mapping[str, np.ndarray]) -> tuple[float, float]:
        """Where the rule wants the FGW, given every node's current position."""
        s = self.scenario
        backhaul = np.asarray(positions_m[s.backhaul.name][:2], float)
        faps = [np.asarray(positions_m[f.name][:2], float) for f in s.faps]
        if self.name == "equal_snr":
            return equal_snr_point(s, backhaul, faps[0])
        # midpoint (one FAP: equal distances to it and the Backhaul) and centroid are both the
        # mean of the nodes' positions; they differ in the scenarios they serve
        p = np.mean([backhaul, *faps], axis=0)
        return (float(p[0]), float(p[1]))

    def act(self, setpoint_m: tuple[float, float], positions_m: Mapping[str, np.ndarray]) -> Action:
        """The next action: one grid move along the straight line to the target, Same there.

        The line starts where the flight towards the current target began; a target that moved
        by more than a cell (a moving FAP) starts a new line from the present setpoint.
        """
        target = self.target_m(positions_m)
        step = self.scenario.episode.step_m
        moved = self._anchored_target is None or math.dist(target, self._anchored_target) > step
        if moved:
            self._anchor, self._anchored_target = tuple(setpoint_m), target
        return grid_action_towards(setpoint_m, target, step, anchor_m=self._anchor)


BASELINES = ("equal_snr", "midpoint", "centroid")
