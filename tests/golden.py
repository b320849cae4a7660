"""Golden flights: what ``evaluate`` flies today, recorded so that a refactor can prove it
changed nothing a user sees.

For seeds 0-2 of each paper scenario, the shipped policy and the scenario's paper baseline fly
their evaluation episodes (``run_episode``'s fixed start), and every decision's action, setpoint,
every node's position, every link's throughput and SNR, every FAP's throughput and the reward
are kept at full precision. ``tests/test_golden.py`` flies them again and compares bit for bit.

A change that is *meant* to alter behaviour (a radio or flight fix) re-records them, in the same
commit, with the reason in the commit message::

    .venv/bin/python -m tests.golden            # rewrites tests/data/golden/*.json.gz

``--compare`` prints first, for every scenario and method, how far the new flights are from
the recorded ones (positions, setpoints, link and FAP throughputs, rewards, and the mean FAP
throughput of each): the evidence a re-recording's commit message quotes. ``--no-write``
compares only::

    .venv/bin/python -m tests.golden --compare [--no-write]
"""

from __future__ import annotations

import argparse
import gzip
import json
from pathlib import Path
from typing import Any

from fgw_service.config import load_scenario
from fgw_service.policy.baselines import Baseline
from fgw_service.policy.env import PositioningEnv
from fgw_service.policy.evaluate import baseline_controller, policy_controller, scenario_baselines
from fgw_service.policy.shipped import SHIPPED_SCENARIOS, shipped_policy
from fgw_service.policy.train import load_policy

REPO = Path(__file__).resolve().parent.parent
GOLDEN = REPO / "tests" / "data" / "golden"
SEEDS = (0, 1, 2)


def fly(scenario, controller, seed: int) -> list[dict[str, Any]]:
    """One evaluation episode, every decision recorded at full precision."""
    env = PositioningEnv(scenario, random_start=False)
    obs, info = env.reset(seed=seed)
    info = {**info, "positions_m": {k: v.tolist() for k, v in env.world.positions_m().items()}}
    steps = []
    done = False
    while not done:
        action = int(controller(obs, info))
        obs, _reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        steps.append(
            {
                "t": info["time_s"],
                "action": info["action"],
                "setpoint": info["setpoint_m"],
                "positions": info["positions_m"],
                "links": info["link_throughputs_mbps"],
                "snrs": info["receiver_snrs_db"],
                "faps": info["fap_throughputs_mbps"],
                "reward": info["paper_reward"],
                "obs": [float(v) for v in obs],
            }
        )
    env.close()
    return steps


def record(name: str) -> dict[str, Any]:
    """Every method's flights on seeds 0-2 of one paper scenario."""
    scenario = load_scenario(REPO / "configs" / f"{name}.yaml")
    methods = {"policy": policy_controller(load_policy(shipped_policy(name)))}
    for baseline in scenario_baselines(scenario):
        methods[baseline] = baseline_controller(Baseline(baseline, scenario))
    return {
        method: {str(seed): fly(scenario, ctrl, seed) for seed in SEEDS}
        for method, ctrl in methods.items()
    }


def path_for(name: str) -> Path:
    return GOLDEN / f"{name}.json.gz"


def load(name: str) -> dict[str, Any]:
    with gzip.open(path_for(name), "rt", encoding="utf-8") as fh:
        return json.load(fh)


def differences(recorded: dict[str, Any], flown: dict[str, Any]) -> dict[str, dict[str, float]]:
    """Per method, over its seeds: the largest differences between two sets of flights, and the
    mean FAP throughput (Mbit/s) of each."""
    out = {}
    for method, seeds in recorded.items():
        worst = {
            "position_m": 0.0,
            "setpoint_m": 0.0,
            "link_mbps": 0.0,
            "fap_mbps": 0.0,
            "reward": 0.0,
            "decisions": 0,
            "differing_decisions": 0,
        }
        means = {"fap_mean_recorded_mbps": [], "fap_mean_flown_mbps": []}
        for seed, want in seeds.items():
            got = flown[method][seed]
            if len(got) != len(want):
                raise ValueError(f"{method} seed {seed}: {len(want)} decisions, {len(got)} flown")
            for a, b in zip(want, got, strict=True):
                worst["decisions"] += 1
                worst["differing_decisions"] += a != b
                for key, name in (
                    ("positions", "position_m"),
                    ("setpoint", "setpoint_m"),
                    ("links", "link_mbps"),
                    ("faps", "fap_mbps"),
                ):
                    pairs = zip(_flat(a[key]), _flat(b[key]), strict=True)
                    worst[name] = max([worst[name]] + [abs(x - y) for x, y in pairs])
                worst["reward"] = max(worst["reward"], abs(a["reward"] - b["reward"]))
                means["fap_mean_recorded_mbps"].extend(_flat(a["faps"]))
                means["fap_mean_flown_mbps"].extend(_flat(b["faps"]))
        out[method] = {**worst, **{k: sum(v) / len(v) for k, v in means.items()}}
    return out


def _flat(value: Any) -> list[float]:
    if isinstance(value, dict):
        return [x for k in sorted(value) for x in _flat(value[k])]
    if isinstance(value, list):
        return [x for v in value for x in _flat(v)]
    return [float(value)]


def compare(write: bool = False) -> None:
    """Fly every golden flight again and print how far it is from the recorded one; with
    ``write``, record the new flights too (one flight of each, not two)."""
    for name in SHIPPED_SCENARIOS:
        flown = record(name)
        for method, d in differences(load(name), flown).items():
            print(
                f"{name:<11} {method:<10} decisions {d['differing_decisions']:>4}/"
                f"{d['decisions']:<4} differ; max |d| position {d['position_m']:.2e} m, "
                f"setpoint {d['setpoint_m']:.2e} m, link {d['link_mbps']:.3f} Mbit/s, "
                f"FAP {d['fap_mbps']:.3f} Mbit/s, reward {d['reward']:.4f}; FAP mean "
                f"{d['fap_mean_recorded_mbps']:.3f} -> {d['fap_mean_flown_mbps']:.3f} Mbit/s",
                flush=True,
            )
        if write:
            _write(name, flown)


def _write(name: str, flights: dict[str, Any]) -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    data = json.dumps(flights, separators=(",", ":"))
    # mtime=0: the same flights give the same bytes, so git sees no change when none is
    with gzip.GzipFile(path_for(name), "wb", mtime=0) as fh:
        fh.write(data.encode("utf-8"))
    print(f"{path_for(name).relative_to(REPO)}: {path_for(name).stat().st_size} bytes")


def main() -> None:
    parser = argparse.ArgumentParser(description="Record (or compare) the golden flights.")
    parser.add_argument("--compare", action="store_true", help="print the differences first")
    parser.add_argument(
        "--no-write", action="store_true", help="with --compare: compare only, write nothing"
    )
    args = parser.parse_args()
    if args.compare:
        compare(write=not args.no_write)
        return
    for name in SHIPPED_SCENARIOS:
        _write(name, record(name))


if __name__ == "__main__":
    main()
