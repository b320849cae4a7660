"""Training's faster path (an env without per-step ``info``, :func:`dqn_class`'s short
epsilon-greedy prediction) trains the same weights, bit for bit, as SB3's own DQN on the env's
full ``info``."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3 import DQN
from stable_baselines3.common.vec_env import DummyVecEnv

from fgw_service.policy.train import _make_env, _new_model, dqn_class
from tests.policy.conftest import scenario

DQN_SHORT = {"learning_starts": 100, "train_freq": 2, "target_update_interval": 100,
             "exploration_fraction": 0.5, "n_steps": 3}  # fmt: skip


def _learn(cls, step_info: bool, n_envs: int, steps: int):
    s = scenario("asymmetric_rate_aware", length_s=15, dqn=DQN_SHORT)
    venv = DummyVecEnv([_make_env(s, 7 + i, step_info=step_info) for i in range(n_envs)])
    model = _new_model(cls, venv, s.training.dqn, seed=7, tensorboard_log=None)
    model.learn(total_timesteps=steps)
    venv.close()
    return model


@pytest.mark.parametrize("n_envs", [1, 2])
def test_fast_training_makes_the_same_weights(n_envs: int) -> None:
    steps = 300  # past learning_starts, with greedy and random actions, over several episodes
    old = _learn(DQN, True, n_envs, steps)
    new = _learn(dqn_class(), False, n_envs, steps)
    assert type(new).__name__ != "DQN" and isinstance(new, DQN)
    old_w, new_w = old.policy.state_dict(), new.policy.state_dict()
    assert old_w.keys() == new_w.keys()
    for key in old_w:
        assert old_w[key].equal(new_w[key]), key
    # it did learn: the weights moved from their initial values, and so did the buffer
    assert old._n_updates >= 40
    n = old.replay_buffer.pos
    assert n == new.replay_buffer.pos > 0
    assert np.array_equal(old.replay_buffer.actions[:n], new.replay_buffer.actions[:n])
    assert np.array_equal(old.replay_buffer.rewards[:n], new.replay_buffer.rewards[:n])


def test_fast_prediction_matches_sb3s() -> None:
    model = _learn(dqn_class(), False, 1, 200)
    obs = np.random.default_rng(0).uniform(-1, 2, (64, *model.observation_space.shape))
    obs = obs.astype(np.float32)
    greedy, _ = model.predict(obs, deterministic=True)
    reference, _ = DQN.predict(model, obs, deterministic=True)
    assert greedy.dtype == reference.dtype and np.array_equal(greedy, reference)
    model.exploration_rate = 0.5
    np.random.seed(3)
    model.action_space.seed(3)
    explored, _ = model.predict(obs)
    np.random.seed(3)
    model.action_space.seed(3)
    reference, _ = DQN.predict(model, obs)
    assert np.array_equal(explored, reference)
    single, _ = model.predict(obs[0], deterministic=True)  # SB3's own path
    assert single.shape == () and single == greedy[0]
