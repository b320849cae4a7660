"""Missions flown in AUTO, the radio emulation, garbage and floods, failures, signing, the CLI."""

from __future__ import annotations

import copy
import logging
import os
import signal
import socket
import struct
import subprocess
import sys
import time

import numpy as np
import pytest
from pymavlink import mavutil

import sitl.server as sitl_server_module
from fgw_service.config import load_scenario
from sitl.cli import build_server
from sitl.codec import mavlink2
from tests.sitl.conftest import (
    ASYMMETRIC,
    ROOT,
    Client,
    RunningSitl,
    free_base_port,
    start_sitl,
)

pytestmark = pytest.mark.timeout(90)
MAV = mavutil.mavlink
GUIDED, AUTO = 4, 3


@pytest.fixture
def sitl():
    running = start_sitl(speedup=40.0)
    yield running
    running.stop()


def upload(c: Client, items: list[tuple], mission_type: int = 0) -> int:
    """Upload (frame, command, p1, p2, p3, p4, lat_deg, lon_deg, z) items; the MISSION_ACK type."""
    c.drain()
    c.mav.mission_count_send(1, 1, len(items), mission_type)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        m = c.wait(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], timeout=2)
        if m is None:
            continue
        if m.get_type() == "MISSION_ACK":
            return m.type
        f, cmd, p1, p2, p3, p4, lat, lon, z = items[m.seq]
        c.mav.mission_item_int_send(1, 1, m.seq, f, cmd, 0, 1, p1, p2, p3, p4,
                                    int(lat * 1e7), int(lon * 1e7), z, mission_type)
    raise AssertionError("mission upload did not finish")


def download(c: Client, mission_type: int = 0) -> list:
    c.drain()
    c.mav.mission_request_list_send(1, 1, mission_type)
    count = c.wait("MISSION_COUNT", timeout=2).count
    out = []
    for seq in range(count):
        c.mav.mission_request_int_send(1, 1, seq, mission_type)
        out.append(c.wait("MISSION_ITEM_INT", lambda m, s=seq: m.seq == s, 2))
    c.mav.mission_ack_send(1, 1, 0, mission_type)
    return out


def test_mission_upload_download_and_auto_flight(sitl):
    c = Client(sitl.port(0))
    assert c.wait("HEARTBEAT") is not None
    c.command(512, MAV.MAVLINK_MSG_ID_HOME_POSITION)
    home = c.wait("HOME_POSITION", timeout=2)
    lat0, lon0 = home.latitude * 1e-7, home.longitude * 1e-7
    dlat, dlon = 30.0 / 111_132.0, 30.0 / (111_320.0 * np.cos(np.radians(lat0)))
    rel = MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    items = [
        (0, 16, 0, 0, 0, 0, lat0, lon0, 0),  # home (replaced by the vehicle's)
        (rel, 22, 0, 0, 0, 0, 0, 0, 20.0),  # take off to 20 m
        (rel, 16, 0, 0, 0, 0, lat0 + dlat, lon0, 20.0),  # 30 m north
        (rel, 16, 0, 0, 0, 0, lat0 + dlat, lon0 + dlon, 20.0),  # then 30 m east
        (rel, 21, 0, 0, 0, 0, 0, 0, 0),  # land here
    ]
    assert upload(c, items) == MAV.MAV_MISSION_ACCEPTED
    got = download(c)
    assert [m.command for m in got] == [16, 22, 16, 16, 21]
    assert got[2].x == pytest.approx(int((lat0 + dlat) * 1e7), abs=2)
    assert got[3].y == pytest.approx(int((lon0 + dlon) * 1e7), abs=2)
    # the fence is the venue: four inclusion vertices
    fence = download(c, MAV.MAV_MISSION_TYPE_FENCE)
    assert [m.command for m in fence] == [5001] * 4
    # fly it: arm in GUIDED (AUTO is not armable in ArduPilot), AUTO, MISSION_START
    assert c.command_ack(176, 1, GUIDED).result == 0
    assert c.command_ack(400, 1).result == 0
    assert c.command_ack(176, 1, AUTO).result == 0
    assert c.command_ack(300, 0, 0).result == 0
    reached = set()
    deadline = time.monotonic() + 40
    positions = []
    c.command(511, MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 2e5)
    disarmed = False
    while time.monotonic() < deadline and not disarmed:
        m = c.wait(["MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT", "HEARTBEAT"], timeout=1)
        if m is None:
            continue
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.add(m.seq)
        elif m.get_type() == "GLOBAL_POSITION_INT":
            positions.append((m.lat * 1e-7, m.lon * 1e-7, m.relative_alt / 1000))
        elif reached and not m.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED:
            disarmed = True
    assert {1, 2, 3} <= reached
    assert disarmed, "the mission's LAND did not end disarmed on the ground"
    pos = np.array(positions)
    assert pos[:, 2].max() == pytest.approx(20.0, abs=1.5)
    # it passed near the second waypoint, and landed near the third
    near = np.hypot((pos[:, 0] - lat0 - dlat) * 111_132, (pos[:, 1] - lon0) * 111_320 * 0.75)
    assert near.min() < 2.5
    last = pos[-1]
    assert abs(last[0] - lat0 - dlat) * 111_132 < 3 and last[2] < 0.5
    c.close()


