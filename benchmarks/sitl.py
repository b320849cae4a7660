"""SITL benchmark: simulated seconds per wall second at the highest speed-up, beside the flight
and radio figures measured in the same run.

Run as ``python benchmarks/sitl.py [--quick] [--scenario configs/two_faps.yaml]``. The scenario
has three UAVs (the FGW and two FAPs), started hovering (``--airborne``) so that all three fly
JSBSim at every step. Measured, each over the same simulated duration:

* **flight only**: the three ``Multirotor`` vehicles advanced in the SITL's 0.05 s ticks,
  nothing else (the floor the SITL cannot beat);
* **radio only**: the scenario's links run over one second of samples, once a simulated second;
* **SITL, no client**: the whole server loop at ``--speedup 1e9`` (autopilots, telemetry
  encoding, radio, sockets) with nobody attached;
* **SITL, daemon-like client**: the same with a pymavlink client attached to every vehicle,
  GLOBAL_POSITION_INT requested at 10 Hz, ATTITUDE at 10 Hz, and a GUIDED position target sent
  to the FGW once per simulated second, as the positioning daemon does.

Prints a table, then one JSON line with the figures (ratios to the flight-only floor included).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

os.environ["MAVLINK20"] = "1"  # before mavutil picks its dialect

from pymavlink import mavutil  # noqa: E402

from fgw_service.config import load_scenario  # noqa: E402
from sitl.cli import build_server  # noqa: E402
from sitl.world import SitlWorld  # noqa: E402


def flight_only(scenario, duration_s: float) -> float:
    world = SitlWorld.from_scenario(scenario, airborne=True)
    t0 = time.perf_counter()
    n = int(round(duration_s / world.step_s))
    for _ in range(n):
        for v in world.vehicles:
            v.advance(world.step_s)
    return duration_s / (time.perf_counter() - t0)


def radio_only(scenario, duration_s: float) -> float:
    world = SitlWorld.from_scenario(scenario, airborne=True)
    world.warm_up()
    d = [np.full(10, 500.0 + 10.0 * i) for i in range(len(world.links))]
    t0 = time.perf_counter()
    for _ in range(int(duration_s)):
        for link, dist in zip(world.links, d, strict=True):
            link.advance(dist, 0.1)
    return duration_s / (time.perf_counter() - t0)


def _free_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(scenario, base: int, duration_s: float, ready, go) -> None:
    server = build_server(scenario, speedup=1e9, base_port=base, airborne=True)
    server.open()
    ready.set()
    go.wait(30)
    server.run(duration_s=duration_s)
    server.close()


def sitl_run(scenario, duration_s: float, with_client: bool) -> tuple[float, dict]:
    """The SITL in a child process (its own interpreter, as ``fgw-sitl`` runs), the client in
    this one; the figure is the simulated duration over the child's wall time."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    base = 30000 + (_free_port() % 20000)
    ready, go = ctx.Event(), ctx.Event()
    child = ctx.Process(target=_serve, args=(scenario, base, duration_s, ready, go))
    child.start()
    if not ready.wait(120):
        child.kill()
        raise RuntimeError("the SITL did not start")
    clients = []
    if with_client:
        for i in range(1 + len(scenario.faps)):
            c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{base + 10 * i}",
                                           source_system=255, source_component=190)
            c.mav.heartbeat_send(6, 8, 0, 0, 0)
            for msg_id in (33, 30):  # GLOBAL_POSITION_INT, ATTITUDE at 10 Hz
                c.mav.command_long_send(i + 1, 1, 511, 0, msg_id, 1e5, 0, 0, 0, 0, 0)
            clients.append(c)
    t0 = time.perf_counter()
    go.set()
    received = 0
    setpoints = 0
    last_sent_s = -1
    rng = np.random.default_rng(0)
    while child.is_alive():
        if not clients:
            child.join(0.05)
            continue
        for i, c in enumerate(clients):
            m = c.recv_match(blocking=True, timeout=0.002)
            while m is not None:
                received += 1
                if i == 0 and m.get_type() == "GLOBAL_POSITION_INT":
                    sim_s = m.time_boot_ms // 1000
                    if sim_s != last_sent_s:
                        last_sent_s = sim_s
                        x, y = rng.uniform(100, 900, 2)
                        c.mav.set_position_target_local_ned_send(
                            m.time_boot_ms, 1, 1, 1, 3576, y, x, -40.0, 0, 0, 0, 0, 0, 0, 0, 0)
                        setpoints += 1
                m = c.recv_match(blocking=False)
    wall = time.perf_counter() - t0
    child.join(10)
    for c in clients:
        c.close()
    return duration_s / wall, {"messages_received": received, "setpoints_sent": setpoints}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="30 simulated seconds, not 120")
    parser.add_argument("--scenario", default=str(ROOT / "configs" / "two_faps.yaml"))
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    duration = 30.0 if args.quick else 120.0
    n_uav = 1 + len(scenario.faps)
    fl = flight_only(scenario, duration)
    ra = radio_only(scenario, duration)
    bare, _ = sitl_run(scenario, duration, with_client=False)
    busy, stats = sitl_run(scenario, duration, with_client=True)
    rows = [
        ("flight only (3 UAVs, 0.05 s ticks)", fl, 1.0),
        ("radio only (the scenario's links)", ra, ra / fl),
        ("SITL flat out, no client", bare, bare / fl),
        ("SITL flat out, daemon-like client", busy, busy / fl),
    ]
    print(f"scenario {scenario.name}: {n_uav} UAVs, {len(scenario.links)} links, "
          f"{duration:.0f} simulated s each")
    print(f"{'what':42s} {'sim s / wall s':>15s} {'vs flight only':>15s}")
    for name, value, ratio in rows:
        print(f"{name:42s} {value:15.1f} {ratio:15.2f}")
    print(f"client: {stats['messages_received']} messages received, "
          f"{stats['setpoints_sent']} setpoints sent")
    print(json.dumps({
        "scenario": scenario.name,
        "uavs": n_uav,
        "duration_sim_s": duration,
        "flight_only_x_realtime": round(fl, 1),
        "radio_only_x_realtime": round(ra, 1),
        "sitl_no_client_x_realtime": round(bare, 1),
        "sitl_with_client_x_realtime": round(busy, 1),
        "sitl_with_client_vs_flight_only": round(busy / fl, 3),
        "client_messages_received": stats["messages_received"],
        "client_setpoints_sent": stats["setpoints_sent"],
    }))


if __name__ == "__main__":
    main()
