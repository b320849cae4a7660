"""Fault-injection soak (issue 13 item 13): the daemon flies the two-FAP scenario against the SITL
through a faulty loopback network for an hour of simulated time, and the figures say how it held.

Run as ``python benchmarks/soak.py [--sim-hours 1] [--speedup 30] [--seed 0] [--out DIR]``
(it keeps a core busy for minutes: on a shared machine, run it when the machine is quiet).

What runs, each in its own process, meeting only over UDP on 127.0.0.1:

* ``fgw-sitl configs/two_faps.yaml --airborne --speedup K`` (the FGW and two FAPs);
* ``fgw-service run`` with the shipped two-FAP policy, ``--duration`` one hour (3600 decisions),
  talking to every vehicle through :class:`FaultyNetwork`, one proxy per vehicle, which drops
  10 % of the datagrams, duplicates 2 %, reorders 2 % (held back until the next one has passed),
  delays 5 % by up to 200 ms, and cuts every link twice for 10 wall seconds;
* the SITL is killed (SIGKILL) once and started again on the same ports (the UAVs come back at
  their start positions, their clocks at 0: a discontinuity for the daemon);
* a pilot (a pymavlink station of its own, straight to the FGW, as an RC link would be) switches
  the FGW to LOITER once and back to GUIDED.

Figures: decisions made (and every one in the record), commands acknowledged (COMMAND_LONG ->
COMMAND_ACK, per the daemon's record) and setpoints that reached the FGW (counted by the proxy),
time to detect each loss and to recover (from the record's events and this script's own clock),
fence breaches (the SITL's records and logs: must be 0), record completeness (one run, one
start, one end, decision steps 1..N), no crash (exit statuses, no traceback), no leaked process
or socket (the daemon's open descriptors over the run, processes and UDP sockets on the soak's
ports after it). A table, then one JSON line (the benchmarks' convention).
"""

from __future__ import annotations

import argparse
import heapq
import json
import os
import random
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink's first import

import yaml  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from fgw_service.service.demo import free_base_port, start_sitl, stop_process  # noqa: E402
from fgw_service.service.record import read_record, split_runs  # noqa: E402

__all__ = ["Faults", "FaultyNetwork", "run_soak", "main"]

_mav = mavutil.mavlink


# --- the faulty network -----------------------------------------------------------------------
@dataclass(frozen=True)
class Faults:
    """What the network does to each datagram (probabilities, independent per datagram)."""

    drop: float = 0.10
    duplicate: float = 0.02
    reorder: float = 0.02
    delay: float = 0.05
    max_delay_s: float = 0.2
    #: a datagram held back for reordering goes anyway after this long (wall s)
    reorder_hold_s: float = 0.05


