"""The shipped policies match the recipes their summaries record (docs/policy.md, "Shipped
policies"): the recorded command names a config of this repository whose training settings,
flags applied, are the ones the model was trained with, and the model fits that scenario's env."""

from __future__ import annotations

import json
import shlex

import pytest

from fgw_service.config import load_scenario
from fgw_service.policy.env import PositioningEnv
from fgw_service.policy.shipped import SHIPPED_SCENARIOS, shipped_policy
from fgw_service.policy.train import load_policy
from tests.conftest import CONFIGS


def _flag(argv: list[str], name: str) -> str | None:
    return argv[argv.index(name) + 1] if name in argv else None


@pytest.mark.parametrize("name", SHIPPED_SCENARIOS)
def test_shipped_policy_matches_its_recorded_command(name: str) -> None:
    path = shipped_policy(name)
    summary = json.loads(path.with_suffix(".summary.json").read_text(encoding="utf-8"))
    argv = shlex.split(summary["command"])
    assert argv[:2] == ["fgw-service", "train"], summary["command"]
    config = CONFIGS.parent / argv[2]
    assert config.is_file() and config.parent == CONFIGS, f"{argv[2]}: not a config in configs/"
    s = load_scenario(config)
    assert s.name == summary["scenario"] == name
    t = s.training
    assert summary["dqn"] == t.dqn.model_dump()
    assert summary["seed"] == int(_flag(argv, "--seed") or t.seed)
    assert summary["n_envs"] == int(_flag(argv, "--n-envs") or t.n_envs)
    assert summary["timesteps"] == int(_flag(argv, "--timesteps") or t.timesteps)
    assert summary.get("validation") == (
        None if t.validation is None else t.validation.model_dump()
    )
    if t.validation is not None:  # the shipped model is the step the validation selected
        best = max(v["mean_last20s_min_mbps"] for v in summary["validations"])
        chosen = next(v for v in summary["validations"] if v["mean_last20s_min_mbps"] == best)
        assert summary["selected_step"] == chosen["step"]
    model = load_policy(path)
    env = PositioningEnv(s, random_start=False)
    assert model.observation_space == env.observation_space
    assert model.action_space == env.action_space
    assert model.n_steps == t.dqn.n_steps
    env.close()
