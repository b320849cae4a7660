# Tests of the ns-3 replay (fgw_service.policy.replay): the Fisher test, the harness's flight
# file and flags, the comparison on hand-made bins, the command without ns-3; and (marked ns3)
# the harness replaying a short static flight.

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.cli import main
from fgw_service.policy.replay import (
    Ns3NotInstalled,
    compare,
    find_ns3,
    fisher_exact,
    harness_flags,
    ns3_available,
    read_replay_csv,
    replay_input,
    select_flights,
    units,
)


def _comb(n: int, k: int) -> int:
    return math.comb(n, k)


@pytest.mark.parametrize(
    ("table", "p"),
    [
        # R: fisher.test(matrix(c(3, 1, 1, 3), 2)) -> 0.4857 (the lady tasting tea)
        ((3, 1, 1, 3), 0.4857142857),
        # scipy.stats.fisher_exact([[6, 2], [1, 4]]).pvalue (its documentation's example)
        ((6, 2), (1, 4)),
        ((0, 12), (0, 60)),
        ((12, 0), (0, 60)),
    ],
)
def test_fisher_exact_matches_the_definition(table, p) -> None:
    if len(table) == 2:  # computed here from the hypergeometric law, by brute force
        (a, b), (c, d) = table, p
        row1, col1, n = a + b, a + c, a + b + c + d
        probs = {
            k: _comb(col1, k) * _comb(n - col1, row1 - k) / _comb(n, row1)
            for k in range(max(0, col1 - (n - row1)), min(row1, col1) + 1)
        }
        want = sum(v for v in probs.values() if v <= probs[a] * (1 + 1e-7))
        assert fisher_exact(a, b, c, d) == pytest.approx(want, rel=1e-9)
    else:
        assert fisher_exact(*table) == pytest.approx(p, abs=1e-9)


def test_fisher_exact_known_values() -> None:
    assert fisher_exact(6, 2, 1, 4) == pytest.approx(0.10256410256, abs=1e-9)
    assert fisher_exact(0, 12, 0, 60) == 1.0
    assert fisher_exact(12, 0, 0, 60) < 1e-10
    with pytest.raises(ValueError, match="a must be"):
        fisher_exact(-1, 1, 1, 1)


def _doc(traffic: str = "per_link") -> dict:
    settings = {
        "standard": "802.11n",
        "channel_frequency_mhz": 2412.0,
        "channel_width_mhz": 20,
        "guard_interval_ns": 800,
        "spatial_streams": 1,
        "tx_power_dbm": 16.0206,
        "tx_gain_dbi": 0.0,
        "rx_gain_dbi": 0.0,
        "noise_figure_db": 7.0,
        "friis_frequency_ghz": 5.15,
        "min_rssi_dbm": None,
        "preamble_threshold_db": 4.0,
        "rate_manager": "minstrel-ht",
        "constant_mcs": None,
        "error_model": "yans",
        "offered_load_mbps": 70.0,
        "packet_bytes": 1400,
        "max_ampdu_bytes": 65535,
        "queue_packets": 500,
    }
    fgw_settings = {**settings, "tx_power_dbm": 20.77}
    return {
        "format": "fgw-service flights v1",
        "scenario": "t",
        "traffic": traffic,
        "sample_interval_s": 0.1,
        "decision_interval_s": 1.0,
        "nodes": [
            {"name": "backhaul", "role": "backhaul"},
            {"name": "fgw", "role": "fgw"},
            {"name": "fap", "role": "fap"},
        ],
        "links": [
            {"source": "backhaul", "sink": "fgw", "offered_load_mbps": 70.0, "settings": settings},
            {"source": "fgw", "sink": "fap", "offered_load_mbps": 70.0, "settings": fgw_settings},
        ],
        "balanced_nodes": ["fgw", "fap"] if traffic == "per_link" else ["fap"],
        "flights": {},
    }


