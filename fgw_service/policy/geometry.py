"""Small geometry helpers shared by the shim, the observation builder and the baselines."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["as_xy"]


def as_xy(value: Sequence[float] | np.ndarray, name: str) -> tuple[float, float]:
    """``value`` as a finite (x, y) pair of metres; ValueError naming ``name`` otherwise."""
    try:
        x, y = float(value[0]), float(value[1])
    except (TypeError, IndexError, ValueError):
        raise ValueError(f"{name} must be an (x, y) pair of metres, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} must be finite, got ({x}, {y})")
    return x, y
