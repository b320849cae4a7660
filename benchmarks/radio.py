"""Radio model speed: simulated link-seconds per wall-second on one core at 70 Mbit/s.

Runs one link at a time (busy, 70 Mbit/s offered, Minstrel-HT, table error model) at short,
middle and long range, advanced the way the training environment does (1 s per call, distance
sampled every 0.1 s), and reports link-seconds per wall-second. Also measured:

* the first-call time of a fresh process (numba loading its on-disk cache) and, with
  ``--cold``, the compile time with an empty cache (a fresh ``NUMBA_CACHE_DIR``);
* ns-3's figure for the same links: with ``--ns3`` the reference program
  (``tools/ns3/build/ns3-reference --mode=speed``) is run in this same run; otherwise the
  figure committed in ``tests/data/ns3/speed.txt`` (if present) is shown, labelled as such.

With ``--baseline REV`` the same links are also run by the radio model of git revision ``REV``
(checked out with ``git worktree`` into a temporary directory), alternating between the two
trees in fresh processes (best of ``--rounds``), and the speed ratio of this tree to ``REV`` is
printed: a change to the model's code is judged against the code before it, in one run.

Usage: ``python benchmarks/radio.py [--seconds 200] [--cold] [--ns3] [--baseline REV]``. The
last line printed is one JSON object with every figure.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

import numpy as np  # noqa: E402

RANGES_M = {"short (50 m, MCS 7)": 50.0, "middle (300 m)": 300.0, "long (800 m)": 800.0}

_FIRST_CALL = """
import time, numpy as np
t = time.perf_counter()
from fgw_service.radio import Link, LinkParams
link = Link(LinkParams(), seed=0)
link.advance(np.full(10, 50.0), 0.1)
print(time.perf_counter() - t)
"""


def link_seconds_per_second(distance_m: float, seconds: int) -> tuple[float, float]:
    """(link-seconds per wall-second, mean throughput) of one busy link at ``distance_m``."""
    from fgw_service.radio import Link, LinkParams

    params = LinkParams(tx_power_dbm=20.0, friis_frequency_hz=2.412e9, min_rssi_dbm=None)
    link = Link(params, rate_manager="minstrel-ht", error_model="table", seed=1,
                offered_load_mbps=70.0, packet_bytes=1400)
    dist = np.full(10, distance_m)
    link.advance(dist, 0.1)  # warm: compile/load and settle
    t0 = time.perf_counter()
    total = 0
    for _ in range(seconds):
        total += link.advance(dist, 0.1).delivered_bytes
    wall = time.perf_counter() - t0
    return seconds / wall, total * 8 / seconds / 1e6


def first_call_s(cold: bool) -> float:
    """Wall time of import + first Link + first advance in a fresh interpreter."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    with tempfile.TemporaryDirectory() as tmp:
        if cold:
            env["NUMBA_CACHE_DIR"] = tmp
        out = subprocess.run([sys.executable, "-c", _FIRST_CALL], env=env, check=True,
                             capture_output=True, text=True).stdout
    return float(out.strip().splitlines()[-1])


def ns3_speed(run: bool) -> tuple[dict[str, float] | None, str]:
    """ns-3 link-seconds per wall-second per distance, and where the figure comes from."""
    binary = REPO / "tools" / "ns3" / "build" / "ns3-reference"
    if run and binary.exists():
        out = subprocess.run([str(binary), "--mode=speed", "--distances=50,300,800",
                              "--seconds=5", "--txPowerDbm=20", "--friisFrequencyHz=2.412e9",
                              "--minRssiDbm=none"], cwd=REPO, check=True, capture_output=True,
                             text=True).stdout
        source = "measured in this run (ns3-reference --mode=speed, 5 s per link)"
    else:
        ref = REPO / "tests" / "data" / "ns3" / "speed.txt"
        if not ref.exists():
            return None, "not available (no ns-3 build; no tests/data/ns3/speed.txt)"
        out = ref.read_text()
        source = "committed reference tests/data/ns3/speed.txt (not this run)"
    figures = {}
    for line in out.splitlines():
        if line.strip().startswith("{") and '"links"' in line:
            for link in json.loads(line)["links"]:
                figures[f"{float(link['distance_m']):g}"] = float(
                    link["link_seconds_per_wall_second"])
    return (figures or None), source


