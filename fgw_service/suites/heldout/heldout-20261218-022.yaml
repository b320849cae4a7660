# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 22 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-022
description: 'generated: 2 FAPs (0 moving), relayed traffic, Backhaul 12.5 dBm, FGW 11 dBm'
venue: {width_m: 1225.0, height_m: 1375.0, altitude_m: 40.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [250.0, 825.0]
- name: fgw
  role: fgw
  position_m: [925.0, 1150.0]
- name: fap1
  role: fap
  position_m: [525.0, 900.0]
- name: fap2
  role: fap
  position_m: [700.0, 925.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 12.5}
- {source: fgw, sink: fap1, tx_power_dbm: 11.0}
- {source: fgw, sink: fap2, tx_power_dbm: 11.0}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
