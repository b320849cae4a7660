"""The paper's balance rewards on hand-made values."""

from __future__ import annotations

import pytest

from fgw_service.policy.rewards import balance_reward


def test_snr_reward_matches_the_paper_equation() -> None:
    snr_fgw, snr_fap = 30.0, 20.0
    assert balance_reward([snr_fgw, snr_fap]) == pytest.approx(30 + 20 - 2 * 10)


def test_balanced_beats_unbalanced_with_the_same_sum() -> None:
    assert balance_reward([25.0, 25.0]) > balance_reward([35.0, 15.0])


def test_throughput_reward_and_weight() -> None:
    assert balance_reward([17.0, 11.0], imbalance_weight=0.0) == 28.0
    assert balance_reward([17.0, 11.0], imbalance_weight=1.0) == 22.0
    assert balance_reward([5.0, 9.0, 7.0]) == pytest.approx(21.0 - 2 * 4.0)


def test_bad_values_are_refused() -> None:
    with pytest.raises(ValueError, match="values"):
        balance_reward([])
    with pytest.raises(ValueError, match="values must be finite"):
        balance_reward([1.0, float("inf")])
    with pytest.raises(ValueError, match="imbalance_weight"):
        balance_reward([1.0, 2.0], imbalance_weight=-1)
