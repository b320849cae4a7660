"""Figures and a summary from a flight record (``fgw-service report LOG --out DIR``)."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fgw_service.atomic import atomic_write_text
from fgw_service.service.record import read_record, split_runs

__all__ = [
    "LAST_S",
    "broken",
    "decision_segments",
    "describe_runs",
    "draw_figures",
    "flight_time_axis",
    "load_flight",
    "summarize",
]

#: The headline window: the last 20 s of the flight, as the evaluator's ``LAST_S``.
LAST_S = 20.0


def load_flight(path: str | Path, run: str | int | None = None) -> dict[str, Any]:
    """One run of a record, split into its ``start`` line, decisions, events and ``end`` line.

    A record may hold several runs (``fgw-service run --append``): ``run`` picks one by its id
    or its 1-based position (default: the last). The result says which it is (``run_id``,
    ``run_index``) and lists every run in the record (``runs``: id, decisions, end reason), so
    that a caller can say what it read, and the numbers of the lines it could not read
    (``skipped_lines``: a torn last line, usually). ValueError naming the file when the chosen
    run holds no ``start`` line (not a flight record) or ``run`` names no run.
    """
    skipped: list[int] = []
    runs = split_runs(read_record(path, skipped))
    if not runs:
        raise ValueError(f"flight record {path}: empty (not a flight record?)")
    index = _pick_run(path, runs, run)
    run_id, lines = runs[index]
    start = next((x for x in lines if x.get("type") == "start"), None)
    if start is None:
        raise ValueError(
            f"flight record {path}: run {run_id!r} has no 'start' line (not a flight record?)"
        )
    return {
        "start": start,
        "decisions": [x for x in lines if x.get("type") == "decision"],
        "events": [x for x in lines if x.get("type") == "event"],
        "end": next((x for x in reversed(lines) if x.get("type") == "end"), None),
        "lines": lines,
        "run_id": run_id,
        "run_index": index + 1,
        "skipped_lines": skipped,
        "runs": [
            {
                "run": rid,
                "decisions": sum(1 for x in ls if x.get("type") == "decision"),
                "end_reason": next(
                    (x.get("reason") for x in reversed(ls) if x.get("type") == "end"), None
                ),
            }
            for rid, ls in runs
        ],
    }


def skipped_warning(path: str | Path, flight: dict[str, Any]) -> str | None:
    """A warning naming the record's unreadable lines (a torn last line: the daemon was killed
    mid-write), or None when every line was read."""
    skipped = flight.get("skipped_lines") or []
    if not skipped:
        return None
    where = f"line {skipped[0]} is" if len(skipped) == 1 else (
        f"lines {', '.join(map(str, skipped[:5]))}{' ...' if len(skipped) > 5 else ''} are"
    )
    return (
        f"warning: flight record {path}: {where} not whole JSON (torn when the writer stopped?) "
        "and skipped"
    )


def _pick_run(path: str | Path, runs: list[tuple[str, list[Any]]], run: str | int | None) -> int:
    if run is None:
        return len(runs) - 1
    ids = [rid for rid, _ in runs]
    if isinstance(run, str) and run in ids:
        return ids.index(run)
    try:
        n = int(run)
    except (TypeError, ValueError):
        n = None
    if n is not None and 1 <= n <= len(runs):
        return n - 1
    raise ValueError(
        f"--run: flight record {path} holds {len(runs)} run(s) ({', '.join(ids)}); "
        f"no run {run!r}"
    )


def describe_runs(flight: dict[str, Any]) -> str:
    """One line saying which run of the record was read, and which others it holds."""
    runs = flight["runs"]
    this = flight["run_index"]
    if len(runs) == 1:
        return f"run {flight['run_id']} (the record's only run)"
    others = ", ".join(
        f"{i} {r['run']} ({r['decisions']} decisions)"
        for i, r in enumerate(runs, start=1)
        if i != this
    )
    return (
        f"run {this} of {len(runs)}, {flight['run_id']} ({len(flight['decisions'])} decisions); "
        f"the record also holds {others}: --run ID or N reads another"
    )


def summarize(flight: dict[str, Any], oracle: dict[str, Any] | None = None) -> dict[str, Any]:
    """The flight's summary: final FGW position and distances, throughput of each balanced node
    over the last 20 s (and their minimum), against the oracle's when given."""
    start, decisions = flight["start"], flight["decisions"]
    names = start["vehicles"]
    out: dict[str, Any] = {
        "scenario": start.get("scenario"),
        "run": flight.get("run_id"),
        "runs_in_record": len(flight.get("runs", [])) or 1,
        "metrics_source": start.get("metrics"),
        "decisions": len(decisions),
        "refusals": sum(1 for e in flight["events"] if e.get("event") == "refused"),
        "events": _count([e.get("event") for e in flight["events"]]),
        "end_reason": None if flight["end"] is None else flight["end"].get("reason"),
    }
    if not decisions:
        out.update(last20s_min_throughput_mbps=None)
        if oracle is not None:
            out["oracle_min_throughput_mbps"] = oracle["min_throughput_mbps"]
            out["oracle"] = oracle
        return out
    last = decisions[-1]
    positions = last["positions_m"]
    fgw = np.asarray(positions[names[0]][:2], dtype=float)
    out["final_time_s"] = last["t_s"]
    out["final_fgw_position_m"] = [round(float(c), 2) for c in positions[names[0]]]
    out["final_distances_m"] = {
        k: round(float(np.linalg.norm(fgw - np.asarray(v[:2], dtype=float))), 2)
        for k, v in positions.items()
        if k != names[0]
    }
    interval = float(start.get("interval_s") or 1.0)
    n = max(1, int(round(LAST_S / interval)))
    window = decisions[-n:]
    nodes = list(window[-1]["balanced_mbps"])
    last_mean = {k: float(np.mean([d["balanced_mbps"][k] for d in window])) for k in nodes}
    out["last20s_throughput_mbps"] = {k: round(v, 3) for k, v in last_mean.items()}
    out["last20s_min_throughput_mbps"] = round(min(last_mean.values()), 3)
    links = [f"{a}->{b}" for a, b in start.get("links", [])]
    out["last20s_link_throughputs_mbps"] = {
        name: round(float(np.mean([d["link_throughputs_mbps"][i] for d in window])), 3)
        for i, name in enumerate(links)
    }
    ms = [d["inference_ms"] for d in decisions if d.get("inference_ms") is not None]
    out["inference_ms_median"] = round(float(np.median(ms)), 3)
    out["inference_ms_max"] = round(float(np.max(ms)), 3)
    if oracle is not None:
        cell = np.asarray(oracle["cell_m"], dtype=float)
        out["oracle_min_throughput_mbps"] = round(float(oracle["min_throughput_mbps"]), 3)
        out["oracle_throughputs_mbps"] = {
            k: round(float(v), 3) for k, v in oracle["throughputs_mbps"].items()
        }
        out["oracle_cell_m"] = [float(c) for c in cell]
        out["distance_to_oracle_cell_m"] = round(float(np.linalg.norm(fgw - cell)), 2)
        best = float(oracle["min_throughput_mbps"])
        out["fraction_of_oracle"] = (
            round(out["last20s_min_throughput_mbps"] / best, 4) if best > 0 else None
        )
    return out


