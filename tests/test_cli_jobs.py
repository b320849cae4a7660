"""The long jobs' commands as a user meets them: ``evaluate`` refuses another scenario's policy at
once and in one line, and shows its progress as ``train`` does (a bar with counts and time left);
its summary reads as English."""

from __future__ import annotations

import pytest
import yaml

from fgw_service.cli import main
from fgw_service.policy import evaluate as evaluate_module
from fgw_service.policy.oracle import OracleResult
from tests.conftest import CONFIGS, REPO


def _short(tmp_path, name: str = "asymmetric", length_s: float = 25) -> str:
    data = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text(encoding="utf-8"))
    data["episode"]["length_s"] = length_s
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return str(path)


def test_evaluate_with_another_scenarios_policy_fails_at_once(tmp_path, monkeypatch, capsys):
    def no_search(*_a, **_k):
        raise AssertionError("the oracle was searched before the policy was checked")

    monkeypatch.setattr(evaluate_module, "oracle", no_search)
    foreign = REPO / "fgw_service" / "policies" / "two_faps.zip"
    cfg = str(CONFIGS / "asymmetric.yaml")
    assert main(["evaluate", cfg, "--policy", str(foreign), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert str(foreign) in err and "'asymmetric'" in err and "another scenario" in err
    # the library says the same before any search
    from fgw_service.config import load_scenario
    from fgw_service.policy.train import load_policy

    model = load_policy(foreign)
    with pytest.raises(ValueError, match="another scenario"):
        evaluate_module.evaluate(load_scenario(cfg), tmp_path, model=model)


def _fixed_oracle(scenario, seed=0) -> OracleResult:
    """A stand-in for the grid search (its numbers are not what these tests look at)."""
    return OracleResult(
        cell_m=(300.0, 425.0), min_throughput_mbps=17.0, throughputs_mbps={"fgw": 17, "fap": 17},
        reward_cell_m=(300.0, 425.0), reward_cell_min_throughput_mbps=17.0,
        reward_cell_reward=1.0, nodes=["fgw", "fap"], plateau_cells=1,
    )


def test_evaluate_shows_a_progress_bar_and_plain_words(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.setattr(evaluate_module, "oracle", _fixed_oracle)
    cfg = _short(tmp_path)
    out = tmp_path / "out"
    args = ["evaluate", cfg, "--no-policy", "--no-flown-oracle", "--episodes", "2"]
    assert main([*args, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "oracle: searching the grid" in captured.err
    assert "2/2" in captured.err and "episodes" in captured.err  # tqdm's count
    assert "100%" in captured.err and "<00:00" in captured.err  # its share and time left
    assert "after never" not in captured.out
    assert "90 % of oracle never reached" in captured.out or "reached after" in captured.out
    assert main([*args, "--out", str(out), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_train_resume_says_whether_it_resumes(tmp_path, monkeypatch, capsys) -> None:
    from fgw_service.policy import train as train_module

    calls = []

    def fake_train(scenario, out, **kwargs):
        calls.append(kwargs)
        return {"timesteps": 1, "wall_s": 0.0, "steps_per_s": 1.0}

    monkeypatch.setattr(train_module, "train", fake_train)
    cfg = str(CONFIGS / "asymmetric.yaml")
    out = tmp_path / "run"
    assert main(["train", cfg, "--out", str(out), "--resume", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "--resume" in err and "holds no checkpoint" in err and "from scratch" in err
    assert calls[-1]["resume"] is True
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    for step in (100, 2000, 300):
        (out / "checkpoints" / f"step_{step}.zip").write_bytes(b"")
    assert main(["train", cfg, "--out", str(out), "--resume", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "resuming from" in err and "step_2000.zip" in err and "from scratch" not in err


def test_sweep_names_its_files_shows_progress_and_draws_against_position(
    tmp_path, monkeypatch, capsys
) -> None:
    from fgw_service.policy import sweep as sweep_module

    drawn = []
    real = sweep_module.plot_series

    def spy(path, x, series, xlabel, ylabel, **kw):
        drawn.append((x, xlabel))
        return real(path, x, series, xlabel, ylabel, **kw)

    monkeypatch.setattr(sweep_module, "plot_series", spy)
    out = tmp_path / "sweep"
    assert main(["sweep", str(CONFIGS / "sweep.yaml"), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    for name in ("sweep.csv", "sweep.json", "sweep_throughput.png", "sweep_snr.png"):
        assert str(out / name) in captured.out and (out / name).is_file(), name
    assert "39/39" in captured.err and "positions" in captured.err  # the bar, as train's
    # against the FGW's position on the diagonal (25 .. 975 m), as the paper's Figs. 3-4
    assert len(drawn) == 2
    for x, xlabel in drawn:
        assert x[0] == 25.0 and x[-1] == 975.0 and "position" in xlabel and "time" not in xlabel


def test_evaluate_needs_a_config_or_a_suite_said_in_one_line(tmp_path, capsys) -> None:
    assert main(["evaluate", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err == "fgw-service evaluate: error: give a scenario CONFIG or --suite DIR\n"
    cfg = str(CONFIGS / "asymmetric.yaml")
    assert main(["evaluate", cfg, "--suite", "heldout", "--out", str(tmp_path)]) == 2
    assert "not both" in capsys.readouterr().err


def test_a_suite_evaluation_shows_a_progress_bar(tmp_path, monkeypatch, capsys) -> None:
    from fgw_service.policy import suite as suite_module

    files = []
    for k in range(3):
        files.append(tmp_path / "suite" / f"s{k}.yaml")
        files[-1].parent.mkdir(exist_ok=True)
        files[-1].write_text((CONFIGS / "asymmetric.yaml").read_text(encoding="utf-8"))

    before: list[str] = []

    def fake(paths, out, seeds, progress=None, **_kw):
        before.append(capsys.readouterr().err)  # what shows before the first job finishes
        for k, path in enumerate(paths, start=1):
            progress(path.stem, k, len(paths))
        return {"summary": {}}

    monkeypatch.setattr(suite_module, "evaluate_suite", fake)
    args = ["evaluate", "--suite", str(tmp_path / "suite"), "--out", str(tmp_path / "out")]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "0/3" in before[0] and "scenarios" in before[0]  # the bar is up from the start
    assert "3/3" in err and "100%" in err and "s2" in err
