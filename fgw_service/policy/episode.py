"""One evaluation episode, flown and recorded second by second: shared by the evaluation, the
flown oracle, training's model selection and the benchmarks.

Owns :func:`run_episode` (the env from the evaluation's fixed start, a controller deciding every
interval, every balanced node's throughput per second from the topology), the controllers it is
flown with (:func:`policy_controller`, :func:`baseline_controller`), the headline window
:data:`LAST_S` and the horizons it is read at (:func:`horizons`, :func:`window_throughputs`): one
steady-state episode gives both the paper's figure (the last 20 s before ``episode.length_s``) and
the steady-state figure (the last 20 s before its end).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from fgw_service.config import Scenario
from fgw_service.policy.actions import Action
from fgw_service.policy.baselines import Baseline
from fgw_service.policy.env import PositioningEnv
from fgw_service.policy.flights import flight_record

__all__ = [
    "LAST_S",
    "Controller",
    "baseline_controller",
    "closed_loop_controller",
    "episode_length",
    "horizons",
    "policy_controller",
    "run_episode",
    "window_throughputs",
    "with_length",
]

#: the headline window: mean throughput over the last 20 s of an episode
LAST_S = 20.0

#: decides an action from the observation and the env's ``info``
Controller = Callable[[np.ndarray, dict[str, Any]], int]


def policy_controller(model) -> Controller:
    """A controller that asks a trained SB3 model for its greedy action."""

    def act(obs: np.ndarray, info: dict[str, Any]) -> int:
        action, _ = model.predict(obs, deterministic=True)
        return int(action)

    return act


def closed_loop_controller(decider) -> Controller:
    """A controller around anything with the daemon's closed-loop seam,
    ``decide(time_s, setpoint_m, positions_m, link_throughputs_mbps) -> action`` (``relock``,
    a general policy's pilot): it reads those from the env's ``info``."""

    def act(obs: np.ndarray, info: dict[str, Any]) -> int:
        return int(
            decider.decide(
                float(info.get("time_s", 0.0)),
                info["setpoint_m"],
                info["positions_m"],
                info.get("link_throughputs_mbps"),
            )
        )

    return act


def baseline_controller(baseline: Baseline) -> Controller:
    """A controller that flies a geometric baseline."""

    def act(obs: np.ndarray, info: dict[str, Any]) -> int:
        positions = {k: np.asarray(v) for k, v in info["positions_m"].items()}
        return int(baseline.act(tuple(info["setpoint_m"]), positions))

    return act


def episode_length(length_s: object, name: str | None = None, also: str = "") -> float:
    """``length_s`` as an episode length: a number of seconds, finite and at least
    :data:`LAST_S` (the headline window must fit). Else a ValueError naming ``name`` and the
    value (``also``: the other values the caller accepts, e.g. ``"'steady' or "``)."""
    try:
        value = float(length_s)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(length_s, bool) or not (math.isfinite(value) and value >= LAST_S):
        where = f"{name}: " if name else ""
        raise ValueError(
            f"{where}expected {also}a number of seconds >= {LAST_S:g}, got {length_s!r}"
        )
    return value


def with_length(scenario: Scenario, length_s: float | None) -> Scenario:
    """The scenario with episodes of ``length_s`` (``None`` or its own: unchanged; another
    length is checked by :func:`episode_length`). Only the episode's end moves: the FAPs' plans,
    the decision interval and the paper's horizon for reading the figures (:func:`horizons`) are
    the scenario's."""
    if length_s is None or length_s == scenario.episode.length_s:
        return scenario  # the scenario's own length, however short, stays allowed
    length = episode_length(length_s, "length_s")
    episode = scenario.episode.model_copy(update={"length_s": length})
    return scenario.model_copy(update={"episode": episode})


def horizons(scenario: Scenario, length_s: float) -> dict[str, float]:
    """The horizons an episode of ``length_s`` is read at: ``paper`` (the scenario's
    ``episode.length_s``, the paper's episode) when the episode reaches it, and ``steady`` (the
    episode's end) when it runs longer."""
    paper = float(scenario.episode.length_s)
    out = {}
    if length_s >= paper - 1e-9:
        out["paper"] = paper
    if length_s > paper + 1e-9 or not out:
        out["steady"] = float(length_s)
    return out


def window_throughputs(
    series: Mapping[str, Sequence[float]], end_s: float, decision_s: float
) -> dict[str, float]:
    """Each node's mean throughput over the :data:`LAST_S` before ``end_s``: the decisions
    ``end - LAST_S / decision_s .. end - 1`` of per-decision ``series`` (decision ``k`` ends at
    ``(k + 1) * decision_s``), fewer where the episode is shorter."""
    count = len(next(iter(series.values())))
    end = int(round(end_s / decision_s))
    if not 1 <= end <= count:
        raise ValueError(f"no decision ends at {end_s:g} s in an episode of {count} decisions")
    start = max(0, end - max(1, int(round(LAST_S / decision_s))))
    return {n: float(np.mean(v[start:end])) for n, v in series.items()}


def run_episode(
    scenario: Scenario,
    controller: Controller,
    seed: int,
    record_flight: bool = False,
    length_s: float | None = None,
) -> dict[str, Any]:
    """Fly one evaluation episode (fixed start) and record it second by second.

    ``length_s`` (default: the scenario's ``episode.length_s``) sets where the episode ends;
    ``horizons`` in the record reads the last-20-s figures at each of :func:`horizons`.
    With ``record_flight`` the result also holds ``"flight"``: every node's position and every
    link's distance at each of the World's samples (:func:`~fgw_service.policy.flights.
    flight_record`), what a replay in another simulator needs."""
    paper_scenario = scenario
    scenario = with_length(scenario, length_s)
    env = PositioningEnv(scenario, random_start=False)
    obs, info = env.reset(seed=seed)
    assert env.world is not None
    info = {**info, "positions_m": {k: v.tolist() for k, v in env.world.positions_m().items()}}
    s = scenario
    topo = env.world.topology
    fgw = topo.fgw.name
    times, fgw_path, setpoints, actions, per_node = [], [], [], [], []
    link_tput, snrs, rewards, paths = [], [], [], []
    flown = 0.0
    done = False
    while not done:
        action = controller(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        flown += info["fgw_flown_m"]
        times.append(info["time_s"])
        fgw_path.append(info["positions_m"][fgw][:2])
        setpoints.append(info["setpoint_m"])
        actions.append(Action(int(action)).name)
        per_node.append(topo.balanced_throughputs(info["link_throughputs_mbps"]))
        link_tput.append(info["link_throughputs_mbps"])
        snrs.append(info["receiver_snrs_db"])
        rewards.append(info["paper_reward"])
        if record_flight:
            paths.append(info["path_m"])
    env.close()
    nodes = list(per_node[0])
    series = {n: [round(p[n], 4) for p in per_node] for n in nodes}
    decision_s = s.episode.decision_interval_s
    last_mean = window_throughputs(series, len(times) * decision_s, decision_s)
    final = info["positions_m"]
    fgw_final = np.asarray(final[fgw][:2])
    distances = {
        name: float(np.linalg.norm(fgw_final - np.asarray(p[:2])))
        for name, p in final.items()
        if name != fgw
    }
    read_at = horizons(paper_scenario, scenario.episode.length_s)
    at = {}
    for name, end in read_at.items():
        means = window_throughputs(series, end, decision_s)
        at[name] = {
            "end_s": end,
            "last20s_throughput_mbps": means,
            "last20s_min_throughput_mbps": min(means.values()),
        }
    out = {
        "seed": seed,
        "length_s": scenario.episode.length_s,
        "horizons": at,
        "final_position_m": [float(v) for v in fgw_final],
        "final_distances_m": distances,
        "time_s": times,
        "throughput_mbps": series,
        "last20s_throughput_mbps": last_mean,
        "last20s_min_throughput_mbps": min(last_mean.values()),
        "min_throughput_mbps": [min(p.values()) for p in per_node],
        "distance_flown_m": round(flown, 2),
        "fgw_path_m": [[round(float(v), 2) for v in p] for p in fgw_path],
        "setpoints_m": setpoints,
        "actions": actions,
        "link_throughputs_mbps": link_tput,
        "receiver_snrs_db": snrs,
        "rewards": rewards,
    }
    if record_flight:
        out["flight"] = flight_record(topo, paths)
    return out
