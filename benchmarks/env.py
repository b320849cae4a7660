"""Env speed: decision steps (simulated seconds) per wall-second on one core.

Runs the positioning env with JSBSim flight and Minstrel-HT links on each paper scenario with
random actions, and prints steps per wall-second and the ratio to real time (one decision per
simulated second), then one JSON line. Usage: python benchmarks/env.py [--steps N]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fgw_service.policy.env import PositioningEnv  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"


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
    args = parser.parse_args()
    rows = [measure(n, args.steps) for n in ("asymmetric", "moving_fap", "two_faps")]
    print(f"{'scenario':<12} {'UAVs':>4} {'links':>5} {'steps/wall-s':>13} {'steps/cpu-s':>12} "
          f"{'x real time':>12}")
    for r in rows:
        print(f"{r['scenario']:<12} {r['uavs']:>4} {r['links']:>5} {r['steps_per_wall_s']:>13.0f} "
              f"{r['steps_per_cpu_s']:>12.0f} {r['x_real_time']:>12.0f}")
    target = 100.0
    print(f"target: >= {target:.0f} steps per wall-second per core (issue 5)")
    print(json.dumps({"benchmark": "env", "target_steps_per_s": target, "results": rows,
                      "min_steps_per_wall_s": min(r["steps_per_wall_s"] for r in rows)}))


if __name__ == "__main__":
    main()
