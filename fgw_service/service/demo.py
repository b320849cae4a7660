"""``fgw-service demo``: the SITL as a subprocess, the daemon against it over UDP, a summary.

The SITL (``fgw-sitl CONFIG --airborne --speedup K --base-port P``) runs in its own process; the
daemon talks to it only over loopback MAVLink, exactly as it would to a real autopilot. The UAVs
start hovering at their start positions in GUIDED (``--airborne``: the FAPs fly their waypoint
schedules from the first simulated second); the daemon flies the FGW with the policy for the
scenario's episode length, then holds it and stops the SITL. The oracle's cell and minimum
throughput (:func:`fgw_service.policy.oracle.oracle`) are the yardstick of the summary.
"""

from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path
from typing import Any, TextIO

from fgw_service.config import Scenario, load_scenario
from fgw_service.service.report import draw_figures, load_flight, summarize, write_json
from fgw_service.service.run import RECORD_NAME, run_service

__all__ = ["DEMO_SCENARIOS", "scenario_path", "free_base_port", "start_sitl", "run_demo"]

DEMO_SCENARIOS = ("asymmetric", "moving_fap", "two_faps")
#: Simulated seconds per wall second: ten times real time keeps the 230 s moving-FAP flight
#: well under a minute while the daemon still has 100 ms of wall time per decision.
DEFAULT_SPEEDUP = 10.0
#: How long the SITL may take to print its endpoints (JSBSim and the radio kernel warm up).
SITL_START_TIMEOUT_S = 60.0


def scenario_path(name: str) -> Path:
    """The scenario YAML shipped in the package for ``name`` (``fgw_service/configs/``, which the
    source tree's ``configs/`` links to), so that an installed wheel runs the demo too."""
    if name not in DEMO_SCENARIOS:
        raise ValueError(f"--scenario: expected one of {', '.join(DEMO_SCENARIOS)}, got {name!r}")
    path = Path(str(resources.files("fgw_service") / "configs" / f"{name}.yaml"))
    if not path.is_file():
        raise ValueError(f"--scenario: {name}.yaml is missing from the package ({path.parent})")
    return path


def free_base_port(n: int) -> int:
    """A base port P with P, P + 10, ..., P + 10 (n - 1) free UDP ports on loopback."""
    for _ in range(200):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", 0))
            base = s.getsockname()[1]
        if base + 10 * n > 65535:
            continue
        socks = []
        try:
            for i in range(n):
                t = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(t)
                t.bind(("127.0.0.1", base + 10 * i))
            return base
        except OSError:
            continue
        finally:
            for t in socks:
                t.close()
    raise RuntimeError("no free range of UDP ports on loopback")


def start_sitl(
    config: str | Path,
    base_port: int,
    speedup: float,
    log_dir: Path | None = None,
    airborne: bool = True,
    extra: list[str] | None = None,
) -> subprocess.Popen:
    """Start ``fgw-sitl`` as a subprocess and wait (bounded) until it serves its endpoints."""
    cmd = [
        sys.executable,
        "-m",
        "sitl.cli",
        str(config),
        "--speedup",
        f"{speedup:g}",
        "--base-port",
        str(base_port),
    ]
    if airborne:
        cmd.append("--airborne")
    if log_dir is not None:
        cmd += ["--log-dir", str(log_dir)]
    cmd += extra or []
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    if log_dir is not None:
        log_dir.mkdir(parents=True, exist_ok=True)
    stderr = (log_dir / "sitl.stderr").open("w") if log_dir is not None else subprocess.DEVNULL
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=stderr, text=True, env=env)
    proc.stderr_file = stderr  # type: ignore[attr-defined]  (closed by stop_process)
    deadline = time.monotonic() + SITL_START_TIMEOUT_S
    lines = []
    assert proc.stdout is not None
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line.rstrip())
        if line.startswith("speedup"):
            return proc
    proc.kill()
    proc.wait(timeout=10)
    raise RuntimeError(f"the SITL did not start: {' | '.join(lines) or 'no output'}")


