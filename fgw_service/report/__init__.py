"""Figures and summaries: trajectories on the venue, throughput over time, radio curves."""

from fgw_service.report.figures import (
    NodeMark,
    plot_series,
    plot_trajectories,
)

__all__ = ["NodeMark", "plot_series", "plot_trajectories"]
