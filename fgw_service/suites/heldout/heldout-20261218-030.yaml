# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 30 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-030
description: 'generated: 1 FAP (0 moving), per_link traffic, Backhaul 11 dBm, FGW 12.5 dBm'
venue: {width_m: 750.0, height_m: 950.0, altitude_m: 35.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [100.0, 225.0]
- name: fgw
  role: fgw
  position_m: [700.0, 50.0]
- name: fap1
  role: fap
  position_m: [300.0, 275.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 11.0}
- {source: fgw, sink: fap1, tx_power_dbm: 12.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
