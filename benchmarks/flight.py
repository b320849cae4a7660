"""Flight model benchmark: speed (times real time) and the integration/control-rate study.

Run as ``python benchmarks/flight.py [--quick]``. Prints readable tables and, as its last line,
one JSON object with the figures. What it measures:

* **speed**: simulated seconds per wall-clock second for one vehicle (hovering, which a vehicle
  at rest does without integrating, and flying random 25 m setpoints once a second as the
  training env does: integrated all the way) and per vehicle of a 3-vehicle
  ``Fleet`` advanced 1 s at a time sampled every 0.1 s; the cost of ``reset`` against building
  a new vehicle (JSBSim's XML parse);
* **integration rate**: the same manoeuvre (a 25 m step, then a 200 m leg) at several JSBSim
  rates, compared with a 480 Hz reference run: the largest position difference, the 25 m
  step's settling time and the speed, so that the default rate is chosen by measurement;
* **control rate**: the Python position loop at several rates at the default JSBSim rate.

In the two rate tables "x real" includes reading the full state every 0.05 s, so it is lower
than the speed figures below, which read positions only as the env does.

``--speed-only`` skips the rate studies; ``--baseline REV`` measures the speed figures of
revision REV's package too, in the same run (e.g. ``3cc59f7``: the interpreted controller and
every vehicle integrated, the old path), and prints the speed-ups.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import baseline  # noqa: E402  (benchmarks/baseline.py)

baseline.use_tree()

from fgw_service.flight import Fleet, Multirotor, Venue  # noqa: E402


def _ground_height(sim_rate_hz: float) -> float:
    """Height of the centre of gravity after 20 s resting on the skids (0.146 m when stable)."""
    v = Multirotor(start_m=(10.0, 10.0, 0.0), airborne=False, sim_rate_hz=sim_rate_hz)
    v.arm()
    v.takeoff(20.0)
    v.advance(20.0)
    v.land()
    for _ in range(100):
        v.advance(1.0)
        if v.landed:
            break
    return float(v.state.position_m[2]) if v.landed else float("nan")


def _manoeuvre(sim_rate_hz: float, control_rate_hz: float) -> dict[str, float | bool]:
    """A 25 m step, then a 200 m leg; positions every 0.05 s, plus the step's figures."""
    v = Multirotor(
        start_m=(100.0, 500.0, 40.0),
        venue=Venue(),
        sim_rate_hz=sim_rate_hz,
        control_rate_hz=control_rate_hz,
    )
    v.advance(1.0)
    v.set_position_target((125.0, 500.0, 40.0))
    track: list[tuple[float, float, float]] = []
    step_x: list[float] = []
    max_tilt = 0.0
    max_speed = 0.0
    t0 = time.perf_counter()
    for k in range(40 * 20):  # 40 s
        if k == 10 * 20:
            v.set_position_target((325.0, 500.0, 40.0))
        v.advance(0.05)
        s = v.state
        track.append(tuple(s.position_m))
        if k < 10 * 20:
            step_x.append(float(s.position_m[0]))
        max_tilt = max(max_tilt, math.degrees(s.tilt_rad))
        max_speed = max(max_speed, s.speed_mps)
    wall = time.perf_counter() - t0
    err = np.abs(np.array(step_x) - 125.0)
    outside = np.nonzero(err > 1.0)[0]
    settle = 0.05 * (outside[-1] + 1) if len(outside) else 0.0
    final = np.array(track[-1])
    diverged = not np.all(np.isfinite(final)) or abs(final[0] - 325.0) > 1.0
    return {
        "track": np.array(track),
        "settle_s": settle,
        "overshoot_m": max(0.0, max(step_x) - 125.0),
        "max_tilt_deg": max_tilt,
        "max_speed_mps": max_speed,
        "diverged": bool(diverged),
        "x_realtime": 40.0 / wall,
    }