class FaultyNetwork:
    """UDP proxies on 127.0.0.1, one per vehicle endpoint, served by one thread.

    The daemon talks to ``ports[i]`` (``udpout:127.0.0.1:PORT``) as it would to the vehicle;
    the proxy forwards to ``127.0.0.1:targets[i]`` and back to whoever spoke last. Every
    datagram, both ways, meets :class:`Faults` (seeded); :meth:`cut` drops everything for a
    while. Counts in :attr:`counts`; SET_POSITION_TARGET_LOCAL_NED forwarded to vehicle 0 (the
    FGW) in :attr:`setpoints_forwarded`.
    """

    def __init__(self, targets: list[int], faults: Faults = Faults(), seed: int = 0) -> None:
        self.faults = faults
        self.rng = random.Random(seed)
        self.sel = selectors.DefaultSelector()
        self.targets = [("127.0.0.1", int(p)) for p in targets]
        self.front: list[socket.socket] = []
        self.back: list[socket.socket] = []
        self.client: list[tuple[str, int] | None] = [None] * len(targets)
        for i in range(len(targets)):
            for role, store in (("up", self.front), ("down", self.back)):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                s.bind(("127.0.0.1", 0))
                s.setblocking(False)
                self.sel.register(s, selectors.EVENT_READ, (i, role))
                store.append(s)
        self.ports = [s.getsockname()[1] for s in self.front]
        self.own_ports = self.ports + [s.getsockname()[1] for s in self.back]
        self.counts: Counter[str] = Counter()
        self.setpoints_forwarded = 0
        self._fgw_parser = _mav.MAVLink(None)
        self._fgw_parser.robust_parsing = True
        self._heap: list[tuple[float, int, int, str, bytes]] = []
        self._n = 0
        self._held: dict[tuple[int, str], tuple[float, bytes]] = {}
        self._cut_until = 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="faulty-network", daemon=True)
        self._thread.start()

    def cut(self, seconds: float) -> tuple[float, float]:
        """Drop every datagram, both ways, for ``seconds``; returns (start, end) Unix times."""
        with self._lock:
            self._cut_until = time.monotonic() + seconds
        now = time.time()
        return now, now + seconds

    def close(self) -> None:
        """Stop the thread and close every socket."""
        self._stop.set()
        self._thread.join(5)
        for s in self.front + self.back:
            self.sel.unregister(s)
            s.close()
        self.sel.close()

    # the thread
    def _loop(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            timeout = 0.01
            if self._heap:
                timeout = max(0.0, min(timeout, self._heap[0][0] - now))
            for key, _ in self.sel.select(timeout):
                i, role = key.data
                sock: socket.socket = key.fileobj  # type: ignore[assignment]
                for _ in range(256):
                    try:
                        data, addr = sock.recvfrom(65536)
                    except (BlockingIOError, InterruptedError):
                        break
                    except OSError:
                        self.counts["receive_errors"] += 1
                        break
                    if role == "up":
                        self.client[i] = addr
                    self._route(i, role, data)
            self._release(time.monotonic())

    def _route(self, i: int, role: str, data: bytes) -> None:
        f, c, now = self.faults, self.counts, time.monotonic()
        c[f"{role}_in"] += 1
        with self._lock:
            cut = now < self._cut_until
        if cut:
            c["cut"] += 1
            return
        if self.rng.random() < f.drop:
            c["dropped"] += 1
            return
        copies = 1
        if self.rng.random() < f.duplicate:
            copies = 2
            c["duplicated"] += 1
        key = (i, role)
        overtaken = self._held.pop(key, None)
        for _ in range(copies):
            if overtaken is None and key not in self._held and self.rng.random() < f.reorder:
                self._held[key] = (now + f.reorder_hold_s, data)
                c["reordered"] += 1
                continue
            if self.rng.random() < f.delay:
                c["delayed"] += 1
                self._n += 1
                due = now + self.rng.uniform(0.0, f.max_delay_s)
                heapq.heappush(self._heap, (due, self._n, i, role, data))
                continue
            self._send(i, role, data)
        if overtaken is not None:
            self._send(i, role, overtaken[1])  # behind the one that overtook it

    def _release(self, now: float) -> None:
        while self._heap and self._heap[0][0] <= now:
            _, _, i, role, data = heapq.heappop(self._heap)
            self._send(i, role, data)
        for key, (due, data) in list(self._held.items()):
            if due <= now:
                del self._held[key]
                self._send(key[0], key[1], data)

    def _send(self, i: int, role: str, data: bytes) -> None:
        if role == "up":
            sock, dest = self.back[i], self.targets[i]
        else:
            sock, dest = self.front[i], self.client[i]
            if dest is None:
                return
        try:
            sock.sendto(data, dest)
        except OSError:  # the vehicle is down (ECONNREFUSED) or the daemon's socket is gone
            self.counts["send_errors"] += 1
            return
        self.counts[f"{role}_out"] += 1
        if role == "up" and i == 0:
            try:
                msgs = self._fgw_parser.parse_buffer(data) or []
            except Exception:  # noqa: BLE001 - counting only; a bad datagram is the SITL's job
                msgs = []
            self.setpoints_forwarded += sum(
                1 for m in msgs if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED"
            )


# --- watching the daemon's record -------------------------------------------------------------
class RecordTail:
    """Reads a growing flight record line by line (a torn last line waits for its end)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._pos = 0
        self._partial = ""
        self.lines: list[dict[str, Any]] = []
        self.decisions = 0
        self.t0_unix: float | None = None

    def poll(self) -> None:
        if not self.path.exists():
            return
        with self.path.open(encoding="utf-8") as fh:
            fh.seek(self._pos)
            chunk = fh.read()
            self._pos = fh.tell()
        text = self._partial + chunk
        *complete, self._partial = text.split("\n")
        for raw in complete:
            if not raw.strip():
                continue
            try:
                line = json.loads(raw)
            except json.JSONDecodeError:
                continue
            self.lines.append(line)
            if line.get("type") == "decision":
                self.decisions += 1
            elif line.get("type") == "start":
                self.t0_unix = line.get("wall_zero_unix_s")

    def unix(self, line: dict[str, Any]) -> float:
        """When a line was written (Unix s)."""
        return float(self.t0_unix or 0.0) + float(line["wall_s"])

    def events(self, name: str, after_unix: float = 0.0) -> list[dict[str, Any]]:
        return [
            x
            for x in self.lines
            if x.get("type") == "event" and x.get("event") == name and self.unix(x) >= after_unix
        ]


def _wait(cond: Any, timeout_s: float, tail: RecordTail, what: str) -> float:
    """Poll until ``cond()``; returns the wall time it took. RuntimeError after the timeout."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        tail.poll()
        if cond():
            return time.monotonic() - t0
        time.sleep(0.02)
    raise RuntimeError(f"soak: timed out after {timeout_s:g} s waiting for {what}")


# --- the pilot ----------------------------------------------------------------------------------
class Pilot:
    """A ground station of its own (system 250) straight to the FGW's SITL port."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=250)
        self.port = port

    def mode(self, mode: int, timeout_s: float = 15.0) -> float:
        """Switch the FGW to ``mode`` (DO_SET_MODE, repeated) until its heartbeat says so;
        returns the Unix time of the first request."""
        deadline = time.monotonic() + timeout_s
        first = time.time()
        sent = -1.0
        while time.monotonic() < deadline:
            if time.monotonic() - sent > 0.5:
                self.conn.mav.heartbeat_send(_mav.MAV_TYPE_GCS, _mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                self.conn.mav.command_long_send(
                    1, 1, _mav.MAV_CMD_DO_SET_MODE, 0,
                    _mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode, 0, 0, 0, 0, 0,
                )  # fmt: skip
                sent = time.monotonic()
            msg = self.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.1)
            if msg is not None and msg.get_srcSystem() == 1 and int(msg.custom_mode) == mode:
                return first
        raise RuntimeError(f"soak: the FGW never reported mode {mode} to the pilot")

    def close(self) -> None:
        self.conn.close()


# --- leaks ----------------------------------------------------------------------------------------
def _fd_count(pid: int) -> int | None:
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return None


def _rss_mb(pid: int) -> float | None:
    try:
        for row in Path(f"/proc/{pid}/status").read_text().splitlines():
            if row.startswith("VmRSS:"):
                return round(int(row.split()[1]) / 1024.0, 1)
    except (OSError, ValueError, IndexError):
        pass
    return None


def udp_sockets_on(ports: set[int]) -> list[int]:
    """Local ports among ``ports`` that some UDP socket on this machine still holds."""
    held = []
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            local = row.split()[1]
            port = int(local.rsplit(":", 1)[1], 16)
            if port in ports:
                held.append(port)
    return sorted(held)


def processes_mentioning(text: str) -> list[int]:
    """Pids of live processes whose command line contains ``text`` (the soak's own config)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode("utf-8", "replace")
        except OSError:
            continue
        if text in cmd:
            out.append(int(entry.name))
    return out


# --- the soak -----------------------------------------------------------------------------------
def _config(out: Path) -> Path:
    data = yaml.safe_load((ROOT / "configs" / "two_faps.yaml").read_text())
    data["service"] = {
        **(data.get("service") or {}),
        # wall seconds: the SITL's clock runs K times faster, the network's faults do not
        "heartbeat_timeout_s": 1.5,
        "position_timeout_s": 1.5,
        "reconnect_backoff_s": 0.25,
        "reconnect_backoff_max_s": 1.0,
        "connect_timeout_s": 60.0,
        "give_up_after_s": 60.0,  # longer than any fault here: the soak must never give up
    }
    path = out / "two_faps_soak.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _fence_breaches(sitl_dirs: list[Path], width: float, height: float, margin: float) -> dict:
    samples = outside = 0
    sim_s = 0.0
    for d in sitl_dirs:
        last = 0.0
        rec = d / "sitl_record.jsonl"
        if rec.exists():
            for raw in rec.read_text().splitlines():
                try:
                    line = json.loads(raw)
                except json.JSONDecodeError:
                    continue
                last = max(last, float(line.get("time_s", 0.0)))
                for v in line.get("vehicles", []):
                    x, y, _z = v["position_m"]
                    samples += 1
                    if not (-margin <= x <= width + margin and -margin <= y <= height + margin):
                        outside += 1
        sim_s += last
        log = d / "sitl.log"
        said = log.read_text().count("Fence Breach") if log.exists() else 0
        outside += said
    return {"samples": samples, "breaches": outside, "sim_s": sim_s}


def run_soak(
    out_dir: str | Path | None = None,
    sim_hours: float = 1.0,
    speedup: float = 30.0,
    seed: int = 0,
    faults: Faults = Faults(),
    cut_s: float = 10.0,
    say: Any = print,
) -> dict[str, Any]:
    """The whole soak; returns its figures (also ``OUT/soak.json``)."""
    out = Path(out_dir) if out_dir is not None else Path(tempfile.mkdtemp(prefix="fgw-soak-"))
    out.mkdir(parents=True, exist_ok=True)
    config = _config(out)
    scenario = yaml.safe_load(config.read_text())
    duration_s = 3600.0 * sim_hours
    interval = float(scenario.get("episode", {}).get("decision_interval_s", 1.0))
    n_decisions = int(round(duration_s / interval))
    base = free_base_port(3)
    sitl_ports = [base + 10 * i for i in range(3)]
    wall0 = time.monotonic()
    sitl = start_sitl(config, base, speedup, log_dir=out / "sitl-1", airborne=True)
    sitls = [sitl]
    net = FaultyNetwork(sitl_ports, faults, seed)
    log_dir = out / "daemon"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    cmd = [
        sys.executable, "-m", "fgw_service", "run", str(config),
        "--fgw", f"udpout:127.0.0.1:{net.ports[0]}",
        "--fap", f"udpout:127.0.0.1:{net.ports[1]}",
        "--fap", f"udpout:127.0.0.1:{net.ports[2]}",
        "--log", str(log_dir), "--duration", f"{duration_s:g}", "--quiet",
    ]  # fmt: skip
    stdout = (out / "daemon.stdout").open("w")
    stderr = (out / "daemon.stderr").open("w")
    daemon = subprocess.Popen(cmd, stdout=stdout, stderr=stderr, env=env, cwd=out)
    say(
        f"soak: SITL on {base}/{base + 10}/{base + 20} at {speedup:g}x, proxies on "
        f"{'/'.join(map(str, net.ports))}, daemon pid {daemon.pid}, {n_decisions} decisions"
    )
    tail = RecordTail(log_dir / "flight.jsonl")
    faults_done: list[dict[str, Any]] = []
    fds: list[tuple[int, int, float | None]] = []
    plan = [(0.15, "cut"), (0.35, "restart"), (0.55, "pilot"), (0.75, "cut")]
    budget_s = 4.0 * duration_s / speedup + 600.0
    error: str | None = None
    try:
        while daemon.poll() is None:
            if time.monotonic() - wall0 > budget_s:
                error = f"the daemon was still flying after {budget_s:.0f} wall s"
                break
            tail.poll()
            n = _fd_count(daemon.pid)
            if n is not None and 0 < tail.decisions < n_decisions:  # flying, not stopping
                fds.append((tail.decisions, n, _rss_mb(daemon.pid)))
            if plan and tail.decisions >= plan[0][0] * n_decisions:
                _, what = plan.pop(0)
                say(f"soak: {what} at decision {tail.decisions}")
                if what == "cut":
                    start, end = net.cut(cut_s)
                    faults_done.append({"fault": "cut", "start": start, "end": end})
                elif what == "restart":
                    t_kill = time.time()
                    sitl.kill()
                    sitl.wait(timeout=10)
                    if sitl.stdout is not None:
                        sitl.stdout.close()
                    _wait(
                        lambda t=t_kill: tail.events("vehicle_lost", t), 30, tail, "the loss"
                    )
                    time.sleep(2.0)  # a while dead, then back on the same ports
                    sitl = start_sitl(config, base, speedup, log_dir=out / "sitl-2", airborne=True)
                    sitls.append(sitl)
                    faults_done.append({"fault": "restart", "start": t_kill, "end": time.time()})
                elif what == "pilot":
                    pilot = Pilot(sitl_ports[0])
                    try:
                        start = pilot.mode(_mav.COPTER_MODE_LOITER)
                        _wait(
                            lambda s=start: tail.events("pilot_takeover", s),
                            30, tail, "the daemon to see the takeover",
                        )  # fmt: skip
                        time.sleep(3.0)
                        end = pilot.mode(_mav.COPTER_MODE_GUIDED)
                    finally:
                        pilot.close()
                    faults_done.append({"fault": "pilot", "start": start, "end": end})
            time.sleep(0.05)
        try:
            daemon.wait(timeout=30 if error is None else 1)
        except subprocess.TimeoutExpired:
            pass
    except Exception as exc:  # noqa: BLE001 - reported as the soak's failure, then cleaned up
        error = f"{type(exc).__name__}: {exc}"
    finally:
        if daemon.poll() is None:
            daemon.send_signal(signal.SIGTERM)
            try:
                daemon.wait(timeout=20)
            except subprocess.TimeoutExpired:
                daemon.kill()
                daemon.wait(timeout=10)
        stdout.close()
        stderr.close()
        sitl_rc = None
        for p in sitls:
            if p.poll() is None:
                stop_process(p)
                sitl_rc = p.returncode
            elif p.stdout is not None and not p.stdout.closed:
                p.stdout.close()
            err = getattr(p, "stderr_file", None)
            if err is not None and not err.closed:
                err.close()
        net.close()
    wall_s = time.monotonic() - wall0
    tail.poll()
    time.sleep(0.2)  # let the kernel finish closing
    leaked_ports = udp_sockets_on(set(sitl_ports) | set(net.own_ports))
    leaked_procs = processes_mentioning(str(config))
    figures = _figures(
        out, tail, faults_done, fds, daemon.returncode, sitl_rc, net, scenario, n_decisions
    )
    figures.update(
        speedup=speedup,
        seed=seed,
        wall_s=round(wall_s, 1),
        error=error,
        leaked_udp_ports=leaked_ports,
        leaked_processes=leaked_procs,
        out=str(out),
        command=" ".join(["python", "benchmarks/soak.py", f"--sim-hours {sim_hours:g}",
                          f"--speedup {speedup:g}", f"--seed {seed}"]),
    )  # fmt: skip
    (out / "soak.json").write_text(json.dumps(figures, indent=2) + "\n")
    return figures


def _figures(
    out: Path,
    tail: RecordTail,
    faults_done: list[dict[str, Any]],
    fds: list[tuple[int, int, float | None]],
    daemon_rc: int | None,
    sitl_rc: int | None,
    net: FaultyNetwork,
    scenario: dict[str, Any],
    n_decisions: int,
) -> dict[str, Any]:
    lines = list(read_record(out / "daemon" / "flight.jsonl"))
    runs = split_runs(lines)
    decisions = [x for x in lines if x.get("type") == "decision"]
    ends = [x for x in lines if x.get("type") == "end"]
    end = ends[-1] if ends else {}
    steps = [d.get("step") for d in decisions]
    recovery = []
    for f in faults_done:
        first = "vehicle_lost" if f["fault"] != "pilot" else "pilot_takeover"
        lost = tail.events(first, f["start"])
        back = tail.events("resumed", f["end"])
        recovery.append(
            {
                "fault": f["fault"],
                "detect_s": round(tail.unix(lost[0]) - f["start"], 2) if lost else None,
                "recover_s": round(tail.unix(back[0]) - f["end"], 2) if back else None,
            }
        )
    venue = scenario.get("venue", {})
    margin = float(scenario.get("service", {}).get("geofence_margin_m", 2.0))
    fence = _fence_breaches(
        sorted(out.glob("sitl-*")),
        float(venue.get("width_m", 1000.0)),
        float(venue.get("height_m", 1000.0)),
        margin,
    )
    tracebacks = sum(
        p.read_text(errors="replace").count("Traceback")
        for p in [out / "daemon.stderr", out / "daemon" / "service.log", *out.glob("sitl-*/*")]
        if p.is_file() and p.suffix in ("", ".stderr", ".log")
    )
    commands = end.get("commands") or {}
    sent = sum(v[0] or 0 for v in commands.values())
    acked = sum(v[1] or 0 for v in commands.values())
    setpoints_sent = sum(1 for d in decisions if d.get("sent"))
    events = Counter(x.get("event") for x in lines if x.get("type") == "event")
    complete = (
        len(runs) == 1
        and sum(x.get("type") == "start" for x in lines) == 1
        and len(ends) == 1
        and steps == list(range(1, len(decisions) + 1))
        and end.get("decisions") == len(decisions)
    )
    fd_first = fds[0][1] if fds else None
    return {
        "decisions": len(decisions),
        "decisions_planned": n_decisions,
        "simulated_s": round(fence["sim_s"], 1),
        "stale_metrics_decisions": sum(1 for d in decisions if d.get("metrics_stale")),
        "commands_sent": sent,
        "commands_acked": acked,
        "setpoints_sent": setpoints_sent,
        "setpoints_reached_fgw": net.setpoints_forwarded,
        "faults": recovery,
        "network": dict(net.counts),
        "events": dict(events),
        "discontinuities": end.get("discontinuities"),
        "fence_breaches": fence["breaches"],
        "fence_samples": fence["samples"],
        "refused_setpoints": end.get("refusals"),
        "record_complete": complete,
        "runs_in_record": len(runs),
        "end_reason": end.get("reason"),
        "daemon_exit": daemon_rc,
        "sitl_exit": sitl_rc,
        "tracebacks": tracebacks,
        "daemon_fds_first": fd_first,
        "daemon_fds_max": max(x[1] for x in fds) if fds else None,
        "daemon_fds_last": fds[-1][1] if fds else None,
        "daemon_rss_mb_first": fds[0][2] if fds else None,
        "daemon_rss_mb_last": fds[-1][2] if fds else None,
    }


def _table(f: dict[str, Any]) -> str:
    rows = [
        ("simulated time flown", f"{f['simulated_s']:.0f} s ({f['wall_s']:.0f} s wall, "
                                 f"{f['speedup']:g}x asked)"),
        ("decisions (planned)", f"{f['decisions']} ({f['decisions_planned']}), "
                                f"{f['stale_metrics_decisions']} on stale metrics"),
        ("commands acknowledged", f"{f['commands_acked']} of {f['commands_sent']}"),
        ("setpoints reaching the FGW", f"{f['setpoints_reached_fgw']} of {f['setpoints_sent']}"),
        *[
            (f"{r['fault']}: detected / recovered", f"{r['detect_s']} s / {r['recover_s']} s")
            for r in f["faults"]
        ],
        ("discontinuities recorded", str(f["discontinuities"])),
        ("fence breaches", f"{f['fence_breaches']} (of {f['fence_samples']} samples)"),
        ("record complete, runs", f"{f['record_complete']}, {f['runs_in_record']}"),
        ("exit: daemon, SITL; tracebacks", f"{f['daemon_exit']}, {f['sitl_exit']}; "
                                          f"{f['tracebacks']}"),
        ("daemon fds first / max / last", f"{f['daemon_fds_first']} / {f['daemon_fds_max']} / "
                                          f"{f['daemon_fds_last']}"),
        ("daemon RSS first / last", f"{f['daemon_rss_mb_first']} / {f['daemon_rss_mb_last']} MB"),
        ("leaked UDP ports, processes", f"{f['leaked_udp_ports']}, {f['leaked_processes']}"),
        ("network", ", ".join(f"{k} {v}" for k, v in sorted(f["network"].items()))),
    ]  # fmt: skip
    width = max(len(a) for a, _ in rows)
    return "\n".join(f"{a:<{width}}  {b}" for a, b in rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sim-hours", type=float, default=1.0, help="simulated hours (default 1)")
    p.add_argument("--speedup", type=float, default=30.0, help="SITL speed-up (default 30)")
    p.add_argument("--seed", type=int, default=0, help="the network's fault seed (default 0)")
    p.add_argument("--out", help="output directory (default: a temporary one)")
    args = p.parse_args(argv)
    figures = run_soak(args.out, args.sim_hours, args.speedup, args.seed)
    print(_table(figures))
    if figures["error"]:
        print(f"soak: {figures['error']}")
    print(json.dumps(figures))
    return 0 if figures["error"] is None else 1


if __name__ == "__main__":
    sys.exit(main())
