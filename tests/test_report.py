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


def _captured(monkeypatch):
    """Keep the figures that plot_* would save and close, to look at them."""
    import matplotlib.colors as mcolors

    from fgw_service.report import figures

    kept = []

    def keep(fig, path):
        kept.append(fig)
        return path

    monkeypatch.setattr(figures, "save_figure", keep)
    return kept, mcolors.to_hex


def test_a_map_explains_its_markers_and_keeps_roles_colours_for_nodes(monkeypatch, tmp_path):
    from fgw_service.report import ROLE_COLORS

    kept, hexed = _captured(monkeypatch)
    still = np.array([[1000.0, 1000.0]] * 5)
    plot_trajectories(
        tmp_path / "t.png", 1000, 1000,
        {"policy": np.array([[500, 500], [400, 400.0]]),
         "equal_snr": np.array([[500, 500], [450, 300.0]]), "midpoint": still * 0.5,
         "fap": still},
        [NodeMark("backhaul", (0, 0), "backhaul"), NodeMark("fap", (1000, 1000), "fap"),
         NodeMark("oracle", (300, 400), "oracle"),
         NodeMark("flown oracle", (350, 420), "flown_oracle")],
        styles={"fap": {"hide_still": True}},
    )
    ax = kept[0].axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "start" in labels and "end" in labels  # the dots are explained
    assert not [x for x in labels if x.startswith("fap")]  # a hovering FAP: its mark alone
    assert "midpoint: stays at its start" in labels  # a method that never moves: one dot
    assert "oracle cell" in labels and "flown oracle cell" in labels
    roles = {hexed(c) for c in ROLE_COLORS.values()}
    tracks = {hexed(line.get_color()) for line in ax.lines if line.get_label() in (
        "policy", "equal_snr")}
    assert len(tracks) == 2 and not tracks & roles  # no method shares a node's colour


def test_evaluate_draws_every_methods_panel_on_one_y_scale(monkeypatch, tmp_path) -> None:
    from types import SimpleNamespace

    from fgw_service.config import load_scenario
    from fgw_service.policy import evaluate as ev
    from tests.conftest import CONFIGS

    panels = {}
    monkeypatch.setattr(ev, "plot_trajectories", lambda *a, **k: None)
    monkeypatch.setattr(ev, "plot_series", lambda path, *a, **k: panels.setdefault(path.name, k))

    def run(scale):
        return [{"seed": 0, "time_s": [1.0, 2.0, 3.0], "fgw_path_m": [[500, 500], [490, 490]],
                 "throughput_mbps": {"fgw": [scale, scale, scale], "fap": [1.0, 2.0, 3.0]}}]

    ev._figures(
        load_scenario(CONFIGS / "asymmetric.yaml"), tmp_path,
        SimpleNamespace(cell_m=(300.0, 425.0), min_throughput_mbps=17.0),
        {"policy": run(30.0), "equal_snr": run(11.0)},
        SimpleNamespace(cell_m=(350.0, 400.0), min_throughput_mbps=15.0),
    )
    ylims = {k["ylim"] for k in panels.values()}
    assert len(panels) == 2 and len(ylims) == 1 and ylims.pop()[1] >= 30.0
    for k in panels.values():
        assert k["span"][2].startswith("last 20 s")
        assert {"oracle (min over nodes)", "flown oracle (min over nodes)"} <= set(k["hlines"])