def test_radio_metrics_published_and_match_the_radio_module():
    server = build_server(load_scenario(ASYMMETRIC), speedup=40.0, base_port=free_base_port())
    links_at_start = copy.deepcopy(server.world.links)  # before the clock starts
    sitl = RunningSitl(server)
    fgw = Client(sitl.port(0))
    fap = Client(sitl.port(1))
    got = {1: {}, 2: {}}
    deadline = time.monotonic() + 3
    while time.monotonic() < deadline:
        for c in (fgw, fap):
            m = c.conn.recv_match(type="NAMED_VALUE_FLOAT", blocking=True, timeout=0.02)
            if m is not None:
                got[m.get_srcSystem()].setdefault(m.time_boot_ms, {})[m.name] = m.value
    sitl.stop()
    history = list(sitl.server.radio_history)
    assert len(history) >= 10
    # replay the same distances through fresh copies of the same links
    expected = {}
    for second in history:
        reports = [link.advance(d, 0.1) for link, d in zip(links_at_start, second.distances_m,
                                                             strict=True)]
        expected[int(round(second.time_s * 1000))] = reports
    checked = 0
    for sysid, link_index in ((1, 0), (2, 1)):  # FGW receives the backhaul link, the FAP the FGW's
        assert got[sysid], f"no NAMED_VALUE_FLOAT from sysid {sysid}"
        for t_ms, values in got[sysid].items():
            if t_ms not in expected or len(values) < 3:
                continue
            r = expected[t_ms][link_index]
            assert values["RX_MBPS"] == pytest.approx(r.throughput_mbps, rel=1e-6, abs=1e-4)
            assert values["RX_SNR"] == pytest.approx(r.mean_snr_db, abs=1e-3)
            checked += 1
    assert checked >= 4
    # once per simulated second
    times = sorted(t for t, v in got[1].items() if len(v) == 3)
    assert len(times) >= 4 and set(np.diff(times)) == {1000}
    fgw.close()
    fap.close()


