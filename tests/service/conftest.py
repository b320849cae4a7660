"""Fixtures for the daemon's tests: policies, a SITL subprocess, a daemon thread, a UDP relay.

The SITL always runs as its own process (``python -m sitl.cli``), the daemon in a thread of the
test process: they meet only over loopback UDP MAVLink, as in the air. Every wait is bounded.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink's first import (dialect choice)

import socket  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402
from collections.abc import Iterator  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402

from fgw_service.config import Scenario, load_scenario, parse_scenario  # noqa: E402
from fgw_service.policy.baselines import grid_action_towards  # noqa: E402
from fgw_service.service.demo import free_base_port, start_sitl, stop_process  # noqa: E402
from fgw_service.service.record import read_record  # noqa: E402
from fgw_service.service.run import build_service  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"


def scenario_with(
    name: str, tmp_path: Path, fgw_start_m: tuple[float, float] | None = None, **service: Any
) -> tuple[Scenario, Path]:
    """A paper scenario with its ``service`` block set (short timeouts for the tests), and
    the FGW starting at ``fgw_start_m`` if given; also written to ``tmp_path`` so that a SITL
    subprocess can read the same file."""
    data = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
    if fgw_start_m is not None:
        fgw = next(n for n in data["nodes"] if n["role"] == "fgw")
        fgw["position_m"] = [float(fgw_start_m[0]), float(fgw_start_m[1])]
    data["service"] = {
        "heartbeat_timeout_s": 1.0,
        "position_timeout_s": 1.0,
        "reconnect_backoff_s": 0.2,
        "reconnect_backoff_max_s": 1.0,
        "connect_timeout_s": 30.0,
        **service,
    }
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return parse_scenario(data, str(path)), path


class TowardsPolicy:
    """A stand-in policy with SB3's ``predict``: from the observation alone (the FGW's x, y and
    the setpoint's lead) it heads the setpoint to each target cell in turn (the next once the
    FGW is within 5 m of the current one), then stays.

    It lets the end-to-end tests check the daemon's whole chain (telemetry -> observation ->
    shim -> MAVLink -> flight -> radio -> metrics) against the oracle without depending on how
    well a DQN was trained; the shipped DQN is tested on the same path when it is present.
    """

    def __init__(self, scenario: Scenario, *targets_m: tuple[float, float]) -> None:
        self.s = scenario
        self.targets = list(targets_m)
        self.calls = 0

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[int, None]:
        self.calls += 1
        v, e = self.s.venue, self.s.episode
        x, y = obs[0] * v.width_m, obs[1] * v.height_m
        lead = e.max_lead_m or 2 * e.step_m
        sp = (x + obs[-2] * lead, y + obs[-1] * lead)
        sp = (round(sp[0] / e.step_m) * e.step_m, round(sp[1] / e.step_m) * e.step_m)
        target = self.targets[0]
        if len(self.targets) > 1 and np.hypot(x - target[0], y - target[1]) < 5.0:
            self.targets.pop(0)
            target = self.targets[0]
        return int(grid_action_towards(sp, target, e.step_m)), None


class SitlProcess:
    """``fgw-sitl`` in a subprocess on a free port range; restartable on the same ports."""

    def __init__(
        self,
        config: Path,
        n: int,
        speedup: float = 10.0,
        airborne: bool = True,
        extra: list[str] | None = None,
        log_dir: Path | None = None,
        base_port: int | None = None,
    ) -> None:
        self.config, self.n, self.speedup = config, n, speedup
        self.airborne, self.extra, self.log_dir = airborne, extra, log_dir
        self.base_port = base_port or free_base_port(n)
        self.proc = None
        self.start()

    def start(self) -> None:
        self.proc = start_sitl(
            self.config,
            self.base_port,
            self.speedup,
            log_dir=self.log_dir,
            airborne=self.airborne,
            extra=self.extra,
        )

    def kill(self) -> None:
        """SIGKILL: the vehicles vanish mid-flight, no goodbye."""
        self.proc.kill()
        self.proc.wait(timeout=10)
        if self.proc.stdout is not None:
            self.proc.stdout.close()

    def stop(self) -> None:
        stop_process(self.proc)

    def endpoints(self, ports: list[int] | None = None) -> list[str]:
        ports = ports or [self.base_port + 10 * i for i in range(self.n)]
        return [f"udpout:127.0.0.1:{p}" for p in ports]

    def port(self, i: int) -> int:
        return self.base_port + 10 * i


class DaemonThread:
    """The daemon (a :class:`~fgw_service.service.daemon.Service`) in a background thread."""

    def __init__(
        self,
        scenario: Scenario,
        policy: Any,
        endpoints: list[str],
        log_dir: Path,
        duration_s: float | None = None,
        metrics: str | None = None,
    ) -> None:
        self.service = build_service(
            scenario, policy, endpoints, log_dir, metrics=metrics, quiet=True
        )
        self.record_path = log_dir / "flight.jsonl"
        self.reason: str | None = None
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, args=(duration_s,), daemon=True)
        self.thread.start()

    def _run(self, duration_s: float | None) -> None:
        try:
            self.reason = self.service.run(duration_s=duration_s)
        except BaseException as exc:  # reported by join()
            self.error = exc
        finally:
            self.service.record.close()

    def lines(self) -> list[dict[str, Any]]:
        return list(read_record(self.record_path)) if self.record_path.exists() else []

    def decisions(self) -> list[dict[str, Any]]:
        return [x for x in self.lines() if x["type"] == "decision"]

    def events(self, name: str | None = None) -> list[dict[str, Any]]:
        return [
            x for x in self.lines() if x["type"] == "event" and (name is None or x["event"] == name)
        ]

    def wait_for(self, cond: Any, timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if cond():
                return
            if not self.thread.is_alive():
                break
            time.sleep(0.05)
        raise AssertionError(
            f"timed out after {timeout_s} s waiting for {what}; "
            f"events: {[e['event'] for e in self.events()]}; "
            f"error: {self.error!r}"
        )

    def join(self, timeout_s: float = 60.0) -> str:
        self.thread.join(timeout_s)
        assert not self.thread.is_alive(), "the daemon did not finish in time"
        if self.error is not None:
            raise self.error
        assert self.reason is not None
        return self.reason

    def stop(self) -> None:
        self.service.request_stop("test over")
        self.thread.join(20)


class UdpRelay:
    """A datagram relay between the daemon and one SITL endpoint that can be muted (a vehicle
    that falls silent: its datagrams stop arriving, in both directions)."""

    def __init__(self, target_port: int) -> None:
        self.target = ("127.0.0.1", target_port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.up.bind(("127.0.0.1", 0))
        self.client: tuple[str, int] | None = None
        self.muted = threading.Event()
        self._stop = threading.Event()
        self.threads = [
            threading.Thread(target=self._down, daemon=True),
            threading.Thread(target=self._back, daemon=True),
        ]
        for s in (self.sock, self.up):
            s.settimeout(0.05)
        for t in self.threads:
            t.start()

    def _down(self) -> None:  # daemon -> vehicle
        while not self._stop.is_set():
            try:
                data, addr = self.sock.recvfrom(65536)
            except (TimeoutError, OSError):
                continue
            self.client = addr
            if not self.muted.is_set():
                self.up.sendto(data, self.target)

    def _back(self) -> None:  # vehicle -> daemon
        while not self._stop.is_set():
            try:
                data, _ = self.up.recvfrom(65536)
            except (TimeoutError, OSError):
                continue
            if self.client is not None and not self.muted.is_set():
                try:
                    self.sock.sendto(data, self.client)
                except OSError:
                    pass

    def close(self) -> None:
        self._stop.set()
        for t in self.threads:
            t.join(2)
        self.sock.close()
        self.up.close()


@pytest.fixture(scope="session")
def asymmetric() -> Scenario:
    return load_scenario(CONFIGS / "asymmetric.yaml")


@pytest.fixture(scope="session")
def oracle_asymmetric(asymmetric: Scenario) -> Any:
    from fgw_service.policy.oracle import oracle

    return oracle(asymmetric)


@pytest.fixture(scope="session")
def tiny_policy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real SB3 DQN, trained for 2000 steps (about 10 s): the shipped policies are trained
    separately; this one only has to load, observe and answer like them."""
    from fgw_service.policy.train import train

    out = tmp_path_factory.mktemp("tiny_policy")
    train(
        load_scenario(CONFIGS / "asymmetric.yaml"),
        out,
        timesteps=2000,
        n_envs=1,
        progress=False,
        command=["pytest", "tiny policy"],
    )
    return out / "model.zip"


