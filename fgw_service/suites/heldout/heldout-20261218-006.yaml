# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 6 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-006
description: 'generated: 1 FAP (0 moving), per_link traffic, Backhaul 12.5 dBm, FGW 18.5 dBm'
venue: {width_m: 1400.0, height_m: 1175.0, altitude_m: 40.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [1075.0, 625.0]
- name: fgw
  role: fgw
  position_m: [150.0, 950.0]
- name: fap1
  role: fap
  position_m: [475.0, 0.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 12.5}
- {source: fgw, sink: fap1, tx_power_dbm: 18.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
