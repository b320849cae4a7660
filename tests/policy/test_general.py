"""The general policy's pieces: the topology-independent observation, its settled-level prior,
the env over drawn scenarios, and flying a general model where a scenario's own policy flies."""

from __future__ import annotations

import json

import numpy as np
import pytest
from gymnasium import spaces

from fgw_service.config import ConfigError, GeneralConfig, load_general_config, parse_scenario
from fgw_service.policy.general import (
    GLOBAL_NAMES,
    HIGH,
    LOW,
    MAX_FAPS,
    PEER_NAMES,
    SIZE,
    GeneralEnv,
    GeneralObservation,
    GeneralPilot,
    SnrPrior,
    as_general,
    is_general_model,
    model_mismatch,
)
from fgw_service.policy.scenarios import HELDOUT_SEED
from fgw_service.topology import Topology
from tests.conftest import CONFIGS

PEERS = len(PEER_NAMES)


def _slot(vector: np.ndarray, slot: int) -> dict[str, float]:
    base = len(GLOBAL_NAMES) + slot * PEERS
    return dict(zip(PEER_NAMES, vector[base:base + PEERS].tolist(), strict=True))


def _scenario(width: float, offset: float, faps: int = 2, relayed: bool = False):
    """A scenario whose nodes sit ``offset`` m from the venue's south-west corner."""
    nodes = [
        {"name": "bh", "role": "backhaul", "position_m": [offset, offset]},
        {"name": "gw", "role": "fgw", "position_m": [offset + 300, offset + 200]},
    ]
    links = [{"source": "bh", "sink": "gw", "tx_power_dbm": 16.0}]
    for k in range(faps):
        nodes.append({"name": f"ap{k}", "role": "fap",
                      "position_m": [offset + 500 + 50 * k, offset + 400 - 100 * k]})
        links.append({"source": "gw", "sink": f"ap{k}", "tx_power_dbm": 20.0})
    return parse_scenario({
        "name": f"w{width:g}-o{offset:g}",
        "venue": {"width_m": width, "height_m": width},
        "nodes": nodes,
        "radio": {"min_rssi_dbm": None, "error_model": "yans"},
        "links": links,
        "traffic": {"mode": "relayed" if relayed else "per_link"},
    })


def _observe(scenario, link_mbps):
    builder = GeneralObservation(scenario)
    pos = {n.name: scenario.position3_m(n) for n in scenario.nodes}
    fgw = pos[scenario.fgw.name]
    return builder.vector(10.0, pos, [fgw[0] + 25.0, fgw[1]], link_mbps)


def test_the_observation_is_the_same_wherever_the_topology_sits() -> None:
    """The same nodes, 300 m further into a larger venue: every peer's entries are the same; only
    the FGW's distances to the venue's edges differ, by what moved."""
    near = _observe(_scenario(1000, 0), [30.0, 20.0, 10.0])
    far = _observe(_scenario(1600, 300), [30.0, 20.0, 10.0])
    assert near.shape == far.shape == (SIZE,) and len(GeneralObservation.names()) == SIZE
    np.testing.assert_allclose(near[len(GLOBAL_NAMES):], far[len(GLOBAL_NAMES):], atol=1e-6)
    assert far[0] == pytest.approx(near[0] + 0.3)  # west edge 300 m further
    assert far[2] == pytest.approx(near[2] + 0.3)  # and the east edge too: 600 m wider venue
    assert near[4] == pytest.approx(0.5)  # the setpoint 25 m ahead, of the shim's 50 m lead