def _speed_single(seconds: float) -> dict[str, float]:
    rng = np.random.default_rng(1)
    warm = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue())  # compiled code loaded
    warm.set_position_target((510.0, 500.0, 40.0))
    warm.advance(2.0)
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue())
    t0, c0 = time.perf_counter(), time.process_time()
    v.advance(seconds)
    hover = seconds / (time.perf_counter() - t0)
    hover_cpu = seconds / max(time.process_time() - c0, 1e-9)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(int(seconds)):
        x, y, _z = v.position_m()
        dx, dy = [(25, 0), (-25, 0), (0, 25), (0, -25), (0, 0)][int(rng.integers(5))]
        v.set_position_target((x + dx, y + dy, 40.0))
        v.advance(1.0)
    moving = seconds / (time.perf_counter() - t0)
    moving_cpu = seconds / max(time.process_time() - c0, 1e-9)
    return {
        "hover_x_realtime": hover,
        "moving_x_realtime": moving,
        "hover_x_cpu": hover_cpu,
        "moving_x_cpu": moving_cpu,
    }


def _speed_fleet(seconds: float) -> float:
    rng = np.random.default_rng(2)
    fleet = Fleet(
        [
            Multirotor(name=f"uav{i}", start_m=(300.0 + 200 * i, 500.0, 40.0), venue=Venue())
            for i in range(3)
        ]
    )
    t0 = time.perf_counter()
    for _ in range(int(seconds)):
        for v in fleet:
            x, y, _z = v.position_m()
            v.set_position_target((x + rng.uniform(-25, 25), y + rng.uniform(-25, 25), 40.0))
        fleet.advance(1.0, sample_interval_s=0.1)
    wall = time.perf_counter() - t0
    return seconds / wall  # fleet-seconds per wall-second (each vehicle advanced that much)


def _inner_loop_cost(n: int) -> dict[str, float]:
    """What the attitude/rate loops would cost in Python at the JSBSim rate, per simulated s.

    The shipped design runs them as JSBSim FCS XML inside ``FGFDMExec.run()``; the alternative
    is a Python function at every JSBSim step reading the attitude and rates, running the same
    P and PID laws and mixer, and writing four rotor commands. This times such a function
    (the same arithmetic, written to the same properties' inputs) against ``run()`` itself.
    """
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue())
    fdm = v._fdm
    state = {"ip": 0.0, "iq": 0.0, "ir": 0.0, "ep": 0.0, "eq": 0.0}
    dt = 1.0 / v.sim_rate_hz

    def python_inner_step() -> None:
        phi = fdm["attitude/phi-rad"]
        theta = fdm["attitude/theta-rad"]
        psi = fdm["attitude/psi-rad"]
        p = fdm["velocities/p-rad_sec"]
        q = fdm["velocities/q-rad_sec"]
        r = fdm["velocities/r-rad_sec"]
        pc = max(-4.0, min(4.0, 6.0 * (fdm["fcs/fgw/roll-cmd-rad"] - phi)))
        qc = max(-4.0, min(4.0, 6.0 * (fdm["fcs/fgw/pitch-cmd-rad"] - theta)))
        e = fdm["fcs/fgw/heading-cmd-rad"] - psi
        rc = max(-1.5, min(1.5, 3.0 * math.atan2(math.sin(e), math.cos(e))))
        ep, eq, er = pc - p, qc - q, rc - r
        state["ip"] += 10.0 * ep * dt
        state["iq"] += 10.0 * eq * dt
        state["ir"] += 2.0 * er * dt
        lt = 0.019 * (25.0 * ep + state["ip"] + 0.25 * (ep - state["ep"]) / dt)
        mt = 0.019 * (25.0 * eq + state["iq"] + 0.25 * (eq - state["eq"]) / dt)
        nt = 0.0252 * (8.0 * er + state["ir"])
        state["ep"], state["eq"] = ep, eq
        c = 0.25 * fdm["fcs/fgw/thrust-cmd-n"]
        lr, mr, nr = lt / 0.6604, mt / 0.6604, nt / 0.064
        for name, val in (
            ("fr", c - lr + mr + nr),
            ("al", c + lr - mr + nr),
            ("fl", c + lr + mr - nr),
            ("ar", c - lr - mr - nr),
        ):
            fdm[f"fcs/fgw/{name}-python-n"] = min(max(val, 0.0), 8.0)

    run = fdm.run
    best_run = best_py = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            run()
        best_run = min(best_run, (time.perf_counter() - t0) / n)
        t0 = time.perf_counter()
        for _ in range(n):
            python_inner_step()
        best_py = min(best_py, (time.perf_counter() - t0) / n)
    return {
        "jsbsim_step_us": best_run * 1e6,
        "python_inner_step_us": best_py * 1e6,
        "python_inner_ms_per_sim_s": best_py * v.sim_rate_hz * 1e3,
        "jsbsim_ms_per_sim_s": best_run * v.sim_rate_hz * 1e3,
    }


