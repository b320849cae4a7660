#!/usr/bin/env python3
"""Print Markdown tables that summarise the ns-3 reference CSVs (for docs/ns3-reference.md).

Usage: ``python tools/ns3/summarize.py [DATA_DIR]`` (default ``tests/data/ns3``). Standard library
only; reads the files, never runs ns-3.
"""

from __future__ import annotations

import csv
import math
import re
import sys
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent.parent / "tests" / "data" / "ns3"
PROBE_DISTANCES_M = (100.0, 200.0, 350.0, 550.0, 775.0, 925.0, 950.0, 1200.0, 1600.0)


def read(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Header comment lines and rows of one CSV."""
    lines = path.read_text().splitlines()
    return ([ln for ln in lines if ln.startswith("#")],
            list(csv.DictReader(ln for ln in lines if not ln.startswith("#"))))


def header_value(header: list[str], pattern: str) -> str:
    """First match of ``pattern``'s group in the header, or ``?``."""
    for line in header:
        match = re.search(pattern, line)
        if match:
            return match.group(1)
    return "?"


def curve_table(data: Path) -> str:
    """Coverage edge and mean throughput at a few distances for every curve."""
    cols = " | ".join(f"{d:.0f} m" for d in PROBE_DISTANCES_M)
    out = [f"| file | tx dBm | Friis GHz | preamble | manager | errors | last alive m | {cols} |",
           "| --- " * (7 + len(PROBE_DISTANCES_M)) + "|"]
    for path in sorted(data.glob("curve_*.csv")):
        header, rows = read(path)
        by_d = {float(r["distance_m"]): float(r["mean_mbps"]) for r in rows}
        alive = [d for d, v in by_d.items() if v > 0.5]
        edge = f"{max(alive):.0f}" if alive else "none"
        pd = header_value(header, r"preamble_detection=(\S+)")
        pd = "off" if pd == "disabled" else header_value(header, r"MinimumRssi=([-\d.]+)")
        freq = float(header_value(header, r"friis_frequency_hz=([\d.e+]+)")) / 1e9
        values = " | ".join(f"{by_d.get(d, math.nan):.1f}" for d in PROBE_DISTANCES_M)
        tx = header_value(header, r"tx_power_dbm=([-\d.]+)")
        manager = header_value(header, r"rate_manager=(\S+)")
        errors = header_value(header, r"error_model=(\S+)").replace("ErrorRateModel", "")
        out.append(f"| `{path.name}` | {tx} | {freq:.3f} | {pd} | {manager} | {errors} | "
                   f"{edge} | {values} |")
    return "\n".join(out)


def time_to_fraction(rows: list[dict[str, str]], at_s: float, fraction: float) -> float:
    """Seconds from the step to the first bin at or above ``fraction`` of the new level.

    The new level is the mean of the last 3 s. One rule for both directions: after a
    degradation ns-3's throughput first collapses (missed BlockAcks at the old rate) and this is
    the time it takes to recover to 90 % of the new, lower level.
    """
    t = [float(r["t_start_s"]) for r in rows]
    v = [float(r["mbps"]) for r in rows]
    tail = [x for tt, x in zip(t, v, strict=True) if tt >= t[-1] - 3.0]
    final = sum(tail) / len(tail)
    for tt, x in zip(t, v, strict=True):
        if tt >= at_s and x >= fraction * final:
            return tt - at_s
    return math.nan


def step_table(data: Path) -> str:
    """Levels before/after each step and the time to reach 90 % of the new level."""
    out = ["| file | step | before Mbit/s | after Mbit/s | t90 after step s | runs |",
           "| --- | --- | --- | --- | --- | --- |"]
    for path in sorted(data.glob("step_*.csv")):
        header, rows = read(path)
        at_s = float(header_value(header, r"until t=([\d.]+) s"))
        frm = header_value(header, r"# distance ([\d.]+) m until")
        to = header_value(header, r"s, then ([\d.]+) m")
        t = [float(r["t_start_s"]) for r in rows]
        v = [float(r["mbps"]) for r in rows]
        before = [x for tt, x in zip(t, v, strict=True) if at_s - 3.0 <= tt < at_s]
        after = [x for tt, x in zip(t, v, strict=True) if tt >= t[-1] - 3.0]
        runs = sum(1 for k in rows[0] if k.startswith("mbps_run"))
        out.append(f"| `{path.name}` | {frm} m -> {to} m at {at_s:g} s | "
                   f"{sum(before) / len(before):.1f} | {sum(after) / len(after):.1f} | "
                   f"{time_to_fraction(rows, at_s, 0.9):.1f} | {runs} |")
    return "\n".join(out)


def relay_table(data: Path) -> str:
    """Mean per-FAP throughput per FGW position for every relay file."""
    out = ["| file | FGW (x, y) | d backhaul / fap1 / fap2 m | FGW rx Mbit/s | FAP1 Mbit/s |"
           " FAP2 Mbit/s |", "| --- | --- | --- | --- | --- | --- |"]
    for path in sorted(data.glob("relay_*.csv")):
        _, rows = read(path)
        groups: dict[tuple[str, str], list[dict[str, str]]] = {}
        for row in rows:
            groups.setdefault((row["fgw_x_m"], row["fgw_y_m"]), []).append(row)
        for (x, y), group in groups.items():
            def mean(key: str, g: list[dict[str, str]] = group) -> str:
                vals = [float(r[key]) for r in g if r[key] != ""]
                return f"{sum(vals) / len(vals):.1f}" if vals else "-"
            first = group[0]
            dists = " / ".join(first[k] or "-" for k in ("d_backhaul_m", "d_fap1_m", "d_fap2_m"))
            out.append(f"| `{path.name}` | ({x}, {y}) | {dists} | {mean('fgw_rx_mbps')} | "
                       f"{mean('fap1_mbps')} | {mean('fap2_mbps')} |")
    return "\n".join(out)


def main(argv: list[str]) -> int:
    """Print all tables; returns the exit status."""
    data = Path(argv[1]) if len(argv) > 1 else DATA
    print("### Static curves\n")
    print(curve_table(data))
    print("\n### Steps\n")
    print(step_table(data))
    print("\n### Relay\n")
    print(relay_table(data))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
