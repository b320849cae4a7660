"""Steady-state evaluation: one episode read at both horizons, and a suite of scenarios."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from fgw_service.cli import main
from fgw_service.policy.baselines import Baseline
from fgw_service.policy.episode import baseline_controller, horizons, run_episode
from fgw_service.policy.evaluate import applicable_baselines, evaluation_length, method_names
from fgw_service.policy.scenarios import generate
from tests.policy.conftest import scenario


def test_one_long_episode_gives_the_paper_and_the_steady_state_figures() -> None:
    s = scenario("asymmetric", length_s=25)
    short = run_episode(s, baseline_controller(Baseline("equal_snr", s)), seed=3)
    long = run_episode(s, baseline_controller(Baseline("equal_snr", s)), seed=3, length_s=45)
    assert len(long["time_s"]) == 45 and long["length_s"] == 45
    assert set(long["horizons"]) == {"paper", "steady"}
    # the first 25 s of the long episode are the short episode: its paper-horizon figure is
    # the short episode's headline
    assert long["horizons"]["paper"]["end_s"] == 25
    assert long["horizons"]["paper"]["last20s_min_throughput_mbps"] == pytest.approx(
        short["last20s_min_throughput_mbps"]
    )
    steady = long["horizons"]["steady"]
    assert steady["end_s"] == 45
    assert steady["last20s_min_throughput_mbps"] == pytest.approx(
        min(np.mean(v[-20:]) for v in long["throughput_mbps"].values())
    )
    assert set(short["horizons"]) == {"paper"}


def test_horizons_and_lengths_follow_the_scenario() -> None:
    s = scenario("moving_fap")
    assert evaluation_length(s, None) == s.episode.length_s
    assert evaluation_length(s, "steady") == s.steady_state_s >= s.last_arrival_s + 200
    assert horizons(s, 500.0) == {"paper": s.episode.length_s, "steady": 500.0}
    assert horizons(s, 30.0) == {"steady": 30.0}
    with pytest.raises(ValueError, match="length_s"):
        evaluation_length(s, 5)


def test_every_scenario_has_an_applicable_paper_baseline() -> None:
    assert applicable_baselines(scenario("asymmetric")) == ["equal_snr", "midpoint"]
    assert applicable_baselines(scenario("two_faps")) == ["centroid"]
    two = scenario("two_faps")
    assert method_names(two, has_policy=False) == ["centroid", "relock"]
    with pytest.raises(ValueError, match="does not apply"):
        method_names(two, has_policy=False, methods=["equal_snr"])
    with pytest.raises(ValueError, match="needs a policy"):
        method_names(two, has_policy=False, methods=["policy"])


def _short_suite(tmp_path, count: int = 2) -> list:
    """Two generated scenarios, their episodes cut short so the test runs in seconds."""
    files = generate(count, seed=7, out_dir=tmp_path / "suite", prefix="t")
    for path in files:
        data = yaml.safe_load(path.read_text())
        data["episode"].update(length_s=25.0, steady_state_s=30.0)
        for node in data["nodes"]:
            node.pop("waypoints", None)  # static FAPs: no arrival to wait for
        path.write_text(yaml.safe_dump(data))
    return files


def test_suite_evaluation_writes_one_table_and_one_json(tmp_path, capsys) -> None:
    files = _short_suite(tmp_path)
    out = tmp_path / "out"
    code = main(["evaluate", "--suite", str(tmp_path / "suite"), "--episodes", "2",
                 "--methods", "centroid,midpoint,relock", "--out", str(out), "--quiet"])
    assert code == 2  # centroid does not apply to a one-FAP scenario, and the error says so
    assert "does not apply" in capsys.readouterr().err
    code = main(["evaluate", "--suite", str(tmp_path / "suite"), "--episodes", "2",
                 "--out", str(out), "--quiet"])
    assert code == 0
    printed = capsys.readouterr().out
    suite = json.loads((out / "suite.json").read_text())
    assert suite["seeds"] == [0, 1] and len(suite["scenarios"]) == len(files)
    for row, path in zip(suite["scenarios"], files, strict=True):
        assert row["scenario"] == path.stem and row["policy"] is None
        assert row["note"].startswith("no policy")
        assert "relock" in row["methods"] and row["oracle_min_throughput_mbps"] > 0
        assert set(row["horizons"]) == {"paper", "steady"}
        for h in ("paper", "steady"):
            shares = {m: v[h]["fraction_of_oracle"] for m, v in row["methods"].items()}
            baselines = {m: v for m, v in shares.items() if m != "relock"}
            assert row["best_baseline"][h]["fraction_of_oracle"] == max(baselines.values())
            for v in row["methods"].values():
                assert len(v[h]["per_seed_fraction_of_oracle"]) == 2
                assert v[h]["worst_fraction_of_oracle"] == min(v[h]["per_seed_fraction_of_oracle"])
        # written by the driver from the job's result: no disk shared with the workers needed
        assert (out / "scenarios" / path.stem / "flights.json.gz").read_bytes()[:2] == b"\x1f\x8b"
        assert "files" not in row
        on_disk = json.loads((out / "scenarios" / path.stem / "metrics.json").read_text())
        assert on_disk["length_s"] == 30.0 and on_disk["seeds"] == [0, 1]
    relock = suite["summary"]["steady"]["relock"]
    rows = [r["methods"]["relock"]["steady"]["fraction_of_oracle"] for r in suite["scenarios"]]
    assert relock["mean_fraction_of_oracle"] == pytest.approx(np.mean(rows))
    assert relock["worst_fraction_of_oracle"] == pytest.approx(min(rows))
    table = (out / "suite.md").read_text()
    assert "## horizon: steady" in table and "| **mean** |" in table
    assert all(p.stem in table for p in files)
    assert "relock" in printed and "suite.json" in printed


def test_a_suite_flies_the_shipped_policy_on_a_paper_scenario_unless_told_not_to() -> None:
    from fgw_service.policy.suite import _policy_for

    s = scenario("asymmetric")
    model, used, note = _policy_for(s, None)
    assert model is not None and used.endswith("asymmetric.zip") and note is None
    model, used, note = _policy_for(s, False)
    assert model is None and used is None and "--no-policy" in note



@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_suite_gives_the_same_figures_inline_and_on_both_pools(tmp_path) -> None:
    """Bit for bit: every figure of suite.json, inline, on the forkserver pool and on a spawned
    one."""
    from fgw_service.jobs import ProcessBackend
    from fgw_service.policy.suite import evaluate_suite

    files = _short_suite(tmp_path, count=3)
    got = {}
    for name, backend in (("inline", None), ("forkserver", ProcessBackend(2)),
                          ("spawn", ProcessBackend(2, start_method="spawn"))):
        suite = evaluate_suite(files, tmp_path / name, [0], length_s="steady",
                               policy_path=False, backend=backend)
        got[name] = json.dumps([{k: v for k, v in r.items() if k != "file"}
                                for r in suite["scenarios"]] + [suite["summary"]])
    assert got["inline"] == got["forkserver"] == got["spawn"]


def test_a_suite_job_s_cost_counts_links_methods_and_seconds_and_its_imports(tmp_path):
    from fgw_service.config import load_scenario
    from fgw_service.policy.suite import ORACLE_EPISODE_S, _job_plan

    for f in _short_suite(tmp_path, count=3):
        s = load_scenario(f)
        cost, imports = _job_plan(s, [0, 1], "steady", None, False)
        flown = len(method_names(s, has_policy=False))
        assert cost == len(s.links) * (flown * 2 * 30.0 + ORACLE_EPISODE_S)
        assert imports == ("fgw_service.policy.evaluate",)  # no policy: no torch to load
        cost, _ = _job_plan(s, [0], 60.0, ["relock"], False)
        assert cost == len(s.links) * (60.0 + ORACLE_EPISODE_S)
    paper = scenario("asymmetric")  # a shipped policy flies on it: one method more, and torch
    cost, imports = _job_plan(paper, [0], 80.0, None, None)
    assert cost == len(paper.links) * ((len(method_names(paper, has_policy=True))) * 80.0
                                       + ORACLE_EPISODE_S)
    assert imports == ("fgw_service.policy.evaluate", "fgw_service.policy.train")
