"""The paper's balance rewards.

Both of the paper's rewards have one shape, ``a + b - w |a - b|`` with ``w = 2``:

* asymmetric and moving-FAP scenarios: ``SNR_FGW + SNR_FAP - 2 |SNR_FGW - SNR_FAP|``, the SNRs
  (dB) measured at the receivers of the Backhaul -> FGW and FGW -> FAP links;
* two FAPs: ``T_FAP1 + T_FAP2 - 2 |T_FAP1 - T_FAP2|``, the throughput (Mbit/s) each FAP receives.

For more than two values this module uses ``sum - w (max - min)``, which is the paper's form
when there are two.

**Balanced nodes**, whose throughput the objective balances and the evaluation reports: with
``traffic.mode: per_link`` the receiver of every link (the FGW, then each FAP), each link being
its own flow; with ``relayed`` every FAP, by its end-to-end flow. ``throughput_balance`` balances
their throughputs; ``snr_balance`` balances the SNR at every link's receiver.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from fgw_service.config import Scenario

__all__ = ["balance_reward", "balanced_nodes", "balanced_throughputs", "reward_values"]


def balance_reward(values: Sequence[float], imbalance_weight: float = 2.0) -> float:
    """``sum(values) - imbalance_weight * (max(values) - min(values))``.

    Raises ValueError naming ``values`` when it is empty or holds a non-finite number, and
    ``imbalance_weight`` when it is negative or not finite.
    """
    if not (math.isfinite(imbalance_weight) and imbalance_weight >= 0):
        raise ValueError(f"imbalance_weight must be finite and >= 0, got {imbalance_weight!r}")
    vals = [float(v) for v in values]
    if not vals:
        raise ValueError("values must hold at least one number")
    if not all(math.isfinite(v) for v in vals):
        raise ValueError(f"values must be finite, got {vals}")
    return sum(vals) - imbalance_weight * (max(vals) - min(vals))


def balanced_nodes(scenario: Scenario) -> list[str]:
    """The nodes whose throughput the objective balances, in order (see the module docstring)."""
    if scenario.traffic.mode == "relayed":
        return [f.name for f in scenario.faps]
    return [link.sink for link in scenario.links]


def balanced_throughputs(
    scenario: Scenario, link_mbps: Sequence[float], fap_mbps: Sequence[float]
) -> dict[str, float]:
    """Each balanced node's throughput, from the links' and the FAP flows' throughputs."""
    values = fap_mbps if scenario.traffic.mode == "relayed" else link_mbps
    return dict(zip(balanced_nodes(scenario), (float(v) for v in values), strict=True))


def reward_values(
    scenario: Scenario,
    receiver_snrs_db: Sequence[float],
    link_mbps: Sequence[float],
    fap_mbps: Sequence[float],
) -> list[float]:
    """The quantities the scenario's reward balances: SNRs (dB) or throughputs (Mbit/s)."""
    if scenario.reward.kind == "snr_balance":
        return [float(v) for v in receiver_snrs_db]
    return list(balanced_throughputs(scenario, link_mbps, fap_mbps).values())
