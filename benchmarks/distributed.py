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
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fgw_service.jobs import (  # noqa: E402
    InlineBackend,
    JobReport,
    ProcessBackend,
    RayBackend,
    prepare,
)
from fgw_service.policy.scenarios import HELDOUT_SEED, generate  # noqa: E402
from fgw_service.policy.suite import evaluate_suite  # noqa: E402

METHODS = "every applicable baseline and relock (no policy fits a generated scenario)"
TARGET = 1.8


class Recording:
    """A backend that keeps the :class:`JobReport` of its run (the jobs' own timings)."""

    def __init__(self, inner) -> None:
        self.inner, self.name, self.report = inner, inner.name, JobReport()

    def prepare(self, modules) -> None:
        prepare(self.inner, modules)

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


def _makers() -> dict:
    return {
        "inline": InlineBackend,
        "process": lambda: ProcessBackend(2, start_method="forkserver"),
        "spawn": lambda: ProcessBackend(2, start_method="spawn"),
        "ray": lambda: RayBackend(num_cpus=2),
    }


def _one(name: str, suite_dir: Path, out: Path, episodes: int, length_s: float) -> None:
    """In a fresh interpreter, as a user's command: evaluate the suite on backend ``name``;
    print the jobs' own timings as JSON (the figures go to ``out``/suite.json)."""
    backend = Recording(_makers()[name]())
    files = sorted(suite_dir.glob("*.yaml"))
    evaluate_suite(files, out, list(range(episodes)), length_s=length_s, methods=None,
                   policy_path=False, backend=backend)
    report = backend.report
    print(json.dumps({"jobs_wall_s": sum(report.seconds.values()),
                      "jobs_cpu_s": sum(report.cpu_s.values())}))


