"""The paper's preliminary study: the FGW swept along the Backhaul-FAP diagonal, no agent.

The FGW starts at ``sweep.start_m`` and every ``sweep.dwell_s`` jumps by ``sweep.step_m`` (the
paper: from (25, 25) to (975, 975), 25 m on x and y every second) while each link carries its
saturated flow; the links keep their state (Minstrel-HT's memory) from one position to the next,
so the figures show the lag the paper's Figs. 3-4 show: throughput per node and SNR per node
along the way.

Owns the sweep's protocol, table and figures; the links, their peers and receivers are the
topology's, the path's sampling the world's.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from fgw_service.atomic import atomic_write_text
from fgw_service.config import Scenario
from fgw_service.report import plot_series
from fgw_service.topology import Topology
from fgw_service.world import SAMPLE_INTERVAL_S, make_link

__all__ = ["run_sweep"]


def run_sweep(scenario: Scenario, out_dir: str | Path, seed: int = 0) -> dict[str, Any]:
    """Run the sweep; write ``sweep.csv``, ``sweep.json`` and the two figures into ``out_dir``."""
    sw = scenario.sweep
    if sw is None:
        raise ValueError(f"scenario {scenario.name!r} has no 'sweep' block to run")
    s = scenario
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    topo = Topology.from_scenario(s)
    links = [make_link(topo, i, int(rng.integers(2**31))) for i in range(len(topo.links))]
    where = {n.name: np.asarray(s.position3_m(n), dtype=float) for n in topo.fgw_peers}
    z = s.venue.altitude_m
    start = np.array([sw.start_m[0], sw.start_m[1], z], dtype=float)
    step = np.array([sw.step_m[0], sw.step_m[1], 0.0], dtype=float)
    n_samples = max(1, int(round(sw.dwell_s / SAMPLE_INTERVAL_S)))
    receivers = topo.receivers
    rows = []
    for k in range(sw.steps):
        fgw = where[topo.fgw.name] = start + k * step
        row: dict[str, Any] = {"t_s": round((k + 1) * sw.dwell_s, 6), "x_m": fgw[0], "y_m": fgw[1]}
        for link, d, rx in zip(links, topo.distances_m(where), receivers, strict=True):
            d = float(d)
            rep = link.advance(np.full(n_samples, d), SAMPLE_INTERVAL_S)
            row[f"{rx}_distance_m"] = round(d, 3)
            row[f"{rx}_throughput_mbps"] = round(rep.throughput_mbps, 4)
            row[f"{rx}_snr_db"] = round(rep.mean_snr_db, 3)
            row[f"{rx}_mcs"] = rep.dominant_mcs
        rows.append(row)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out / "sweep.csv", buf.getvalue())
    t = [r["t_s"] for r in rows]
    for quantity, column, label in (
        ("throughput", "throughput_mbps", "throughput (Mbit/s)"),
        ("snr", "snr_db", "SNR (dB)"),
    ):
        plot_series(
            out / f"sweep_{quantity}.png",
            t,
            {rx: [r[f"{rx}_{column}"] for r in rows] for rx in receivers},
            "time (s)",
            label,
            title=f"{s.name}: {label.split(' (')[0]} per node along the sweep",
        )
    result = {"scenario": s.name, "seed": seed, "rows": rows}
    atomic_write_text(out / "sweep.json", json.dumps(result, indent=1) + "\n")
    return result
