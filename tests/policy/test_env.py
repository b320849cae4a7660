"""The gymnasium env: checker, registration, determinism, the MDP's pieces."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import fgw_service.policy  # noqa: F401  (registers the env)
from fgw_service.policy.actions import Action
from fgw_service.policy.env import ENV_ID, PositioningEnv
from tests.conftest import CONFIGS
from tests.policy.conftest import scenario


@pytest.mark.parametrize("name", ["asymmetric", "moving_fap", "two_faps"])
def test_env_checker_passes_on_every_paper_scenario(name) -> None:
    env = gymnasium.make(ENV_ID, config=str(CONFIGS / f"{name}.yaml"))
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert env.action_space.n == 5
    env.close()


def test_same_seed_same_trajectory_and_rewards(asymmetric_short) -> None:
    def run(seed: int) -> tuple[list[float], list[list[float]]]:
        env = PositioningEnv(asymmetric_short, random_start=True)
        env.reset(seed=seed)
        rng = np.random.default_rng(5)
        rewards, positions = [], []
        for _ in range(8):
            _, r, _, _, info = env.step(int(rng.integers(5)))
            rewards.append(r)
            positions.append(info["positions_m"]["fgw"])
        return rewards, positions

    assert run(11) == run(11)
    assert run(11) != run(12)


def test_step_flies_the_fgw_and_reports_the_paper_reward(asymmetric_short) -> None:
    env = PositioningEnv(asymmetric_short, random_start=False)
    obs, info = env.reset(seed=0)
    assert info["setpoint_m"] == [500.0, 500.0]
    for _ in range(6):
        obs, reward, terminated, truncated, info = env.step(Action.LEFT)
    x, y, _ = info["positions_m"]["fgw"]
    assert 440.0 < x < 480.0 and abs(y - 500.0) < 1.0  # flown, not teleported: it lags
    snr_fgw, snr_fap = info["receiver_snrs_db"]
    assert reward == pytest.approx(snr_fgw + snr_fap - 2 * abs(snr_fgw - snr_fap))
    assert info["raw"]["distances_m"][0] == pytest.approx(np.hypot(x, y), rel=1e-6)
    assert not terminated and not truncated


def test_episode_truncates_at_its_length(asymmetric_short) -> None:
    env = PositioningEnv(asymmetric_short)
    env.reset(seed=0)
    flags = [env.step(Action.SAME)[3] for _ in range(20)]
    assert flags == [False] * 19 + [True]


def test_two_faps_reward_balances_fap_throughput() -> None:
    env = PositioningEnv(scenario("two_faps", length_s=5), random_start=False)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(Action.RIGHT)
    t1, t2 = info["fap_throughputs_mbps"]
    assert info["paper_reward"] == pytest.approx(t1 + t2 - 2 * abs(t1 - t2))
    assert reward == pytest.approx(env.scenario.reward.scale * info["paper_reward"])
    assert len(info["raw"]["distances_m"]) == 3 and info["raw"]["throughputs_mbps"] is None


def test_bad_arguments_are_named(asymmetric_short) -> None:
    with pytest.raises(TypeError, match="config"):
        PositioningEnv(42)  # type: ignore[arg-type]
    env = PositioningEnv(asymmetric_short)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(9)


def test_reward_scale_scales_what_the_agent_sees_only() -> None:
    plain = PositioningEnv(scenario("asymmetric", length_s=5), random_start=False)
    scaled_s = scenario("asymmetric", length_s=5).model_copy(
        update={"reward": scenario("asymmetric").reward.model_copy(update={"scale": 0.1})}
    )
    scaled = PositioningEnv(scaled_s, random_start=False)
    plain.reset(seed=4)
    scaled.reset(seed=4)
    _, r1, _, _, i1 = plain.step(Action.UP)
    _, r2, _, _, i2 = scaled.step(Action.UP)
    assert r2 == pytest.approx(0.1 * r1) and i2["paper_reward"] == pytest.approx(r1)
