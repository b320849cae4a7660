"""The daemon's record keeps runs apart (issue 13 item 1); losses, give-up and discontinuities
(issue 13 item 6): fake vehicles, no SITL, every test a few seconds at most."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fgw_service.cli import main
from fgw_service.service.record import FlightRecord, RecordExistsError, read_record, split_runs
from fgw_service.service.report import load_flight, summarize
from tests.service.conftest import CONFIGS
from tests.service.test_units import _drive, _service


# --- item 1: one run per record ---------------------------------------------------------------
def _fly(tmp_path: Path, seconds: float, append: bool = False) -> str:
    """A fake flight of about ``seconds`` decisions into ``tmp_path/flight.jsonl``."""
    svc, fgw, fap, clock = _service(tmp_path, append=append)
    svc.record_start()
    _drive(svc, [fgw, fap], clock, seconds + 2.0)
    svc._shutdown("test over")
    svc.record.close()
    return svc.record.run_id


def test_a_second_run_into_the_same_record_is_refused_unless_appended(tmp_path):
    first = _fly(tmp_path, 6.0)
    size = (tmp_path / "flight.jsonl").stat().st_size
    with pytest.raises(RecordExistsError, match="already holds a flight record.*--append"):
        FlightRecord(tmp_path / "flight.jsonl")
    assert (tmp_path / "flight.jsonl").stat().st_size == size  # nothing written
    second = _fly(tmp_path, 3.0, append=True)
    assert second != first
    runs = split_runs(read_record(tmp_path))
    assert [rid for rid, _ in runs] == [first, second]
    assert all(line["run"] == rid for rid, lines in runs for line in lines)
    assert [sum(x["type"] == "start" for x in lines) for _, lines in runs] == [1, 1]


def test_run_command_refuses_an_existing_record_in_one_line(tmp_path, capsys):
    _fly(tmp_path, 2.0)
    status = main(["run", str(CONFIGS / "asymmetric.yaml"), "--log", str(tmp_path)])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1, err
    assert "--log" in err and "--append" in err


def test_report_reads_one_run_and_says_which(tmp_path, capsys):
    """Two runs in one record: the report summarises the last one only, names it and the
    others, and draws no line joining them; ``--run`` picks another."""
    first = _fly(tmp_path, 8.0)
    second = _fly(tmp_path, 3.0, append=True)
    flight = load_flight(tmp_path)
    n_first = flight["runs"][0]["decisions"]
    n_second = len(flight["decisions"])
    assert flight["run_id"] == second and n_first > n_second >= 3
    assert all(d["run"] == second for d in flight["decisions"])
    assert summarize(flight)["decisions"] == n_second
    status = main(["report", str(tmp_path), "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert status == 0
    assert f"run 2 of 2, {second}" in out and first in out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["decisions"] == n_second and summary["run"] == second
    assert summary["runs_in_record"] == 2
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "o1"), "--run", "1"]) == 0
    assert json.loads((tmp_path / "o1" / "summary.json").read_text())["decisions"] == n_first
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "o3"), "--run", "3"]) == 2
    assert "no run '3'" in capsys.readouterr().err


def test_a_record_from_before_run_ids_is_split_at_its_start_lines(tmp_path):
    _fly(tmp_path, 5.0)
    _fly(tmp_path, 2.0, append=True)
    path = tmp_path / "flight.jsonl"
    old = [json.loads(x) for x in path.read_text().splitlines()]
    for line in old:
        del line["run"]
    path.write_text("".join(json.dumps(x) + "\n" for x in old))
    flight = load_flight(path)
    assert [r["run"] for r in flight["runs"]] == ["run 1", "run 2"]
    assert flight["run_id"] == "run 2"
    assert len(flight["decisions"]) == flight["runs"][1]["decisions"] < flight["runs"][0][
        "decisions"
    ]