def _measure(name: str, suite_dir: Path, out: Path, args) -> dict:
    """One backend's run as its own command (interpreter start and imports included, as for a
    user), the machine's busy cores over it beside the jobs' own CPU."""
    cores = os.cpu_count() or 1
    workers = 1 if name == "inline" else 2
    cmd = [sys.executable, __file__, "--one", name, "--suite-dir", str(suite_dir),
           "--out", str(out), "--episodes", str(args.episodes), "--length-s", str(args.length_s)]
    ticks, load, started = _cpu_ticks(), os.getloadavg()[0], time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - started
    after = _cpu_ticks()
    busy = None
    if ticks and after and after[1] > ticks[1]:
        busy = (after[0] - ticks[0]) / (after[1] - ticks[1]) * cores
    jobs = json.loads(done.stdout.strip().splitlines()[-1])
    return {
        "backend": name,
        "workers": workers,
        "wall_s": round(wall, 2),
        "jobs_wall_s": round(jobs["jobs_wall_s"], 2),
        "jobs_cpu_s": round(jobs["jobs_cpu_s"], 2),
        # the workers' time inside jobs: the rest is start-up, imports and the idle tail
        "in_jobs": round(jobs["jobs_wall_s"] / (workers * wall), 3),
        "cores_busy": None if busy is None else round(busy, 2),
        "jobs_cores": round(jobs["jobs_cpu_s"] / wall, 2),
        "load_1min_before": round(load, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, default=8, help="scenarios in the suite")
    parser.add_argument("--draw-seed", type=int, default=17, help="the suite's draw")
    parser.add_argument("--episodes", type=int, default=2, help="evaluation seeds per method")
    parser.add_argument("--length-s", type=float, default=120.0, help="episode length (s)")
    parser.add_argument("--backends", default="inline,process,spawn,ray",
                        help="among inline, process, spawn, ray (ray skipped when not installed)")
    parser.add_argument("--rounds", type=int, default=2,
                        help="rounds over the backends, every other one in reverse order")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    parser.add_argument("--suite-dir", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        _one(args.one, args.suite_dir, args.out, args.episodes, args.length_s)
        return
    if args.draw_seed == HELDOUT_SEED:
        parser.error("--draw-seed: that is the held-out suite's seed")
    wanted = [b.strip() for b in args.backends.split(",") if b.strip()]
    bad = [b for b in wanted if b not in _makers()]
    if bad:
        parser.error(f"--backends: unknown {bad}; expected among {', '.join(_makers())}")
    if importlib.util.find_spec("ray") is None and "ray" in wanted:
        wanted.remove("ray")
        print("ray: skipped, Ray is not installed")
    cores = os.cpu_count()
    rows, figures = [], {}
    load_before = os.getloadavg()
    print(f"machine: os.cpu_count() = {cores}; load average before "
          f"{load_before[0]:.2f} {load_before[1]:.2f} {load_before[2]:.2f} (1, 5, 15 min)")
    with tempfile.TemporaryDirectory(prefix="fgw-distributed-") as tmp:
        suite_dir = Path(tmp) / "suite"
        generate(args.scenarios, args.draw_seed, suite_dir, stratified=True)
        for k in range(args.rounds):
            for name in (wanted if k % 2 == 0 else wanted[::-1]):
                out = Path(tmp) / f"{name}-{k}"
                row = {"round": k + 1, **_measure(name, suite_dir, out, args)}
                figures[(name, k)] = _figures(json.loads((out / "suite.json").read_text()))
                rows.append(row)
                print(f"  round {k + 1}, {name}: {row['wall_s']:.1f} s", flush=True)
    reference = figures[(wanted[0], 0)]
    for r in rows:
        r["identical_figures"] = figures[(r["backend"], r["round"] - 1)] == reference
    best = {name: min((r for r in rows if r["backend"] == name), key=lambda r: r["wall_s"])
            for name in wanted}
    base = best.get("inline")
    load_after = os.getloadavg()
    print(f"suite: {args.scenarios} generated scenarios (draw {args.draw_seed}) x {METHODS}, "
          f"{args.episodes} seeds of {args.length_s:g} s each; each run a command of its own "
          "(interpreter start and imports included)")
    print(f"{'round':>5} {'backend':<8} {'workers':>7} {'wall s':>7} {'speed-up':>9} "
          f"{'in jobs s':>9} {'jobs CPU s':>10} {'in jobs':>8} {'cores busy':>10} "
          f"{'of them jobs':>12} {'same figures':>12}")
    for r in rows:
        inline = next((x for x in rows if x["backend"] == "inline" and x["round"] == r["round"]),
                      None)
        r["speedup_same_round"] = round(inline["wall_s"] / r["wall_s"], 3) if inline else None
        speed = "-" if inline is None else f"{r['speedup_same_round']:.2f}x"
        busy = "-" if r["cores_busy"] is None else f"{r['cores_busy']:.2f}"
        same = "yes" if r["identical_figures"] else "NO"
        print(f"{r['round']:>5} {r['backend']:<8} {r['workers']:>7} {r['wall_s']:>7.1f} "
              f"{speed:>9} {r['jobs_wall_s']:>9.1f} {r['jobs_cpu_s']:>10.1f} "
              f"{r['in_jobs']:>8.1%} {busy:>10} {r['jobs_cores']:>12.2f} {same:>12}")
    print(f"load average after {load_after[0]:.2f} {load_after[1]:.2f} {load_after[2]:.2f}; "
          f"'cores busy': every process on the machine during that run (of {cores}), "
          "'of them jobs': the jobs' own CPU; speed-up: over inline in the same round")
    summary = {}
    for name, r in best.items():
        summary[name] = {"best_wall_s": r["wall_s"],
                         "speedup_best": round(base["wall_s"] / r["wall_s"], 3) if base else None}
        print(f"best of {args.rounds}: {name} {r['wall_s']:.1f} s"
              + ("" if base is None else f", {summary[name]['speedup_best']:.2f}x over inline's "
                 f"best {base['wall_s']:.1f} s"))
    process = summary.get("process", {}).get("speedup_best")
    met = None if process is None else process >= TARGET
    print(f"target: speed-up >= {TARGET} with 2 workers (process, best of each): "
          + ("-" if met is None else f"{process:.2f}x, " + ("met" if met else "missed")))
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
        "best": summary,
        "all_identical": all(r["identical_figures"] for r in rows),
    }))


if __name__ == "__main__":
    main()
