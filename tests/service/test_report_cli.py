"""``fgw-service report`` on a record whose last line was torn (the daemon killed mid-write):
the report is still drawn from the whole lines, and a warning on stderr names the line skipped
instead of dropping it silently."""

from __future__ import annotations

from fgw_service.cli import main
from fgw_service.service.record import FlightRecord
from tests.service.conftest import write_straight_flight


def _record(path, decisions: int = 5) -> None:
    record = FlightRecord(path)
    write_straight_flight(record, "asymmetric", decisions)
    record.close()


def test_report_warns_of_a_torn_last_line(tmp_path, capsys) -> None:
    log = tmp_path / "flight.jsonl"
    _record(log)
    with log.open("a", encoding="utf-8") as fh:
        fh.write('{"type": "decision", "t_s": 6.0, "positions_m": {"fgw": [4')  # killed here
    assert main(["report", str(log), "--out", str(tmp_path / "out")]) == 0
    captured = capsys.readouterr()
    assert "warning" in captured.err and f"{log}: line 7 is not whole JSON" in captured.err
    assert captured.err.count("\n") == 1
    assert "5 decisions" in captured.out


def test_report_of_a_whole_record_warns_of_nothing(tmp_path, capsys) -> None:
    _record(tmp_path / "flight.jsonl")
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "out")]) == 0
    assert capsys.readouterr().err == ""


def test_the_flights_figures_say_what_they_show(tmp_path, monkeypatch) -> None:
    """throughput.png: each line once (a link equal to a node's is not drawn again), the oracle's
    minimum that the summary compares with; trajectory.png: no legend entry for a FAP that never
    moved, the setpoints in the FGW's colour, start and end dots explained."""
    import matplotlib.colors as mcolors

    from fgw_service.report import figures
    from fgw_service.service.report import draw_figures, load_flight

    kept = {}
    monkeypatch.setattr(figures, "save_figure", lambda fig, path: kept.setdefault(path.name, fig))
    _record(tmp_path / "flight.jsonl", decisions=30)
    draw_figures(load_flight(tmp_path), tmp_path, (300.0, 425.0), oracle_min_mbps=17.0)
    tput = kept["throughput.png"].axes[0]
    labels = [t.get_text() for t in tput.get_legend().get_texts()]
    assert "oracle (min over nodes)" in labels
    assert not [x for x in labels if x.startswith("link")], labels  # same as fgw's and fap's
    assert sum(1 for x in labels if x in ("fgw", "fap")) == 2 and "balanced" not in " ".join(labels)
    traj = kept["trajectory.png"].axes[0]
    labels = [t.get_text() for t in traj.get_legend().get_texts()]
    assert "fap" not in labels and {"start", "end", "fgw setpoints"} <= set(labels)
    lines = {line.get_label(): mcolors.to_hex(line.get_color()) for line in traj.lines}
    assert lines["fgw setpoints"] == lines["fgw"]
