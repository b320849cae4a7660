"""PNG figures like the paper's: trajectories on the venue and quantities over time.

Everything is drawn with matplotlib's non-interactive Agg backend and written atomically (a
temporary file renamed into place), so an interrupted run never leaves half a PNG.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from fgw_service.atomic import atomic_save  # noqa: E402

__all__ = [
    "NodeMark",
    "ROLE_COLORS",
    "node_colors",
    "plot_trajectories",
    "plot_series",
    "save_figure",
    "track_colors",
]

#: one colour per role and reference, the same in every figure: a node keeps its colour from
#: the map to the throughput panels
ROLE_COLORS = {
    "backhaul": "tab:red",
    "fap": "tab:green",
    "fgw": "tab:blue",
    "oracle": "gold",
    "flown_oracle": "tab:orange",
}
_ROLE_STYLE = {
    "backhaul": {"marker": "s"},
    "fap": {"marker": "^"},
    "fgw": {"marker": "o"},
    "oracle": {"marker": "*"},
    "flown_oracle": {"marker": "P"},
}
#: the FAPs after the first (a second green would not tell them apart)
_MORE_FAP_COLORS = ("tab:olive", "tab:cyan", "darkgreen", "lime")
#: what is no node (the methods flown, a setpoint path): none of the roles' colours
_TRACK_COLORS = ("tab:purple", "tab:brown", "tab:pink", "tab:gray", "black", "indigo")
#: how far a track must move to be drawn as one (a FAP that hovers is its mark alone)
_STILL_M = 1.0


def node_colors(roles: Mapping[str, str]) -> dict[str, str]:
    """A colour per node name from its role (``fgw``, ``fap``, ``backhaul``); the second and
    later FAPs get colours of their own."""
    out, faps = {}, 0
    for name, role in roles.items():
        if role == "fap":
            out[name] = ROLE_COLORS["fap"] if faps == 0 else _MORE_FAP_COLORS[
                (faps - 1) % len(_MORE_FAP_COLORS)
            ]
            faps += 1
        else:
            out[name] = ROLE_COLORS.get(role, "0.3")
    return out


def track_colors(labels: Sequence[str]) -> dict[str, str]:
    """Colours for tracks that are no node (the methods an evaluation flies): never a role's."""
    return {label: _TRACK_COLORS[i % len(_TRACK_COLORS)] for i, label in enumerate(labels)}


