"""Checks of the committed ns-3 reference data (tests/data/ns3/*.csv).

The default tests read the files only (no ns-3 needed): every file says how it was made, its
columns are as documented in docs/ns3-reference.md, and its numbers are physically consistent
with the settings its header declares (SNR from Friis and ns-3's noise floor; the preamble
detection cliff; no more throughput than the offered load). The ``ns3`` test rebuilds the
reference program and re-runs a slice of a committed curve to show the data are reproducible.
"""

from __future__ import annotations

import csv
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parent
REPO = DATA.parent.parent.parent
CURVES = sorted(DATA.glob("curve_*.csv"))
STEPS = sorted(DATA.glob("step_*.csv"))
RELAYS = sorted(DATA.glob("relay_*.csv"))
SWEEPS = sorted(DATA.glob("sweep_*.csv"))

# ns-3's constants (InterferenceHelper: Boltzmann 1.3803e-23 J/K at 290 K; Friis: c = 299792458).
BOLTZMANN = 1.3803e-23
SPEED_OF_LIGHT_M_S = 299_792_458.0


def read(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Return the ``#`` header lines and the rows of a reference CSV."""
    lines = path.read_text().splitlines()
    header = [line for line in lines if line.startswith("#")]
    body = [line for line in lines if not line.startswith("#")]
    return header, list(csv.DictReader(body))


def setting(header: list[str], pattern: str) -> str:
    """First capture group of ``pattern`` in the header lines."""
    for line in header:
        match = re.search(pattern, line)
        if match:
            return match.group(1)
    raise AssertionError(f"no {pattern!r} in header")


def expected_snr_db(tx_power_dbm: float, frequency_hz: float, distance_m: float,
                    noise_figure_db: float) -> float:
    """Friis received power minus thermal noise in 20 MHz, computed by hand."""
    wavelength_m = SPEED_OF_LIGHT_M_S / frequency_hz
    loss_db = -20.0 * math.log10(wavelength_m / (4.0 * math.pi * distance_m))
    noise_dbm = 10.0 * math.log10(BOLTZMANN * 290.0 * 20e6 * 10 ** (noise_figure_db / 10)) + 30
    return tx_power_dbm - loss_db - noise_dbm


def test_expected_files_exist() -> None:
    names = {p.name for p in DATA.glob("*.csv")}
    for required in ("curve_default.csv", "curve_16dbm_2412_rssi82.csv",
                     "curve_16dbm_2412_nopd.csv", "curve_20dbm_2412_rssi82.csv",
                     "curve_10dbm_5150_rssi82.csv", "curve_yans_default.csv"):
        assert required in names


@pytest.mark.parametrize("path", CURVES + STEPS + RELAYS + SWEEPS, ids=lambda p: p.name)
def test_every_file_records_its_command(path: Path) -> None:
    header, rows = read(path)
    command = setting(header, r"^# command: (.+)$")
    assert "ns3-reference" in command and f"--out=tests/data/ns3/{path.name}" in command
    assert rows, "no data rows"


@pytest.mark.parametrize("path", CURVES, ids=lambda p: p.name)
def test_curve_columns_distances_and_snr(path: Path) -> None:
    header, rows = read(path)
    assert list(rows[0]) == ["distance_m", "snr_db", "mean_mbps", "min_mbps", "max_mbps",
                             "top_mcs", "mcs_mix", "tx_per_mpdu", "max_tx_per_mpdu",
                             "drop_retry_per_s", "drop_lifetime_per_s", "drop_enqueue_per_s",
                             "mpdus_per_psdu", "bar_per_s"]
    distances = [float(r["distance_m"]) for r in rows]
    assert distances == [25.0 + 25.0 * i for i in range(64)]
    tx = float(setting(header, r"tx_power_dbm=([-\d.]+)"))
    freq = float(setting(header, r"friis_frequency_hz=([\d.e+]+)"))
    nf = float(setting(header, r"rx_noise_figure_db=([\d.]+)"))
    for row in rows:
        snr = expected_snr_db(tx, freq, float(row["distance_m"]), nf)
        assert float(row["snr_db"]) == pytest.approx(snr, abs=0.01), row["distance_m"]
        lo, mean, hi = (float(row[k]) for k in ("min_mbps", "mean_mbps", "max_mbps"))
        assert 0.0 <= lo <= mean <= hi < 65.0  # never above MCS 7's PHY rate


@pytest.mark.parametrize("path", CURVES, ids=lambda p: p.name)
def test_curve_has_the_preamble_cliff_it_declares(path: Path) -> None:
    header, rows = read(path)
    noise = float(setting(header, r"noise_dbm=([-\d.]+)"))
    line = setting(header, r"^# preamble_detection=(.+)$")
    alive = [float(r["mean_mbps"]) > 0.0 for r in rows]
    rx_dbm = [float(r["snr_db"]) + noise for r in rows]
    if line.startswith("disabled"):
        return
    min_rssi = float(setting(header, r"MinimumRssi=([-\d.]+)"))
    for ok, rx, row in zip(alive, rx_dbm, rows, strict=True):
        if rx < min_rssi - 0.01:
            assert not ok, f"traffic below MinimumRssi at {row['distance_m']} m"


def test_defaults_curve_shape() -> None:
    """Pure defaults: MCS 7 goodput near the PHY rate close in, nothing beyond ~375 m."""
    _, rows = read(DATA / "curve_default.csv")
    by_d = {float(r["distance_m"]): float(r["mean_mbps"]) for r in rows}
    assert 0.85 * 65.0 < by_d[25.0] < 65.0
    assert all(v == 0.0 for d, v in by_d.items() if d >= 400.0)
    means = [by_d[d] for d in sorted(by_d)]
    # non-increasing with distance, 1 Mbit/s slack for noise
    assert all(a + 1.0 >= b for a, b in zip(means, means[1:], strict=False))


def test_documented_blockackreq_stall_is_flagged() -> None:
    """docs/ns3-reference.md: at 1575 m without preamble detection the link stalls, and only
    there; the stall shows as hundreds of BlockAckReqs per second."""
    _, rows = read(DATA / "curve_16dbm_2412_nopd.csv")
    by_d = {float(r["distance_m"]): r for r in rows}
    stalled = by_d[1575.0]
    assert float(stalled["bar_per_s"]) > 100.0 and float(stalled["min_mbps"]) == 0.0
    for d, row in by_d.items():
        if float(row["mean_mbps"]) > 5.0:
            assert float(row["bar_per_s"]) < 50.0, d


def test_aggregation_is_time_limited() -> None:
    """A-MPDUs hold 3 MPDUs per 6.5 Mbit/s of PHY rate: the 5484 us PPDU limit, not 65535 B."""
    _, rows = read(DATA / "aggregation_constant_mcs.csv")
    assert [int(float(r["max_mpdus_per_ppdu"])) for r in rows] == [3, 6, 9, 12, 18, 24, 27, 30]
    for row in rows:
        assert 5400 <= int(row["mean_ppdu_us"]) <= 5484
        assert 0.88 < float(row["goodput_over_phy_rate"]) < 0.91


@pytest.mark.parametrize("path", STEPS, ids=lambda p: p.name)
def test_step_files(path: Path) -> None:
    header, rows = read(path)
    assert list(rows[0])[:4] == ["t_start_s", "mbps", "mcs_mean", "bar_per_s"]
    at_s = float(setting(header, r"until t=([\d.]+) s"))
    t = [float(r["t_start_s"]) for r in rows]
    assert t[0] == 0.0 and all(b > a for a, b in zip(t, t[1:], strict=False))
    before = [float(r["mbps"]) for r in rows if at_s - 3.0 <= float(r["t_start_s"]) < at_s]
    after = [float(r["mbps"]) for r in rows if float(r["t_start_s"]) >= t[-1] - 3.0]
    mean_before = sum(before) / len(before)
    mean_after = sum(after) / len(after)
    snr_before, snr_after = (float(x) for x in setting(
        header, r"snr_db before/after the step: ([-\d.]+ / [-\d.]+)").split(" / "))
    margin = 5.0 if ("improve" in path.name or "degrade" in path.name) else -1.0
    if snr_after > snr_before:
        assert mean_after > mean_before + margin
    else:
        assert mean_after + margin < mean_before


@pytest.mark.parametrize("path", RELAYS, ids=lambda p: p.name)
def test_relay_bounded_by_offered_load(path: Path) -> None:
    _, rows = read(path)
    assert {"fgw_x_m", "fgw_y_m", "t_start_s", "fgw_rx_mbps", "fap1_mbps", "fap2_mbps"} <= set(
        rows[0])
    groups: dict[tuple[str, str], list[dict[str, str]]] = {}
    for row in rows:
        groups.setdefault((row["fgw_x_m"], row["fgw_y_m"]), []).append(row)
    for group in groups.values():
        fap_sum = [sum(float(r[k]) for k in ("fap1_mbps", "fap2_mbps") if r[k] != "")
                   for r in group]
        fgw_rx = [float(r["fgw_rx_mbps"]) for r in group]
        # the shared backhaul hop never carries more than MCS 7 allows; over the whole window
        # the FGW forwards no more than it received (single bins can: its queue drains)
        assert max(fap_sum) < 65.0
        assert sum(fap_sum) / len(group) <= sum(fgw_rx) / len(group) + 0.5


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.name)
def test_sweep_files(path: Path) -> None:
    """The FGW moves from the Backhaul towards the FAP: the backhaul link's SNR falls, the FAP
    link's rises, and so (over the first and last quarter) do their throughputs."""
    _, rows = read(path)
    assert list(rows[0])[:9] == ["t_start_s", "fgw_x_m", "fgw_y_m", "d_backhaul_m", "d_fap_m",
                                 "snr_backhaul_db", "snr_fap_db", "backhaul_mbps", "fap_mbps"]
    snr_bh = [float(r["snr_backhaul_db"]) for r in rows]
    snr_fap = [float(r["snr_fap_db"]) for r in rows]
    assert all(b < a for a, b in zip(snr_bh, snr_bh[1:], strict=False))
    assert all(b > a for a, b in zip(snr_fap, snr_fap[1:], strict=False))
    q = len(rows) // 4

    def mean(key: str, part: list[dict[str, str]]) -> float:
        return sum(float(r[key]) for r in part) / len(part)

    assert mean("backhaul_mbps", rows[:q]) > mean("backhaul_mbps", rows[-q:]) + 10.0
    assert mean("fap_mbps", rows[-q:]) > mean("fap_mbps", rows[:q]) + 10.0
    for row in rows:
        assert 0.0 <= float(row["backhaul_mbps"]) < 65.0 and 0.0 <= float(row["fap_mbps"]) < 65.0


