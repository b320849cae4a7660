# The paper's moving-FAP scenario: symmetric links. The FAP hovers at (600, 600) for 20 s, flies
# to (1000, 1000), then to (700, 300), and hovers there to the end, so the last 20 s (and more)
# measure how well the FGW tracks it. Leg speeds: 566 m in 71 s and 762 m in 95 s, 8 m/s on
# average, inside the FAP's 10 m/s limit (ArduPilot WPNAV_SPEED) with time to accelerate.
name: moving_fap
description: symmetric links; the FAP moves (600,600) -> (1000,1000) -> (700,300); FGW starts (400,400)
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
episode: {decision_interval_s: 1.0, step_m: 25, length_s: 230, random_start: true}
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
