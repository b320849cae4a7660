"""Training speed: environment steps per wall- and CPU-second of ``fgw-service train``.

Trains a scenario's recipe (its ``training`` block: DQN settings, env workers, seed) for
``--steps`` steps with the package's :func:`~fgw_service.policy.train.train`, as the ``train``
command does, and prints steps per wall-second and per CPU-second (this process and its env
workers; numba's compilation and the imports are done before the clock starts), and a digest
of the trained weights. With ``--baseline REV`` the same training runs
first on revision REV's package, in the same run, and the speed-ups are printed beside, with
whether both trained the same weights (they must, for a change that only makes training
faster).

Usage: python benchmarks/train.py [--config PATH] [--steps N] [--baseline REV]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import baseline  # noqa: E402  (benchmarks/baseline.py, beside this script)

baseline.use_tree()

import stable_baselines3  # noqa: E402,F401  (imported before the clock starts)
import torch  # noqa: E402,F401

from fgw_service.config import load_scenario  # noqa: E402
from fgw_service.policy.env import PositioningEnv  # noqa: E402
from fgw_service.policy.train import load_policy, train  # noqa: E402

DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "asymmetric_rate_aware.yaml"


def _cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)  # env workers, once joined
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def measure(config: Path, steps: int) -> dict:
    scenario = load_scenario(config)
    warm = PositioningEnv(scenario)  # numba's compilation (or cache load) before the clock
    warm.reset(seed=0)
    for _ in range(3):
        warm.step(0)
    with tempfile.TemporaryDirectory() as out:
        started, cpu0 = time.perf_counter(), _cpu_s()
        summary = train(scenario, out, timesteps=steps, progress=False, command=["benchmark"])
        wall, cpu = time.perf_counter() - started, _cpu_s() - cpu0
        model = load_policy(Path(out) / "model.zip")
    digest = hashlib.sha256()
    for name, tensor in sorted(model.policy.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.numpy().tobytes())
    return {
        "config": config.name,
        "steps": int(summary["timesteps"]),
        "n_envs": int(summary["n_envs"]),
        "wall_s": wall,
        "cpu_s": cpu,
        "steps_per_wall_s": summary["timesteps"] / wall,
        "steps_per_cpu_s": summary["timesteps"] / cpu,
        "weights_sha256": digest.hexdigest(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    parser.add_argument("--steps", type=int, default=10000)
    parser.add_argument("--baseline", metavar="REV", help="measure REV's package too (old path)")
    args = parser.parse_args()
    config = args.config.resolve()
    old = None
    if args.baseline:
        old = baseline.run(
            args.baseline, Path(__file__), "--config", str(config), "--steps", str(args.steps)
        )
    row = measure(config, args.steps)
    print(
        f"{'':<10} {'steps':>7} {'envs':>4} {'wall s':>8} {'cpu s':>8} {'steps/wall-s':>13} "
        f"{'steps/cpu-s':>12}"
    )
    for label, r in ((f"old {args.baseline}", old), ("new", row)):
        if r is not None:
            print(
                f"{label[:10]:<10} {r['steps']:>7} {r['n_envs']:>4} {r['wall_s']:>8.1f} "
                f"{r['cpu_s']:>8.1f} {r['steps_per_wall_s']:>13.1f} {r['steps_per_cpu_s']:>12.1f}"
            )
    if old is not None:
        row["baseline"] = {"rev": args.baseline, **old}
        row["speedup_wall"] = row["steps_per_wall_s"] / old["steps_per_wall_s"]
        row["speedup_cpu"] = row["steps_per_cpu_s"] / old["steps_per_cpu_s"]
        row["same_weights"] = row["weights_sha256"] == old["weights_sha256"]
        print(
            f"speed-up: {row['speedup_wall']:.2f} x wall, {row['speedup_cpu']:.2f} x CPU; "
            f"same trained weights: {'yes' if row['same_weights'] else 'NO'}"
        )
    print(json.dumps({"benchmark": "train", **row}))


if __name__ == "__main__":
    main()