def test_garbage_floods_and_foreign_sysids_survived(sitl, caplog):
    caplog.set_level(logging.INFO, logger="sitl")
    # The receive buffer Linux gives by default (net.core.rmem_max 212992, doubled): the SITL
    # asks for 1 MiB, which a machine with a larger rmem_max grants and one with the default
    # does not; at the default the flood below overflows the queue and the kernel drops the
    # excess. Pinned so that the test exercises that on every machine.
    sitl.server.endpoints[0].sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 212992)
    c = Client(sitl.port(0))
    assert c.wait("HEARTBEAT") is not None
    sock = c.conn.port
    dest = ("127.0.0.1", sitl.port(0))
    rng = np.random.default_rng(1)
    enc = mavlink2.MAVLink(None, 255, 190)
    good = mavlink2.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(enc)
    unknown = bytes([0xFD, 1, 0, 0, 0, 255, 190, 0x60, 0xEA, 0]) + b"\x00\x00\x00"
    for _ in range(50):
        sock.sendto(unknown, dest)  # message id 60000: unknown
    for k in range(300):
        sock.sendto(rng.integers(0, 256, rng.integers(1, 300)).astype(np.uint8).tobytes(), dest)
        if k % 50 == 0:
            time.sleep(0.002)
    for k in range(100):
        sock.sendto(good[: 1 + k % (len(good) - 1)], dest)  # truncated packets
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    for _ in range(50):
        sock.sendto(bytes(bad_crc), dest)
    for _ in range(1000):  # a flood of requests and of commands for another system
        c.mav.param_request_list_send(1, 1)
        c.command(400, 1, target_system=9)
    # Until the SITL has read its way through the flood, its receive queue is full and the
    # kernel drops whatever else arrives, a request included (once in five CI runs the request
    # below was sent into a full queue). So ask for a TIMESYNC, again every 0.2 s, until one is
    # answered: the queue is first in, first out, so the answer says that everything sent before
    # that request has been read or dropped, and that the queue has room again.
    n_params = len(sitl.server.vehicles[0].params.specs)
    index, caught_up, last_ask = [], False, 0.0
    deadline = time.monotonic() + 5.0  # the SITL reads 200 datagrams a tick: well within
    while time.monotonic() < deadline and not (caught_up and index[-1:] == [n_params - 1]):
        if not caught_up and time.monotonic() - last_ask > 0.2:
            c.mav.timesync_send(0, 4242)
            last_ask = time.monotonic()
        m = c.conn.recv_match(type=["PARAM_VALUE", "TIMESYNC"], blocking=True, timeout=0.05)
        if m is not None and m.get_type() == "TIMESYNC":
            caught_up = caught_up or m.ts1 == 4242
        elif m is not None:
            index.append(m.param_index)
    assert caught_up, "the SITL did not work through the flood within 5 s"
    # A repeated PARAM_REQUEST_LIST restarts the list (ArduPilot), it does not queue another: at
    # most one list per tick that read requests (about ten), never a thousand lists; the last
    # one, sent after the flood was read, is whole.
    assert index[-n_params:] == list(range(n_params)), index[-n_params:]
    assert index.count(0) < 250, f"{index.count(0)} parameter lists for 1000 requests"

    def state() -> str:  # what the SITL was doing, should a reply be missing
        v = sitl.server.vehicles[0]
        ep = sitl.server.endpoints[0]
        return (f"SITL thread alive {sitl.thread.is_alive()}, {sitl.server.ticks} ticks, "
                f"sim {sitl.server.world.time_s:.2f} s, peers {list(ep.peers)}, "
                f"drops {dict(ep.drops)}, send errors {ep.send_errors}, "
                f"counters {dict(v.counters)}, "
                f"outbox {len(v.outbox)}, param queue {len(v._param_queue)}")

    # still flying the clock and answering
    t0 = c.wait("HEARTBEAT", timeout=2)
    assert t0 is not None, state()
    c.command(512, MAV.MAVLINK_MSG_ID_SYSTEM_TIME)
    s1 = c.wait("SYSTEM_TIME", timeout=3)
    assert s1 is not None, state()
    time.sleep(0.5)
    c.drain()
    c.command(512, MAV.MAVLINK_MSG_ID_SYSTEM_TIME)
    s2 = c.wait("SYSTEM_TIME", timeout=3)
    assert s2 is not None, state()
    assert s2.time_boot_ms > s1.time_boot_ms + 5000
    ack = c.command_ack(400, 1)
    assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED
    # the other vehicles were never disturbed
    other = Client(sitl.port(1))
    assert other.wait("HEARTBEAT", lambda m: m.get_srcSystem() == 2, 3) is not None
    time.sleep(2.2)  # the drop log is written every 2 s
    c.heartbeat()
    time.sleep(0.2)
    text = caplog.text
    assert "dropped input" in text
    assert "bad CRC" in text and "truncated packet" in text and "garbage bytes" in text
    assert "unknown message id 60000" in text
    assert "for sysid 9" in text
    c.close()
    other.close()


