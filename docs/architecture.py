"""Draws docs/figures/architecture.png: the rooms of fgw-service and the one path data takes.

Owns this one figure of docs/architecture.md and nothing else; run it again after a room moves:

    .venv/bin/python docs/architecture.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

OUT = Path(__file__).resolve().parent / "figures" / "architecture.png"

#: name -> (x, y, width, height, title, room, colour); the canvas is 16 x 9 units
BOXES = {
    "yaml": (0.3, 7.2, 2.2, 1.2, "scenario YAML", "configs/", "#eeeeee"),
    "config": (3.1, 7.2, 2.4, 1.2, "config", "config.py: typed, validated", "#dde8f5"),
    "topology": (
        6.1, 7.2, 3.4, 1.2, "topology", "topology.py: nodes, link ends,\nflows, balanced nodes",
        "#dde8f5",
    ),
    "world": (10.1, 6.5, 5.6, 2.2, "world", "world.py: one step", "#d8efd8"),
    "observation": (10.4, 3.9, 2.6, 1.3, "observation", "policy/observation.py", "#fbe9d0"),
    "policy": (
        7.0, 3.9, 2.6, 1.3, "policy (DQN)", "policy/: env, train,\nbaselines, oracle", "#fbe9d0"
    ),
    "shim": (3.6, 3.9, 2.6, 1.3, "action shim", "policy/actions.py:\n25 m setpoints", "#fbe9d0"),
    "env": (0.3, 3.9, 2.6, 1.3, "setpoint", "env: training,\nevaluation", "#eeeeee"),
    "daemon": (
        3.6, 0.5, 4.2, 1.5, "daemon", "service/: MAVLink client,\nmetrics, safety, record",
        "#f3dcef",
    ),
    "sitl": (
        10.1, 0.5, 5.6, 1.5, "SITL or a real autopilot",
        "sitl/: ArduCopter-like\nvehicles on the world", "#f3dcef",
    ),
}
INNER = [  # the world's two halves
    (10.3, 6.65, 2.5, 1.25, "flight/", "JSBSim multirotors,\nlock-step fleet"),
    (13.0, 6.65, 2.5, 1.25, "radio/", "Friis, 802.11n,\nMinstrel-HT links"),
]


def _box(ax, x, y, w, h, title, room, colour) -> None:
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.05", fc=colour, ec="#444"))
    ax.text(x + w / 2, y + h - 0.28, title, ha="center", va="top", fontsize=11, weight="bold")
    ax.text(x + w / 2, y + h - 0.62, room, ha="center", va="top", fontsize=8.5, color="#333")


def _arrow(ax, a, b, label="", dashed=False, rad=0.0, offset=(0.0, 0.12)) -> None:
    ax.add_patch(
        FancyArrowPatch(
            a, b, arrowstyle="-|>", mutation_scale=14, lw=1.4, color="#333",
            linestyle="--" if dashed else "-", connectionstyle=f"arc3,rad={rad}",
        )
    )
    if label:
        mx, my = (a[0] + b[0]) / 2 + offset[0], (a[1] + b[1]) / 2 + offset[1]
        ax.text(mx, my, label, ha="center", va="bottom", fontsize=8, style="italic")


def draw(path: Path = OUT) -> Path:
    fig, ax = plt.subplots(figsize=(13, 7.3))
    ax.set_xlim(0, 16)
    ax.set_ylim(0, 9)
    ax.axis("off")
    for name, spec in BOXES.items():
        if name == "world":
            x, y, w, h, title, room, colour = spec
            ax.add_patch(
                FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.05", fc=colour, ec="#444")
            )
            ax.text(x + w / 2, y + h - 0.12, f"{title}: {room}", ha="center", va="top",
                    fontsize=11, weight="bold")
            for ix, iy, iw, ih, ititle, iroom in INNER:
                _box(ax, ix, iy, iw, ih, ititle, iroom, "#f4fbf4")
            _arrow(ax, (12.8, 7.25), (13.0, 7.25))
        else:
            _box(ax, *spec)
    _arrow(ax, (2.55, 7.8), (3.05, 7.8))
    _arrow(ax, (5.55, 7.8), (6.05, 7.8))
    _arrow(ax, (9.55, 7.8), (10.05, 7.8))
    _arrow(ax, (12.0, 6.45), (11.7, 5.25), "positions,\nthroughputs", offset=(0.55, -0.2))
    _arrow(ax, (10.35, 4.55), (9.65, 4.55), "vector")
    _arrow(ax, (6.95, 4.55), (6.25, 4.55), "action")
    _arrow(ax, (3.55, 4.55), (2.95, 4.55), "setpoint")
    _arrow(ax, (1.6, 5.25), (10.05, 6.6), "World.set_fgw_target: training and evaluation",
           offset=(-0.6, 0.05))
    _arrow(ax, (4.9, 3.85), (5.3, 2.05), "setpoint", offset=(0.45, -0.1))
    _arrow(ax, (7.85, 1.45), (10.05, 1.45), "SET_POSITION_TARGET_LOCAL_NED", offset=(0.0, 0.05))
    _arrow(ax, (10.05, 0.95), (7.85, 0.95), "telemetry, link metrics", dashed=True,
           offset=(0.0, -0.45))
    _arrow(ax, (7.0, 2.05), (10.6, 3.85), "positions, throughputs", dashed=True, rad=0.15,
           offset=(0.3, -0.2))
    _arrow(ax, (12.9, 2.05), (12.9, 6.45), "flown by\nthe world", dashed=True, offset=(0.8, 0.3))
    ax.text(0.3, 2.4, "solid: the decision path\ndashed: what flows back\nMAVLink between the\n"
            "daemon and the vehicles only", fontsize=8.5, va="top", color="#333")
    fig.suptitle("fgw-service: the rooms and the one path data takes", fontsize=13)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == "__main__":
    print(draw())
