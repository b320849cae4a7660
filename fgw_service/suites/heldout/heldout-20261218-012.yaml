# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 12 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-012
description: 'generated: 1 FAP (1 moving), per_link traffic, Backhaul 20.5 dBm, FGW 20.5 dBm'
venue: {width_m: 700.0, height_m: 1225.0, altitude_m: 45.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [100.0, 200.0]
- name: fgw
  role: fgw
  position_m: [425.0, 1050.0]
- name: fap1
  role: fap
  position_m: &id001 [50.0, 700.0]
  waypoints:
  - t_s: 38.0
    position_m: *id001
  - t_s: 97.0
    position_m: [450.0, 900.0]
  - t_s: 175.0
    position_m: [200.0, 550.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 20.5}
- {source: fgw, sink: fap1, tx_power_dbm: 20.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 215.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
