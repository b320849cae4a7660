"""The FGW positioning task as a gymnasium environment, on JSBSim flight and Minstrel-HT links.

Owns the MDP's bookkeeping (spaces, starts, steps, truncation, ``info``); the simulation is the
world's, the observation the builder's, the reward
:class:`~fgw_service.policy.rewards.BalanceReward`'s, and which node is where the topology's.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from fgw_service.config import Scenario, load_scenario
from fgw_service.policy.actions import Action, ActionShim
from fgw_service.policy.observation import HIGH, LOW, ObservationBuilder
from fgw_service.policy.rewards import BalanceReward
from fgw_service.topology import Topology
from fgw_service.world import World, WorldStep

__all__ = ["PositioningEnv", "ENV_ID"]

ENV_ID = "fgw/Positioning-v0"


class PositioningEnv(gym.Env):
    """Position a Flying Gateway where its relay links are best.

    ## Description
    A Flying Gateway (FGW) relays Wi-Fi traffic between a ground Backhaul and one or more Flying
    Access Points (FAPs). Each decision interval (1 s by default, as the paper) the agent moves
    the FGW's position setpoint one 25 m grid cell or keeps it; a JSBSim multirotor flies there
    with autopilot-like limits while 802.11n links with Minstrel-HT rate adaptation carry
    saturated UDP traffic along the positions actually flown. The scenario (venue, nodes, radio
    settings, FAP waypoints) comes from a YAML file, see ``configs/``.

    ## Action Space
    ``Discrete(5)``: 0 Left (-x), 1 Right (+x), 2 Up (+y), 3 Down (-y), 4 Same. A move that
    would leave the venue, or put the setpoint more than ``episode.max_lead_m`` from the
    vehicle, holds the setpoint (:mod:`fgw_service.policy.actions`).

    ## Observation Space
    ``Box(-1, 2, (n,), float32)``, see :class:`~fgw_service.policy.observation.ObservationBuilder`:
    the FGW's x / width and y / height, its distance to the Backhaul and to each FAP over the
    venue diagonal, and (when ``observation.include_throughput``) each link's throughput over the
    last interval over ``observation.throughput_scale_mbps``, and (when
    ``observation.include_setpoint``, this project's addition) the setpoint's offset from the FGW
    over ``episode.max_lead_m``. ``info["raw"]`` holds the same in metres and Mbit/s.

    ## Rewards
    The paper's balance reward ``a + b - w |a - b|`` (``w = reward.imbalance_weight``, 2):
    ``snr_balance`` over the mean SNR (dB) at every link's receiver, ``throughput_balance`` over
    the throughput (Mbit/s) of every balanced node (each link's receiver with ``per_link``
    traffic, each FAP's end-to-end flow with ``relayed``), during the interval; multiplied by
    ``reward.scale`` (default 1). ``info["paper_reward"]`` is the unscaled value.

    ## Starting State
    The FGW hovers at its configured start (or, with ``episode.random_start``, at a uniformly
    drawn grid cell of the venue); FAPs hover at theirs and follow their waypoints from t = 0.
    Links start fresh: Minstrel-HT knows nothing yet.

    ## Episode End
    No terminal state: the task is continuing. Truncated once ``episode.length_s`` of simulated
    time has passed.

    ## Arguments
    ``config``: a scenario YAML path or a loaded :class:`~fgw_service.config.Scenario`.
    ``random_start``: overrides ``episode.random_start`` (True for training, False to evaluate).
    ``step_info``: False makes :meth:`step` return an empty ``info`` (training: stable-baselines3
    copies every step's ``info`` and reads none of it; the observations, rewards and the
    simulation are the same either way).

    ## Version History
    * v0: the paper's three scenarios on JSBSim flight and Minstrel-HT links.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        config: str | Path | Scenario,
        random_start: bool | None = None,
        step_info: bool = True,
    ) -> None:
        super().__init__()
        self.step_info = bool(step_info)
        if isinstance(config, Scenario):
            self.scenario = config
        elif isinstance(config, str | Path):
            self.scenario = load_scenario(config)
        else:
            raise TypeError(f"config must be a path or a Scenario, got {type(config).__name__}")
        s = self.scenario
        self.random_start = s.episode.random_start if random_start is None else bool(random_start)
        self.shim = ActionShim.for_scenario(s)
        self.builder = ObservationBuilder.for_scenario(s)
        self.topology = Topology.from_scenario(s)
        self.reward = BalanceReward(s, self.topology)
        self.action_space = spaces.Discrete(len(Action))
        self.observation_space = spaces.Box(LOW, HIGH, (self.builder.size,), dtype=np.float32)
        self.max_steps = max(1, math.ceil(s.episode.length_s / s.episode.decision_interval_s))
        self.world: World | None = None
        self._steps = 0
        self._fgw_xy = np.zeros(2)

    # --- gymnasium API ---------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        s = self.scenario
        start = None
        if options and "fgw_start_m" in options:
            start = tuple(float(v) for v in options["fgw_start_m"])[:2]
        elif self.random_start:
            cells_x = int(s.venue.width_m // s.episode.step_m)
            cells_y = int(s.venue.height_m // s.episode.step_m)
            start = (
                float(self.np_random.integers(0, cells_x + 1) * s.episode.step_m),
                float(self.np_random.integers(0, cells_y + 1) * s.episode.step_m),
            )
        world_seed = int(self.np_random.integers(2**31))
        if self.world is None:
            self.world = World(s, seed=world_seed, fgw_start_m=start)
        else:
            self.world.reset(seed=world_seed, fgw_start_m=start)
        self._steps = 0
        fgw_xy = np.array(self.world.fgw.position_m()[:2], dtype=float)
        self._fgw_xy = fgw_xy.copy()
        self.shim.reset(fgw_xy)
        obs, raw = self._observe(self.world.positions_m(), [0.0] * len(self.topology.links))
        return obs, {"raw": raw.as_dict(), "setpoint_m": list(self.shim.setpoint_m)}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.world is None:
            raise RuntimeError("step() before reset(): call env.reset() first")
        if not self.action_space.contains(int(action)):
            raise ValueError(f"action must be in 0..{len(Action) - 1}, got {action!r}")
        s = self.scenario
        move = self.shim.apply(int(action), np.array(self.world.fgw.position_m()[:2]))
        self.world.set_fgw_target(move.setpoint_m)
        result = self.world.advance(s.episode.decision_interval_s)
        self._steps += 1
        obs, raw = self._observe(result.positions_m, result.link_throughputs_mbps)
        paper_reward = self._reward(result)
        reward = paper_reward * s.reward.scale
        truncated = self._steps >= self.max_steps
        if not self.step_info:
            return obs, reward, False, truncated, {}
        fgw_xy = np.vstack([self._fgw_xy[None, :], result.path_m[:, 0, :2]])
        flown_m = float(np.linalg.norm(np.diff(fgw_xy, axis=0), axis=1).sum())
        self._fgw_xy = fgw_xy[-1].copy()
        info = {
            "raw": raw.as_dict(),
            "time_s": result.time_s,
            "action": Action(int(action)).name,
            "setpoint_m": list(move.setpoint_m),
            "move": move.outcome.value,
            "positions_m": {k: v.tolist() for k, v in result.positions_m.items()},
            "link_throughputs_mbps": result.link_throughputs_mbps,
            "receiver_snrs_db": result.receiver_snrs_db,
            "fap_throughputs_mbps": result.fap_throughputs_mbps,
            "fgw_flown_m": flown_m,
            "paper_reward": paper_reward,
            # the flown path sampled for the links, (samples, vehicles, 3): what they saw
            "path_m": result.path_m,
        }
        return obs, reward, False, truncated, info

    # --- helpers ------------------------------------------------------------------------------
    def _observe(self, pos: dict[str, np.ndarray], link_mbps: list[float]):
        """The observation from every node's position and each link's throughput."""
        return self.builder.from_positions(pos, link_mbps, self.shim.setpoint_m)

    def _reward(self, result: WorldStep) -> float:
        return self.reward(result.receiver_snrs_db, result.link_throughputs_mbps)