def test_every_peer_has_its_slot_and_absent_faps_read_zero() -> None:
    s = _scenario(1200, 0, faps=2, relayed=True)
    v = _observe(s, [30.0, 20.0, 10.0])
    bh, ap0, ap1, absent = (_slot(v, k) for k in range(1 + MAX_FAPS))
    assert bh["present"] == ap0["present"] == ap1["present"] == 1.0
    assert set(absent.values()) == {0.0}
    assert bh["distance"] == pytest.approx(np.hypot(300, 200) / 1000, abs=1e-6)
    assert bh["dx"] == pytest.approx(-0.3) and ap0["dx"] == pytest.approx(0.2)
    assert v[GLOBAL_NAMES.index("relayed")] == 1.0
    assert v[GLOBAL_NAMES.index("fap_count")] == pytest.approx(2 / 3)
    # relayed: the Backhaul hop's 30 Mbit/s shared by the two flows, at most each FAP hop's
    flows = Topology.from_scenario(s).fap_throughputs_mbps([30.0, 20.0, 10.0])
    assert ap0["flow"] * 70 == pytest.approx(flows[0], abs=1e-4)
    assert ap1["flow"] * 70 == pytest.approx(flows[1], abs=1e-4)
    assert bh["measured"] * 70 == pytest.approx(30.0, abs=1e-4)
    # the prior: a fresh link settles higher at the nearer FAP (its own, stronger SNR)
    assert ap0["snr"] > bh["snr"]
    assert 0 < bh["settled"] <= ap0["settled"] <= 1


def test_more_faps_than_slots_is_refused_by_name() -> None:
    s = _scenario(1600, 0, faps=MAX_FAPS + 1)
    with pytest.raises(ValueError, match=r"w1600-o0.*4 FAPs.*at most 3"):
        GeneralObservation(s)


def test_the_prior_depends_on_the_snr_alone() -> None:
    """Friis: 6.02 dB more power carries the same SNR twice as far, so the settled level there
    is the same; and the level falls with distance."""
    s = _scenario(1200, 0, faps=1)
    prior = SnrPrior(Topology.from_scenario(s))
    d = np.array([100.0, 250.0, 400.0, 600.0])
    backhaul = prior.level(0, d)  # 16 dBm
    assert np.all(np.diff(backhaul) <= 1e-9) and backhaul[0] > 2 * backhaul[-1]
    stronger = _scenario(1200, 0, faps=1).model_dump(mode="json")
    stronger["links"][0]["tx_power_dbm"] = 16.0 + 20 * np.log10(2.0)
    strong = SnrPrior(Topology.from_scenario(parse_scenario(stronger)))
    np.testing.assert_allclose(strong.level(0, 2 * d), backhaul, rtol=1e-6)


def test_the_env_draws_reproducible_scenarios_and_never_the_heldout_seed() -> None:
    env = GeneralEnv(scenario_seed=3, paper_share=0.0, length_s=5.0)
    first = [env.reset(seed=s) for s in (11, 11, 12)]
    assert first[0][1]["scenario"] == first[1][1]["scenario"]
    np.testing.assert_array_equal(first[0][0], first[1][0])
    assert not np.array_equal(first[0][0], first[2][0])
    assert env.observation_space.contains(first[0][0])
    steps = 0
    truncated = False
    while not truncated:
        obs, reward, _, truncated, info = env.step(4)
        steps += 1
        assert env.observation_space.contains(obs) and np.isfinite(reward)
    assert steps == 5 and info["scenario"] == first[2][1]["scenario"]
    with pytest.raises(ValueError, match="held-out"):
        GeneralEnv(scenario_seed=HELDOUT_SEED)


def test_the_paper_share_draws_the_papers_scenarios() -> None:
    env = GeneralEnv(scenario_seed=3, paper_share=1.0, length_s=5.0)
    names = {env.reset(seed=s)[1]["scenario"] for s in range(8)}
    assert names <= {"asymmetric", "moving_fap", "two_faps"} and len(names) >= 2


def test_as_general_scores_the_evaluation_objective_at_steady_state() -> None:
    from fgw_service.config import load_scenario

    asym = load_scenario(CONFIGS / "asymmetric.yaml")
    g = as_general(asym)
    assert g.reward.kind == "throughput_balance"
    assert g.episode.length_s == asym.steady_state_s


class _Model:
    """A stand-in for a trained DQN: its spaces, and an action it records inputs for."""

    def __init__(self, size: int = SIZE, low: float = LOW, high: float = HIGH) -> None:
        self.observation_space = spaces.Box(low, high, (size,), dtype=np.float32)
        self.action_space = spaces.Discrete(5)
        self.seen: list[np.ndarray] = []

    def predict(self, obs, deterministic=True):
        self.seen.append(np.asarray(obs))
        return np.array([1]), None


