"""Figures are written as real PNGs, atomically."""

from __future__ import annotations

import numpy as np

from fgw_service.report import NodeMark, plot_series, plot_trajectories


def test_trajectory_and_series_figures_are_pngs(tmp_path) -> None:
    track = np.array([[500, 500], [525, 500], [550, 475]], dtype=float)
    out = plot_trajectories(
        tmp_path / "traj.png", 1000, 1000, {"policy": track},
        [NodeMark("Backhaul", (0, 0), "backhaul"), NodeMark("oracle", (550, 475), "oracle")],
        title="asymmetric",
    )
    series = plot_series(
        tmp_path / "sub" / "tput.png", [0, 1, 2], {"FGW": [1, 2, 3], "FAP": [3, 2]},
        "time (s)", "Mbit/s", hlines={"oracle": 2.5},
    )
    for path in (out, series):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.rglob(".*")]  # no temporary left behind
