"""Static throughput curves and step responses of one link (what ``fgw-service radio`` prints).

``curve``: per distance a fresh link, ``warmup_s`` seconds to let the rate manager settle, then
``seconds`` one-second bins; reports the SNR and the mean, min and max per-second throughput
(the ns-3 reference harness measures the same way: warm-up 2 s, then 10 one-second bins).

``step``: one link at ``from_m`` until ``at_s``, then at ``to_m``; throughput per ``bin_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .link import Link, LinkParams


@dataclass(frozen=True)
class CurvePoint:
    """One distance of a static curve."""

    distance_m: float
    snr_db: float
    mean_mbps: float
    min_mbps: float
    max_mbps: float
    top_mcs: int


def distances(from_m: float, to_m: float, step_m: float) -> list[float]:
    """``from_m, from_m + step_m, ... <= to_m`` (validated)."""
    for name, v in (("from_m", from_m), ("to_m", to_m), ("step_m", step_m)):
        if not math.isfinite(v):
            raise ValueError(f"{name}: must be finite, got {v}")
    if from_m < 0:
        raise ValueError(f"from_m: must be >= 0, got {from_m}")
    if step_m <= 0:
        raise ValueError(f"step_m: must be positive, got {step_m}")
    if to_m < from_m:
        raise ValueError(f"to_m: must be >= from_m ({from_m}), got {to_m}")
    n = int(math.floor((to_m - from_m) / step_m + 1e-9)) + 1
    return [from_m + i * step_m for i in range(n)]


def curve(
    params: LinkParams,
    distances_m: list[float],
    seconds: int = 10,
    warmup_s: int = 2,
    rate_manager: str = "minstrel-ht",
    error_model: str = "table",
    seed: int = 1,
    offered_load_mbps: float = 70.0,
    packet_bytes: int = 1400,
    constant_mcs: int = 7,
) -> list[CurvePoint]:
    """Static throughput per distance (fresh link per distance, seeded ``seed + index``)."""
    if isinstance(seconds, bool) or not isinstance(seconds, int) or seconds < 1:
        raise ValueError(f"seconds: must be an integer >= 1, got {seconds}")
    if isinstance(warmup_s, bool) or not isinstance(warmup_s, int) or warmup_s < 0:
        raise ValueError(f"warmup_s: must be an integer >= 0, got {warmup_s}")
    points = []
    for i, dist in enumerate(distances_m):
        link = Link(params, rate_manager=rate_manager, error_model=error_model, seed=seed + i,
                    offered_load_mbps=offered_load_mbps, packet_bytes=packet_bytes,
                    constant_mcs=constant_mcs)
        if warmup_s:
            link.advance(np.full(warmup_s, dist), 1.0)
        per_s = []
        hist = np.zeros(8 * params.spatial_streams, dtype=np.int64)
        for _ in range(seconds):
            rep = link.advance([dist], 1.0)
            per_s.append(rep.throughput_mbps)
            hist += np.asarray(rep.mcs_histogram)
        points.append(CurvePoint(dist, float(link.snr_db(dist)), float(np.mean(per_s)),
                                 float(np.min(per_s)), float(np.max(per_s)),
                                 int(np.argmax(hist)) if hist.sum() else -1))
    return points


def step(
    params: LinkParams,
    from_m: float,
    to_m: float,
    at_s: float,
    seconds: float,
    bin_s: float = 0.1,
    rate_manager: str = "minstrel-ht",
    error_model: str = "table",
    seed: int = 1,
    offered_load_mbps: float = 70.0,
    packet_bytes: int = 1400,
    constant_mcs: int = 7,
) -> list[tuple[float, float]]:
    """Throughput per bin of a link whose distance jumps from ``from_m`` to ``to_m`` at ``at_s``.

    Returns ``(t_start_s, mbps)`` per bin.
    """
    for name, v in (("from_m", from_m), ("to_m", to_m), ("at_s", at_s), ("seconds", seconds),
                    ("bin_s", bin_s)):
        if not math.isfinite(v):
            raise ValueError(f"{name}: must be finite, got {v}")
    if from_m < 0:
        raise ValueError(f"from_m: must be >= 0, got {from_m}")
    if to_m < 0:
        raise ValueError(f"to_m: must be >= 0, got {to_m}")
    if bin_s <= 0:
        raise ValueError(f"bin_s: must be positive, got {bin_s}")
    if seconds <= 0:
        raise ValueError(f"seconds: must be positive, got {seconds}")
    if not 0 <= at_s <= seconds:
        raise ValueError(f"at_s: must be within 0..seconds ({seconds}), got {at_s}")
    link = Link(params, rate_manager=rate_manager, error_model=error_model, seed=seed,
                offered_load_mbps=offered_load_mbps, packet_bytes=packet_bytes,
                    constant_mcs=constant_mcs)
    n_bins = int(round(seconds / bin_s))
    rows = []
    for k in range(n_bins):
        t = k * bin_s
        dist = from_m if t + 1e-9 < at_s else to_m
        rep = link.advance([dist], bin_s)
        rows.append((round(t, 9), rep.throughput_mbps))
    return rows


def time_to_fraction(rows: list[tuple[float, float]], at_s: float, fraction: float = 0.9,
                     settle_s: float = 5.0) -> float:
    """Seconds after ``at_s`` until the throughput first reaches ``fraction`` of the new level.

    The new steady level is the mean over the last ``settle_s`` seconds; the time is that of
    the start of the first bin at or after ``at_s`` whose throughput is at least ``fraction``
    of it. The same rule serves both directions: after an improvement it measures the climb,
    after a degradation the recovery from the losses the old, too fast rate causes (a
    degradation without such a dip gives 0).
    """
    t = np.array([r[0] for r in rows])
    y = np.array([r[1] for r in rows])
    level = float(np.mean(y[t >= t[-1] - settle_s + 1e-9]))
    hit = np.flatnonzero((t >= at_s - 1e-9) & (y >= fraction * level))
    if hit.size == 0:
        return float("inf")
    return float(t[hit[0]] - at_s)
