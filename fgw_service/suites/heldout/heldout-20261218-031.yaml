# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 31 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-031
description: 'generated: 2 FAPs (1 moving), per_link traffic, Backhaul 11.5 dBm, FGW 19.5 dBm'
venue: {width_m: 1325.0, height_m: 1200.0, altitude_m: 60.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [750.0, 1150.0]
- name: fgw
  role: fgw
  position_m: [1250.0, 175.0]
- name: fap1
  role: fap
  position_m: &id001 [300.0, 75.0]
  waypoints:
  - t_s: 13.0
    position_m: *id001
  - t_s: 159.0
    position_m: [125.0, 925.0]
- name: fap2
  role: fap
  position_m: [875.0, 275.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 11.5}
- {source: fgw, sink: fap1, tx_power_dbm: 19.5}
- {source: fgw, sink: fap2, tx_power_dbm: 19.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 199.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
