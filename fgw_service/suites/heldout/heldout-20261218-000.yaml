# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 0 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-000
description: 'generated: 1 FAP (0 moving), per_link traffic, Backhaul 11 dBm, FGW 14 dBm'
venue: {width_m: 1300.0, height_m: 1200.0, altitude_m: 35.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [275.0, 225.0]
- name: fgw
  role: fgw
  position_m: [350.0, 1100.0]
- name: fap1
  role: fap
  position_m: [1050.0, 275.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 11.0}
- {source: fgw, sink: fap1, tx_power_dbm: 14.0}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
