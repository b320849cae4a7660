"""The ``fgw-service`` command line: help, version, check, and one-line errors with status 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from fgw_service import __version__
from fgw_service.cli import main
from tests.conftest import CONFIGS


def test_version_and_help(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert __version__ in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "check" in capsys.readouterr().out


def test_check_valid_config_prints_what_it_describes(capsys) -> None:
    assert main(["check", str(CONFIGS / "asymmetric.yaml")]) == 0
    out = capsys.readouterr().out
    assert "backhaul -> fgw" in out and "noise_figure_db: 7.0" in out and "valid" in out


def test_check_json(capsys) -> None:
    assert main(["check", "--format", "json", str(CONFIGS / "asymmetric.yaml")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["links"][0]["source"] == "backhaul"


def test_bad_config_is_one_line_and_status_2(write_yaml, capsys) -> None:
    path = write_yaml("name: x\nnodes: 3\nlinks: []\n")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "nodes" in err


def test_bad_flag_is_one_line_and_status_2(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["check", "--format", "xml", "x.yaml"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--format" in err


def test_console_script_runs_without_traceback(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [\n", encoding="utf-8")
    run = subprocess.run(
        [sys.executable, "-m", "fgw_service", "check", str(bad)],
        capture_output=True, text=True, timeout=60, check=False,
    )
    assert run.returncode == 2
    assert "Traceback" not in run.stderr and "invalid YAML" in run.stderr