def measure_tree(tree: Path, seconds: int) -> dict[str, float]:
    """Link-seconds per wall-second per range, measured by the model of ``tree`` in a fresh
    process (``--measure-only``), so that two trees never share one interpreter."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--measure-only",
                          "--tree", str(tree), "--seconds", str(seconds)], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def against_baseline(rev: str, seconds: int, rounds: int) -> dict[str, dict[str, float]]:
    """Best-of-``rounds`` speed per range of this tree and of revision ``rev``, alternating."""
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(base), rev],
                       check=True, capture_output=True, text=True)
        try:
            best: dict[str, dict[str, float]] = {"this": {}, "baseline": {}}
            for _ in range(rounds):
                for label, tree in (("baseline", base), ("this", REPO)):
                    for name, rate in measure_tree(tree, seconds).items():
                        best[label][name] = max(best[label].get(name, 0.0), rate)
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(base)],
                           check=False, capture_output=True)
    return best


def main() -> int:
    """Print the speed table; last line one JSON object."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=int, default=200, help="link-seconds per range")
    ap.add_argument("--cold", action="store_true", help="also time a compile from empty cache")
    ap.add_argument("--ns3", action="store_true", help="run ns-3's speed mode in this run")
    ap.add_argument("--baseline", metavar="REV",
                    help="also run the model of git revision REV and print the speed ratio")
    ap.add_argument("--rounds", type=int, default=2,
                    help="alternations of the two trees with --baseline (best of)")
    ap.add_argument("--measure-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--tree", type=Path, default=REPO, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure_only:
        sys.path.insert(0, str(args.tree))
        import fgw_service

        if not Path(fgw_service.__file__).resolve().is_relative_to(args.tree.resolve()):
            raise SystemExit(f"--tree {args.tree}: imported {fgw_service.__file__} instead")
        rates = {name: link_seconds_per_second(dist, args.seconds)[0]
                 for name, dist in RANGES_M.items()}
        print(json.dumps(rates))
        return 0

    rows = {}
    for name, dist in RANGES_M.items():
        rate, mbps = link_seconds_per_second(dist, args.seconds)
        rows[name] = (dist, rate, mbps)
    warm = first_call_s(cold=False)
    cold = first_call_s(cold=True) if args.cold else None
    ns3, ns3_source = ns3_speed(args.ns3)

    print("radio model speed (one core, one link at a time, 70 Mbit/s offered, Minstrel-HT)")
    print(f"{'range':24s} {'throughput':>12s} {'link-s/wall-s':>14s} {'vs ns-3':>10s}")
    fig: dict[str, object] = {"benchmark": "radio", "seconds_per_range": args.seconds}
    for name, (dist, rate, mbps) in rows.items():
        ref = ns3.get(f"{dist:g}") if ns3 else None
        ratio = f"{rate / ref:9.0f}x" if ref else "       n/a"
        print(f"{name:24s} {mbps:9.1f} Mb/s {rate:14.0f} {ratio}")
        key = name.split(" ")[0]
        fig[f"{key}_link_s_per_s"] = round(rate, 1)
        fig[f"{key}_mbps"] = round(mbps, 2)
        if ref:
            fig[f"{key}_speedup_vs_ns3"] = round(rate / ref, 1)
    print(f"first call in a fresh process (cache warm): {warm:.2f} s")
    fig["first_call_s"] = round(warm, 3)
    if cold is not None:
        print(f"first call with an empty numba cache (compile): {cold:.2f} s")
        fig["cold_compile_s"] = round(cold, 3)
    if args.baseline:
        best = against_baseline(args.baseline, args.seconds, args.rounds)
        print(f"against {args.baseline} (best of {args.rounds}, alternating fresh processes):")
        fig["baseline"] = args.baseline
        for name in RANGES_M:
            this, base = best["this"][name], best["baseline"][name]
            print(f"{name:24s} {this:10.0f} vs {base:10.0f} link-s/wall-s: {this / base:6.3f}x")
            fig[f"{name.split(' ')[0]}_vs_baseline"] = round(this / base, 3)
    print(f"ns-3 figure: {ns3_source}")
    if ns3:
        fig["ns3_link_s_per_s"] = ns3
    fig["ns3_source"] = ns3_source
    print(json.dumps(fig))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
