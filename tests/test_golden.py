"""Behaviour is unchanged: the paper scenarios' evaluation flights (the shipped policy and the
paper baseline, seeds 0-2) are the recorded ones, bit for bit (tests/golden.py says how and when
to re-record them)."""

from __future__ import annotations

import pytest

from fgw_service.policy.shipped import SHIPPED_SCENARIOS
from tests import golden


def _first_difference(want, got, where: str = "") -> str | None:
    if isinstance(want, dict) and isinstance(got, dict):
        if sorted(want) != sorted(got):
            return f"{where}: keys {sorted(want)} != {sorted(got)}"
        for k in want:
            d = _first_difference(want[k], got[k], f"{where}.{k}")
            if d:
                return d
        return None
    if isinstance(want, list) and isinstance(got, list):
        if len(want) != len(got):
            return f"{where}: length {len(want)} != {len(got)}"
        for i, (a, b) in enumerate(zip(want, got, strict=True)):
            d = _first_difference(a, b, f"{where}[{i}]")
            if d:
                return d
        return None
    return None if want == got else f"{where}: recorded {want!r}, flown {got!r}"


@pytest.mark.parametrize("name", SHIPPED_SCENARIOS)
def test_evaluation_flights_are_the_recorded_ones(name: str) -> None:
    recorded = golden.load(name)
    flown = golden.record(name)
    assert sorted(flown) == sorted(recorded)
    diff = _first_difference(recorded, flown, name)
    assert diff is None, diff
