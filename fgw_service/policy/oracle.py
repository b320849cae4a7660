"""The oracle: the best any positioning could do, found by exhaustive search of the grid.

For every cell of the scenario's grid (25 m by default) the oracle places the FGW there with the
FAPs at their final positions, lets every link settle (Minstrel-HT included) and measures its
steady-state throughput; it reports the cell with the highest **minimum throughput among the
nodes the objective balances** (the FGW and the FAP for the SNR-balance scenarios, every FAP's
end-to-end throughput for the throughput-balance one), and the reward-optimal cell too. Settled
throughput is step-like in distance, so many cells come within 1 % of the best minimum (the
plateau, whose size is reported); of those, the oracle's cell is the one the reward ranks first.

A link's settled throughput depends only on its length, so each link's throughput-distance curve
is measured once on a fine distance grid and interpolated per cell: a 41 x 41 grid costs a few
thousand link-seconds instead of millions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fgw_service.config import Scenario
from fgw_service.policy.rewards import balance_reward, balanced_nodes
from fgw_service.radio import relay_throughput, sweep
from fgw_service.world import link_params, link_snr_db, offered_load_mbps

__all__ = ["OracleResult", "oracle", "settled_curve"]

#: the settled curves: a fresh link per distance, warmed up, then measured (whole seconds)
CURVE_STEP_M = 5.0
WARMUP_S = 3
MEASURE_S = 5
#: cells whose minimum throughput is within this fraction of the best form the optimal plateau
PLATEAU = 0.01


def settled_curve(scenario: Scenario, link_index: int, max_distance_m: float, seed: int = 0):
    """Distances (every ``CURVE_STEP_M``) and the link's settled throughput at each, Mbit/s."""
    settings = scenario.links[link_index]
    d_grid = sweep.distances(CURVE_STEP_M, max_distance_m + CURVE_STEP_M, CURVE_STEP_M)
    points = sweep.curve(
        link_params(settings),
        [1.0, *d_grid],
        seconds=MEASURE_S,
        warmup_s=WARMUP_S,
        rate_manager=settings.rate_manager,
        error_model=settings.error_model,
        seed=seed,
        offered_load_mbps=offered_load_mbps(scenario, link_index),
        packet_bytes=settings.packet_bytes,
    )
    return (
        np.array([p.distance_m for p in points]),
        np.array([p.mean_mbps for p in points]),
    )


@dataclass(frozen=True)
class OracleResult:
    """The oracle's best cells and what they achieve."""

    cell_m: tuple[float, float]
    min_throughput_mbps: float
    throughputs_mbps: dict[str, float]
    reward_cell_m: tuple[float, float]
    reward_cell_min_throughput_mbps: float
    reward_cell_reward: float
    nodes: list[str]
    plateau_cells: int

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "cell_m": list(self.cell_m),
            "min_throughput_mbps": self.min_throughput_mbps,
            "throughputs_mbps": self.throughputs_mbps,
            "reward_cell_m": list(self.reward_cell_m),
            "reward_cell_min_throughput_mbps": self.reward_cell_min_throughput_mbps,
            "reward_cell_reward": self.reward_cell_reward,
            "balanced_nodes": self.nodes,
            "plateau_cells": self.plateau_cells,
        }


def oracle(scenario: Scenario, seed: int = 0) -> OracleResult:
    """Search every grid cell for the best settled minimum throughput (see module docstring)."""
    s = scenario
    step = s.episode.step_m
    xs = np.arange(0.0, s.venue.width_m + 1e-9, step)
    ys = np.arange(0.0, s.venue.height_m + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    cells = np.stack([gx.ravel(), gy.ravel()], axis=1)
    final = {s.backhaul.name: np.asarray(s.position3_m(s.backhaul)[:2])}
    for fap in s.faps:
        final[fap.name] = np.asarray(s.final_position3_m(fap)[:2])
    diag = float(np.hypot(s.venue.width_m, s.venue.height_m))
    link_mbps, link_snr = [], []
    for i, link in enumerate(s.links):
        peer = link.source if link.sink == s.fgw.name else link.sink
        dist = np.linalg.norm(cells - final[peer], axis=1)
        d_grid, t_grid = settled_curve(s, i, diag, seed=seed + 1000 * i)
        link_mbps.append(np.interp(dist, d_grid, t_grid))
        link_snr.append(link_snr_db(link, np.maximum(dist, 1.0)))
    link_mbps = np.stack(link_mbps, axis=1)  # (cells, links)
    if s.traffic.mode == "relayed":
        offered = [link.offered_load_mbps for link in s.links[1:]]
        fap_mbps = np.array(
            [relay_throughput(row[0], row[1:], offered).flow_mbps for row in link_mbps]
        )
    else:
        fap_mbps = link_mbps[:, 1:]
    nodes = balanced_nodes(s)
    balanced = fap_mbps if s.traffic.mode == "relayed" else link_mbps
    mins = balanced.min(axis=1)
    values = np.stack(link_snr, axis=1) if s.reward.kind == "snr_balance" else balanced
    w = s.reward.imbalance_weight
    rewards = np.array([balance_reward(v, w) for v in values])
    # settled throughput is step-like in distance (one MCS per band), so many cells tie: take
    # the near-optimal plateau (within PLATEAU of the best) and, in it, the best-rewarded cell
    plateau = np.flatnonzero(mins >= (1.0 - PLATEAU) * mins.max())
    best = int(plateau[np.argmax(rewards[plateau])])
    best_r = int(np.argmax(rewards))
    return OracleResult(
        cell_m=(float(cells[best, 0]), float(cells[best, 1])),
        min_throughput_mbps=float(mins[best]),
        throughputs_mbps={n: float(v) for n, v in zip(nodes, balanced[best], strict=True)},
        reward_cell_m=(float(cells[best_r, 0]), float(cells[best_r, 1])),
        reward_cell_min_throughput_mbps=float(mins[best_r]),
        reward_cell_reward=float(rewards[best_r]),
        nodes=nodes,
        plateau_cells=int(plateau.size),
    )
