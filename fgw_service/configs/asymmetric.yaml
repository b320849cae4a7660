# The paper's asymmetric-links scenario: the Backhaul transmits at lower power than the FGW, so
# the best FGW position is nearer the Backhaul. Radio powers: see docs/radio.md ("Settings for
# the paper's scenarios"): Backhaul at ns-3's 16.0206 dBm, FGW 4.75 dB above it, 20.77 dBm, so
# that equal SNRs fall at 550 m / 950 m as in the paper.
name: asymmetric
description: Backhaul (0, 0) at low power, FAP (1000, 1000); FGW starts at (500, 500)
venue: {width_m: 1000, height_m: 1000, altitude_m: 40}
nodes:
  - {name: backhaul, role: backhaul, position_m: [0, 0]}
  - {name: fgw, role: fgw, position_m: [500, 500]}
  - {name: fap, role: fap, position_m: [1000, 1000]}
radio:  # the paper's settings, deduced in docs/radio.md: Friis at ns-3's 5.15 GHz, no -82 dBm cliff
  min_rssi_dbm: null
  error_model: yans
links:
  - {source: backhaul, sink: fgw, tx_power_dbm: 16.0206}
  - {source: fgw, sink: fap, tx_power_dbm: 20.77}
episode: {decision_interval_s: 1.0, step_m: 25, length_s: 80, random_start: true}
observation: {include_throughput: true}
reward: {kind: snr_balance, imbalance_weight: 2.0}
training:
  timesteps: 150000
  n_envs: 2
  seed: 0
  checkpoint_every_steps: 25000
  dqn: {learning_rate: 0.001, gamma: 0.9, batch_size: 64, buffer_size: 100000, learning_starts: 1000,
        train_freq: 4, gradient_steps: 1, target_update_interval: 1000, exploration_fraction: 0.2,
        exploration_initial_eps: 1.0, exploration_final_eps: 0.05, net_arch: [64, 32]}