def test_replay_input_moves_every_node_at_every_sample() -> None:
    doc = _doc()
    fgw = [[500.0 - k, 500.0, 40.0] for k in range(30)]
    text = replay_input(doc, {"backhaul": [0, 0, 40], "fgw": fgw, "fap": [[1000, 1000, 40]] * 30})
    lines = [ln for ln in text.splitlines() if not ln.startswith("#")]
    assert lines[:5] == [
        "traffic per_link",
        "dt 0.1",
        "nodes 3",
        "links 2",
        "link 0 1 16.0206 20.77",
    ]  # the FGW answers at its own power
    assert lines[5] == "link 1 2 20.77 20.77"
    assert lines[6] == "samples 30"
    assert lines[7].split() == [
        "0.000",
        "0.000",
        "40.000",
        "500.000",
        "500.000",
        "40.000",
        "1000.000",
        "1000.000",
        "40.000",
    ]
    assert lines[-1].split()[3] == "471.000"
    flags = harness_flags(doc)
    assert "--minRssiDbm=none" in flags and "--errorModel=yans" in flags
    assert "--friisFrequencyHz=5.15e+09" in flags and "--offeredMbps=70" in flags
    doc["links"][1]["settings"] = {**doc["links"][1]["settings"], "error_model": "table"}
    with pytest.raises(ValueError, match="error_model"):
        harness_flags(doc)


def test_compare_judges_both_simulators_alike(tmp_path) -> None:
    doc = _doc()
    samples = 300
    # the FGW 550 m from the Backhaul and 950 m from the FAP (settled 17 / 17 Mbit/s)
    flight = {
        "seed": 0,
        "positions_m": {},
        "link_distances_m": [[550.0] * samples, [950.0] * samples],
    }
    doc["flights"] = {"m": [flight, {**flight, "seed": 1}]}
    t = 30
    model_runs = []
    for seed, bh in ((0, 17.0), (1, 11.3)):  # seed 1 ends with its backhaul link locked
        model_runs.append(
            {
                "seed": seed,
                "throughput_mbps": {"fgw": [bh] * t, "fap": [17.0] * t},
                "link_throughputs_mbps": [[bh, 17.0]] * t,
            }
        )
    metrics = {"oracle": {"min_throughput_mbps": 17.0}, "runs": {"m": model_runs}}
    csv_text = "# x\nrun,t_start_s,link0_mbps,link1_mbps,link0_mcs,link1_mcs\n"
    for run, bh in ((1, 11.3), (2, 11.3), (3, 17.0)):
        csv_text += "".join(f"{run},{i}.00,{bh},17.0,1,2\n" for i in range(t))
    path = tmp_path / "r.csv"
    path.write_text(csv_text)
    bins = read_replay_csv(path)
    assert sorted(bins) == [1, 2, 3] and bins[1].shape == (t, 2)
    oracle = {1: np.full((13, 2), 17.0)}
    rep = compare(doc, metrics, {"m": [bins, bins]}, oracle)
    m = rep["methods"]["m"]
    assert m["model_mbps"] == pytest.approx((17.0 + 11.3) / 2)
    assert m["ns3_mbps"] == pytest.approx((11.3 * 4 + 17.0 * 2) / 6)
    assert rep["ns3_oracle_mbps"] == pytest.approx(17.0)
    bh = m["lock"]["backhaul->fgw"]
    # both flights fly one path, so ns-3's (RngRun 1..3) runs of the second repeat the first's:
    # their locks count once
    assert (bh["model_locked"], bh["model_runs"], bh["ns3_locked"], bh["ns3_runs"]) == (1, 2, 2, 3)
    assert bh["fisher_p"] == pytest.approx(fisher_exact(1, 1, 2, 1))
    assert m["lock"]["fgw->fap"]["model_locked"] == m["lock"]["fgw->fap"]["ns3_locked"] == 0
    assert [u for u, _ in units(_doc("relayed"))] == ["backhaul->fgw", "flow to fap"]
    assert select_flights(doc, None, [1])["flights"]["m"][0]["seed"] == 1
    with pytest.raises(ValueError, match="seeds"):
        select_flights(doc, None, [7])


