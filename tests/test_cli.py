"""The ``fgw-service`` command line: help (every flag explained, defaults shown), version, check,
and one-line errors with status 2 (bad flags, configs, output directories)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

from fgw_service import __version__
from fgw_service.cli import build_parser, main
from sitl.cli import main as sitl_main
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


# --- help: every flag explained, every default shown, no reST markup ----------------------------
def _parsers(parser: argparse.ArgumentParser):
    """``parser`` and every subcommand's parser below it."""
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                yield from _parsers(sub)


def _options(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if action.option_strings and action.help is not argparse.SUPPRESS and not isinstance(
            action, argparse._HelpAction | argparse._VersionAction
        ):
            yield action


def test_every_flag_has_help_and_help_shows_defaults() -> None:
    parsers = list(_parsers(build_parser()))
    assert any(p.prog.endswith("radio curve") for p in parsers)
    for parser in parsers:
        text = " ".join(parser.format_help().split())
        for action in _options(parser):
            flag = action.option_strings[-1]
            assert action.help, f"{parser.prog} {flag}: no help text"
            if action.default not in (None, False):
                assert f"default: {action.default}" in text or "default" in action.help.lower(), (
                    f"{parser.prog} {flag}: --help does not show its default {action.default!r}"
                )


def test_help_has_no_restructuredtext_markup(capsys) -> None:
    for parser in _parsers(build_parser()):
        assert "``" not in parser.format_help(), f"{parser.prog} --help shows reST markup"
    with pytest.raises(SystemExit):
        sitl_main(["--help"])
    out = capsys.readouterr().out
    assert "--duration" in out and "``" not in out


# --- an --out that cannot be made: one line, exit 2, before any work ---------------------------
@pytest.mark.parametrize("command", ["sweep", "train", "evaluate", "report", "run"])
@pytest.mark.parametrize("where", ["under a file", "in /proc"])
def test_an_out_that_cannot_be_created_is_one_line(command, where, tmp_path, capsys) -> None:
    afile = tmp_path / "afile"
    afile.write_text("x", encoding="utf-8")
    out = str(afile / "runs" / "x") if where == "under a file" else "/proc/fgw-test/x"
    first = {
        "sweep": str(CONFIGS / "sweep.yaml"),
        "train": str(CONFIGS / "asymmetric.yaml"),
        "evaluate": str(CONFIGS / "asymmetric.yaml"),
        "report": str(tmp_path / "flight.jsonl"),
        "run": str(CONFIGS / "asymmetric.yaml"),
    }[command]
    flag = "--log" if command == "run" else "--out"  # run's output directory is its record's
    assert main([command, first, flag, out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"fgw-service {command}: error: {flag} {out}: cannot create"), err
    if where == "under a file":
        assert f"{afile} is a file" in err


def test_a_refused_command_leaves_no_output_directory_behind(write_yaml, tmp_path) -> None:
    bad = write_yaml("name: x\nnodes: 3\nlinks: []\n")
    fresh = tmp_path / "runs" / "new"
    assert main(["sweep", str(bad), "--out", str(fresh)]) == 2
    assert not (tmp_path / "runs").exists()  # made for the command, taken back when it refused
    kept = tmp_path / "kept"
    kept.mkdir()
    assert main(["sweep", str(bad), "--out", str(kept / "sub")]) == 2
    assert kept.is_dir() and not (kept / "sub").exists()  # only what it made itself
