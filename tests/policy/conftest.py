"""Scenario fixtures for the policy tests: the shipped configs, shortened where it helps."""

from __future__ import annotations

import pytest
import yaml

from fgw_service.config import Scenario, parse_scenario
from tests.conftest import CONFIGS


def scenario(name: str, dqn: dict | None = None, **episode) -> Scenario:
    """A shipped scenario with some episode (and DQN) settings replaced."""
    data = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text(encoding="utf-8"))
    data.setdefault("episode", {}).update(episode)
    if dqn:
        data.setdefault("training", {}).setdefault("dqn", {}).update(dqn)
    return parse_scenario(data, source=f"{name}.yaml")


@pytest.fixture
def asymmetric_short() -> Scenario:
    return scenario("asymmetric", length_s=20)