def _ns3_python() -> str | None:
    python = os.environ.get("NS3_PYTHON", "/tmp/ns3venv/bin/python")
    if not Path(python).exists():
        return None
    probe = subprocess.run([python, "-c", "import importlib.util as u; "
                            "raise SystemExit(u.find_spec('ns3') is None)"], check=False)
    return python if probe.returncode == 0 else None


@pytest.mark.ns3
def test_committed_curve_reproduces(tmp_path: Path) -> None:
    """Rebuild the program and re-run 100-150 m of curve_default: identical rows."""
    python = _ns3_python()
    if python is None:
        pytest.skip("no venv with the ns3 package (set NS3_PYTHON)")
    build = tmp_path / "build"
    env = {**os.environ, "NS3_BUILD_DIR": str(build)}
    subprocess.run(["bash", str(REPO / "tools/ns3/build.sh"), python], check=True, env=env,
                   capture_output=True)
    out = tmp_path / "slice.csv"
    subprocess.run([str(build / "ns3-reference"), "--mode=curve", "--fromM=100", "--toM=150",
                    f"--out={out}"], check=True, capture_output=True)
    _, fresh = read(out)
    _, committed = read(DATA / "curve_default.csv")
    wanted = {r["distance_m"]: r for r in committed}
    for row in fresh:
        assert row == wanted[row["distance_m"]]


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
