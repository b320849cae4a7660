"""`radio curve` / `radio step` through the module's register() (as fgw_service/cli.py wires it)."""

from __future__ import annotations

import argparse
import csv
import io
import json
from contextlib import redirect_stdout

import pytest

from fgw_service.radio import cli as radio_cli


def _run(argv: list[str]) -> str:
    parser = argparse.ArgumentParser(prog="fgw-service")
    sub = parser.add_subparsers(dest="command")
    radio_cli.register(sub)
    args = parser.parse_args(argv)
    buf = io.StringIO()
    with redirect_stdout(buf):
        assert args.func(args) == 0
    return buf.getvalue()


def test_curve_csv_columns_and_ns3_defaults():
    out = _run(["radio", "curve", "--from-m", "25", "--to-m", "400", "--step-m", "125",
                "--seconds", "2", "--warmup-s", "1"])
    rows = list(csv.DictReader(io.StringIO(out)))
    assert list(rows[0]) == ["distance_m", "snr_db", "mean_mbps", "min_mbps", "max_mbps"]
    assert [float(r["distance_m"]) for r in rows] == [25, 150, 275, 400]
    # ns-3 defaults: 16.0206 dBm at 5.15 GHz -> 35.34 dB at 25 m; nothing beyond the -82 dBm cliff.
    assert float(rows[0]["snr_db"]) == pytest.approx(35.344, abs=1e-3)
    assert float(rows[0]["mean_mbps"]) > 55
    assert float(rows[-1]["mean_mbps"]) == 0.0
    for r in rows:
        assert float(r["min_mbps"]) <= float(r["mean_mbps"]) <= float(r["max_mbps"])


def test_curve_json_and_min_rssi_none():
    out = _run(["radio", "curve", "--from-m", "400", "--to-m", "400", "--seconds", "1",
                "--min-rssi-dbm", "none", "--format", "json"])
    data = json.loads(out)
    assert data[0]["distance_m"] == 400 and data[0]["mean_mbps"] > 20


def test_step_csv():
    out = _run(["radio", "step", "--from-m", "300", "--to-m", "100", "--at-s", "1",
                "--seconds", "2", "--bin-s", "0.5"])
    rows = list(csv.DictReader(io.StringIO(out)))
    assert list(rows[0]) == ["t_start_s", "mbps"]
    assert [float(r["t_start_s"]) for r in rows] == [0.0, 0.5, 1.0, 1.5]


def test_bad_values_raise_value_error_naming_the_flag():
    with pytest.raises(ValueError, match="step_m"):
        _run(["radio", "curve", "--step-m", "0"])
    with pytest.raises(ValueError, match="friis-frequency-ghz"):
        _run(["radio", "curve", "--friis-frequency-ghz", "-1"])
    with pytest.raises(ValueError, match="tx_power_dbm"):
        _run(["radio", "curve", "--tx-power-dbm", "400", "--to-m", "25"])
    with pytest.raises(ValueError, match="at_s"):
        _run(["radio", "step", "--from-m", "1", "--to-m", "2", "--at-s", "9", "--seconds", "2"])


def test_constant_manager_mcs_flag():
    out = _run(["radio", "curve", "--from-m", "25", "--to-m", "25", "--seconds", "1",
                "--rate-manager", "constant", "--constant-mcs", "3"])
    row = next(csv.DictReader(io.StringIO(out)))
    # ns-3's loss-free goodput at MCS 3 (aggregation_constant_mcs.csv): 23.35 Mbit/s.
    assert float(row["mean_mbps"]) == pytest.approx(23.35, rel=0.01)
    with pytest.raises(ValueError, match="constant_mcs"):
        _run(["radio", "curve", "--to-m", "25", "--rate-manager", "constant",
              "--constant-mcs", "9"])
