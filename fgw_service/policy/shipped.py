"""The policies shipped inside the package, one per paper scenario.

How each was made, and how well it does: docs/policy.md, "Shipped policies".
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["SHIPPED_SCENARIOS", "shipped_policy"]

SHIPPED_SCENARIOS = ("asymmetric", "moving_fap", "two_faps")


def shipped_policy(scenario_name: str) -> Path:
    """The shipped model for a scenario; ValueError naming it when none ships."""
    path = Path(str(resources.files("fgw_service") / "policies" / f"{scenario_name}.zip"))
    if not path.is_file():
        raise ValueError(
            f"no shipped policy for scenario {scenario_name!r} (shipped: "
            f"{', '.join(SHIPPED_SCENARIOS)}); pass --policy MODEL from fgw-service train"
        )
    return path
