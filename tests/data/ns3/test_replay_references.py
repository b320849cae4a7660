"""The committed ns-3 replays of evaluated flights (tests/data/ns3/replay/SCENARIO/, made by
tools/ns3/replay_references.sh) against the radio model on the same flights; no ns-3 needed.

Each directory holds the evaluation (``metrics.json.gz``: the model's runs, one per seed;
``flights.json.gz``: what every link saw), ns-3's replays of the seeds replayed
(``METHOD_seedK_runs5.csv``, ``oracle_runs5.csv``) and the report ``fgw-service replay`` wrote.
The tests recompute the comparison from those files and check the issue's targets per method:
the model's share of runs that end locked within ns-3's (Fisher exact p > 0.05, per unit) and
the model's mean within 3 points of its fresh oracle of ns-3's mean (of ns-3's fresh oracle).
Where the model misses a target the test is an ``xfail`` that names the measured gap.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fgw_service.policy.flights import read_flights
from fgw_service.policy.replay import compare, read_metrics, read_replay_csv, select_flights

DATA = Path(__file__).resolve().parent / "replay"
SCENARIOS = (
    sorted(p.name for p in DATA.iterdir() if (p / "report.json").exists())
    if (DATA.exists())
    else []
)
#: the issue's targets
FISHER_P = 0.05
POINTS = 3.0

#: (scenario, method) -> why the model misses the target there (measured on these files)
KNOWN_GAPS: dict[tuple[str, str, str], str] = {
    ("asymmetric", "policy", "mean"): (
        "the model's policy flights reach 98.1 % of its fresh oracle, ns-3's 85.9 % (+12.2 "
        "points, seeds 0-2): in ns-3 7 of 15 runs end with the Backhaul link and 5 of 15 with "
        "the FAP link one MCS below a fresh link's level, in the model 0 of 3 (too few model "
        "runs for Fisher's test to tell, p 0.25 and 0.52)"
    ),
}


def _recompute(name: str) -> tuple[dict, dict]:
    d = DATA / name
    saved = json.loads((d / "report.json").read_text())
    doc = read_flights(d)
    seeds = sorted({s for e in saved["methods"].values() for s in e["seeds"]})
    doc = select_flights(doc, list(saved["methods"]), seeds)
    runs = saved["runs"]
    ns3 = {
        m: [read_replay_csv(d / f"{m}_seed{f['seed']}_runs{runs}.csv") for f in fl]
        for m, fl in doc["flights"].items()
    }
    rep = compare(doc, read_metrics(d), ns3, read_replay_csv(d / f"oracle_runs{runs}.csv"))
    return saved, rep


@pytest.fixture(scope="module", params=SCENARIOS)
def recomputed(request) -> tuple[str, dict, dict]:
    saved, rep = _recompute(request.param)
    return request.param, saved, rep


def test_references_exist() -> None:
    assert SCENARIOS, f"no replay references under {DATA}"


def test_the_committed_report_is_what_the_files_say(recomputed) -> None:
    name, saved, rep = recomputed
    assert rep["ns3_oracle_mbps"] == pytest.approx(saved["ns3_oracle_mbps"], abs=1e-6)
    for method, e in saved["methods"].items():
        got = rep["methods"][method]
        assert got["model_mbps"] == pytest.approx(e["model_mbps"], abs=1e-6)
        assert got["ns3_mbps"] == pytest.approx(e["ns3_mbps"], abs=1e-6)
        assert got["lock"] == e["lock"]
        assert all(len(f["ns3_mbps"]) == saved["runs"] >= 5 for f in got["flights"])


def _targets(name: str, method: str, rep: dict) -> list[tuple[str, bool, str]]:
    e = rep["methods"][method]
    out = []
    gap = 100 * (e["model_fraction_of_oracle"] - e["ns3_fraction_of_oracle"])
    out.append(
        (
            "mean",
            abs(gap) <= POINTS,
            f"model {100 * e['model_fraction_of_oracle']:.1f} % of its fresh oracle, ns-3 "
            f"{100 * e['ns3_fraction_of_oracle']:.1f} % ({gap:+.1f} points)",
        )
    )
    for unit, lk in e["lock"].items():
        out.append(
            (
                unit,
                lk["fisher_p"] > FISHER_P,
                f"{unit} locked: model {lk['model_locked']}/{lk['model_runs']}, ns-3 "
                f"{lk['ns3_locked']}/{lk['ns3_runs']} (Fisher p {lk['fisher_p']:.3g})",
            )
        )
    return out


def _cases() -> list:
    cases = []
    for name in SCENARIOS:
        saved = json.loads((DATA / name / "report.json").read_text())
        for method in saved["methods"]:
            for target in ["mean", *saved["methods"][method]["lock"]]:
                key = (name, method, target)
                marks = []
                if key in KNOWN_GAPS:
                    marks = [pytest.mark.xfail(reason=KNOWN_GAPS[key], strict=True)]
                cases.append(pytest.param(*key, marks=marks, id="-".join(key)))
    return cases


@pytest.mark.parametrize(("name", "method", "target"), _cases())
def test_the_model_agrees_with_ns3_on_the_replayed_flights(name, method, target) -> None:
    _, rep = _recompute(name)
    for what, ok, text in _targets(name, method, rep):
        if what == target:
            assert ok, text
            return
    pytest.fail(f"no target {target!r}")
