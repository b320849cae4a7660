"""The fault-injection soak (issue 13 item 13, ``benchmarks/soak.py``): its faulty network,
checked quickly, and the soak itself as a ``slow`` test (an hour of simulated flight, about
four minutes on two cores: ``pytest -m slow tests/service/test_soak.py``)."""

from __future__ import annotations

import importlib.util
import socket
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _soak():
    spec = importlib.util.spec_from_file_location("fgw_soak", ROOT / "benchmarks" / "soak.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_the_faulty_network_drops_duplicates_reorders_delays_and_cuts():
    soak = _soak()
    vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    vehicle.bind(("127.0.0.1", 0))
    vehicle.settimeout(0.5)
    net = soak.FaultyNetwork([vehicle.getsockname()[1]], soak.Faults(), seed=1)
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        n = 3000
        t_sent: dict[int, float] = {}
        got: list[int] = []
        late = [0.0]

        def receive() -> None:  # the vehicle reads as it goes, as the SITL does
            while True:
                try:
                    data, _ = vehicle.recvfrom(64)
                except (TimeoutError, OSError):
                    return
                k = int.from_bytes(data, "big")
                got.append(k)
                late[0] = max(late[0], time.monotonic() - t_sent[k])

        reader = threading.Thread(target=receive, daemon=True)
        reader.start()
        for i in range(n):
            t_sent[i] = time.monotonic()
            client.sendto(i.to_bytes(4, "big"), ("127.0.0.1", net.ports[0]))
            if i % 50 == 49:
                time.sleep(0.005)
        reader.join(10.0)
        late = late[0]
        assert 0.86 * n < len(set(got)) < 0.94 * n  # 10 % dropped
        assert 0.01 * n < len(got) - len(set(got)) < 0.04 * n  # about 2 % twice
        behind = sum(1 for a, b in zip(got, got[1:], strict=False) if b < a)
        assert behind > 0.02 * n  # reordered and delayed ones arrive after later ones
        assert 0.1 < late < 1.0  # delays up to 0.2 s (plus the sending loop)
        start, end = net.cut(0.5)
        assert end - start == pytest.approx(0.5)
        for _ in range(200):
            client.sendto(b"x", ("127.0.0.1", net.ports[0]))
        with pytest.raises(TimeoutError):
            while True:
                if vehicle.recvfrom(64)[0] == b"x":
                    break
        assert net.counts["cut"] >= 200
    finally:
        net.close()
        client.close()
        vehicle.close()
    assert soak.udp_sockets_on(set(net.own_ports)) == []  # closed means closed


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_an_hour_through_a_faulty_network_with_a_restart_and_a_pilot(tmp_path):
    """The issue's bar: >= 1 h simulated, every decision recorded in one run, no fence breach,
    no crash, nothing leaked; each loss seen within the heartbeat timeout and recovered within
    seconds of the fault's end."""
    soak = _soak()
    f = soak.run_soak(tmp_path, sim_hours=1.0, speedup=30.0, seed=0, say=lambda _m: None)
    assert f["error"] is None, f
    assert f["decisions"] == f["decisions_planned"] == 3600 and f["simulated_s"] >= 3600
    assert f["record_complete"] and f["runs_in_record"] == 1
    assert f["fence_breaches"] == 0 and f["refused_setpoints"] == 0
    assert f["daemon_exit"] == 0 and f["sitl_exit"] == 0 and f["tracebacks"] == 0
    assert f["leaked_udp_ports"] == [] and f["leaked_processes"] == []
    assert f["daemon_fds_last"] <= f["daemon_fds_first"] + 2
    assert [x["fault"] for x in f["faults"]] == ["cut", "restart", "pilot", "cut"]
    for x in f["faults"]:
        assert x["detect_s"] is not None and x["detect_s"] <= 3.0, x
        assert x["recover_s"] is not None and x["recover_s"] <= 5.0, x
    assert f["events"].get("pilot_takeover") == 1  # late heartbeats never flap it
    assert f["discontinuities"] == 3  # each vehicle, once, back from the restart at t = 0
    assert f["commands_acked"] >= 0.5 * f["commands_sent"]  # each way lossy, acks in bursts
    assert f["setpoints_reached_fgw"] >= 0.8 * f["setpoints_sent"]
