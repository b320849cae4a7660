"""``fgw-service tune``: Ray Tune draws recipes from the documented space, ASHA stops trials at
rungs, and best.yaml is a config that loads and holds the best finished trial's recipe. Slow (a
local Ray and a few tiny trainings); skipped without the optional extra."""

from __future__ import annotations

import json

import pytest
import yaml

from fgw_service.cli import main
from fgw_service.config import load_scenario
from tests.conftest import CONFIGS


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_tune_writes_the_best_finished_recipe_as_a_config(tmp_path, capsys) -> None:
    pytest.importorskip("ray.tune")
    from fgw_service.policy.tune import SEARCH_SPACE

    data = yaml.safe_load((CONFIGS / "asymmetric.yaml").read_text(encoding="utf-8"))
    data["episode"]["length_s"] = 20
    data["training"]["dqn"].update(learning_starts=50)
    data["training"]["validation"] = {"episodes": 1, "first_seed": 1000}
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(data), encoding="utf-8")
    out = tmp_path / "tune"
    args = ["tune", str(cfg), "--trials", "3", "--timesteps", "200", "--rungs", "2"]
    assert main([*args, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    printed = captured.out
    assert "trial 0: rung 1/2, validation" in captured.err  # progress as the trials report
    assert "(3/3 trials)" in captured.err
    report = json.loads((out / "tune.json").read_text())
    trials = report["trials"]
    assert [t["trial"] for t in trials] == [0, 1, 2] and "<- best" in printed
    for t in trials:
        assert set(t["recipe"]) == set(SEARCH_SPACE)
        lo, hi = SEARCH_SPACE["learning_rate"][1]
        assert lo <= t["recipe"]["learning_rate"] <= hi
        assert t["recipe"]["gamma"] in SEARCH_SPACE["gamma"][1]
        assert 1 <= len(t["rungs"]) <= 2 and t["stopped_early"] == (len(t["rungs"]) < 2)
        assert (out / "trials" / f"{t['trial']:03d}" / "model.zip").is_file()
    finished = [t for t in trials if not t["stopped_early"]]
    best = max(finished, key=lambda t: (t["final"], -t["trial"]))
    assert report["best_trial"] == best["trial"]
    tuned = load_scenario(out / "best.yaml")  # a config a user can train from
    dqn = tuned.training.dqn.model_dump()
    assert all(dqn[k] == v for k, v in best["recipe"].items())
    assert tuned.training.timesteps == 200 and tuned.name == "asymmetric"
    assert f"| {best['trial']} (best) |" in (out / "tune.md").read_text()


def test_tune_refuses_bad_flags_in_one_line(tmp_path, capsys) -> None:
    cfg = str(CONFIGS / "asymmetric.yaml")
    with pytest.raises(SystemExit) as info:
        main(["tune", cfg, "--trials", "0", "--out", str(tmp_path)])
    assert info.value.code == 2 and "--trials" in capsys.readouterr().err


def test_without_ray_tune_and_ray_flags_say_how_to_install_it(tmp_path, monkeypatch, capsys):
    import sys

    for name in ("ray", "ray.tune", "ray.tune.schedulers", "ray.tune.search"):
        monkeypatch.setitem(sys.modules, name, None)  # import ray -> ImportError, as uninstalled
    cfg = str(CONFIGS / "asymmetric.yaml")
    out = str(tmp_path / "o")
    assert main(["tune", cfg, "--trials", "2", "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'fgw-service[ray]'" in err
    assert main(["train", cfg, "--seeds", "0-1", "--ray", "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--ray:" in err and "fgw-service[ray]" in err
