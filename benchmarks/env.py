"""Env speed: decision steps (simulated seconds) per wall- and CPU-second on one core.

Runs the positioning env with JSBSim flight and Minstrel-HT links on each paper scenario with
random actions, and prints steps per wall-second, per CPU-second (the per-core figure on a
shared machine) and the ratio to real time (one decision per simulated second), then one JSON
line. With ``--baseline REV`` each scenario is first measured on revision REV's package (the
old path, e.g. ``3cc59f7``: the interpreted position controller, every vehicle integrated), in
the same run, and the speed-ups are printed beside.

Usage: python benchmarks/env.py [--steps N] [--baseline REV] [--scenario NAME]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

import baseline  # noqa: E402  (benchmarks/baseline.py, beside this script)

baseline.use_tree()

from fgw_service.policy.env import PositioningEnv  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
SCENARIOS = ("asymmetric", "moving_fap", "two_faps")
TARGET = 1000.0  # issue 15: decision steps per second per core on each paper scenario


def measure(name: str, steps: int) -> dict:
    env = PositioningEnv(CONFIGS / f"{name}.yaml", random_start=True)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(20):  # warm-up: numba compilation, caches
        env.step(int(rng.integers(5)))
    done_steps, resets = 0, 0
    started = time.perf_counter()
    cpu0 = time.process_time()
    while done_steps < steps:
        _, _, term, trunc, _ = env.step(int(rng.integers(5)))
        done_steps += 1
        if term or trunc:
            env.reset()
            resets += 1
    wall = time.perf_counter() - started
    cpu = time.process_time() - cpu0
    interval = env.scenario.episode.decision_interval_s
    return {
        "scenario": name,
        "uavs": 1 + len(env.scenario.faps),
        "links": len(env.scenario.links),
        "steps": done_steps,
        "resets": resets,
        "steps_per_wall_s": done_steps / wall,
        "steps_per_cpu_s": done_steps / cpu,
        "x_real_time": done_steps * interval / wall,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--baseline", metavar="REV", help="measure REV's package too (old path)")
    parser.add_argument("--scenario", choices=SCENARIOS, help="only this scenario")
    args = parser.parse_args()
    rows = []
    for name in [args.scenario] if args.scenario else SCENARIOS:
        old = None
        if args.baseline:
            old = baseline.run(
                args.baseline, Path(__file__), "--steps", str(args.steps), "--scenario", name
            )["results"][0]
        row = measure(name, args.steps)
        if old is not None:
            row["baseline"] = {"rev": args.baseline, **old}
            row["speedup_wall"] = row["steps_per_wall_s"] / old["steps_per_wall_s"]
            row["speedup_cpu"] = row["steps_per_cpu_s"] / old["steps_per_cpu_s"]
        rows.append(row)
    print(
        f"{'scenario':<12} {'UAVs':>4} {'links':>5} {'steps/wall-s':>13} {'steps/cpu-s':>12} "
        f"{'x real time':>12}"
        + (f"  {'old wall':>9} {'old cpu':>8} {'x wall':>7} {'x cpu':>6}" if args.baseline else "")
    )
    for r in rows:
        line = (
            f"{r['scenario']:<12} {r['uavs']:>4} {r['links']:>5} {r['steps_per_wall_s']:>13.0f} "
            f"{r['steps_per_cpu_s']:>12.0f} {r['x_real_time']:>12.0f}"
        )
        if "baseline" in r:
            b = r["baseline"]
            line += (
                f"  {b['steps_per_wall_s']:>9.0f} {b['steps_per_cpu_s']:>8.0f} "
                f"{r['speedup_wall']:>7.2f} {r['speedup_cpu']:>6.2f}"
            )
        print(line)
    print(f"target: >= {TARGET:.0f} steps per second per core on each scenario (issue 15)")
    print(
        json.dumps(
            {
                "benchmark": "env",
                "target_steps_per_s": TARGET,
                "results": rows,
                "min_steps_per_wall_s": min(r["steps_per_wall_s"] for r in rows),
                "min_steps_per_cpu_s": min(r["steps_per_cpu_s"] for r in rows),
            }
        )
    )


if __name__ == "__main__":
    main()
