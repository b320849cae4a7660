"""Distributed evaluation: a suite evaluation's wall time with 1 and 2 workers, and its figures.

Generates a suite (``--scenarios`` scenarios drawn with ``--draw-seed``, stratified over FAP
counts and traffic modes, never the held-out seed) and evaluates it as ``fgw-service evaluate
--suite DIR --no-policy --episodes E --length-s L --workers W`` does (every applicable paper
baseline and relock, ``--episodes`` seeds of ``--length-s`` seconds each) on each backend:

* ``inline``: one worker, the command's own process (``--workers 1``);
* ``process``: 2 worker processes forked from a forkserver that loaded the jobs' modules once
  (``--workers 2``, the default pool);
* ``spawn``: 2 worker processes each started as a fresh interpreter that imports everything
  itself (the pool before the forkserver), for comparison in the same run;
* ``ray``: a local Ray with 2 CPUs started for the run (``--ray``), when Ray is installed.

It prints each backend's wall time and the speed-up over inline measured in this run, what the
workers spent inside the jobs (wall and CPU, as each job measured itself) and the share of the
workers' time that went to the jobs (the rest: start-up, imbalance at the end), how busy the
machine's cores were during each run (all processes, from /proc/stat) beside the jobs' own CPU,
``os.cpu_count()`` and the load average, and whether every backend's suite.json figures are
identical to the inline ones (they must be). The target is a speed-up >= 1.8 with 2 workers on
2 cores; other jobs on the machine take cores from the pool, and the busy/own columns say how
much. The default suite (8 scenarios x 2 seeds x 120 s, about 2-3 CPU-minutes inline) is sized
so that the work dominates the workers' start-up, as in a user's suite (the held-out suite at
``--episodes 3``, steady state, is about ten times more work per scenario). Last line: one JSON
object.

Usage: python benchmarks/distributed.py [--scenarios 8] [--episodes 2] [--length-s 120]
       [--backends inline,process,spawn,ray]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fgw_service.jobs import InlineBackend, JobReport, ProcessBackend, RayBackend  # noqa: E402
from fgw_service.policy.scenarios import HELDOUT_SEED, generate  # noqa: E402
from fgw_service.policy.suite import evaluate_suite  # noqa: E402

METHODS = "every applicable baseline and relock (no policy fits a generated scenario)"
TARGET = 1.8


class Recording:
    """A backend that keeps the :class:`JobReport` of its run (the jobs' own timings)."""

    def __init__(self, inner) -> None:
        self.inner, self.name, self.report = inner, inner.name, JobReport()

    def run(self, jobs, progress=None) -> JobReport:
        self.report = self.inner.run(jobs, progress)
        return self.report


def _figures(suite: dict) -> str:
    """The suite's figures, every path removed: what must be identical across backends."""
    rows = [{k: v for k, v in r.items() if k != "file"} for r in suite["scenarios"]]
    return json.dumps({"scenarios": rows, "summary": suite["summary"]}, sort_keys=True)


def _cpu_ticks() -> tuple[int, int] | None:
    """(busy, all) jiffies of every core since boot, from /proc/stat; None where there is none."""
    try:
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except (OSError, ValueError):
        return None
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)  # idle + iowait
    total = sum(fields[:8])  # guest time is already inside user
    return total - idle, total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=8, help="scenarios in the suite")
    parser.add_argument("--draw-seed", type=int, default=17, help="the suite's draw")
    parser.add_argument("--episodes", type=int, default=2, help="evaluation seeds per method")
    parser.add_argument("--length-s", type=float, default=120.0, help="episode length (s)")
    parser.add_argument("--backends", default="inline,process,spawn,ray",
                        help="among inline, process, spawn, ray (ray skipped when not installed)")
    args = parser.parse_args()
    if args.draw_seed == HELDOUT_SEED:
        parser.error("--draw-seed: that is the held-out suite's seed")
    wanted = [b.strip() for b in args.backends.split(",") if b.strip()]
    makers = {
        "inline": InlineBackend,
        "process": lambda: ProcessBackend(2, start_method="forkserver"),
        "spawn": lambda: ProcessBackend(2, start_method="spawn"),
        "ray": lambda: RayBackend(num_cpus=2),
    }
    bad = [b for b in wanted if b not in makers]
    if bad:
        parser.error(f"--backends: unknown {bad}; expected among {', '.join(makers)}")
    has_ray = importlib.util.find_spec("ray") is not None
    cores = os.cpu_count()
    rows, figures = [], {}
    load_before = os.getloadavg()
    print(f"machine: os.cpu_count() = {cores}; load average before "
          f"{load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f} (1, 5, 15 min)")
    with tempfile.TemporaryDirectory(prefix="fgw-distributed-") as tmp:
        files = generate(args.scenarios, args.draw_seed, Path(tmp) / "suite", stratified=True)
        for name in wanted:
            if name == "ray" and not has_ray:
                rows.append({"backend": "ray", "skipped": "Ray is not installed"})
                continue
            backend = Recording(makers[name]())
            workers = 1 if name == "inline" else 2
            ticks, load, started = _cpu_ticks(), os.getloadavg()[0], time.perf_counter()
            suite = evaluate_suite(files, Path(tmp) / name, list(range(args.episodes)),
                                   length_s=args.length_s, methods=None, policy_path=False,
                                   backend=backend)
            wall = time.perf_counter() - started
            after = _cpu_ticks()
            busy = None
            if ticks and after and after[1] > ticks[1]:
                busy = (after[0] - ticks[0]) / (after[1] - ticks[1]) * (cores or 1)
            report = backend.report
            jobs_wall, jobs_cpu = sum(report.seconds.values()), sum(report.cpu_s.values())
            figures[name] = _figures(suite)
            rows.append({
                "backend": name,
                "workers": workers,
                "wall_s": round(wall, 2),
                "jobs_wall_s": round(jobs_wall, 2),
                "jobs_cpu_s": round(jobs_cpu, 2),
                # the workers' time inside jobs: the rest is start-up and the idle tail
                "in_jobs": round(jobs_wall / (workers * wall), 3),
                "cores_busy": None if busy is None else round(busy, 2),
                "jobs_cores": round(jobs_cpu / wall, 2),
                "load_1min_before": round(load, 2),
            })
            print(f"  {name}: {wall:.1f} s", flush=True)
    base = next((r["wall_s"] for r in rows if r["backend"] == "inline"), None)
    reference = figures.get("inline") or next(iter(figures.values()), None)
    load_after = os.getloadavg()
    print(f"suite: {args.scenarios} generated scenarios (draw {args.draw_seed}) x {METHODS}, "
          f"{args.episodes} seeds of {args.length_s:g} s each")
    print(f"{'backend':<8} {'workers':>7} {'wall s':>7} {'speed-up':>9} {'in jobs s':>9} "
          f"{'jobs CPU s':>10} {'in jobs':>8} {'cores busy':>10} {'of them jobs':>12} "
          f"{'same figures':>12}")
    for r in rows:
        if "skipped" in r:
            print(f"{r['backend']:<8} skipped: {r['skipped']}")
            continue
        r["speedup"] = round(base / r["wall_s"], 3) if base else None
        r["identical_figures"] = figures[r["backend"]] == reference
        speed = "-" if r["speedup"] is None else f"{r['speedup']:.2f}x"
        busy = "-" if r["cores_busy"] is None else f"{r['cores_busy']:.2f}"
        same = "yes" if r["identical_figures"] else "NO"
        print(f"{r['backend']:<8} {r['workers']:>7} {r['wall_s']:>7.1f} {speed:>9} "
              f"{r['jobs_wall_s']:>9.1f} {r['jobs_cpu_s']:>10.1f} {r['in_jobs']:>8.1%} "
              f"{busy:>10} {r['jobs_cores']:>12.2f} {same:>12}")
    print(f"load average after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}; "
          f"'cores busy': every process on the machine during that run (of {cores}), "
          "'of them jobs': the jobs' own CPU")
    process = next((r for r in rows if r["backend"] == "process" and "speedup" in r), None)
    met = None if process is None or process["speedup"] is None else (
        process["speedup"] >= TARGET)
    print(f"target: speed-up >= {TARGET} with 2 workers (process): "
          + ("-" if met is None else f"{process['speedup']:.2f}x, "
             + ("met" if met else "missed")))
    measured = [r for r in rows if "wall_s" in r]
    print(json.dumps({
        "benchmark": "distributed",
        "target_speedup": TARGET,
        "target_met": met,
        "cores": cores,
        "loadavg_before": list(load_before),
        "loadavg_after": list(load_after),
        "suite": {"scenarios": args.scenarios, "draw_seed": args.draw_seed,
                  "episodes": args.episodes, "length_s": args.length_s},
        "results": rows,
        "all_identical": all(r["identical_figures"] for r in measured),
    }))


if __name__ == "__main__":
    main()
