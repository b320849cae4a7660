"""What any flight can reach: scripted flights against the fresh-link oracle.

The fresh oracle (``fgw_service.policy.oracle.oracle``) scores every cell with links that start
there. A flown FGW arrives with Minstrel-HT's memory of the way (docs/radio.md, calibration
note 5, checked against ns-3 in docs/ns3-reference.md): a link that comes closer often stays one
MCS low for the rest of the episode, and flying past a node and back out "unlocks" it only in
some runs. This benchmark measures how much of the fresh oracle a family of hand-written flights
reaches under the evaluation's seeds, beside the shipped policy, so the policy's figures can be
judged against what is reachable at all and not only against the fresh-link bound.

The flights, for each target cell (the fresh oracle's cell and the flown oracle's cell):
- straight there, one grid move per decision (``direct``) or one every two (``direct-slow``);
- a dip first: out to the point ``D`` m from one peer on the line from that peer to the target,
  then to the target (``dip-<peer>-<D>``), D in 150 m and 250 m; with two peers also both dips in
  either order. A dip toward a moving FAP waits until 30 s before the FAP's last arrival.

Prints one row per flight (mean last-20 s minimum over the seeds, as % of the fresh oracle, and
the share of runs at >= 90 % and >= 95 % of it), a summary line per scenario, and last one JSON
line with every scenario's summary. For the
asymmetric scenario the summary also gives the best flight that ends within 50 m of the oracle
cell, the service's end-to-end bar (issue 7). Last, each link the FGW approaches on its way
to the fresh oracle's cell is flown alone (20 seeds, 10 m/s): straight in, and after dips to
50-350 m, against a fresh link at that distance.

Usage: python benchmarks/reachable.py [--scenario NAME ...] [--seeds N]   (about 6 min for all
three scenarios with 12 seeds on one core)
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fgw_service.config import Scenario, load_scenario  # noqa: E402
from fgw_service.policy.actions import Action  # noqa: E402
from fgw_service.policy.baselines import grid_action_towards  # noqa: E402
from fgw_service.policy.episode import policy_controller, run_episode  # noqa: E402
from fgw_service.policy.oracle import flown_oracle, oracle  # noqa: E402
from fgw_service.policy.shipped import shipped_policy  # noqa: E402
from fgw_service.policy.train import load_policy  # noqa: E402
from fgw_service.topology import Topology  # noqa: E402
from fgw_service.world import SAMPLE_INTERVAL_S, make_link  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
SCENARIOS = ("asymmetric", "moving_fap", "two_faps")
DIP_DEPTHS_M = (150.0, 250.0)
E2E_RADIUS_M = 50.0
LINK_SEEDS = 20
LINK_SPEED_MPS = 10.0
LINK_DIPS_M = (50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0)
LINK_HOLDS_S = (3.0, 15.0)


def waypoint_controller(
    waypoints: list[tuple[tuple[float, float], float]], step_m: float, every: int
):
    """Fly the setpoint through ``waypoints`` ((x, y), not before t s) in order, on the grid."""
    state = {"i": 0}

    def act(obs: np.ndarray, info: dict) -> int:
        t = float(info.get("time_s", 0.0))
        sp = tuple(info["setpoint_m"])
        i = state["i"]
        while (
            i + 1 < len(waypoints)
            and t >= waypoints[i][1]
            and math.dist(sp, waypoints[i][0]) < step_m / 2
        ):
            i += 1
        state["i"] = i
        if every > 1 and int(round(t)) % every:
            return int(Action.SAME)
        point, due = waypoints[i]
        # until a waypoint is due, head for the final target
        return int(grid_action_towards(sp, point if t >= due else waypoints[-1][0], step_m))

    return act


def snap(p: np.ndarray, step: float) -> tuple[float, float]:
    return (float(round(p[0] / step) * step), float(round(p[1] / step) * step))


def peers(s: Scenario) -> dict[str, tuple[np.ndarray, float]]:
    """Each peer of the FGW: its final position and the time it gets there."""
    out = {}
    topo = Topology.from_scenario(s)
    for i in range(len(topo.links)):
        node = topo.peer(i)
        arrive = max((w.t_s for w in node.waypoints), default=0.0)
        out[node.name] = (np.asarray(s.final_position3_m(node)[:2], float), float(arrive))
    return out


def flights(s: Scenario, target: tuple[float, float]) -> dict[str, tuple[list, int]]:
    step = s.episode.step_m
    tgt = np.asarray(target, float)
    ends = peers(s)
    dips = {}
    for name, (pos, arrive) in ends.items():
        for depth in DIP_DEPTHS_M:
            d = np.linalg.norm(tgt - pos)
            if d <= depth + step:
                continue
            point = snap(pos + (tgt - pos) * depth / d, step)
            dips[(name, depth)] = (point, max(0.0, arrive - 30.0))
    out = {"direct": ([(target, 0.0)], 1), "direct-slow": ([(target, 0.0)], 2)}
    for (name, depth), dip in dips.items():
        out[f"dip-{name}-{depth:.0f}"] = ([dip, (target, 0.0)], 1)
    if len(ends) == 2:  # both dips, in either order, at one depth
        for ((na, da), a), ((nb, db), b) in itertools.permutations(dips.items(), 2):
            if na != nb and da == db:
                key = f"dip-{na}-{da:.0f}+{nb}-{db:.0f}"
                out[key] = ([a, (b[0], max(a[1], b[1])), (target, 0.0)], 1)
    return out


def link_study(s: Scenario, cell: tuple[float, float]) -> list[dict]:
    """Each link to a static peer that the FGW approaches on its way from the start to ``cell``,
    alone: fresh at the cell's distance, flown straight in at 10 m/s, and flown in after each dip
    (to 50-350 m, holding 3 s or 15 s); the share of 20 seeds that reach the fresh level."""
    out = []
    topo = Topology.from_scenario(s)
    start = np.asarray(topo.fgw.position_m[:2], float)
    length = int(s.episode.length_s)
    samples = round(1.0 / SAMPLE_INTERVAL_S)  # a second's
    for index, link in enumerate(topo.links):
        node = topo.peer(index)
        if node.waypoints:
            continue
        peer = np.asarray(node.position_m[:2], float)
        d0, d1 = float(np.linalg.norm(start - peer)), float(np.linalg.norm(np.asarray(cell) - peer))
        if d1 >= d0 - s.episode.step_m:
            continue

        def last20(path: list[tuple[float, float]], index: int = index) -> np.ndarray:
            ts, ds = zip(*path, strict=True)
            res = []
            for seed in range(LINK_SEEDS):
                lk = make_link(topo, index, seed)
                per = [
                    lk.advance(
                        np.interp(sec + np.arange(samples) * SAMPLE_INTERVAL_S, ts, ds),
                        SAMPLE_INTERVAL_S,
                    ).throughput_mbps
                    for sec in range(length)
                ]
                res.append(np.mean(per[-20:]))
            return np.array(res)

        fresh = last20([(0.0, d1), (length, d1)])
        level = 0.9 * float(np.median(fresh))
        paths = {"straight": [(0.0, d0), (5.0, d0), (5.0 + (d0 - d1) / LINK_SPEED_MPS, d1)]}
        for dip in LINK_DIPS_M:
            if dip >= d1:
                continue
            for hold in LINK_HOLDS_S:
                t1 = 5.0 + (d0 - dip) / LINK_SPEED_MPS
                t3 = t1 + hold + (d1 - dip) / LINK_SPEED_MPS
                if t3 > length - 30:  # back with 10 s to settle before the last 20 s
                    continue
                paths[f"dip {dip:.0f} m, hold {hold:.0f} s"] = [
                    (0.0, d0),
                    (5.0, d0),
                    (t1, dip),
                    (t1 + hold, dip),
                    (t3, d1),
                ]
        rows = {}
        for key, path in paths.items():
            v = last20([*path, (float(length), d1)])
            rows[key] = {"mean_mbps": float(v.mean()), "share": float((v >= level).mean())}
        dips = [k for k in rows if k != "straight"]
        best = max(dips, key=lambda k: rows[k]["mean_mbps"]) if dips else None
        r = {
            "link": f"{link.source}->{link.sink}",
            "from_m": d0,
            "to_m": d1,
            "fresh_mean_mbps": float(fresh.mean()),
            "straight": rows["straight"],
            "best_dip": best,
            "best_dip_result": rows[best] if best else None,
        }
        out.append(r)
        dip_text = (
            f"best {best}: {rows[best]['mean_mbps']:.2f} ({rows[best]['share']:.2f})"
            if best
            else "no dip returns in time"
        )
        print(
            f"  {s.name:10s} link {r['link']} alone, {d0:.0f} -> {d1:.0f} m, {LINK_SEEDS} seeds:"
            f" fresh {r['fresh_mean_mbps']:.2f}; straight {rows['straight']['mean_mbps']:.2f}"
            f" ({rows['straight']['share']:.2f} at the fresh level); {dip_text}",
            flush=True,
        )
    return out


def measure(name: str, seeds: list[int]) -> dict:
    s = load_scenario(CONFIGS / f"{name}.yaml")
    fresh = oracle(s)
    flown = flown_oracle(s, seeds[:3], fresh_cell_m=fresh.cell_m)
    ref = fresh.min_throughput_mbps
    rows = []
    for label, cell in (("oracle", fresh.cell_m), ("flown", flown.cell_m)):
        cell = (float(cell[0]), float(cell[1]))
        for fname, (wps, every) in flights(s, cell).items():
            runs = [
                run_episode(s, waypoint_controller(wps, s.episode.step_m, every), seed)
                for seed in seeds
            ]
            v = np.array([r["last20s_min_throughput_mbps"] for r in runs])
            end_m = float(np.mean([math.dist(r["final_position_m"], fresh.cell_m) for r in runs]))
            rows.append(
                {
                    "target": label,
                    "cell_m": list(cell),
                    "flight": fname,
                    "mean_mbps": float(v.mean()),
                    "share_90": float((v >= 0.9 * ref).mean()),
                    "share_95": float((v >= 0.95 * ref).mean()),
                    "end_from_oracle_cell_m": end_m,
                }
            )
            r = rows[-1]
            print(
                f"  {name:10s} {label:6s} {str(cell):14s} {fname:28s} {r['mean_mbps']:6.2f} Mbit/s"
                f" {100 * r['mean_mbps'] / ref:5.1f} %  >=90 %: {r['share_90']:4.2f}"
                f"  >=95 %: {r['share_95']:4.2f}",
                flush=True,
            )
    links = link_study(s, (float(fresh.cell_m[0]), float(fresh.cell_m[1])))
    model = load_policy(shipped_policy(s.name))
    pol = np.array(
        [
            run_episode(s, policy_controller(model), seed)["last20s_min_throughput_mbps"]
            for seed in seeds
        ]
    )
    best = max(rows, key=lambda r: r["mean_mbps"])
    near = [r for r in rows if r["end_from_oracle_cell_m"] <= E2E_RADIUS_M]
    best_near = max(near, key=lambda r: r["share_90"]) if near else None
    return {
        "scenario": name,
        "seeds": len(seeds),
        "fresh_oracle_mbps": ref,
        "fresh_oracle_cell_m": list(fresh.cell_m),
        "flown_oracle_cell_m": list(flown.cell_m),
        "best_flight": best,
        "best_flight_pct_of_oracle": 100 * best["mean_mbps"] / ref,
        "best_flight_near_oracle_cell": best_near,
        "policy_mean_mbps": float(pol.mean()),
        "policy_pct_of_oracle": 100 * float(pol.mean()) / ref,
        "policy_share_90": float((pol >= 0.9 * ref).mean()),
        "policy_share_95": float((pol >= 0.95 * ref).mean()),
        "links_alone": links,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", choices=SCENARIOS)
    ap.add_argument("--seeds", type=int, default=12, help="evaluation seeds 0..N-1 (default 12)")
    args = ap.parse_args()
    if args.seeds < 1:
        ap.error("--seeds must be at least 1")
    seeds = list(range(args.seeds))
    results = []
    for name in args.scenario or SCENARIOS:
        t0 = time.perf_counter()
        res = measure(name, seeds)
        print(
            f"{name}: fresh oracle {res['fresh_oracle_mbps']:.2f} Mbit/s; best scripted flight"
            f" {res['best_flight']['flight']} to {res['best_flight']['cell_m']}:"
            f" {res['best_flight_pct_of_oracle']:.1f} %;"
            f" shipped policy {res['policy_pct_of_oracle']:.1f} %"
            f" ({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
        results.append(res)
    print(json.dumps({"seeds": args.seeds, "scenarios": results}))


if __name__ == "__main__":
    main()
