"""The scenario generator: valid, feasible files covering the documented distribution, the same
files for the same seed, and a held-out suite that is what its command writes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fgw_service.cli import main
from fgw_service.config import load_scenario
from fgw_service.policy.scenarios import (
    DISTRIBUTION,
    HELDOUT_SEED,
    MIN_RELAY_SNR_DB,
    generate,
    heldout_suite,
    load_suite,
)
from fgw_service.world import link_snr_db


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    out = tmp_path_factory.mktemp("gen")
    return [load_scenario(p) for p in generate(60, 11, out)]


def test_every_scenario_loads_and_a_relay_is_possible(drawn):
    d = DISTRIBUTION
    for s in drawn:
        assert d.venue_m[0] <= s.venue.width_m <= d.venue_m[1]
        assert d.venue_m[0] <= s.venue.height_m <= d.venue_m[1]
        assert s.venue.altitude_m in d.altitude_m
        backhaul = s.backhaul.position_m
        finals = [s.final_position3_m(f)[:2] for f in s.faps]
        assert all(math.dist(p, backhaul) >= d.fap_min_from_backhaul_m for p in finals)
        assert all(
            math.dist(a, b) >= d.fap_min_separation_m
            for i, a in enumerate(finals)
            for b in finals[i + 1 :]
        )
        for link in s.links:
            assert d.tx_power_dbm[0] <= link.tx_power_dbm <= d.tx_power_dbm[1]
        # some cell of the grid gives every link the relay SNR, FAPs at rest
        xs = np.arange(0, s.venue.width_m + 1, 25.0)
        ys = np.arange(0, s.venue.height_m + 1, 25.0)
        cells = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        final = {n.name: np.asarray(s.final_position3_m(n)[:2]) for n in s.nodes}
        # each link's far end from the FGW: the Backhaul or a FAP
        peers = [link.source if link.sink == s.fgw.name else link.sink for link in s.links]
        worst = np.min(
            [
                link_snr_db(link, np.maximum(np.linalg.norm(cells - final[p], axis=1), 1.0))
                for link, p in zip(s.links, peers, strict=True)
            ],
            axis=0,
        )
        assert worst.max() >= MIN_RELAY_SNR_DB
        assert s.steady_state_s >= max(300.0, s.last_arrival_s + 200.0)


def test_the_draw_covers_the_documented_ranges(drawn):
    assert {len(s.faps) for s in drawn} == set(DISTRIBUTION.fap_counts)
    assert {s.traffic.mode for s in drawn} == set(DISTRIBUTION.traffic)
    moving = [f for s in drawn for f in s.faps if f.waypoints]
    static = [f for s in drawn for f in s.faps if not f.waypoints]
    assert moving and static
    share = len(moving) / (len(moving) + len(static))
    assert 0.15 < share < 0.45  # 0.3 documented
    powers = [link.tx_power_dbm for s in drawn for link in s.links]
    assert min(powers) < 12 and max(powers) > 21
    starts = np.array([s.fgw.position_m for s in drawn])
    assert starts.min() < 150 and starts.max() > 900  # FGW starts anywhere
    for f in moving:  # every leg flyable inside WPNAV_SPEED with time to brake
        points = [f.position_m] + [w.position_m for w in f.waypoints]
        times = [0.0] + [w.t_s for w in f.waypoints]
        for a, b, ta, tb in zip(points, points[1:], times, times[1:], strict=False):
            assert math.dist(a, b) / (tb - ta) <= DISTRIBUTION.leg_speed_mps[1] + 1e-9


def test_same_seed_same_files_other_seed_other_files(tmp_path):
    a = [p.read_bytes() for p in generate(4, 5, tmp_path / "a")]
    b = [p.read_bytes() for p in generate(4, 5, tmp_path / "b")]
    c = [p.read_bytes() for p in generate(4, 6, tmp_path / "c")]
    assert a == b
    assert a != c


def test_the_shipped_heldout_suite_is_what_its_command_writes(tmp_path):
    shipped = sorted(heldout_suite().glob("*.yaml"))
    assert len(shipped) >= 30
    again = generate(len(shipped), HELDOUT_SEED, tmp_path, prefix="heldout", stratified=True)
    assert [p.name for p in again] == [p.name for p in shipped]
    assert [p.read_bytes() for p in again] == [p.read_bytes() for p in shipped]
    suite = load_suite(heldout_suite())
    counts = {}
    for _path, s in suite:
        key = (len(s.faps), s.traffic.mode)
        counts[key] = counts.get(key, 0) + 1
    assert len(counts) == 6 and len(set(counts.values())) == 1  # stratified


def test_cli_writes_checked_files_and_guards_the_heldout_seed(tmp_path, capsys):
    assert main(["scenarios", "generate", "--count", "2", "--seed", "3", "--out",
                 str(tmp_path)]) == 0
    written = capsys.readouterr().out.split()
    assert len(written) == 2
    for path in written:
        assert main(["check", path]) == 0
    capsys.readouterr()
    assert main(["scenarios", "generate", "--seed", str(HELDOUT_SEED), "--out",
                 str(tmp_path / "h")]) == 2
    err = capsys.readouterr().err
    assert "held-out" in err and "--heldout" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "h").exists()


def test_bad_arguments_name_the_parameter(tmp_path):
    with pytest.raises(ValueError, match="count"):
        generate(0, 1, tmp_path)
    with pytest.raises(ValueError, match="seed"):
        generate(1, -1, tmp_path)
    with pytest.raises(ValueError, match="not a directory"):
        load_suite(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no scenario files"):
        load_suite(tmp_path / "empty")