def test_vanishing_client_and_its_return(sitl, monkeypatch, caplog):
    caplog.set_level(logging.INFO, logger="sitl")
    monkeypatch.setattr(sitl_server_module, "PEER_TIMEOUT_S", 0.5)
    a = Client(sitl.port(0))
    assert a.wait("HEARTBEAT") is not None
    a.close()
    time.sleep(1.0)
    assert "no longer sent to" in caplog.text
    b = Client(sitl.port(0))  # a new client (new port) and the vehicle answers it at once
    assert b.wait("HEARTBEAT", timeout=2) is not None
    assert b.command_ack(176, 1, GUIDED).result == 0
    b.close()


def test_one_vehicle_failure_is_reported_and_the_others_fly_on(sitl):
    fap_frame = sitl.server.world.vehicles[1]

    def broken(dt_s):
        raise RuntimeError("simulated JSBSim divergence")

    fap_frame.advance = broken
    fap = Client(sitl.port(1))
    hb = fap.wait("HEARTBEAT", lambda m: m.system_status == MAV.MAV_STATE_CRITICAL, 3)
    assert hb is not None
    fap.drain()
    # the failure is said, not silent: refusals name it
    assert fap.command_ack(176, 1, GUIDED, target_system=2).result == MAV.MAV_RESULT_FAILED
    assert fap.command_ack(400, 1, target_system=2).result == MAV.MAV_RESULT_FAILED
    assert fap.wait("STATUSTEXT", lambda m: "failure" in m.text, 2) is not None
    fgw = Client(sitl.port(0))
    assert fgw.command_ack(176, 1, GUIDED).result == 0
    assert fgw.command_ack(400, 1).result == 0
    hb = fgw.wait("HEARTBEAT", lambda m: m.system_status == MAV.MAV_STATE_STANDBY, 2)
    assert hb is not None
    fap.close()
    fgw.close()


def test_signing_refuses_unsigned_commands(caplog):
    caplog.set_level(logging.INFO, logger="sitl")
    from sitl.codec import SigningConfig, signing_key_from_text

    key = signing_key_from_text("correct horse battery staple")
    running = start_sitl(speedup=20.0, signing=SigningConfig(key))
    try:
        unsigned = Client(running.port(0))
        unsigned.command(176, 1, GUIDED)
        unsigned.command(400, 1)
        assert unsigned.ack(400, timeout=1.0) is None
        assert not running.server.vehicles[0].armed
        wrong = Client(running.port(0), source_system=254,
                       signing_key=signing_key_from_text("wrong"))
        wrong.command(400, 1)
        assert wrong.ack(400, timeout=1.0) is None
        assert not running.server.vehicles[0].armed
        signed = Client(running.port(0), source_system=253, signing_key=key)
        hb = signed.wait("HEARTBEAT", timeout=3)
        assert hb is not None and hb._signed  # the vehicle signs what it sends
        assert signed.command_ack(176, 1, GUIDED).result == 0
        ack = signed.command_ack(400, 1)
        assert ack is not None and ack.result == MAV.MAV_RESULT_ACCEPTED
        assert running.server.vehicles[0].armed
        # what a command produces follows its ack with a newer signing timestamp, so a signed
        # client keeps it (HOME_POSITION was once dropped as "old timestamp" here)
        signed.command(512, 242)  # MAV_CMD_REQUEST_MESSAGE HOME_POSITION
        assert signed.wait("HOME_POSITION", timeout=3) is not None
        time.sleep(2.2)
        signed.heartbeat()
        time.sleep(0.2)
        assert "unsigned or wrongly signed" in caplog.text
    finally:
        running.stop()


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "sitl.cli", *args], capture_output=True,
                          text=True, timeout=60, env=env, cwd=ROOT, **kw)