def _reset_cost(n: int) -> dict[str, float]:
    v = Multirotor(start_m=(500.0, 500.0, 40.0), venue=Venue())
    t0 = time.perf_counter()
    for i in range(n):
        v.reset(start_m=(100.0 + i % 800, 500.0, 40.0))
    reset_ms = (time.perf_counter() - t0) / n * 1e3
    t0 = time.perf_counter()
    for i in range(max(3, n // 10)):
        Multirotor(start_m=(100.0 + i, 500.0, 40.0), venue=Venue())
    new_ms = (time.perf_counter() - t0) / max(3, n // 10) * 1e3
    return {"reset_ms": reset_ms, "new_vehicle_ms": new_ms}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs (a smoke check)")
    parser.add_argument("--speed-only", action="store_true", help="skip the rate studies")
    parser.add_argument("--baseline", metavar="REV", help="measure REV's package too (old path)")
    args = parser.parse_args()
    seconds = 60.0 if args.quick else 300.0
    if args.speed_only:
        _speed(seconds, args)
        return

    print("Integration rate (control loop 40 Hz); reference: JSBSim at 480 Hz")
    ref = _manoeuvre(480.0, 40.0)
    rates = {}
    print(
        f"{'sim Hz':>7} {'max |dp| m':>11} {'settle s':>9} {'overshoot m':>12} "
        f"{'tilt deg':>9} {'speed m/s':>10} {'landed CG m':>12} {'x real':>8}"
    )
    for hz in (40.0, 80.0, 120.0, 240.0, 480.0):
        r = _manoeuvre(hz, 40.0)
        ground = _ground_height(hz)
        dev = float(np.max(np.linalg.norm(r["track"] - ref["track"], axis=1)))
        if not np.isfinite(dev):
            dev = float("inf")
        rates[str(int(hz))] = {
            "max_dev_from_480hz_m": dev,
            "settle_s": r["settle_s"],
            "overshoot_m": r["overshoot_m"],
            "max_tilt_deg": r["max_tilt_deg"],
            "max_speed_mps": r["max_speed_mps"],
            "diverged": r["diverged"],
            "landed_cg_height_m": ground,
            "x_realtime": r["x_realtime"],
        }
        print(
            f"{hz:7.0f} {dev:11.3f} {r['settle_s']:9.2f} {r['overshoot_m']:12.2f} "
            f"{r['max_tilt_deg']:9.1f} {r['max_speed_mps']:10.2f} {ground:12.3f} "
            f"{r['x_realtime']:8.0f}" + ("  DIVERGED" if r["diverged"] else "")
        )

    print("\nControl (Python position loop) rate, JSBSim at 80 Hz; reference: control at 80 Hz")
    ctrl_ref = _manoeuvre(80.0, 80.0)
    print(
        f"{'ctrl Hz':>7} {'max |dp| m':>11} {'settle s':>9} {'overshoot m':>12} "
        f"{'tilt deg':>9} {'speed m/s':>10} {'x real':>8}"
    )
    controls = {}
    for hz in (10.0, 20.0, 40.0, 80.0):
        r = _manoeuvre(80.0, hz)
        dev = float(np.max(np.linalg.norm(r["track"] - ctrl_ref["track"], axis=1)))
        controls[str(int(hz))] = {
            "max_dev_from_80hz_control_m": dev,
            "settle_s": r["settle_s"],
            "overshoot_m": r["overshoot_m"],
            "max_tilt_deg": r["max_tilt_deg"],
            "max_speed_mps": r["max_speed_mps"],
            "x_realtime": r["x_realtime"],
        }
        print(
            f"{hz:7.0f} {dev:11.3f} {r['settle_s']:9.2f} {r['overshoot_m']:12.2f} "
            f"{r['max_tilt_deg']:9.1f} {r['max_speed_mps']:10.2f} {r['x_realtime']:8.0f}"
        )

    figures = {"integration_rate": rates, "control_rate": controls}
    _speed(seconds, args, figures)


def _speed(seconds: float, args: argparse.Namespace, figures: dict | None = None) -> None:
    """The speed figures (and the baseline's, measured first, with the speed-ups)."""
    old = None
    if args.baseline:
        extra = ["--quick"] if args.quick else []
        old = baseline.run(args.baseline, Path(__file__), "--speed-only", *extra)
    single = _speed_single(seconds)
    fleet = _speed_fleet(seconds / 3.0)
    reset = _reset_cost(200)
    inner = _inner_loop_cost(4000)
    print("\nSpeed at the defaults (JSBSim 80 Hz, control 40 Hz), simulated s per wall s")
    print(
        f"  one vehicle, hovering:                  {single['hover_x_realtime']:8.0f} x"
        f"  ({single['hover_x_cpu']:.0f} x per CPU second)"
    )
    print(
        f"  one vehicle, a 25 m setpoint each 1 s:  {single['moving_x_realtime']:8.0f} x"
        f"  ({single['moving_x_cpu']:.0f} x per CPU second)"
    )
    print(
        f"  3-vehicle fleet, sampled every 0.1 s:   {fleet:8.0f} x (fleet),"
        f" {3 * fleet:8.0f} x per vehicle"
    )
    print(
        f"  reset: {reset['reset_ms']:.3f} ms; new vehicle (XML load): "
        f"{reset['new_vehicle_ms']:.2f} ms ({reset['new_vehicle_ms'] / reset['reset_ms']:.0f}x)"
    )
    print("\nInner loops: JSBSim XML (inside run()) against the same loops in Python, per step")
    print(
        f"  FGFDMExec.run() with the XML attitude/rate FCS: {inner['jsbsim_step_us']:6.2f} us"
        f"  = {inner['jsbsim_ms_per_sim_s']:.2f} ms per simulated s"
    )
    print(
        f"  the same loops as a Python function:            "
        f"{inner['python_inner_step_us']:6.2f} us  = "
        f"{inner['python_inner_ms_per_sim_s']:.2f} ms per simulated s, on top"
    )
    figures = {
        **(figures or {}),
        "benchmark": "flight",
        "sim_rate_hz": 80.0,
        "control_rate_hz": 40.0,
        "hover_x_realtime": single["hover_x_realtime"],
        "moving_x_realtime": single["moving_x_realtime"],
        "hover_x_cpu": single["hover_x_cpu"],
        "moving_x_cpu": single["moving_x_cpu"],
        "fleet3_x_realtime": fleet,
        "fleet3_per_vehicle_x_realtime": 3 * fleet,
        "reset_ms": reset["reset_ms"],
        "new_vehicle_ms": reset["new_vehicle_ms"],
        "inner_loops": inner,
    }
    if old is not None:
        figures["baseline"] = {"rev": args.baseline, **{k: old[k] for k in _SPEED_KEYS}}
        print(f"\nAgainst {args.baseline} (the old path), measured first in this run:")
        for key in _SPEED_KEYS:
            figures[f"speedup_{key}"] = figures[key] / old[key]
            ratio = figures[key] / old[key]
            print(f"  {key:<30} {old[key]:8.0f} -> {figures[key]:8.0f}  ({ratio:.2f}x)")
    print(json.dumps(figures))


_SPEED_KEYS = (
    "hover_x_realtime",
    "moving_x_realtime",
    "hover_x_cpu",
    "moving_x_cpu",
    "fleet3_per_vehicle_x_realtime",
)


if __name__ == "__main__":
    main()