@pytest.fixture
def sitl_factory() -> Iterator[Any]:
    started: list[SitlProcess] = []

    def make(*args: Any, **kw: Any) -> SitlProcess:
        p = SitlProcess(*args, **kw)
        started.append(p)
        return p

    yield make
    for p in started:
        if p.proc is not None and p.proc.poll() is None:
            p.stop()


def write_straight_flight(record: Any, scenario: str, decisions: int) -> None:
    """A made-up flight into ``record`` (a FlightRecord): the start line of a two-UAV
    per-link scenario, then ``decisions`` decisions flying the FGW 5 m a second south-west."""
    record.write(
        "start", scenario=scenario, vehicles=["fgw", "fap"], metrics="sitl",
        links=[["backhaul", "fgw"], ["fgw", "fap"]], interval_s=1.0,
        venue=[1000.0, 1000.0], backhaul_m=[0.0, 0.0, 0.0],
    )
    for k in range(decisions):
        xy = [500.0 - 5 * k, 500.0 - 5 * k, 40.0]
        record.write(
            "decision", t_s=float(k + 1), setpoint_m=xy[:2], action="LEFT",
            positions_m={"fgw": xy, "fap": [1000.0, 1000.0, 40.0]},
            link_throughputs_mbps=[11.0, 20.0], balanced_mbps={"fgw": 11.0, "fap": 20.0},
            inference_ms=0.5,
        )
