# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 16 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-016
description: 'generated: 2 FAPs (0 moving), relayed traffic, Backhaul 11 dBm, FGW 10.5 dBm'
venue: {width_m: 675.0, height_m: 700.0, altitude_m: 50.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [550.0, 50.0]
- name: fgw
  role: fgw
  position_m: [125.0, 175.0]
- name: fap1
  role: fap
  position_m: [250.0, 275.0]
- name: fap2
  role: fap
  position_m: [600.0, 550.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 11.0}
- {source: fgw, sink: fap1, tx_power_dbm: 10.5}
- {source: fgw, sink: fap2, tx_power_dbm: 10.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
