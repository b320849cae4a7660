# The paper's two-FAP scenario: the Backhaul (0, 500) sends one flow to each FAP through the FGW,
# so the Backhaul -> FGW link carries both flows; the reward balances the FAPs' throughputs.
name: two_faps
description: Backhaul (0,500); FAP1 (1000,1000), FAP2 (1000,0); FGW starts (25,25); relayed flows
venue: {width_m: 1000, height_m: 1000, altitude_m: 40}
nodes:
  - {name: backhaul, role: backhaul, position_m: [0, 500]}
  - {name: fgw, role: fgw, position_m: [25, 25]}
  - {name: fap1, role: fap, position_m: [1000, 1000]}
  - {name: fap2, role: fap, position_m: [1000, 0]}
radio:  # the paper's settings, deduced in docs/radio.md: Friis at ns-3's 5.15 GHz, no -82 dBm cliff
  min_rssi_dbm: null
  error_model: yans
links:
  - {source: backhaul, sink: fgw}
  - {source: fgw, sink: fap1}
  - {source: fgw, sink: fap2}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25, length_s: 120, random_start: true}
observation: {include_throughput: false}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
training:
  timesteps: 150000
  n_envs: 2
  seed: 0
  checkpoint_every_steps: 25000
  dqn: {learning_rate: 0.001, gamma: 0.95, batch_size: 64, buffer_size: 100000, learning_starts: 1000,
        train_freq: 4, gradient_steps: 1, target_update_interval: 1000, exploration_fraction: 0.3,
        exploration_initial_eps: 1.0, exploration_final_eps: 0.05, net_arch: [64, 32]}
