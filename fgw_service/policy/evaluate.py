"""Evaluation: fly the policy and the paper's baselines under the same seeds, against the oracle.

``fgw-service evaluate CONFIG --out DIR`` writes ``DIR/metrics.json`` (schema in
``docs/evaluation.md``) and PNG figures: ``trajectories.png`` (every method's FGW path on the
venue with the nodes, the oracle cell and the flown oracle's cell) and
``throughput_<method>.png`` (each balanced node's throughput per second), as the paper's
Figs. 5-7, and ``flights.json.gz`` (:mod:`fgw_service.policy.flights`: every node's position
and every link's distance at each of the World's samples, for ``fgw-service replay``).

Two references: the (fresh) oracle, every link settled from scratch at the best cell, the upper
bound and the headline; and the flown oracle
(:func:`~fgw_service.policy.oracle.flown_oracle`), the best cell a straight flight from the
start can reach with the links' memory, what any go-to-a-cell positioning can achieve.

Methods: the policy (when given), every paper baseline whose rule applies to the scenario
(:func:`applicable_baselines`) and the closed-loop ``relock`` controller
(:mod:`fgw_service.policy.relock`). Horizons: an episode of ``length_s`` (default the paper's
``episode.length_s``; ``"steady"`` for the scenario's steady-state horizon) is read at the paper's
horizon and, when longer, at its end (``horizons`` in the summary and each run).

Owns the evaluation's protocol (methods, seeds, horizons, the summary and its references) and its
figures; one episode is :mod:`fgw_service.policy.episode`'s (re-exported here: ``run_episode``,
the controllers, ``LAST_S``).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fgw_service.atomic import atomic_write_text
from fgw_service.config import Scenario
from fgw_service.policy.baselines import BASELINES, Baseline
from fgw_service.policy.episode import (
    LAST_S,
    Controller,
    baseline_controller,
    episode_length,
    horizons,
    policy_controller,
    run_episode,
    with_length,
)
from fgw_service.policy.flights import write_flights
from fgw_service.policy.oracle import FlownOracleResult, OracleResult, oracle
from fgw_service.policy.oracle import flown_oracle as find_flown_oracle
from fgw_service.policy.train import check_policy_fits
from fgw_service.progress import Progress, as_progress
from fgw_service.report import NodeMark, node_colors, plot_series, plot_trajectories

__all__ = [
    "LAST_S",
    "METHODS",
    "TO_ORACLE_FRACTION",
    "Controller",
    "applicable_baselines",
    "baseline_controller",
    "evaluate",
    "evaluation_length",
    "method_names",
    "policy_controller",
    "run_episode",
    "scenario_baselines",
]

#: "seconds until 90 % of the oracle's throughput"
TO_ORACLE_FRACTION = 0.9
#: ... measured on a rolling mean of this many decisions, so one lucky second does not count
ROLLING = 3


def scenario_baselines(scenario: Scenario) -> list[str]:
    """The paper's baseline for a scenario: equal SNR (static FAP), midpoint (moving FAP),
    centroid (two or more FAPs)."""
    if len(scenario.faps) > 1:
        return ["centroid"]
    if scenario.faps[0].waypoints:
        return ["midpoint"]
    return ["equal_snr"]


def applicable_baselines(scenario: Scenario) -> list[str]:
    """Every paper baseline whose rule makes sense for the scenario: with one FAP the equal-SNR
    point and the midpoint (which follows a moving FAP at equal distances), with more the
    centroid of the nodes. The best of them is the baseline a positioning method must beat."""
    if len(scenario.faps) > 1:
        return ["centroid"]
    return ["equal_snr", "midpoint"]


#: every method the evaluation knows; ``policy`` needs a model
METHODS = ("policy", *BASELINES, "relock")


def method_names(
    scenario: Scenario, has_policy: bool, methods: Sequence[str] | None = None
) -> list[str]:
    """The methods evaluated on a scenario: ``methods`` (default: the policy when there is one,
    the applicable baselines and ``relock``), each checked to apply."""
    default = (["policy"] if has_policy else []) + applicable_baselines(scenario) + ["relock"]
    if methods is None:
        return default
    out = []
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"method {m!r} is not one of {', '.join(METHODS)}")
        if m == "policy" and not has_policy:
            raise ValueError("method 'policy' needs a policy (--policy MODEL, or a shipped one)")
        if m in BASELINES and m not in applicable_baselines(scenario):
            raise ValueError(
                f"baseline {m!r} does not apply to scenario {scenario.name!r} "
                f"({len(scenario.faps)} FAPs; applicable: "
                f"{', '.join(applicable_baselines(scenario))})"
            )
        if m not in out:
            out.append(m)
    return out


def evaluation_length(scenario: Scenario, length_s: float | str | None) -> float:
    """The episode length to evaluate at: the paper's ``episode.length_s`` (``None``), the
    scenario's steady-state horizon (``"steady"``) or ``length_s`` seconds."""
    if length_s is None:
        return float(scenario.episode.length_s)
    if length_s == "steady":
        return float(scenario.steady_state_s)
    return episode_length(length_s, "length_s", also="'steady' or ")


