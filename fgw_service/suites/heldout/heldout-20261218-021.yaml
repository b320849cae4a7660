# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 21 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-021
description: 'generated: 1 FAP (1 moving), relayed traffic, Backhaul 10.5 dBm, FGW 19 dBm'
venue: {width_m: 1050.0, height_m: 1225.0, altitude_m: 40.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [775.0, 625.0]
- name: fgw
  role: fgw
  position_m: [675.0, 575.0]
- name: fap1
  role: fap
  position_m: &id001 [25.0, 1225.0]
  waypoints:
  - t_s: 29.0
    position_m: *id001
  - t_s: 247.0
    position_m: [650.0, 350.0]
  - t_s: 337.0
    position_m: [1000.0, 700.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 10.5}
- {source: fgw, sink: fap1, tx_power_dbm: 19.0}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 377.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
