"""Training, evaluation and their commands, on short runs."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from fgw_service.cli import main
from fgw_service.config import parse_scenario
from fgw_service.policy.env import PositioningEnv
from fgw_service.policy.evaluate import evaluate, seconds_to_fraction
from fgw_service.policy.train import load_policy, train, validate
from tests.conftest import CONFIGS
from tests.policy.conftest import scenario


def _episode_return(s, act, seed: int, start=(850.0, 850.0)) -> float:
    env = PositioningEnv(s, random_start=False)
    obs, _ = env.reset(seed=seed, options={"fgw_start_m": start})
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(act(obs))
        total += r
        done = term or trunc
    return total


def test_short_training_beats_a_random_policy(tmp_path) -> None:
    # a start far from the balanced point, near the FAP: random moves stay poor there
    s = scenario(
        "asymmetric", length_s=30, dqn={"learning_starts": 200, "exploration_fraction": 0.5}
    )
    summary = train(
        s,
        tmp_path,
        timesteps=3000,
        seed=0,
        n_envs=1,
        progress=False,
        command=["fgw-service", "train", "test"],
    )
    assert summary["timesteps"] == 3000
    for name in ("model.zip", "config.yaml", "command.txt", "summary.json"):
        assert (tmp_path / name).is_file(), name
    assert (tmp_path / "command.txt").read_text().strip() == "fgw-service train test"
    assert list((tmp_path / "checkpoints").glob("step_*.zip"))
    model = load_policy(tmp_path / "model.zip")
    rng = np.random.default_rng(0)
    trained = _episode_return(s, lambda o: int(model.predict(o, deterministic=True)[0]), seed=0)
    random = _episode_return(s, lambda o: int(rng.integers(5)), seed=0)
    assert trained > random


def test_training_refuses_to_overwrite_and_resumes(tmp_path) -> None:
    s = scenario("asymmetric", length_s=10)
    train(s, tmp_path, timesteps=300, seed=1, n_envs=1, progress=False, command=["x"])
    with pytest.raises(ValueError, match="already holds a trained model"):
        train(s, tmp_path, timesteps=300, seed=1, n_envs=1, progress=False, command=["x"])
    again = train(
        s, tmp_path, timesteps=600, seed=1, n_envs=1, resume=True, progress=False, command=["x"]
    )
    assert again["resumed_from"] == "step_300.zip" and again["timesteps"] == 600
    edited = scenario("asymmetric", length_s=12)  # an edited recipe is not the one trained
    with pytest.raises(ValueError, match=r"another configuration \(episode\.length_s: 10\.0"):
        train(edited, tmp_path, timesteps=900, seed=1, n_envs=1, resume=True, progress=False,
              command=["x"])


def test_n_step_returns_reach_the_trained_model(tmp_path) -> None:
    s = scenario("asymmetric", length_s=10, dqn={"n_steps": 5, "learning_starts": 100})
    summary = train(s, tmp_path, timesteps=300, seed=0, n_envs=1, progress=False, command=["x"])
    assert summary["dqn"]["n_steps"] == 5
    assert load_policy(tmp_path / "model.zip").n_steps == 5
    with pytest.raises(ValueError, match=r"training\.dqn\.n_steps"):
        scenario("asymmetric", dqn={"n_steps": 0})


def test_validation_keeps_the_best_checkpoint(tmp_path) -> None:
    """With ``training.validation`` model.zip is the checkpoint whose greedy policy flew best on
    the validation seeds, each checkpoint's figure is that checkpoint's own, and --resume keeps
    the validations made before it."""
    data = yaml.safe_load((CONFIGS / "asymmetric.yaml").read_text(encoding="utf-8"))
    data["episode"]["length_s"] = 25
    data["training"].update(checkpoint_every_steps=200, validation={"episodes": 1, "first_seed": 7})
    data["training"]["dqn"].update(learning_starts=100, exploration_fraction=0.5)
    s = parse_scenario(data, source="asymmetric.yaml")
    train(s, tmp_path, timesteps=600, seed=0, n_envs=1, progress=False, command=["x"])
    summary = train(
        s, tmp_path, timesteps=1000, seed=0, n_envs=1, resume=True, progress=False, command=["x"]
    )
    vals = summary["validations"]
    assert [v["step"] for v in vals] == [200, 400, 600, 800, 1000]
    for v in vals[::2]:  # the recorded figure is that checkpoint's, on seed 7
        model = load_policy(tmp_path / "checkpoints" / f"step_{v['step']}.zip")
        again = validate(s, model, s.training.validation)
        assert again["last20s_min_mbps"] == pytest.approx(v["last20s_min_mbps"], abs=1e-3)
    best = max(v["mean_last20s_min_mbps"] for v in vals)
    chosen = next(v for v in vals if v["mean_last20s_min_mbps"] == best)
    assert summary["selected_step"] == chosen["step"]
    selected = tmp_path / "checkpoints" / f"step_{chosen['step']}.zip"
    assert (tmp_path / "model.zip").read_bytes() == selected.read_bytes()
    with pytest.raises(ValueError, match=r"training\.validation\.episodes"):
        data["training"]["validation"] = {"episodes": 0}
        parse_scenario(data, source="asymmetric.yaml")


def test_seconds_to_fraction_uses_a_rolling_mean() -> None:
    times = [1, 2, 3, 4, 5, 6]
    assert seconds_to_fraction([0, 10, 0, 9, 9, 9], times, 9.0) == 6.0
    assert seconds_to_fraction([0, 0, 0], times[:3], 1.0) is None


def test_evaluate_writes_the_documented_metrics(tmp_path) -> None:
    s = scenario("asymmetric", length_s=25)
    metrics = evaluate(s, tmp_path, model=None, episodes=1, seed=0)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["oracle"]["min_throughput_mbps"] == metrics["oracle"]["min_throughput_mbps"]
    run = on_disk["runs"]["equal_snr"][0]
    for key in (
        "final_position_m",
        "final_distances_m",
        "throughput_mbps",
        "last20s_min_throughput_mbps",
        "seconds_to_90pct_oracle",
        "distance_flown_m",
    ):
        assert key in run, key
    assert len(run["throughput_mbps"]["fgw"]) == 25
    assert run["last20s_min_throughput_mbps"] == pytest.approx(
        min(np.mean(v[-20:]) for v in run["throughput_mbps"].values())
    )
    assert run["distance_flown_m"] > 0
    # the flown oracle, beside the fresh one (whose keys stay as they were)
    flown = on_disk["oracle"]["flown"]
    for key in (
        "cell_m",
        "min_throughput_mbps",
        "per_seed_min_throughput_mbps",
        "throughputs_mbps",
        "screened_cells",
        "verified_cells",
        "method",
    ):
        assert key in flown, key
    assert flown["per_seed_min_throughput_mbps"] and set(flown["throughputs_mbps"]) == {
        "fgw",
        "fap",
    }
    assert flown["min_throughput_mbps"] == pytest.approx(
        max(v["min_throughput_mbps"] for v in flown["verified_cells"])
    )
    assert any(v["fresh_oracle_cell"] for v in flown["verified_cells"])
    assert run["last20s_fraction_of_flown_oracle"] == pytest.approx(
        run["last20s_min_throughput_mbps"] / flown["min_throughput_mbps"]
    )
    for png in ("trajectories.png", "throughput_equal_snr.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"


def test_commands_refuse_bad_input_in_one_line(tmp_path, capsys) -> None:
    cfg = str(CONFIGS / "asymmetric.yaml")
    missing = str(tmp_path / "none.zip")
    assert main(["evaluate", cfg, "--policy", missing, "--out", str(tmp_path)]) == 2
    assert "none.zip: no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["train", cfg, "--out", str(tmp_path), "--timesteps", "-5"])
    assert info.value.code == 2 and "--timesteps" in capsys.readouterr().err
    assert main(["sweep", cfg, "--out", str(tmp_path)]) == 2
    assert "no 'sweep' block" in capsys.readouterr().err


def test_ctrl_c_on_a_two_worker_training_saves_and_says_so(tmp_path) -> None:
    """A Ctrl-C reaches the whole process group (the trainer and its env workers): the training
    stops with a checkpoint to resume from and its summary written, exit 130."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fgw_service", "train", str(CONFIGS / "asymmetric.yaml"),
         "--out", str(out), "--timesteps", "100000", "--n-envs", "2", "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 90
        while not list((out / "tb").glob("*/events.*")) and time.monotonic() < deadline:
            time.sleep(0.5)  # learning has started once SB3 opened its TensorBoard log
        time.sleep(2.0)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and 0 < summary["timesteps"] < 100000
    assert (out / "checkpoints" / f"step_{summary['timesteps']}.zip").is_file()
