"""fgw-sitl's flags: a port range that does not fit, a bad seed or log directory, the help."""

from __future__ import annotations

import pytest

from sitl.cli import main
from tests.sitl.conftest import ASYMMETRIC, ROOT


def _error(capsys, *args: str) -> str:
    assert main([str(ASYMMETRIC), *args]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("fgw-sitl: error: ")
    return err


@pytest.mark.parametrize("port", ["65535", "65526"])
def test_base_port_leaving_no_room_for_every_vehicle_is_one_line(capsys, port):
    # two UAVs need P and P + 10: 65525 is the highest base port that fits
    err = _error(capsys, "--base-port", port)
    assert "--base-port" in err and "[1, 65525]" in err and port in err


def test_the_range_follows_the_number_of_uavs(capsys):
    assert main([str(ROOT / "configs" / "two_faps.yaml"), "--base-port", "65520"]) == 2
    assert "[1, 65515] for the 3 UAVs" in capsys.readouterr().err


def test_negative_seed_and_unwritable_log_dir_are_one_line(capsys, tmp_path):
    assert "--seed" in _error(capsys, "--seed", "-1")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert "--log-dir" in _error(capsys, "--log-dir", str(blocker / "sub"))


def test_help_reads_as_text_and_shows_defaults(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    text = capsys.readouterr().out
    assert max(len(line) for line in text.splitlines()) <= 80  # an 80-column terminal
    words = " ".join(text.split())
    assert "``" not in words  # no reStructuredText literals
    assert "(default: 5760)" in words and "(default: 1)" in words and "(default: 0)" in words
    assert "--duration S stop after S simulated seconds (default: run until stopped)" in words
