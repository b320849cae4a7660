# The paper's moving-FAP scenario (configs/moving_fap.yaml: the same nodes, waypoints, radio and
# episodes) with the rate-aware training recipe of configs/asymmetric_rate_aware.yaml: reward
# the balance of the links' throughputs with weight 1 (twice the minimum throughput), start
# every episode where evaluation starts, n-step returns; here with a discount of 0.98 (the FAP's
# loop takes minutes), two envs, and model selection on validation seeds (training.validation).
# docs/policy.md ("Rate-aware training"); the shipped moving-FAP policy is trained from this file.
name: moving_fap
description: symmetric links; the FAP moves (600,600) -> (1000,1000) -> (700,300); FGW starts (400,400); rate-aware training
venue: {width_m: 1000, height_m: 1000, altitude_m: 40}
nodes:
  - {name: backhaul, role: backhaul, position_m: [0, 0]}
  - {name: fgw, role: fgw, position_m: [400, 400]}
  - name: fap
    role: fap
    position_m: [600, 600]
    waypoints:
      - {t_s: 20, position_m: [600, 600]}
      - {t_s: 91, position_m: [1000, 1000]}
      - {t_s: 186, position_m: [700, 300]}
radio:  # the paper's settings, deduced in docs/radio.md: Friis at ns-3's 5.15 GHz, no -82 dBm cliff
  min_rssi_dbm: null
  error_model: yans
links:
  - {source: backhaul, sink: fgw}
  - {source: fgw, sink: fap}
episode: {decision_interval_s: 1.0, step_m: 25, length_s: 230, random_start: false}
observation: {include_throughput: true}
reward: {kind: throughput_balance, imbalance_weight: 1.0, scale: 0.05}
training:
  timesteps: 150000
  n_envs: 2
  seed: 0
  checkpoint_every_steps: 25000
  validation: {episodes: 3, first_seed: 1000}
  dqn: {learning_rate: 0.0005, gamma: 0.98, batch_size: 64, buffer_size: 100000, learning_starts: 1000,
        train_freq: 4, gradient_steps: 1, target_update_interval: 1000, exploration_fraction: 0.3,
        exploration_initial_eps: 1.0, exploration_final_eps: 0.05, net_arch: [64, 32], n_steps: 5}
