"""Random scenarios: the distribution a positioning method must work on, and the held-out suite.

The paper's three scenarios are three points of a much larger space: a user's venue, wherever
their Backhaul stands, one to three FAPs anywhere, their own transmit powers, per-link or
relayed traffic, FAPs that hover or fly a plan. :func:`generate` draws scenarios from that space
with an explicit seed (same seed, same files), and every one it writes is a valid scenario
(``fgw-service check`` accepts it) in which a relay is possible at all.

The distribution (``DISTRIBUTION`` holds the ranges; ``docs/evaluation.md`` explains them):

* **venue**: width and height uniform in [600, 1400] m on the 25 m grid, flight altitude
  uniform in {30, 35, ..., 60} m; the home point is the default one.
* **Backhaul**: uniform on the grid anywhere in the venue (a ground node on a mast, at the
  flight altitude as in the paper).
* **FAPs**: one, two or three, equally likely (the count is drawn first and kept while the
  rest is redrawn for feasibility, so infeasible draws do not skew it). Each one's (final)
  position is uniform on the grid, at least 200 m from the Backhaul and 150 m from every other
  FAP. With probability 0.3 a
  FAP flies a plan: it starts elsewhere in the venue, hovers until a time uniform in [10, 40] s,
  then flies one or two legs at an average 4-8 m/s (inside the 10 m/s ``WPNAV_SPEED`` limit with
  time to accelerate and brake) to its final position, where it hovers to the end.
* **transmit powers**: the Backhaul's and the FGW's, each uniform in [10, 23] dBm in 0.5 dB
  steps (the paper: 16.02 and 20.77 dBm); every link is sent with its source's power. The other
  radio settings are the paper's (``configs/asymmetric.yaml``): Friis at ns-3's 5.15 GHz, Yans
  error model, no preamble-detection cliff, 70 Mbit/s of 1400 B UDP per flow.
* **traffic**: ``per_link`` or ``relayed``, equally likely.
* **FGW start**: uniform on the grid anywhere in the venue.
* **horizons**: the paper-like episode (``episode.length_s``) is 120 s, or 40 s past the last
  FAP arrival when that is later; the steady-state horizon (``episode.steady_state_s``) is the
  scenario's default (300 s, and at least 200 s past the last arrival).
* **feasibility**: a draw is kept only if some grid cell gives every link, with the FAPs at their
  final positions, an SNR of at least ``MIN_RELAY_SNR_DB`` (6 dB: MCS 0 carries its full rate and
  the link is clear of the regime where ns-3's links die, docs/radio.md); otherwise it is drawn
  again. The reward is the evaluation's objective (``throughput_balance``).

Held-out scenarios (:data:`HELDOUT_SUITE`, in the package) were drawn once with
``HELDOUT_SEED``, stratified (six of each FAP count and traffic mode), by ``fgw-service
scenarios generate --count 36 --seed 20261218 --stratified --heldout --prefix heldout --out
fgw_service/suites/heldout``; they are never used to train or tune anything. Training and model
selection draw from other seeds (:func:`training_seed_ok` refuses the held-out one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fgw_service.atomic import atomic_write_text
from fgw_service.config import Scenario, load_scenario, parse_scenario
from fgw_service.topology import Topology
from fgw_service.world import link_snr_db

__all__ = [
    "DISTRIBUTION",
    "HELDOUT_SEED",
    "HELDOUT_SUITE",
    "MIN_RELAY_SNR_DB",
    "draw_scenario",
    "draw_suite",
    "generate",
    "heldout_suite",
    "load_suite",
    "training_seed_ok",
]

#: the held-out suite's seed and size; training and tuning never use this seed
HELDOUT_SEED = 20261218
HELDOUT_COUNT = 36
#: where the held-out suite ships (package data)
HELDOUT_SUITE = "heldout"

#: a draw is feasible when some cell gives every link at least this SNR (dB), FAPs at rest
MIN_RELAY_SNR_DB = 6.0


@dataclass(frozen=True)
class Distribution:
    """The ranges :func:`draw_scenario` draws from (see the module docstring)."""

    grid_m: float = 25.0
    venue_m: tuple[float, float] = (600.0, 1400.0)
    altitude_m: tuple[float, ...] = (30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)
    fap_counts: tuple[int, ...] = (1, 2, 3)
    fap_min_from_backhaul_m: float = 200.0
    fap_min_separation_m: float = 150.0
    moving_fap_probability: float = 0.3
    hover_before_s: tuple[float, float] = (10.0, 40.0)
    leg_speed_mps: tuple[float, float] = (4.0, 8.0)
    legs: tuple[int, ...] = (1, 2)
    tx_power_dbm: tuple[float, float] = (10.0, 23.0)
    tx_power_step_db: float = 0.5
    traffic: tuple[str, ...] = ("per_link", "relayed")
    paper_length_s: float = 120.0
    paper_after_arrival_s: float = 40.0
    max_draws: int = 200


DISTRIBUTION = Distribution()

# The paper's radio settings for every generated link (configs/asymmetric.yaml, docs/radio.md).
_RADIO = {"min_rssi_dbm": None, "error_model": "yans"}


def _grid_point(rng: np.random.Generator, width: float, height: float, step: float) -> list[float]:
    return [
        float(rng.integers(0, int(width // step) + 1) * step),
        float(rng.integers(0, int(height // step) + 1) * step),
    ]


def _power(rng: np.random.Generator, d: Distribution) -> float:
    lo, hi = d.tx_power_dbm
    steps = int(round((hi - lo) / d.tx_power_step_db))
    return lo + d.tx_power_step_db * int(rng.integers(0, steps + 1))


def _waypoints(
    rng: np.random.Generator, final: list[float], width: float, height: float, d: Distribution
) -> tuple[list[float], list[dict[str, Any]]]:
    """A start and a timed plan ending at ``final``: hover, then one or two legs."""
    legs = int(rng.choice(d.legs))
    points = [_grid_point(rng, width, height, d.grid_m) for _ in range(legs)] + [final]
    t = float(np.round(rng.uniform(*d.hover_before_s)))
    plan = [{"t_s": t, "position_m": points[0]}]
    for a, b in zip(points, points[1:], strict=False):
        speed = float(rng.uniform(*d.leg_speed_mps))
        t += max(10.0, math.ceil(math.dist(a, b) / speed))
        plan.append({"t_s": t, "position_m": b})
    return points[0], plan


def _feasible(scenario: Scenario) -> bool:
    """Some grid cell gives every link at least MIN_RELAY_SNR_DB with the FAPs at rest."""
    s = scenario
    step = s.episode.step_m
    xs = np.arange(0.0, s.venue.width_m + 1e-9, step)
    ys = np.arange(0.0, s.venue.height_m + 1e-9, step)
    cells = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    worst = np.full(len(cells), np.inf)
    topo = Topology.from_scenario(s)
    for link, d in zip(topo.links, topo.cell_distances_m(cells), strict=True):
        worst = np.minimum(worst, link_snr_db(link.settings, np.maximum(d, 1.0)))
    return bool(worst.max() >= MIN_RELAY_SNR_DB)


def draw_scenario(
    rng: np.random.Generator,
    name: str,
    distribution: Distribution = DISTRIBUTION,
    fap_count: int | None = None,
    traffic: str | None = None,
) -> dict[str, Any]:
    """One feasible scenario drawn from ``distribution``, as the mapping its YAML holds;
    ``fap_count`` and ``traffic`` fix those two instead of drawing them (a stratified suite).

    Raises ``RuntimeError`` if ``distribution.max_draws`` draws in a row are infeasible (a
    distribution too wide for any relay to work)."""
    d = distribution
    # drawn once, before the loop: infeasible draws must not skew them
    count = int(rng.choice(d.fap_counts)) if fap_count is None else int(fap_count)
    mode = str(rng.choice(d.traffic)) if traffic is None else str(traffic)
    for _ in range(d.max_draws):
        width = float(rng.integers(d.venue_m[0] // d.grid_m, d.venue_m[1] // d.grid_m + 1))
        height = float(rng.integers(d.venue_m[0] // d.grid_m, d.venue_m[1] // d.grid_m + 1))
        width, height = width * d.grid_m, height * d.grid_m
        altitude = float(rng.choice(d.altitude_m))
        backhaul = _grid_point(rng, width, height, d.grid_m)
        finals: list[list[float]] = []
        tries = 0
        while len(finals) < count and tries < 100:
            tries += 1
            p = _grid_point(rng, width, height, d.grid_m)
            if math.dist(p, backhaul) < d.fap_min_from_backhaul_m:
                continue
            if any(math.dist(p, q) < d.fap_min_separation_m for q in finals):
                continue
            finals.append(p)
        if len(finals) < count:
            continue
        p_backhaul, p_fgw = _power(rng, d), _power(rng, d)
        fgw_start = _grid_point(rng, width, height, d.grid_m)
        nodes: list[dict[str, Any]] = [
            {"name": "backhaul", "role": "backhaul", "position_m": backhaul},
            {"name": "fgw", "role": "fgw", "position_m": fgw_start},
        ]
        last_arrival = 0.0
        for k, final in enumerate(finals, start=1):
            node: dict[str, Any] = {"name": f"fap{k}", "role": "fap", "position_m": final}
            if rng.random() < d.moving_fap_probability:
                start, plan = _waypoints(rng, final, width, height, d)
                node = {**node, "position_m": start, "waypoints": plan}
                last_arrival = max(last_arrival, plan[-1]["t_s"])
            nodes.append(node)
        links = [{"source": "backhaul", "sink": "fgw", "tx_power_dbm": p_backhaul}]
        links += [{"source": "fgw", "sink": f"fap{k}", "tx_power_dbm": p_fgw} for k in
                  range(1, count + 1)]
        moving = sum(1 for n in nodes if n.get("waypoints"))
        length = max(d.paper_length_s, last_arrival + d.paper_after_arrival_s)
        data = {
            "name": name,
            "description": (
                f"generated: {count} FAP{'s' if count > 1 else ''} ({moving} moving), "
                f"{mode} traffic, Backhaul {p_backhaul:g} dBm, FGW {p_fgw:g} dBm"
            ),
            "venue": {"width_m": width, "height_m": height, "altitude_m": altitude},
            "nodes": nodes,
            "radio": dict(_RADIO),
            "links": links,
            "traffic": {"mode": mode},
            "episode": {"decision_interval_s": 1.0, "step_m": d.grid_m, "length_s": length},
            "reward": {"kind": "throughput_balance", "imbalance_weight": 2.0, "scale": 0.1},
        }
        if _feasible(parse_scenario(data, source=name)):
            return data
    raise RuntimeError(
        f"no feasible scenario in {d.max_draws} draws: the distribution puts the nodes too far "
        "apart for any relay"
    )


def training_seed_ok(seed: int) -> bool:
    """False for the held-out suite's seed: nothing may be trained or tuned on it."""
    return int(seed) != HELDOUT_SEED


