"""Figures and summaries: trajectories on the venue, throughput over time, radio curves."""

from fgw_service.report.figures import (
    ROLE_COLORS,
    NodeMark,
    node_colors,
    plot_series,
    plot_trajectories,
    track_colors,
)

__all__ = [
    "NodeMark",
    "ROLE_COLORS",
    "node_colors",
    "plot_series",
    "plot_trajectories",
    "track_colors",
]