def test_cli_errors_are_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nnodes: []\n")
    for args in ([str(bad)], [str(ASYMMETRIC), "--out", "nowhere"],
                 [str(ASYMMETRIC), "--speedup", "-3"], [str(tmp_path / "missing.yaml")],
                 [str(ASYMMETRIC), "--signing-key-env", "FGW_NO_SUCH_VARIABLE"]):
        r = _cli(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert r.stderr.startswith("fgw-sitl: error:")


def test_cli_serves_prints_endpoints_and_stops_on_sigterm(tmp_path):
    port = free_base_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl.cli", str(ASYMMETRIC), "--speedup", "20", "--base-port",
         str(port), "--log-dir", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT,
    )
    try:
        lines = [proc.stdout.readline() for _ in range(3)]
        assert lines[0].startswith(f"fgw: sysid 1 udp 127.0.0.1:{port}")
        assert lines[1].startswith(f"fap: sysid 2 udp 127.0.0.1:{port + 10}")
        c = Client(port)
        assert c.wait("HEARTBEAT", timeout=5) is not None
        c.close()
        time.sleep(1.5)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
        assert proc.returncode == 0, err
        assert "stopped at simulation time" in out
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)
    assert (tmp_path / "sitl.log").read_text()
    record = (tmp_path / "sitl_record.jsonl").read_text().splitlines()
    assert len(record) >= 10 and '"RX_MBPS"' in record[-1]


def test_unknown_message_bytes_are_really_unknown():
    # the test above relies on id 60000 not being in the dialect
    assert 60000 not in mavlink2.mavlink_map
    assert struct.calcsize("<B") == 1


def test_airborne_start_and_fap_schedule_as_mission():
    moving = ROOT / "configs" / "moving_fap.yaml"
    running = start_sitl(speedup=40.0, scenario_path=moving, airborne=True, fap_missions=True)
    try:
        fgw = Client(running.port(0))
        hb = fgw.wait("HEARTBEAT", lambda m: m.get_srcSystem() == 1, 3)
        assert hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == GUIDED
        assert hb.system_status == MAV.MAV_STATE_ACTIVE
        fap = Client(running.port(1))
        fap.drain()
        fap.mav.mission_request_list_send(2, 1, 0)
        count = fap.wait("MISSION_COUNT", timeout=2).count
        cmds = []
        for seq in range(count):
            fap.mav.mission_request_int_send(2, 1, seq, 0)
            cmds.append(fap.wait("MISSION_ITEM_INT", lambda m, s=seq: m.seq == s, 2).command)
        # home, take-off, hover 20 s at (600, 600), speed + leg to (1000, 1000), speed + leg
        assert cmds == [16, 22, 19, 178, 16, 178, 16]
        # airborne, the FAP flies the scenario's schedule: at t = 91 s it is near (1000, 1000)
        fap.command(511, MAV.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 2e5, target_system=2)
        m = fap.wait("LOCAL_POSITION_NED", lambda m: m.time_boot_ms > 95_000, 10)
        assert m is not None and abs(m.x - 1000) < 15 and abs(m.y - 1000) < 15
    finally:
        running.stop()


