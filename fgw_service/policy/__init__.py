"""Policies for the FGW positioning task: the gymnasium env, DQN training, baselines, oracle.

Importing this package registers the env as ``fgw/Positioning-v0``::

    import gymnasium
    import fgw_service.policy  # noqa: F401  (registers the env)
    env = gymnasium.make("fgw/Positioning-v0", config="configs/asymmetric.yaml")

The episode length comes from the scenario (``episode.length_s``), so the env truncates itself
and is registered without a ``max_episode_steps`` of its own.
"""

import gymnasium

from fgw_service.policy.env import ENV_ID

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="fgw_service.policy.env:PositioningEnv")

__all__ = ["ENV_ID"]
