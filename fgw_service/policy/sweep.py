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
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fgw_service.atomic import atomic_write_text
from fgw_service.config import Scenario
from fgw_service.jobs import Backend, Job, require_all, run_jobs
from fgw_service.progress import Progress, as_progress
from fgw_service.report import node_colors, plot_series
from fgw_service.topology import Topology
from fgw_service.world import SAMPLE_INTERVAL_S, make_link

__all__ = ["run_sweep", "sweep_links"]


def run_sweep(
    scenario: Scenario,
    out_dir: str | Path,
    seed: int = 0,
    progress: Progress | Callable[[str], None] | None = None,
    backend: Backend | None = None,
) -> dict[str, Any]:
    """Run the sweep; write ``sweep.csv``, ``sweep.json`` and the two figures into ``out_dir``
    (their paths in the result's ``files``). ``progress`` hears each position swept.

    The links do not share a channel, so each one's sweep is independent of the others': on a
    ``backend`` other than inline (:mod:`fgw_service.jobs`) each link is one job, with the same
    figures (each link's seed is drawn up front, in order); ``progress`` then hears each link."""
    sw = scenario.sweep
    if sw is None:
        raise ValueError(f"scenario {scenario.name!r} has no 'sweep' block to run")
    s = scenario
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    say = as_progress(progress)
    topo = Topology.from_scenario(s)
    positions = _positions(s)
    indices = list(range(len(topo.links)))
    if backend is None or backend.name == "inline":
        say.start(sw.steps, "positions", label="sweep")
        columns = sweep_links(s, seed, indices, say)
        say.close()
    else:
        say.start(len(indices), "links", label="sweep")
        jobs = [Job(f"link {topo.links[i].source}->{topo.links[i].sink}", sweep_links,
                    (s, seed, [i])) for i in indices]
        names = [j.name for j in jobs]
        results = require_all(
            run_jobs(jobs, backend, lambda name, _d, _t: say.advance(note=name))
        )
        say.close()
        columns = [results[name][0] for name in names]
    rows = []
    for k, fgw in enumerate(positions):
        row: dict[str, Any] = {"t_s": round((k + 1) * sw.dwell_s, 6), "x_m": fgw[0], "y_m": fgw[1]}
        for column in columns:
            row.update(column[k])
        rows.append(row)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    files = [atomic_write_text(out / "sweep.csv", buf.getvalue())]
    files += _figures(s, topo, rows, out)
    result = {"scenario": s.name, "seed": seed, "rows": rows}
    files.insert(1, atomic_write_text(out / "sweep.json", json.dumps(result, indent=1) + "\n"))
    return {**result, "files": files}


def _positions(s: Scenario) -> list[np.ndarray]:
    """The FGW's position (venue frame, m) at each step of the sweep."""
    sw = s.sweep
    assert sw is not None
    start = np.array([sw.start_m[0], sw.start_m[1], s.venue.altitude_m], dtype=float)
    step = np.array([sw.step_m[0], sw.step_m[1], 0.0], dtype=float)
    return [start + k * step for k in range(sw.steps)]


def sweep_links(
    scenario: Scenario, seed: int, indices: Sequence[int], say: Progress | None = None
) -> list[list[dict[str, Any]]]:
    """Sweep links ``indices`` of ``scenario``: per link, per position, its receiver's distance,
    throughput, SNR and dominant MCS. Every link's seed is drawn from ``seed`` in order, so a
    link's figures are the same swept alone or with the others (a job of :func:`run_sweep`)."""
    s = scenario
    sw = s.sweep
    assert sw is not None
    rng = np.random.default_rng(seed)
    topo = Topology.from_scenario(s)
    seeds = [int(rng.integers(2**31)) for _ in topo.links]
    links = {i: make_link(topo, i, seeds[i]) for i in indices}
    where = {n.name: np.asarray(s.position3_m(n), dtype=float) for n in topo.fgw_peers}
    n_samples = max(1, int(round(sw.dwell_s / SAMPLE_INTERVAL_S)))
    receivers = topo.receivers
    columns: list[list[dict[str, Any]]] = [[] for _ in indices]
    for fgw in _positions(s):
        where[topo.fgw.name] = fgw
        distances = topo.distances_m(where)
        for column, i in zip(columns, indices, strict=True):
            d = float(distances[i])
            rep = links[i].advance(np.full(n_samples, d), SAMPLE_INTERVAL_S)
            rx = receivers[i]
            column.append({
                f"{rx}_distance_m": round(d, 3),
                f"{rx}_throughput_mbps": round(rep.throughput_mbps, 4),
                f"{rx}_snr_db": round(rep.mean_snr_db, 3),
                f"{rx}_mcs": rep.dominant_mcs,
            })
        if say is not None:
            say.advance(note=f"FGW at ({fgw[0]:g}, {fgw[1]:g}) m")
    return columns


def _figures(s: Scenario, topo: Topology, rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """Throughput and SNR per node against the FGW's position along the sweep, as the paper's
    Figs. 3-4 read: on the diagonal, the FGW's x (= y); else the distance along the sweep."""
    sw = s.sweep
    assert sw is not None
    diagonal = sw.start_m[0] == sw.start_m[1] and sw.step_m[0] == sw.step_m[1]
    if diagonal:
        x = [float(r["x_m"]) for r in rows]
        xlabel = "FGW position on the diagonal, x = y (m)"
    else:
        x = [k * float(np.hypot(*sw.step_m)) for k in range(len(rows))]
        xlabel = f"FGW position: distance along the sweep from ({sw.start_m[0]:g}, " + (
            f"{sw.start_m[1]:g}) m (m)"
        )
    roles = {n.name: n.role.value for n in topo.nodes}
    colors = node_colors(roles)
    sources = dict(zip(topo.receivers, (link.source for link in topo.links), strict=True))
    label = {rx: f"{rx} (from {sources[rx]})" for rx in topo.receivers}
    styles = {label[rx]: {"color": colors[rx], "marker": "o", "ms": 2.5} for rx in topo.receivers}
    vlines = {}
    if len(topo.receivers) == 2:  # where the two hops are equally long: the SNR curves cross
        a, b = topo.receivers
        gap = [abs(r[f"{a}_distance_m"] - r[f"{b}_distance_m"]) for r in rows]
        k = int(np.argmin(gap))
        if 0 < k < len(rows) - 1:
            vlines["both hops equally long"] = x[k]
    paths = []
    per_position = f"{sw.dwell_s:g} s at each position; the links keep their state"
    for quantity, column, ylabel, what in (
        ("throughput", "throughput_mbps", "throughput received (Mbit/s)", "throughput"),
        ("snr", "snr_db", "SNR at the receiver (dB)", "SNR"),
    ):
        paths.append(
            plot_series(
                out / f"sweep_{quantity}.png",
                x,
                {label[rx]: [r[f"{rx}_{column}"] for r in rows] for rx in topo.receivers},
                xlabel,
                ylabel,
                title=f"{s.name}: {what} per node along the sweep\n"
                f"({per_position})",
                styles=styles,
                vlines=vlines,
            )
        )
    return paths