def test_signing_key_named_in_the_config(tmp_path):
    import fgw_service.config as config

    service = getattr(config, "ServiceSettings", None)  # the daemon's settings block
    if service is None or "signing_key_file" not in service.model_fields:
        pytest.skip("the config has no signing settings")
    import yaml

    data = yaml.safe_load(ASYMMETRIC.read_text())
    data["service"] = {"signing_key_file": "key.txt"}
    cfg = tmp_path / "signed.yaml"
    cfg.write_text(yaml.safe_dump(data))
    (tmp_path / "key.txt").write_text("fgwdemo\n")
    port = free_base_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl.cli", str(cfg), "--speedup", "20", "--base-port", str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT,
    )
    try:
        lines = [proc.stdout.readline() for _ in range(3)]
        assert "signing on" in lines[2]
        from sitl.codec import signing_key_from_text

        unsigned = Client(port)
        unsigned.command(176, 1, GUIDED)
        assert unsigned.ack(176, timeout=1.0) is None
        signed = Client(port, source_system=253, signing_key=signing_key_from_text("fgwdemo"))
        assert signed.command_ack(176, 1, GUIDED).result == 0
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=10)
        assert proc.returncode == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


def test_relayed_flows_published_per_fap():
    from fgw_service.radio import relay_throughput

    running = start_sitl(speedup=40.0, scenario_path=ROOT / "configs" / "two_faps.yaml")
    try:
        clients = [Client(running.port(i)) for i in range(3)]
        got: dict = {}
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline:
            for c in clients:
                m = c.conn.recv_match(type="NAMED_VALUE_FLOAT", blocking=True, timeout=0.02)
                if m is not None:
                    got.setdefault(m.time_boot_ms, {})[(m.get_srcSystem(), m.name)] = m.value
        offered = [link.offered_load_mbps for link in running.server.world.links[1:]]
    finally:
        running.stop()
    complete = [v for v in got.values() if len(v) == 3 * 3 + 2]  # 3 RX_* each, 2 FLOW_MBPS
    assert len(complete) >= 3
    for v in complete:
        relay = relay_throughput(v[(1, "RX_MBPS")], [v[(2, "RX_MBPS")], v[(3, "RX_MBPS")]],
                                 offered)
        assert v[(2, "FLOW_MBPS")] == pytest.approx(relay.flow_mbps[0], abs=1e-3)
        assert v[(3, "FLOW_MBPS")] == pytest.approx(relay.flow_mbps[1], abs=1e-3)
        assert v[(2, "FLOW_MBPS")] <= v[(2, "RX_MBPS")] + 1e-3


def test_out_pushes_the_stream_to_a_listening_station():
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", 0))
        gcs.settimeout(3.0)
        running = start_sitl(speedup=20.0, outs=[gcs.getsockname()])
        try:
            seen = set()
            deadline = time.monotonic() + 3
            parser = mavlink2.MAVLink(None)
            parser.robust_parsing = True
            while time.monotonic() < deadline and len(seen) < 2:
                data, _ = gcs.recvfrom(65535)
                for m in parser.parse_buffer(data) or []:
                    if m.get_type() == "HEARTBEAT":
                        seen.add(m.get_srcSystem())
            assert seen == {1, 2}  # both vehicles, without the station sending anything
        finally:
            running.stop()


def test_config_key_starts_the_vehicles_hovering(tmp_path):
    text = ASYMMETRIC.read_text(encoding="utf-8") + "\nsitl: {start: airborne}\n"
    config = tmp_path / "airborne.yaml"
    config.write_text(text, encoding="utf-8")
    port = free_base_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl.cli", str(config), "--speedup", "20", "--base-port",
         str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT,
    )
    try:
        assert proc.stdout.readline().startswith("fgw: sysid 1")
        c = Client(port)
        hb = c.wait("HEARTBEAT", lambda m: m.get_srcSystem() == 1, 5)
        assert hb is not None and hb.custom_mode == GUIDED
        assert hb.base_mode & MAV.MAV_MODE_FLAG_SAFETY_ARMED
        c.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
