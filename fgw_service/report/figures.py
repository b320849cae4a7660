"""PNG figures like the paper's: trajectories on the venue and quantities over time.

Everything is drawn with matplotlib's non-interactive Agg backend and written atomically (a
temporary file renamed into place), so an interrupted run never leaves half a PNG.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from fgw_service.atomic import atomic_save  # noqa: E402

__all__ = ["NodeMark", "plot_trajectories", "plot_series", "save_figure"]

_ROLE_STYLE = {
    "backhaul": {"marker": "s", "color": "tab:red"},
    "fap": {"marker": "^", "color": "tab:green"},
    "fgw": {"marker": "o", "color": "tab:blue"},
    "oracle": {"marker": "*", "color": "gold"},
    "flown_oracle": {"marker": "P", "color": "tab:orange"},
}


@dataclass(frozen=True)
class NodeMark:
    """A labelled point on the venue map (a node, the oracle's or the flown oracle's cell)."""

    label: str
    xy_m: tuple[float, float]
    role: str = "fap"


def save_figure(fig: plt.Figure, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (PNG) atomically and close it."""
    try:
        return atomic_save(lambda tmp: fig.savefig(tmp, dpi=120, bbox_inches="tight"), path)
    finally:
        plt.close(fig)


def plot_trajectories(
    path: str | Path,
    width_m: float,
    height_m: float,
    tracks: Mapping[str, np.ndarray],
    marks: Sequence[NodeMark] = (),
    title: str = "",
) -> Path:
    """Draw each track (an ``(n, 2)`` or ``(n, 3)`` array of venue metres) over the venue."""
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    ax.add_patch(plt.Rectangle((0, 0), width_m, height_m, fill=False, ls="--", color="0.6"))
    for label, track in tracks.items():
        xy = np.asarray(track, dtype=float)
        if xy.ndim != 2 or xy.shape[0] == 0:
            continue
        (line,) = ax.plot(xy[:, 0], xy[:, 1], lw=1.5, label=label)
        ax.plot(xy[0, 0], xy[0, 1], "o", ms=4, color=line.get_color(), mfc="none")
        ax.plot(xy[-1, 0], xy[-1, 1], "o", ms=6, color=line.get_color())
    for mark in marks:
        style = _ROLE_STYLE.get(mark.role, _ROLE_STYLE["fap"])
        ax.plot(
            *mark.xy_m,
            ls="none",
            ms=11 if mark.role in ("oracle", "flown_oracle") else 9,
            mec="k",
            **style,
        )
        ax.annotate(mark.label, mark.xy_m, textcoords="offset points", xytext=(6, 6), fontsize=8)
    margin = 0.05 * max(width_m, height_m)
    ax.set_xlim(-margin, width_m + margin)
    ax.set_ylim(-margin, height_m + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.grid(alpha=0.3)
    if tracks:
        ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    return save_figure(fig, path)


def plot_series(
    path: str | Path,
    x: Sequence[float] | np.ndarray,
    series: Mapping[str, Sequence[float] | np.ndarray],
    xlabel: str,
    ylabel: str,
    title: str = "",
    hlines: Mapping[str, float] | None = None,
) -> Path:
    """Draw several series against one x axis, with optional labelled horizontal references."""
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    for label, y in series.items():
        ax.plot(
            np.asarray(x, dtype=float)[: len(y)], np.asarray(y, dtype=float), lw=1.4, label=label
        )
    for label, value in (hlines or {}).items():
        ax.axhline(value, ls=":", color="0.3", lw=1.0)
        ax.annotate(
            label,
            (ax.get_xlim()[0], value),
            textcoords="offset points",
            xytext=(4, 3),
            fontsize=8,
            color="0.3",
        )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if series:
        ax.legend(loc="best", fontsize=8)
    ax.set_title(title)
    return save_figure(fig, path)