def decision_segments(flight: dict[str, Any]) -> list[int]:
    """Each decision's segment: a new one begins after every ``discontinuity`` event (a
    restarted autopilot, a position jump, another system id) and after a gap of more than two
    intervals without a decision (the daemon holding through a loss, a pilot flying), so that
    figures never draw a line through either. In record order, the order things happened."""
    interval = float(flight["start"].get("interval_s") or 1.0)
    seg, out = 0, []
    last_t: float | None = None
    for line in flight.get("lines") or flight["decisions"]:
        if line.get("type") == "event" and line.get("event") == "discontinuity":
            seg += 1 if out else 0
            last_t = None
        elif line.get("type") == "decision":
            t = float(line["t_s"])
            if last_t is not None and t - last_t > 2.0 * interval + 1e-9:
                seg += 1
            last_t = t
            out.append(seg)
    return out


def broken(values: Sequence[Any], segments: Sequence[int]) -> np.ndarray:
    """``values`` (one row per decision) as floats with a NaN row between two segments, where
    matplotlib lifts the pen."""
    rows = np.asarray(values, dtype=float)
    if rows.ndim == 1:
        rows = rows[:, None]
    out: list[np.ndarray] = []
    for i, row in enumerate(rows):
        if i and segments[i] != segments[i - 1]:
            out.append(np.full(rows.shape[1], np.nan))
        out.append(row)
    res = np.array(out, dtype=float).reshape(-1, rows.shape[1])
    return res[:, 0] if np.asarray(values, dtype=float).ndim == 1 else res


def flight_time_axis(
    decisions: Sequence[dict[str, Any]], segments: Sequence[int], interval_s: float = 1.0
) -> list[float]:
    """The FGW clock of each decision; a segment whose clock restarted (a rebooted autopilot)
    is shifted to carry on one interval after the previous segment's last decision."""
    out: list[float] = []
    offset = 0.0
    for i, d in enumerate(decisions):
        t = float(d["t_s"])
        if i and segments[i] != segments[i - 1] and t + offset <= out[-1]:
            offset = out[-1] + interval_s - t
        out.append(t + offset)
    return out


def _count(items: Sequence[Any]) -> dict[str, int]:
    out: dict[str, int] = {}
    for x in items:
        out[str(x)] = out.get(str(x), 0) + 1
    return out


