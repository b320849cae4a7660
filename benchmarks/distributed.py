"""Distributed evaluation: a suite evaluation's wall time with 1 and 2 workers, and its figures.

Generates a small suite (``--scenarios`` scenarios drawn with ``--draw-seed``, stratified over FAP
counts and traffic modes, never the held-out seed), evaluates it as ``fgw-service evaluate
--suite`` does (the paper's baselines and relock, no policy, ``--length-s`` seconds, one
evaluation seed) inline (``--workers 1``), on a process pool of 2 (``--workers 2``) and, when Ray
is installed, on a local Ray with 2 CPUs (``--ray``); prints each backend's wall time, the
speed-up over inline measured in this run, and whether every backend's suite.json figures are
identical to the inline ones (they must be). The target is a speed-up >= 1.8 on an idle 2-core
machine: on a machine others are loading, the figure is what the cores left over allowed, and
``loadavg`` (printed) says how busy it was. Last line: one JSON object.

Usage: python benchmarks/distributed.py [--scenarios 6] [--length-s 60] [--backends LIST]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import resource
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fgw_service.jobs import InlineBackend, ProcessBackend, RayBackend  # noqa: E402
from fgw_service.policy.scenarios import HELDOUT_SEED, generate  # noqa: E402
from fgw_service.policy.suite import evaluate_suite  # noqa: E402

METHODS = "every applicable baseline and relock (no policy fits a generated scenario)"


def _figures(suite: dict) -> str:
    """The suite's figures, every path removed: what must be identical across backends."""
    rows = [{k: v for k, v in r.items() if k != "file"} for r in suite["scenarios"]]
    return json.dumps({"scenarios": rows, "summary": suite["summary"]}, sort_keys=True)


def _cpu_s() -> float:
    """CPU seconds of this process and of its reaped children (a process pool's workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=6, help="scenarios in the suite")
    parser.add_argument("--draw-seed", type=int, default=17, help="the suite's draw")
    parser.add_argument("--length-s", type=float, default=60.0, help="episode length (s)")
    parser.add_argument("--backends", default="inline,process,ray",
                        help="among inline, process, ray (ray skipped when not installed)")
    args = parser.parse_args()
    if args.draw_seed == HELDOUT_SEED:
        parser.error("--draw-seed: that is the held-out suite's seed")
    wanted = [b.strip() for b in args.backends.split(",") if b.strip()]
    has_ray = importlib.util.find_spec("ray") is not None
    backends = {
        "inline": InlineBackend,
        "process": lambda: ProcessBackend(2),
        "ray": lambda: RayBackend(num_cpus=2),
    }
    rows, figures = [], {}
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="fgw-distributed-") as tmp:
        files = generate(args.scenarios, args.draw_seed, Path(tmp) / "suite", stratified=True)
        for name in wanted:
            if name == "ray" and not has_ray:
                rows.append({"backend": "ray", "skipped": "Ray is not installed"})
                continue
            backend = backends[name]()
            started, cpu = time.perf_counter(), _cpu_s()
            suite = evaluate_suite(files, Path(tmp) / name, [0], length_s=args.length_s,
                                   methods=None, backend=backend)
            wall = time.perf_counter() - started
            cpu = _cpu_s() - cpu
            figures[name] = _figures(suite)
            rows.append({"backend": name, "workers": 1 if name == "inline" else 2,
                         "wall_s": round(wall, 2),
                         # Ray's workers are not our children: their CPU is not seen here
                         "cpu_s": None if name == "ray" else round(cpu, 2)})
    base = next((r["wall_s"] for r in rows if r["backend"] == "inline"), None)
    reference = figures.get("inline") or next(iter(figures.values()), None)
    print(f"suite: {args.scenarios} generated scenarios x {METHODS}, one "
          f"{args.length_s:g}-s episode each; loadavg before {load_before[0]:.1f}, "
          f"after {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'backend':<8} {'workers':>7} {'wall s':>8} {'CPU s':>7} {'speed-up':>9} "
          f"{'same figures':>13}")
    for r in rows:
        if "skipped" in r:
            print(f"{r['backend']:<8} skipped: {r['skipped']}")
            continue
        r["speedup"] = round(base / r["wall_s"], 3) if base else None
        r["identical_figures"] = figures[r["backend"]] == reference
        speed = "-" if r["speedup"] is None else f"{r['speedup']:.2f}x"
        cpu = "-" if r["cpu_s"] is None else f"{r['cpu_s']:.1f}"
        print(f"{r['backend']:<8} {r['workers']:>7} {r['wall_s']:>8.1f} {cpu:>7} {speed:>9} "
              f"{'yes' if r['identical_figures'] else 'NO':>13}")
    target = 1.8
    print(f"target: speed-up >= {target} with 2 workers on an idle 2-core machine")
    bound = None
    inline_cpu = next((r["cpu_s"] for r in rows if r["backend"] == "inline"), None)
    pooled_cpu = next((r.get("cpu_s") for r in rows if r["backend"] == "process"), None)
    if inline_cpu and pooled_cpu:
        bound = round(2 * inline_cpu / pooled_cpu, 3)
        # the pool's extra CPU (spawned interpreters importing torch, numba's caches) bounds
        # what 2 idle cores could give: 2 x inline CPU / pool CPU, if the jobs balance
        print(f"process pool's CPU over inline's: {pooled_cpu / inline_cpu:.2f}; bound on 2 "
              f"idle cores: {2 * inline_cpu / pooled_cpu:.2f}x (if the jobs balance)")
    measured = [r for r in rows if "wall_s" in r]
    print(json.dumps({
        "benchmark": "distributed",
        "target_speedup": target,
        "loadavg_before": load_before[0],
        "cores": os.cpu_count(),
        "results": rows,
        "all_identical": all(r["identical_figures"] for r in measured),
        "process_speedup_bound_idle": bound,
    }))


if __name__ == "__main__":
    main()
