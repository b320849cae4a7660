"""Fixtures: a SITL served from a background thread, and a pymavlink (mavutil) client."""

from __future__ import annotations

import os

# mavutil picks its dialect when first imported: MAVLink 2 must be chosen before that, or the
# client speaks MAVLink 1 (no extension fields such as mission_type).
os.environ["MAVLINK20"] = "1"

import threading  # noqa: E402
import time  # noqa: E402
from collections.abc import Iterator  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import pytest  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from fgw_service.config import load_scenario  # noqa: E402
from fgw_service.service.demo import free_base_port as _free_ports  # noqa: E402
from sitl.cli import build_server  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ASYMMETRIC = ROOT / "configs" / "asymmetric.yaml"


def free_base_port(n: int = 3) -> int:
    """A base port for ``n`` vehicles (three by default): the demo's own search."""
    return _free_ports(n)


class RunningSitl:
    """A server running in a thread; ``stop()`` joins it (bounded)."""

    def __init__(self, server: Any) -> None:
        self.server = server
        self.base_port = server.base_port
        server.open()
        self.thread = threading.Thread(target=server.run, daemon=True)
        self.thread.start()

    def port(self, i: int) -> int:
        return self.base_port + 10 * i

    def stop(self) -> None:
        self.server.stop()
        self.thread.join(timeout=10)
        assert not self.thread.is_alive(), "SITL thread did not stop"
        self.server.close()


def start_sitl(speedup: float = 40.0, scenario_path: Path = ASYMMETRIC, **kw: Any) -> RunningSitl:
    scenario = load_scenario(scenario_path)
    server = build_server(scenario, speedup=speedup, base_port=free_base_port(), **kw)
    return RunningSitl(server)


class Client:
    """A ground station: pymavlink's mavutil over ``udpout`` to one vehicle."""

    def __init__(self, port: int, source_system: int = 255, signing_key: bytes | None = None):
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", source_system=source_system, source_component=190
        )
        self.mav = self.conn.mav
        assert mavutil.mavlink.WIRE_PROTOCOL_VERSION == "2.0", "the test client must speak v2"
        if signing_key is not None:
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self.heartbeat()

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                                0, 0, 0)

    def wait(self, mtype: str | list[str], cond: Any = None, timeout: float = 5.0) -> Any:
        """The first message of ``mtype`` satisfying ``cond`` within ``timeout`` wall s, or None."""
        deadline = time.monotonic() + timeout
        last_hb = 0.0
        while time.monotonic() < deadline:
            if time.monotonic() - last_hb > 1.0:
                self.heartbeat()
                last_hb = time.monotonic()
            m = self.conn.recv_match(type=mtype, blocking=True, timeout=0.05)
            if m is not None and (cond is None or cond(m)):
                return m
        return None

    def collect(self, mtype: str, duration_s: float) -> list[Any]:
        out = []
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline:
            m = self.conn.recv_match(type=mtype, blocking=True, timeout=0.05)
            if m is not None:
                out.append(m)
        return out

    def command(self, cmd: int, *params: float, target_system: int = 1,
                target_component: int = 1, confirmation: int = 0) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(target_system, target_component, cmd, confirmation, *p)

    def ack(self, cmd: int, timeout: float = 2.0) -> Any:
        return self.wait("COMMAND_ACK", lambda m: m.command == cmd, timeout)

    def command_ack(self, cmd: int, *params: float, timeout: float = 2.0, **kw: Any) -> Any:
        self.drain()
        self.command(cmd, *params, **kw)
        return self.ack(cmd, timeout)

    def drain(self) -> None:
        """Discard what has arrived (and what is still in flight for a few ms)."""
        for _ in range(2):
            while self.conn.recv_match(blocking=False) is not None:
                pass
            time.sleep(0.02)

    def set_mode(self, mode: int) -> Any:
        return self.command_ack(176, 1, mode)

    def close(self) -> None:
        self.conn.close()


@pytest.fixture(scope="module")
def sitl_server() -> Iterator[RunningSitl]:
    running = start_sitl(speedup=40.0)
    yield running
    running.stop()
