# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 29 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-029
description: 'generated: 3 FAPs (0 moving), relayed traffic, Backhaul 13.5 dBm, FGW 12.5 dBm'
venue: {width_m: 800.0, height_m: 850.0, altitude_m: 30.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [300.0, 575.0]
- name: fgw
  role: fgw
  position_m: [600.0, 75.0]
- name: fap1
  role: fap
  position_m: [800.0, 675.0]
- name: fap2
  role: fap
  position_m: [275.0, 850.0]
- name: fap3
  role: fap
  position_m: [550.0, 325.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 13.5}
- {source: fgw, sink: fap1, tx_power_dbm: 12.5}
- {source: fgw, sink: fap2, tx_power_dbm: 12.5}
- {source: fgw, sink: fap3, tx_power_dbm: 12.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