def seconds_to_fraction(
    min_series: Sequence[float], times: Sequence[float], target_mbps: float
) -> float | None:
    """The first time the rolling mean of the minimum throughput reaches ``target_mbps``."""
    values = np.asarray(min_series, dtype=float)
    for i in range(len(values)):
        lo = max(0, i - ROLLING + 1)
        if values[lo : i + 1].mean() >= target_mbps:
            return float(times[i])
    return None


def evaluate(
    scenario: Scenario,
    out_dir: str | Path,
    model=None,
    policy_path: str | None = None,
    episodes: int = 1,
    seed: int = 0,
    progress: Progress | Callable[[str], None] | None = None,
    flown_oracle: bool = True,
    length_s: float | str | None = None,
    methods: Sequence[str] | None = None,
    figures: bool = True,
) -> dict[str, Any]:
    """Evaluate the policy (if given), the applicable baselines and ``relock`` under seeds
    ``seed .. seed + episodes - 1``; write metrics and figures.

    ``length_s``: see :func:`evaluation_length`. With ``flown_oracle`` (default) the flown
    oracle is found too, under the evaluation's seeds and length (``oracle.flown``, and
    ``last20s_fraction_of_flown_oracle`` per run, read at the episode's end). A ``model``
    trained for other spaces than the scenario's is a ValueError before any search.
    ``progress`` hears the searches as stages and each episode flown
    (:mod:`fgw_service.progress`; a ``say(str)`` callback gets them as lines)."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if model is not None:
        check_policy_fits(model, scenario, name=f"policy {policy_path or ''}".rstrip())
    names = method_names(scenario, model is not None, methods)
    length = evaluation_length(scenario, length_s)
    read_at = horizons(scenario, length)
    flown_scenario = with_length(scenario, length)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    say = as_progress(progress)
    say("oracle: searching the grid")
    best: OracleResult = oracle(scenario, seed=seed)
    target = TO_ORACLE_FRACTION * best.min_throughput_mbps
    seeds = [seed + k for k in range(episodes)]
    flown: FlownOracleResult | None = None
    flown_wall_s = 0.0
    if flown_oracle:
        wall0 = time.monotonic()
        flown = find_flown_oracle(
            flown_scenario, seeds, fresh_cell_m=best.cell_m, progress=say
        )
        flown_wall_s = round(time.monotonic() - wall0, 2)
    controllers = _controllers(scenario, names, model, flown_scenario, say)
    runs: dict[str, list[dict[str, Any]]] = {}
    flights: dict[str, list[dict[str, Any]]] = {}  # what each link saw: flights.json.gz
    say.start(len(names) * episodes, "episodes", label="evaluate")
    for method in names:
        runs[method] = []
        for k in range(episodes):
            run = run_episode(
                scenario, controllers[method](), seed=seed + k, record_flight=True,
                length_s=length,
            )
            flights.setdefault(method, []).append({"seed": seed + k, **run.pop("flight")})
            say.advance(note=f"{method} {k + 1}/{episodes}")
            run["seconds_to_90pct_oracle"] = seconds_to_fraction(
                run["min_throughput_mbps"], run["time_s"], target
            )
            run["last20s_fraction_of_oracle"] = _share(
                run["last20s_min_throughput_mbps"], best.min_throughput_mbps
            )
            for h in run["horizons"].values():
                h["fraction_of_oracle"] = _share(
                    h["last20s_min_throughput_mbps"], best.min_throughput_mbps
                )
            if flown is not None:
                run["last20s_fraction_of_flown_oracle"] = _share(
                    run["last20s_min_throughput_mbps"], flown.min_throughput_mbps
                )
            runs[method].append(run)
    say.close()
    summary = {method: _summary(rs, best) for method, rs in runs.items()}
    metrics = {
        "scenario": scenario.name,
        "episodes": episodes,
        "seeds": seeds,
        "length_s": length,
        "horizons": read_at,
        "methods": names,
        "policy": policy_path,
        "oracle": best.as_dict(),
        "summary": summary,
        "runs": runs,
    }
    if flown is not None:
        metrics["oracle"]["flown"] = {**flown.as_dict(), "wall_s": flown_wall_s}
    write_flights(out, scenario, flights)
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=1) + "\n")
    if figures:
        _figures(scenario, out, best, runs, flown)
    return metrics


def _controllers(
    scenario: Scenario,
    names: Sequence[str],
    model,
    flown_scenario: Scenario,
    say: Callable[[str], None],
) -> dict[str, Callable[[], Controller]]:
    """A factory per method: a fresh controller for each episode (baselines and ``relock``
    carry state)."""
    out: dict[str, Callable[[], Controller]] = {}
    for name in names:
        if name == "policy":
            from fgw_service.policy.general import general_controller, is_general_model

            if is_general_model(model):  # one policy for any scenario: its own observation
                out[name] = lambda: general_controller(flown_scenario, model)
            else:
                out[name] = lambda: policy_controller(model)
        elif name == "relock":
            from fgw_service.policy.relock import SettledPrior, relock_controller

            say("relock: measuring the settled curves (its prior)")
            prior = SettledPrior.measure(scenario)
            out[name] = lambda prior=prior: relock_controller(flown_scenario, prior)
        else:
            out[name] = lambda name=name: baseline_controller(Baseline(name, scenario))
    return out


def _share(value: float, reference: float) -> float:
    return value / reference if reference > 0 else math.nan


def _summary(rs: list[dict[str, Any]], best: OracleResult) -> dict[str, Any]:
    """A method's means over its runs, at the episode's end and at each horizon."""
    at = {}
    for h in rs[0]["horizons"]:
        mins = [r["horizons"][h]["last20s_min_throughput_mbps"] for r in rs]
        at[h] = {
            "end_s": rs[0]["horizons"][h]["end_s"],
            "last20s_min_throughput_mbps": float(np.mean(mins)),
            "fraction_of_oracle": _share(float(np.mean(mins)), best.min_throughput_mbps),
            "worst_fraction_of_oracle": _share(float(np.min(mins)), best.min_throughput_mbps),
        }
    return {
        "last20s_min_throughput_mbps": float(
            np.mean([r["last20s_min_throughput_mbps"] for r in rs])
        ),
        "seconds_to_90pct_oracle": _mean_or_none([r["seconds_to_90pct_oracle"] for r in rs]),
        "distance_flown_m": float(np.mean([r["distance_flown_m"] for r in rs])),
        "horizons": at,
    }


def _mean_or_none(values: list[float | None]) -> float | None:
    got = [v for v in values if v is not None]
    return float(np.mean(got)) if len(got) == len(values) else None


def _figures(
    scenario: Scenario,
    out: Path,
    best: OracleResult,
    runs: dict[str, list[dict]],
    flown: FlownOracleResult | None = None,
) -> None:
    s = scenario
    colors = node_colors({n.name: n.role.value for n in s.nodes})
    marks = [NodeMark(s.backhaul.name, tuple(s.backhaul.position_m[:2]), "backhaul")]
    for fap in s.faps:
        marks.append(
            NodeMark(fap.name, s.final_position3_m(fap)[:2], "fap", color=colors[fap.name])
        )
    marks.append(NodeMark("oracle", best.cell_m, "oracle"))
    hlines = {"oracle (min over nodes)": best.min_throughput_mbps}
    if flown is not None:
        marks.append(NodeMark("flown oracle", flown.cell_m, "flown_oracle"))
        hlines["flown oracle (min over nodes)"] = flown.min_throughput_mbps
    tracks = {method_label(m): np.asarray(rs[0]["fgw_path_m"]) for m, rs in runs.items()}
    styles: dict[str, dict[str, Any]] = {}
    for fap in s.faps:
        if fap.waypoints:
            label = f"{fap.name}'s waypoints"
            tracks[label] = np.asarray(
                [fap.position_m[:2]] + [w.position_m[:2] for w in fap.waypoints]
            )
            styles[label] = {"color": colors[fap.name], "ls": "--", "lw": 1.0, "ends": False}
    plot_trajectories(
        out / "trajectories.png",
        s.venue.width_m,
        s.venue.height_m,
        tracks,
        marks,
        title=f"{s.name}: the FGW's path under each method",
        styles=styles,
    )
    # one y scale for every method's panel, from 0, so that the panels compare at a glance
    top = max(
        [max((max(v) for v in rs[0]["throughput_mbps"].values()), default=0.0)
         for rs in runs.values()] + list(hlines.values())
    )
    for method, rs in runs.items():
        run = rs[0]
        end = float(run["time_s"][-1])
        plot_series(
            out / f"throughput_{method}.png",
            run["time_s"],
            run["throughput_mbps"],
            "time (s)",
            "throughput per balanced node (Mbit/s)",
            title=f"{s.name}: {method_label(method)}, seed {run['seed']}",
            hlines=hlines,
            styles={  # dashes too, so that a node's line under another still shows
                n: {"color": colors.get(n, "0.3"), "ls": _DASHES[i % len(_DASHES)]}
                for i, n in enumerate(run["throughput_mbps"])
            },
            ylim=(0.0, 1.08 * top if top > 0 else 1.0),
            span=(max(0.0, end - LAST_S), end, f"last {LAST_S:g} s (the headline's window)"),
        )


_DASHES = ("-", "--", "-.", ":")

#: how the figures name the methods (the paper's baselines said to be so)
_METHOD_LABELS = {
    "policy": "policy (DQN)",
    "equal_snr": "equal SNR (paper's baseline)",
    "midpoint": "midpoint (paper's baseline)",
    "centroid": "centroid (paper's baseline)",
    "relock": "relock (closed-loop controller)",
}


def method_label(method: str) -> str:
    """A method's name as a reader of the paper knows it."""
    return _METHOD_LABELS.get(method, method.replace("_", " "))
