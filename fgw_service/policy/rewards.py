"""The paper's balance rewards.

Both of the paper's rewards have one shape, ``a + b - w |a - b|`` with ``w = 2``:

* asymmetric and moving-FAP scenarios: ``SNR_FGW + SNR_FAP - 2 |SNR_FGW - SNR_FAP|``, the SNRs
  (dB) measured at the receivers of the Backhaul -> FGW and FGW -> FAP links;
* two FAPs: ``T_FAP1 + T_FAP2 - 2 |T_FAP1 - T_FAP2|``, the throughput (Mbit/s) each FAP receives.

For more than two values this module uses ``sum - w (max - min)``, which is the paper's form
when there are two.

Owns the reward's shape (:func:`balance_reward`) and :class:`BalanceReward`, the scenario's reward
over one interval, shared by the env and the daemon. What it balances comes from the topology:
``snr_balance`` balances the SNR at every link's receiver; ``throughput_balance`` balances the
throughput of every balanced node (:attr:`fgw_service.topology.Topology.balanced_nodes`: each
link's receiver with ``traffic.mode: per_link``, each FAP's end-to-end flow with ``relayed``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from fgw_service.config import Scenario
from fgw_service.topology import Topology

__all__ = ["BalanceReward", "balance_reward"]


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


class BalanceReward:
    """The scenario's reward over one interval: ``reward.kind`` over the topology's quantities,
    ``reward.imbalance_weight`` as the weight (the paper's reward, before ``reward.scale``).

    Args:
        scenario: the validated scenario.
        topology: its topology (built from the scenario when not given).
    """

    def __init__(self, scenario: Scenario, topology: Topology | None = None) -> None:
        self.kind = scenario.reward.kind
        self.imbalance_weight = scenario.reward.imbalance_weight
        self.topology = topology if topology is not None else Topology.from_scenario(scenario)

    def values(
        self, receiver_snrs_db: Sequence[float], link_mbps: Sequence[float]
    ) -> list[float]:
        """The quantities balanced: every link receiver's SNR (dB) or every balanced node's
        throughput (Mbit/s), from each link's SNR and throughput over the interval."""
        if self.kind == "snr_balance":
            return [float(v) for v in receiver_snrs_db]
        return self.topology.flow_throughputs_mbps(link_mbps)

    def __call__(self, receiver_snrs_db: Sequence[float], link_mbps: Sequence[float]) -> float:
        """The reward for one interval."""
        values = self.values(receiver_snrs_db, link_mbps)
        return float(balance_reward(values, self.imbalance_weight))
