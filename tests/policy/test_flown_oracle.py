"""The flown oracle: the best cell a straight flight from the start reaches, links' memory
included, beside the fresh-link oracle."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from fgw_service.cli import main
from fgw_service.policy.oracle import (
    fap_paths,
    flown_oracle,
    oracle,
    screen_cell,
    straight_path,
)
from fgw_service.world import SAMPLE_INTERVAL_S
from tests.conftest import CONFIGS
from tests.policy.conftest import scenario


def test_straight_path_accelerates_cruises_and_holds() -> None:
    path = straight_path((500.0, 500.0), (200.0, 100.0), 800, 10.0, 2.5, 40.0)
    assert path.shape == (800, 3) and np.all(path[:, 2] == 40.0)
    speed = np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1) / SAMPLE_INTERVAL_S
    assert speed.max() == pytest.approx(10.0, abs=1e-6)
    assert speed[:5].max() < 2.5  # starts from a hover
    assert path[-1, :2] == pytest.approx((200.0, 100.0))
    # 500 m at 10 m/s plus 4 s of accelerating and braking: there by 54 s, held from then on
    arrived = int(np.argmax(np.all(np.isclose(path[:, :2], (200.0, 100.0)), axis=1)))
    assert arrived * SAMPLE_INTERVAL_S == pytest.approx(53.9, abs=0.2)
    # a short hop never reaches cruise, and staying put stays put
    hop = straight_path((0.0, 0.0), (10.0, 0.0), 100, 10.0, 2.5, 40.0)
    assert hop[-1, 0] == pytest.approx(10.0)
    # peak speed sqrt(a d) = 5 m/s: 0.5 m a sample at most
    assert np.diff(hop[:, 0]).max() <= 0.5 + 1e-9
    assert np.all(straight_path((5.0, 5.0), (5.0, 5.0), 10, 10.0, 2.5, 40.0)[:, :2] == 5.0)
    with pytest.raises(ValueError, match="max_speed_mps"):
        straight_path((0, 0), (1, 1), 10, 0.0, 2.5, 40.0)


def test_screen_follows_the_faps_as_they_fly() -> None:
    s = scenario("moving_fap", length_s=30)
    faps = fap_paths(s)
    assert faps.shape == (300, 1, 3)
    # the FAP hovers at (600, 600) for 20 s, then leaves for (1000, 1000)
    assert faps[150, 0, :2] == pytest.approx((600.0, 600.0), abs=2.0)
    assert faps[-1, 0, 0] > 620.0
    value, per_seed = screen_cell(s, (400.0, 400.0), faps, [0, 1], 20.0)
    assert per_seed.shape == (2,) and value == pytest.approx(per_seed.mean())
    assert value > 5.0
    with pytest.raises(ValueError, match="faps_m"):
        screen_cell(s, (400.0, 400.0), faps[:10], [0], 20.0)


def test_flown_oracle_beats_flying_to_the_fresh_oracle_cell() -> None:
    """The asymmetric scenario's lock-in: flown to, the fresh oracle's cell leaves the
    Backhaul -> FGW link at HT MCS 1 (11.3 Mbit/s) in every run; nearer the Backhaul about half
    the runs unlock 16.3 Mbit/s (which ones is the seed's luck, so four seeds)."""
    s = scenario("asymmetric")
    fresh = oracle(s)
    best = flown_oracle(
        s,
        seeds=[0, 1, 2, 3],
        screen_step_m=100.0,
        screen_seeds=(0,),
        verify=2,
        fresh_cell_m=fresh.cell_m,
    )
    assert best.min_throughput_mbps <= fresh.min_throughput_mbps * 1.05
    assert best.cell_m != fresh.cell_m
    assert math.dist(best.cell_m, (0, 0)) < math.dist(fresh.cell_m, (0, 0))
    to_fresh = [v for v in best.verified_cells if v["fresh_oracle_cell"]]
    assert len(to_fresh) == 1 and to_fresh[0]["cell_m"] == list(fresh.cell_m)
    assert to_fresh[0]["min_throughput_mbps"] < 12.0
    assert best.min_throughput_mbps > to_fresh[0]["min_throughput_mbps"] + 1.0
    assert max(best.per_seed_min_throughput_mbps) > 15.0
    assert best.min_throughput_mbps == pytest.approx(np.mean(best.per_seed_min_throughput_mbps))
    assert best.min_throughput_mbps == pytest.approx(min(best.throughputs_mbps.values()))
    assert best.seeds == [0, 1, 2, 3] and best.screened_cells >= 2


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"seeds": []}, "seeds"),
        ({"seeds": [0], "screen_seeds": ()}, "screen_seeds"),
        ({"seeds": [0], "verify": 0}, "verify"),
        ({"seeds": [0], "screen_step_m": -50.0}, "screen_step_m"),
        ({"seeds": [0], "screen_step_m": 40.0}, "screen_step_m"),
        ({"seeds": [0], "prune_margin": -0.1}, "prune_margin"),
    ],
)
def test_flown_oracle_names_a_bad_argument(kwargs, name) -> None:
    with pytest.raises(ValueError, match=name):
        flown_oracle(scenario("asymmetric"), **kwargs)


def _short_config(tmp_path, length_s: int = 25):
    data = yaml.safe_load((CONFIGS / "asymmetric.yaml").read_text(encoding="utf-8"))
    data["episode"]["length_s"] = length_s
    path = tmp_path / "asymmetric_short.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return str(path)


def test_evaluate_command_can_skip_the_flown_oracle(tmp_path, capsys) -> None:
    out = tmp_path / "eval"
    cfg = _short_config(tmp_path)
    assert (
        main(["evaluate", cfg, "--no-policy", "--no-flown-oracle", "--quiet", "--out", str(out)])
        == 0
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert "flown" not in metrics["oracle"]
    run = metrics["runs"]["equal_snr"][0]
    assert "last20s_fraction_of_flown_oracle" not in run and "last20s_fraction_of_oracle" in run
    assert "flown oracle" not in capsys.readouterr().out


def test_evaluate_command_reports_the_flown_oracle_by_default(tmp_path, capsys, monkeypatch):
    import fgw_service.policy.evaluate as ev
    from fgw_service.policy.oracle import FlownOracleResult

    asked = []

    def fake(scenario, seeds, fresh_cell_m=None, progress=None):
        asked.append((list(seeds), tuple(fresh_cell_m)))
        return FlownOracleResult(
            cell_m=(200.0, 250.0),
            min_throughput_mbps=10.0,
            per_seed_min_throughput_mbps=[10.0],
            throughputs_mbps={"fgw": 12.0, "fap": 10.0},
            seeds=list(seeds),
            screened_cells=1,
            verified_cells=[],
            nodes=["fgw", "fap"],
        )

    monkeypatch.setattr(ev, "find_flown_oracle", fake)
    out = tmp_path / "eval"
    assert (
        main(["evaluate", _short_config(tmp_path), "--no-policy", "--quiet", "--out", str(out)])
        == 0
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert asked == [([0], tuple(metrics["oracle"]["cell_m"]))]
    assert metrics["oracle"]["flown"]["cell_m"] == [200.0, 250.0]
    run = metrics["runs"]["equal_snr"][0]
    assert run["last20s_fraction_of_flown_oracle"] == pytest.approx(
        run["last20s_min_throughput_mbps"] / 10.0
    )
    assert "flown oracle cell [200.0, 250.0]" in capsys.readouterr().out