def test_a_general_model_fits_any_scenario_with_its_slots() -> None:
    from fgw_service.config import load_scenario

    model = _Model()
    assert is_general_model(model)
    assert not is_general_model(_Model(size=9, low=-1.0, high=2.0))
    assert not is_general_model(object())  # no observation space: not a general policy
    for name in ("asymmetric", "moving_fap", "two_faps"):
        assert model_mismatch(model, load_scenario(CONFIGS / f"{name}.yaml")) is None
    why = model_mismatch(model, _scenario(1600, 0, faps=4), name="policy general.zip")
    assert why is not None and "policy general.zip" in why and "4" in why


def test_the_pilot_flies_a_general_model_from_what_the_daemon_measures() -> None:
    s = _scenario(1200, 0, faps=2)
    model = _Model()
    pilot = GeneralPilot(s, model)
    positions = {n.name: np.asarray(s.position3_m(n)) for n in s.nodes}
    assert pilot.decide(0.0, [300.0, 200.0], positions, None) == 1
    assert pilot.decide(1.0, [300.0, 200.0], positions, [40.0, 30.0, 20.0]) == 1
    before, after = model.seen
    assert _slot(before, 0)["measured"] == 0.0  # nothing measured yet
    assert _slot(after, 0)["measured"] * 70 == pytest.approx(40.0, abs=1e-4)
    assert pilot.events == []


def test_the_general_config_names_what_is_wrong(tmp_path, capsys) -> None:
    from fgw_service.cli import main
    from fgw_service.config import GeneralSettings, load_scenario
    from fgw_service.policy.train import train

    assert load_general_config(CONFIGS / "general.yaml").general.paper_share == 0.25
    bad = tmp_path / "g.yaml"
    bad.write_text("general: {scenario_seed: 5, validation_seed: 5}\n")
    with pytest.raises(ConfigError, match=r"g\.yaml.*validation_seed.*must differ"):
        load_general_config(bad)
    bad.write_text(f"general: {{validation_seed: {HELDOUT_SEED}}}\n")
    assert main(["check", str(bad)]) == 2  # refused before any training, by name
    assert "general.validation_seed" in capsys.readouterr().err
    with pytest.raises(ValueError, match="general.scenario_seed.*held-out"):
        train(load_general_config(bad).model_copy(update={"general": GeneralSettings(
            scenario_seed=HELDOUT_SEED)}), tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()
    with pytest.raises(ConfigError, match="general policy's training configuration"):
        load_scenario(CONFIGS / "general.yaml")  # evaluate, sweep, run say what it is
    bad.write_text("general: {paper_shar: 0.5}\n")
    with pytest.raises(ConfigError, match=r"paper_shar"):
        load_general_config(bad)


def test_training_a_general_policy_end_to_end(tmp_path) -> None:
    """A tiny run: the model observes the general vector, validates on drawn scenarios apart
    from the training ones, and flies a paper scenario through evaluate's policy method."""
    from fgw_service.config import load_scenario
    from fgw_service.policy.evaluate import evaluate
    from fgw_service.policy.train import load_policy, train

    config = GeneralConfig.model_validate({
        "general": {"length_s": 20.0, "validation_count": 2, "paper_share": 0.5},
        "training": {
            "timesteps": 120, "n_envs": 1, "checkpoint_every_steps": 1000,
            "validation": {"episodes": 1, "first_seed": 1000},
            "dqn": {"learning_starts": 50, "buffer_size": 1000, "net_arch": [16]},
        },
    })
    summary = train(config, tmp_path / "run", progress=False, command=["test"])
    assert summary["scenario"] == "general" and summary["timesteps"] == 120
    picked = summary["validations"][-1]["last20s_min_mbps"]
    assert sorted(picked) == ["validation-4242-000", "validation-4242-001"]
    model = load_policy(tmp_path / "run" / "model.zip")
    assert is_general_model(model)
    asym = load_scenario(CONFIGS / "asymmetric.yaml")
    metrics = evaluate(asym, tmp_path / "eval", model=model, episodes=1, methods=["policy"],
                       flown_oracle=False, figures=False, length_s=30)
    run = metrics["runs"]["policy"][0]
    assert len(run["actions"]) == 30 and run["last20s_min_throughput_mbps"] >= 0
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["n_envs"] == 1