def stop_process(proc: subprocess.Popen, timeout_s: float = 10.0) -> None:
    """SIGTERM, then SIGKILL after ``timeout_s``."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=timeout_s)
    if proc.stdout is not None:
        proc.stdout.close()
    err = getattr(proc, "stderr_file", None)
    if err is not None and hasattr(err, "close"):
        err.close()


def run_demo(
    name: str = "asymmetric",
    out_dir: str | Path = "fgw-demo",
    policy_path: str | Path | None = None,
    speedup: float = DEFAULT_SPEEDUP,
    duration_s: float | None = None,
    metrics: str = "sitl",
    quiet: bool = False,
    stream: TextIO | None = None,
    say: Any = print,
) -> dict[str, Any]:
    """The whole demo; returns the summary (also written to ``OUT/summary.json``)."""
    from fgw_service.policy.oracle import oracle
    from fgw_service.policy.shipped import shipped_policy
    from fgw_service.policy.train import load_policy

    path = scenario_path(name)
    scenario: Scenario = load_scenario(path)
    policy_file = Path(policy_path) if policy_path is not None else shipped_policy(scenario.name)
    from fgw_service.policy.general import pilot_for

    policy = pilot_for(load_policy(policy_file, scenario), scenario)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / RECORD_NAME).unlink(missing_ok=True)
    wall0 = time.monotonic()
    say(f"demo: scenario {scenario.name} ({path}), policy {policy_file}")
    best = oracle(scenario).as_dict()
    say(
        f"demo: oracle cell {best['cell_m']}, minimum throughput "
        f"{best['min_throughput_mbps']:.2f} Mbit/s"
    )
    n = 1 + len(scenario.faps)
    base = free_base_port(n)
    proc = start_sitl(path, base, speedup, log_dir=out / "sitl")
    say(
        f"demo: SITL running at {speedup:g}x real time on udp 127.0.0.1:{base}"
        f"{''.join(f', {base + 10 * i}' for i in range(1, n))}"
    )
    flight_s = duration_s or scenario.episode.length_s
    try:
        result = run_service(
            scenario,
            policy,
            [f"udpout:127.0.0.1:{base + 10 * i}" for i in range(n)],
            out,
            metrics=metrics,
            quiet=quiet,
            duration_s=flight_s,
            stream=stream,
        )
    finally:
        stop_process(proc)
    flight = load_flight(out / RECORD_NAME)
    summary = summarize(flight, best)
    summary["policy"] = str(policy_file)
    summary["speedup"] = speedup
    summary["wall_s"] = round(time.monotonic() - wall0, 2)
    summary["record"] = str(out / RECORD_NAME)
    summary["daemon_end"] = result["reason"]
    # a flight cut short (a signal, a lost vehicle) is no episode: say so wherever it is read
    interval_s = scenario.episode.decision_interval_s
    summary["planned_decisions"] = math.ceil(flight_s / interval_s - 1e-9)
    summary["interrupted"] = result.get("interrupted")
    summary["partial"] = bool(
        summary["interrupted"] or summary["decisions"] < summary["planned_decisions"]
    )
    if flight["decisions"]:
        figures = draw_figures(flight, out, best["cell_m"], best["min_throughput_mbps"])
        summary["figures"] = [str(p) for p in figures]
    write_json(out / "summary.json", summary)
    return summary


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as a person reads it."""
    partial = bool(summary.get("partial"))
    lines = [
        f"scenario {summary['scenario']}: {summary['decisions']} decisions, "
        f"{summary['wall_s']} s wall at {summary['speedup']:g}x ({summary['daemon_end']})"
    ]
    if partial:
        why = "interrupted" if summary.get("interrupted") else "cut short"
        lines.append(
            f"PARTIAL FLIGHT: {why} after {summary['decisions']} of "
            f"{summary.get('planned_decisions', '?')} decisions; the figures below describe the "
            "part flown, not the episode"
        )
    if summary.get("final_fgw_position_m"):
        p = summary["final_fgw_position_m"]
        d = ", ".join(f"{k} {v:.0f} m" for k, v in summary["final_distances_m"].items())
        lines.append(f"final FGW position ({p[0]:.1f}, {p[1]:.1f}, {p[2]:.1f}) m; distances: {d}")
        lines.append(
            f"oracle cell {summary['oracle_cell_m']}: "
            f"{summary['distance_to_oracle_cell_m']:.0f} m away"
        )
        for node, v in summary["last20s_throughput_mbps"].items():
            o = summary["oracle_throughputs_mbps"].get(node)
            ref = f" (oracle {o:.2f})" if o is not None else ""
            lines.append(f"  {node}: last-20 s throughput {v:.2f} Mbit/s{ref}")
        frac = summary.get("fraction_of_oracle")
        lines.append(
            f"last-20 s minimum throughput {summary['last20s_min_throughput_mbps']:.2f} Mbit/s, "
            f"oracle {summary['oracle_min_throughput_mbps']:.2f} Mbit/s"
            + (f" ({frac:.0%})" if frac is not None else "")
            + (" (partial flight)" if partial else "")
        )
        lines.append(
            f"policy inference: median {summary['inference_ms_median']:.2f} ms, "
            f"max {summary['inference_ms_max']:.2f} ms"
        )
    lines.append(f"record: {summary['record']}")
    for f in summary.get("figures", []):
        lines.append(f"figure: {f}")
    lines.append(f"summary: {Path(summary['record']).parent / 'summary.json'}")
    return "\n".join(lines)
