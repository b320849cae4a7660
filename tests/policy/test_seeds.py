"""``fgw-service train --seeds``: each seed its own job, the best-validating one kept, the same
models and table inline and on a process pool, each seed reproducible from its recorded command
line, failed seeds named."""

from __future__ import annotations

import json
import shlex

import pytest
import yaml

from fgw_service.cli import main
from fgw_service.policy import seeds as seeds_module
from fgw_service.policy.train import load_policy
from tests.conftest import CONFIGS


def _tiny_config(tmp_path) -> str:
    """The asymmetric recipe, shrunk: 20-s episodes, learning after 100 steps, one env."""
    data = yaml.safe_load((CONFIGS / "asymmetric.yaml").read_text(encoding="utf-8"))
    data["episode"]["length_s"] = 20
    data["training"].update(n_envs=1, checkpoint_every_steps=10_000)
    data["training"]["dqn"].update(learning_starts=100, exploration_fraction=0.5)
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return str(path)


def _weights(path) -> dict:
    return {k: v.clone() for k, v in load_policy(path).policy.state_dict().items()}


def _same_weights(a, b) -> bool:
    import torch

    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _stable(table: dict) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in table["seeds"]]


ARGS = ["--seeds", "0,1", "--timesteps", "300", "--quiet"]


@pytest.mark.timeout(240)
def test_seeds_train_as_jobs_keep_the_best_and_record_how(tmp_path, capsys) -> None:
    cfg = _tiny_config(tmp_path)
    inline = tmp_path / "inline"
    assert main(["train", cfg, *ARGS, "--out", str(inline)]) == 0
    out = capsys.readouterr().out
    assert "seed 0: validation" in out and "seed 1: validation" in out and "selected" in out
    a = json.loads((inline / "seeds.json").read_text())
    assert a["backend"] == "inline"
    # the best mean is selected and DIR holds its model, config and summary
    rows = a["seeds"]
    assert [r["seed"] for r in rows] == [0, 1]
    assert a["validation"]["source"] == "default" and a["validation"]["first_seed"] == 1000
    assert all(len(r["last20s_min_mbps"]) == 3 for r in rows)
    best = max(rows, key=lambda r: (r["mean_last20s_min_mbps"], -r["seed"]))
    assert a["selected_seed"] == best["seed"]
    chosen = inline / "seeds" / str(best["seed"])
    assert (inline / "model.zip").read_bytes() == (chosen / "model.zip").read_bytes()
    assert (inline / "config.yaml").read_text() == (chosen / "config.yaml").read_text()
    summary = json.loads((inline / "summary.json").read_text())
    assert summary["seed"] == best["seed"]
    assert summary["seed_selection"]["selected_seed"] == best["seed"]
    table = (inline / "seeds.md").read_text()
    assert "| 0 |" in table and "| 1 |" in table and "Spread over the seeds" in table
    recorded = (inline / "command.txt").read_text().strip()
    assert recorded == shlex.join(["fgw-service", "train", cfg, *ARGS, "--out", str(inline)])
    # a seed's own command line trains the same model again
    line = (inline / "seeds" / "1" / "command.txt").read_text().strip()
    argv = shlex.split(line)
    assert argv[:3] == ["fgw-service", "train", cfg] and "--seed" in argv
    again = tmp_path / "again"
    argv[argv.index("--out") + 1] = str(again)
    assert main([*argv[1:], "--quiet"]) == 0
    assert _same_weights(_weights(again / "model.zip"),
                         _weights(inline / "seeds" / "1" / "model.zip"))
    # DIR is not overwritten without --resume
    assert main(["train", cfg, *ARGS, "--out", str(inline)]) == 2
    assert "already holds a trained model.zip" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_seeds_on_a_process_pool_match_the_inline_ones(tmp_path, capsys) -> None:
    cfg = _tiny_config(tmp_path)
    inline, pooled = tmp_path / "inline", tmp_path / "pooled"
    assert main(["train", cfg, *ARGS, "--out", str(inline)]) == 0
    assert main(["train", cfg, *ARGS, "--workers", "2", "--out", str(pooled)]) == 0
    a = json.loads((inline / "seeds.json").read_text())
    b = json.loads((pooled / "seeds.json").read_text())
    assert a["backend"] == "inline" and b["backend"] == "process"
    assert _stable(a) == _stable(b) and a["selected_seed"] == b["selected_seed"]
    for s in (0, 1):
        assert _same_weights(
            _weights(inline / "seeds" / str(s) / "model.zip"),
            _weights(pooled / "seeds" / str(s) / "model.zip"),
        )