@dataclass(frozen=True)
class NodeMark:
    """A labelled point on the venue map (a node, the oracle's or the flown oracle's cell)."""

    label: str
    xy_m: tuple[float, float]
    role: str = "fap"
    #: its colour when not its role's (a second FAP's own, as in its throughput panel)
    color: str | None = None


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
    styles: Mapping[str, Mapping[str, Any]] | None = None,
) -> Path:
    """Draw each track (an ``(n, 2)`` or ``(n, 3)`` array of venue metres; NaN rows break the
    line) over the venue, with a hollow dot where it starts and a filled one where it ends
    (both explained in the legend). ``styles`` gives a track its matplotlib line style (colour,
    ``ls``; ``"ends": False`` leaves out its start and end dots; ``"hide_still": True`` leaves
    the track out when it never moves, where its node's mark says it all); tracks without one
    get colours that are no role's. A track that never moves is one dot (in the legend). Node
    marks are labelled on the map, the oracles' cells in the legend."""
    styles = styles or {}
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    ax.add_patch(plt.Rectangle((0, 0), width_m, height_m, fill=False, ls="--", color="0.6"))
    free = iter(track_colors([k for k in tracks if "color" not in styles.get(k, {})]).values())
    ends = False
    for label, track in tracks.items():
        xy = np.asarray(track, dtype=float)
        if xy.ndim != 2 or xy.shape[0] == 0:
            continue
        xy = xy[:, :2]
        ok = xy[np.isfinite(xy).all(axis=1)]
        style = dict(styles.get(label, {}))
        show_ends = style.pop("ends", True)
        hide_still = style.pop("hide_still", False)
        if "color" not in style:
            style["color"] = next(free)
        if ok.shape[0] == 0:
            continue
        if np.ptp(ok, axis=0).max() < _STILL_M:  # never moved
            if not hide_still:  # (a hovering FAP: its node mark says where it is)
                ax.plot(*ok[-1], "o", ms=12, color=style["color"], alpha=0.8, zorder=2,
                        label=f"{label}: stays at its start")
            continue
        style.setdefault("lw", 1.5)
        (line,) = ax.plot(xy[:, 0], xy[:, 1], label=label, **style)
        if show_ends:
            ends = True
            ax.plot(*ok[0], "o", ms=5, color=line.get_color(), mfc="white", zorder=3)
            ax.plot(*ok[-1], "o", ms=6, color=line.get_color(), zorder=3)
    for mark in marks:
        style = {**_ROLE_STYLE.get(mark.role, _ROLE_STYLE["fap"])}
        color = mark.color or ROLE_COLORS.get(mark.role, ROLE_COLORS["fap"])
        reference = mark.role in ("oracle", "flown_oracle")
        ax.plot(
            *mark.xy_m, ls="none", ms=12 if reference else 9, mec="k", color=color,
            label=f"{mark.label} cell" if reference else None, zorder=4, **style,
        )
        if not reference:  # the label inside the venue, whichever corner the node is in
            right = mark.xy_m[0] > 0.8 * width_m
            top = mark.xy_m[1] > 0.9 * height_m
            ax.annotate(
                mark.label, mark.xy_m, textcoords="offset points",
                xytext=(-8 if right else 8, -12 if top else 6),
                ha="right" if right else "left", fontsize=8,
            )
    if ends:
        ax.plot([], [], "o", ms=5, color="0.3", mfc="white", ls="none", label="start")
        ax.plot([], [], "o", ms=6, color="0.3", ls="none", label="end")
    margin = 0.05 * max(width_m, height_m)
    ax.set_xlim(-margin, width_m + margin)
    ax.set_ylim(-margin, height_m + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8, framealpha=0.9)
    ax.set_title(title)
    return save_figure(fig, path)


_HLINE_STYLES = ({"ls": ":", "color": "0.2"}, {"ls": "-.", "color": "tab:orange"},
                 {"ls": "--", "color": "0.5"})


def plot_series(
    path: str | Path,
    x: Sequence[float] | np.ndarray,
    series: Mapping[str, Sequence[float] | np.ndarray],
    xlabel: str,
    ylabel: str,
    title: str = "",
    hlines: Mapping[str, float] | None = None,
    styles: Mapping[str, Mapping[str, Any]] | None = None,
    ylim: tuple[float, float] | None = None,
    vlines: Mapping[str, float] | None = None,
    span: tuple[float, float, str] | None = None,
) -> Path:
    """Draw several series against one x axis (NaN breaks a line), each in its ``styles``
    entry (matplotlib keywords) if given; ``hlines`` are labelled horizontal references and
    ``vlines`` vertical ones, both in the legend; ``span`` shades ``(x0, x1, label)``;
    ``ylim`` fixes the y range (to compare panels drawn apart)."""
    styles = styles or {}
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    if span is not None:
        ax.axvspan(span[0], span[1], color="0.9", zorder=0, label=span[2])
    xs = np.asarray(x, dtype=float)
    for label, y in series.items():
        style = {"lw": 1.4, **styles.get(label, {})}
        ax.plot(xs[: len(y)], np.asarray(y, dtype=float), label=label, **style)
    for k, (label, value) in enumerate((hlines or {}).items()):
        ax.axhline(value, lw=1.1, label=label, **_HLINE_STYLES[k % len(_HLINE_STYLES)])
    for label, value in (vlines or {}).items():
        ax.axvline(value, ls=":", lw=1.0, color="0.4", label=label)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8, framealpha=0.9)
    ax.set_title(title)
    return save_figure(fig, path)