def _yaml_text(data: dict[str, Any], seed: int, index: int) -> str:
    head = (
        f"# Drawn by fgw-service scenarios generate --seed {seed} (scenario {index} of the "
        "draw);\n# the distribution: fgw_service/policy/scenarios.py.\n"
    )
    return head + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def draw_suite(
    count: int, seed: int, prefix: str = "gen", stratified: bool = False
) -> list[dict[str, Any]]:
    """Draw ``count`` scenarios with ``seed``, named ``<prefix>-<seed>-<k>``, as the mappings
    their YAML holds (what :func:`generate` writes). ``stratified``: instead of drawing the FAP
    count and the traffic mode, cycle through every combination (1, 2, 3 FAPs times per-link,
    relayed), so a suite of 6 k scenarios holds k of each; everything else is drawn as usual."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count must be an integer >= 1, got {count!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        strata = {}
        if stratified:
            d = DISTRIBUTION
            strata = {
                "fap_count": d.fap_counts[k % len(d.fap_counts)],
                "traffic": d.traffic[(k // len(d.fap_counts)) % len(d.traffic)],
            }
        out.append(draw_scenario(rng, f"{prefix}-{seed}-{k:03d}", **strata))
    return out


def generate(
    count: int, seed: int, out_dir: str | Path, prefix: str = "gen", stratified: bool = False
) -> list[Path]:
    """Draw ``count`` scenarios with ``seed`` (:func:`draw_suite`) and write
    ``DIR/<prefix>-<seed>-<k>.yaml``; returns the paths. The same seed gives the same files;
    each is checked by loading it back. The held-out suite is drawn ``stratified``."""
    out = Path(out_dir)
    paths = []
    for k, data in enumerate(draw_suite(count, seed, prefix, stratified)):
        path = out / f"{data['name']}.yaml"
        atomic_write_text(path, _yaml_text(data, seed, k))
        load_scenario(path)  # what `check` does: a file that does not load is never left behind
        paths.append(path)
    return paths


def load_suite(directory: str | Path) -> list[tuple[Path, Scenario]]:
    """Every scenario file (``*.yaml``) of a suite directory, sorted by name, loaded."""
    root = Path(directory)
    if not root.is_dir():
        raise ValueError(f"suite {root}: not a directory")
    files = sorted(root.glob("*.yaml"))
    if not files:
        raise ValueError(f"suite {root}: holds no scenario files (*.yaml)")
    return [(path, load_scenario(path)) for path in files]


def heldout_suite() -> Path:
    """The directory of the held-out suite shipped in the package."""
    return Path(str(resources.files("fgw_service") / "suites" / HELDOUT_SUITE))