def test_replay_says_in_one_line_when_ns3_is_missing(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setenv("NS3_REFERENCE", str(tmp_path / "nowhere"))
    with pytest.raises(Ns3NotInstalled, match="ns-3 is not installed"):
        find_ns3()
    assert main(["replay", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ns-3 is not installed" in err[0] and "build.sh" in err[0]


@pytest.mark.ns3
def test_the_harness_replays_a_static_flight(tmp_path) -> None:
    """A static flight at 550 m / 950 m: ns-3 settles both links at 17 Mbit/s (HT MCS 2), as
    tests/data/ns3/relay_chain_yans_16_20.77dbm_5150_nopd.csv at (519.6, 180.4)."""
    if not ns3_available():
        pytest.skip("the ns-3 harness is not built (tools/ns3/build.sh)")
    import subprocess

    doc = _doc()
    fgw = [[519.6, 180.4, 40.0]] * 80
    flight = tmp_path / "f.flight"
    flight.write_text(
        replay_input(doc, {"backhaul": [0, 0, 40], "fgw": fgw, "fap": [[1000, 1000, 40]] * 80})
    )
    out = tmp_path / "f.csv"
    subprocess.run(
        [
            str(find_ns3()),
            "--mode=replay",
            f"--replay={flight}",
            f"--out={out}",
            "--runs=1",
            "--binS=1",
            *harness_flags(doc),
        ],
        check=True,
        timeout=120,
        capture_output=True,
    )
    bins = read_replay_csv(out)[1]
    assert bins.shape == (8, 2)
    np.testing.assert_allclose(bins[3:].mean(axis=0), [17.0, 17.0], atol=0.3)


_FAKE_HARNESS = """#!{python}
# A stand-in for ns3-reference --mode=replay: constant bins, one line per call in a log.
import sys
args = dict(a[2:].split("=", 1) for a in sys.argv[1:] if "=" in a)
with open(args["replay"]) as fh:
    lines = [ln.split() for ln in fh if ln.strip() and not ln.startswith("#")]
keys = dict((ln[0], ln[1]) for ln in lines if ln[0] in ("dt", "links", "samples"))
seconds = float(keys["dt"]) * int(keys["samples"])
links = int(keys["links"])
with open("{log}", "a") as log:
    log.write(args["replay"] + "\\n")
rows = ["# fake", "run,t_start_s," + ",".join(f"link{{i}}_mbps" for i in range(links))]
for run in range(1, int(args["runs"]) + 1):
    for b in range(int(seconds)):
        rows.append(f"{{run}},{{b}}.00," + ",".join(["17.0"] * links))
with open(args["out"], "w") as fh:
    fh.write("\\n".join(rows) + "\\n")
"""


def test_replay_resumes_and_runs_a_repeated_flight_once(tmp_path) -> None:
    """The command over an evaluation, with a stand-in harness: every distinct flight and the
    fresh oracle run once, a baseline's repeated path is not run again, nor is anything on a
    second call; the report says what the files say."""
    import json
    import sys

    from fgw_service.policy.evaluate import evaluate
    from fgw_service.policy.replay import replay
    from tests.policy.conftest import scenario

    s = scenario("asymmetric", length_s=25)
    evaluate(
        s, tmp_path, episodes=2, seed=0, flown_oracle=False, methods=["equal_snr"], figures=False
    )
    log = tmp_path / "calls.log"
    fake = tmp_path / "fake-ns3"
    fake.write_text(_FAKE_HARNESS.format(python=sys.executable, log=log))
    fake.chmod(0o755)
    rep = replay(tmp_path, runs=2, binary=fake, model_runs=2)
    calls = log.read_text().splitlines()
    flights = json.loads((tmp_path / "metrics.json").read_text())["runs"]["equal_snr"]
    # the baseline flies one path whatever the seed (no wind): ns-3 runs it once, then the oracle
    assert flights[0]["fgw_path_m"] == flights[1]["fgw_path_m"]
    assert len(calls) == 2
    assert (tmp_path / "ns3" / "equal_snr_seed1_runs2.csv").exists()
    e = rep["methods"]["equal_snr"]
    assert e["ns3_mbps"] == pytest.approx(17.0) and rep["ns3_oracle_mbps"] == pytest.approx(17.0)
    assert e["lock"]["backhaul->fgw"]["ns3_runs"] == 2  # the repeated flight's runs count once
    assert e["lock"]["backhaul->fgw"]["model_replay_runs"] == 4
    assert (tmp_path / "ns3" / "report.md").read_text().startswith("scenario asymmetric")
    replay(tmp_path, runs=2, binary=fake, model_runs=2)
    assert len(log.read_text().splitlines()) == len(calls)  # resumed: nothing run again
