"""The paper's balance rewards.

Both of the paper's rewards have one shape, ``a + b - w |a - b|`` with ``w = 2``:

* asymmetric and moving-FAP scenarios: ``SNR_FGW + SNR_FAP - 2 |SNR_FGW - SNR_FAP|``, the SNRs
  (dB) measured at the receivers of the Backhaul -> FGW and FGW -> FAP links;
* two FAPs: ``T_FAP1 + T_FAP2 - 2 |T_FAP1 - T_FAP2|``, the throughput (Mbit/s) each FAP receives.

For more than two values this module uses ``sum - w (max - min)``, which is the paper's form
when there are two.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["balance_reward"]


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
