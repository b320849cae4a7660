"""How ``fgw-service demo`` ends: a flight cut short by Ctrl-C exits 130 (as ``train`` does) and
its summary says it is partial, on screen and in summary.json, instead of a full comparison with
the oracle. The SITL and the daemon are stood in for; the summary, figures and exit are real."""

from __future__ import annotations

import json
import signal
import threading
import time

import pytest

from fgw_service.cli import main
from fgw_service.policy import oracle as oracle_module
from fgw_service.service import demo as demo_module
from fgw_service.service.demo import free_base_port
from fgw_service.service.record import FlightRecord
from fgw_service.service.run import RunResult, run_service
from tests.service.conftest import scenario_with, write_straight_flight


class _Proc:
    def poll(self) -> int:
        return 0


def _fake_flight(decisions: int, interrupted: str | None):
    def run_service(scenario, policy, endpoints, log_dir, **_kw):
        record = FlightRecord(log_dir / "flight.jsonl")
        write_straight_flight(record, scenario.name, decisions)
        reason = f"signal {interrupted}" if interrupted else f"flew {decisions} decisions"
        record.write("end", reason=reason)
        record.close()
        return RunResult(reason=reason, decisions=decisions, refusals=0,
                         record=str(log_dir / "flight.jsonl"), interrupted=interrupted)

    return run_service


@pytest.fixture
def no_sitl(monkeypatch):
    best = {"cell_m": [300.0, 425.0], "min_throughput_mbps": 17.0,
            "throughputs_mbps": {"fgw": 17.0, "fap": 17.0}}

    class _Oracle:
        def as_dict(self):
            return best

    monkeypatch.setattr(oracle_module, "oracle", lambda scenario, seed=0: _Oracle())
    monkeypatch.setattr(demo_module, "start_sitl", lambda *a, **k: _Proc())
    monkeypatch.setattr(demo_module, "stop_process", lambda proc: None)

    def use(decisions: int, interrupted: str | None) -> None:
        monkeypatch.setattr(demo_module, "run_service", _fake_flight(decisions, interrupted))

    return use


def test_an_interrupted_demo_exits_130_and_says_its_summary_is_partial(no_sitl, tmp_path, capsys):
    no_sitl(30, "SIGINT")
    assert main(["demo", "--out", str(tmp_path), "--quiet"]) == 130
    out = capsys.readouterr().out
    assert "PARTIAL FLIGHT: interrupted after 30 of 80 decisions" in out
    assert "(partial flight)" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["partial"] is True and summary["interrupted"] == "SIGINT"
    assert summary["planned_decisions"] == 80


def test_a_whole_demo_exits_0_and_is_not_partial(no_sitl, tmp_path, capsys):
    no_sitl(80, None)
    assert main(["demo", "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "PARTIAL" not in out and "partial" not in out
    assert json.loads((tmp_path / "summary.json").read_text())["partial"] is False


class _Stay:
    def predict(self, obs, deterministic: bool = True):
        return 4, None


def test_run_service_says_which_signal_stopped_it(tmp_path) -> None:
    """The real path: SIGINT reaches run_service's handler while it waits for vehicles."""
    scenario, _ = scenario_with("asymmetric", tmp_path, metrics="model")
    port = free_base_port(2)
    endpoints = [f"udpout:127.0.0.1:{port}", f"udpout:127.0.0.1:{port + 10}"]
    ours = signal.getsignal(signal.SIGINT)

    def interrupt() -> None:  # once run_service has put its handler in place
        deadline = time.monotonic() + 30
        while signal.getsignal(signal.SIGINT) is ours and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)
        signal.raise_signal(signal.SIGINT)

    threading.Thread(target=interrupt, daemon=True).start()
    result = run_service(scenario, _Stay(), endpoints, tmp_path / "log", quiet=True)
    assert result["interrupted"] == "SIGINT" and result["reason"] == "signal SIGINT"
    assert signal.getsignal(signal.SIGINT) is ours


@pytest.mark.slow
def test_ctrl_c_during_a_real_demo_exits_130_with_a_partial_summary(tmp_path) -> None:
    """The whole chain: the SITL subprocess, the daemon, SIGINT mid-flight (about a minute)."""
    import subprocess
    import sys

    out = tmp_path / "demo"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fgw_service", "demo", "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        deadline = time.monotonic() + 240
        record = out / "flight.jsonl"
        while time.monotonic() < deadline and proc.poll() is None:
            if record.is_file() and record.read_text().count('"type":"decision"') >= 5:
                break
            time.sleep(0.2)
        assert proc.poll() is None, "the demo ended before five decisions"
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
    assert proc.returncode == 130, stderr
    assert "PARTIAL FLIGHT: interrupted" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["partial"] is True and summary["interrupted"] == "SIGINT"
    assert 5 <= summary["decisions"] < summary["planned_decisions"]