def draw_figures(
    flight: dict[str, Any],
    out_dir: str | Path,
    oracle_cell_m: Sequence[float] | None = None,
    oracle_min_mbps: float | None = None,
) -> list[Path]:
    """``trajectory.png`` (every vehicle's track that moves, the FGW's setpoints, the Backhaul,
    the FAPs and the oracle's cell) and ``throughput.png`` (the throughput of each node the
    policy balances, the minimum the summary reads; a link's own line only where it differs
    from every node's; the oracle's minimum and the last-20 s window when known)."""
    from fgw_service.report import NodeMark, node_colors, plot_series, plot_trajectories

    out_dir = Path(out_dir)
    start, decisions = flight["start"], flight["decisions"]
    if not decisions:
        raise ValueError("the flight record holds no decision: nothing to draw")
    names = start["vehicles"]
    colors = node_colors({names[0]: "fgw", **{n: "fap" for n in names[1:]}, "backhaul": "backhaul"})
    width, height = start.get("venue") or (1000.0, 1000.0)
    segments = decision_segments(flight)
    tracks = {
        name: broken([d["positions_m"][name][:2] for d in decisions], segments)
        for name in names
    }
    setpoints = f"{names[0]} setpoints"
    tracks[setpoints] = broken([d["setpoint_m"][:2] for d in decisions], segments)
    styles: dict[str, dict[str, Any]] = {
        n: {"color": colors[n], "hide_still": n != names[0]} for n in names
    }
    styles[setpoints] = {"color": colors[names[0]], "ls": ":", "lw": 1.0, "alpha": 0.7,
                         "ends": False}
    marks = []
    backhaul = start.get("backhaul_m")
    if backhaul is not None:
        marks.append(NodeMark("backhaul", (backhaul[0], backhaul[1]), "backhaul"))
    for name in names[1:]:
        p = decisions[-1]["positions_m"][name]
        marks.append(NodeMark(name, (p[0], p[1]), "fap", color=colors[name]))
    if oracle_cell_m is not None:
        marks.append(NodeMark("oracle", (oracle_cell_m[0], oracle_cell_m[1]), "oracle"))
    paths = [
        plot_trajectories(
            out_dir / "trajectory.png",
            float(width),
            float(height),
            tracks,
            marks,
            title=f"{start.get('scenario')}: the daemon's flight (link metrics: "
            f"{start.get('metrics')})",
            styles=styles,
        )
    ]
    interval = float(start.get("interval_s") or 1.0)
    axis = flight_time_axis(decisions, segments, interval)
    shifted = any(abs(a - float(d["t_s"])) > 1e-9 for a, d in zip(axis, decisions, strict=True))
    t = broken(axis, segments)
    nodes = list(decisions[-1]["balanced_mbps"])
    balanced = {
        node: [d["balanced_mbps"].get(node, math.nan) for d in decisions] for node in nodes
    }
    series = {node: broken(v, segments) for node, v in balanced.items()}
    series_styles: dict[str, dict[str, Any]] = {
        node: {"color": colors.get(node, "0.3")} for node in nodes
    }
    for i, (a, b) in enumerate(start.get("links", [])):
        values = np.asarray([d["link_throughputs_mbps"][i] for d in decisions], dtype=float)
        if any(
            np.allclose(values, np.asarray(v, dtype=float), equal_nan=True)
            for v in balanced.values()
        ):
            continue  # the same line as a node's: drawn once
        label = f"link {a} -> {b}"
        series[label] = broken(values, segments)
        series_styles[label] = {"color": colors.get(b, "0.5"), "ls": "--", "lw": 0.9}
    end = float(axis[-1])
    top = max([float(np.nanmax(np.asarray(v, dtype=float))) for v in series.values()]
              + [float(oracle_min_mbps or 0.0)])
    paths.append(
        plot_series(
            out_dir / "throughput.png",
            t,
            series,
            "FGW clock (s; a restarted autopilot's carried on)" if shifted else "FGW clock (s)",
            "throughput over each decision interval (Mbit/s)",
            title=f"{start.get('scenario')}: throughput of the nodes whose minimum the policy "
            "raises"
            + (" (solid) and the links (dashed)" if len(series) > len(nodes) else ""),
            hlines=None if oracle_min_mbps is None else {
                "oracle (min over nodes)": float(oracle_min_mbps)
            },
            styles=series_styles,
            ylim=(0.0, 1.08 * top if top > 0 else 1.0),
            span=(max(float(axis[0]), end - LAST_S), end, f"last {LAST_S:g} s (the summary's)"),
        )
    )
    return paths


def write_json(path: Path, data: Any) -> None:
    """Write JSON atomically (temporary file, then rename)."""
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")