def test_a_failed_seed_is_named_and_the_others_still_select(tmp_path, monkeypatch, capsys):
    validation = {"mean_last20s_min_mbps": 0.0, "last20s_min_mbps": [0.0]}

    def fake(scenario, out_dir, seed, timesteps, n_envs, resume, command):
        if seed == 1:
            raise RuntimeError("the replay buffer did not fit")
        files = {name: f"{name} of seed {seed}".encode() for name in seeds_module.SHIPPED_BACK}
        files["summary.json"] = json.dumps({"seed": seed}).encode()
        mean = 10.0 + seed
        return {"seed": seed, "validation_source": "default", "step": 1, "timesteps": 1,
                "wall_s": 0.0, **validation, "mean_last20s_min_mbps": mean, "files": files}

    monkeypatch.setattr(seeds_module, "train_seed", fake)
    cfg = str(CONFIGS / "asymmetric.yaml")
    out = tmp_path / "run"
    assert main(["train", cfg, "--seeds", "0-2", "--out", str(out), "--quiet"]) == 1
    printed = capsys.readouterr().out
    assert "seed 1: failed: RuntimeError: the replay buffer did not fit" in printed
    table = json.loads((out / "seeds.json").read_text())
    assert table["selected_seed"] == 2 and list(table["failed"]) == ["1"]
    assert (out / "model.zip").read_text() == "model.zip of seed 2"  # shipped back, written
    assert (out / "seeds" / "0" / "command.txt").read_text() == "command.txt of seed 0"
    assert not (out / "seeds" / "1" / "model.zip").exists()
    assert "failed: RuntimeError" in (out / "seeds.md").read_text()


@pytest.mark.parametrize(
    ("extra", "flag"),
    [
        (["--seeds", "0-1", "--seed", "3"], "--seed:"),
        (["--workers", "2"], "--workers:"),
        (["--seeds", "3-1"], "--seeds:"),
        (["--seeds", "0,0"], "--seeds:"),
        (["--seeds", "0-1", "--workers", "2", "--ray"], "--workers:"),
    ],
)
def test_bad_seed_flags_are_one_line_errors_naming_the_flag(tmp_path, capsys, extra, flag):
    cfg = str(CONFIGS / "asymmetric.yaml")
    try:
        code = main(["train", cfg, "--out", str(tmp_path / "x"), *extra])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and flag in err, err


def test_ray_without_ray_installed_names_the_flag(tmp_path, capsys):
    import importlib.util

    if importlib.util.find_spec("ray") is not None:
        pytest.skip("Ray is installed here")
    cfg = str(CONFIGS / "asymmetric.yaml")
    assert main(["train", cfg, "--seeds", "0-1", "--ray", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--ray:" in err and "fgw-service[ray]" in err, err


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_resume_adds_seeds_and_keeps_the_ones_already_trained(tmp_path, capsys) -> None:
    cfg = _tiny_config(tmp_path)
    out = tmp_path / "run"
    base = ["train", cfg, "--timesteps", "300", "--quiet", "--out", str(out)]
    assert main([*base, "--seeds", "0"]) == 0
    first = json.loads((out / "seeds.json").read_text())["seeds"][0]
    weights = _weights(out / "seeds" / "0" / "model.zip")
    assert main([*base, "--seeds", "0-1"]) == 2  # seed 0 is there: --resume or a new DIR
    assert "already holds" in capsys.readouterr().err
    assert main([*base, "--seeds", "0-1", "--resume"]) == 0
    table = json.loads((out / "seeds.json").read_text())
    assert [r["seed"] for r in table["seeds"]] == [0, 1]
    assert table["seeds"][0] == first  # a finished seed is kept as it is, not retrained
    assert _same_weights(weights, _weights(out / "seeds" / "0" / "model.zip"))
    # a seed interrupted before its budget is not finished: --resume trains it on
    summary = json.loads((out / "seeds" / "1" / "summary.json").read_text())
    assert seeds_module._finished(out / "seeds" / "1", 300) is not None
    assert seeds_module._finished(out / "seeds" / "1", 400) is None
    (out / "seeds" / "1" / "summary.json").write_text(json.dumps({**summary, "interrupted": True}))
    assert seeds_module._finished(out / "seeds" / "1", 300) is None
    assert "--resume" in (out / "command.txt").read_text()
    # an edited recipe does not pass its seeds off as this one's: refused before any job
    data = yaml.safe_load(open(cfg, encoding="utf-8"))
    data["training"]["dqn"]["learning_rate"] = 0.002
    with open(cfg, "w", encoding="utf-8") as f:
        yaml.safe_dump(data, f)
    assert main([*base, "--seeds", "0-1", "--resume"]) == 2
    assert "another configuration" in capsys.readouterr().err
