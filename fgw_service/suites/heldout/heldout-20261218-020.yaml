# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 20 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-020
description: 'generated: 3 FAPs (2 moving), per_link traffic, Backhaul 15 dBm, FGW 15.5 dBm'
venue: {width_m: 825.0, height_m: 1200.0, altitude_m: 55.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [325.0, 225.0]
- name: fgw
  role: fgw
  position_m: [450.0, 275.0]
- name: fap1
  role: fap
  position_m: &id001 [175.0, 525.0]
  waypoints:
  - t_s: 25.0
    position_m: *id001
  - t_s: 89.0
    position_m: [425.0, 700.0]
  - t_s: 133.0
    position_m: [425.0, 925.0]
- name: fap2
  role: fap
  position_m: [150.0, 625.0]
- name: fap3
  role: fap
  position_m: &id002 [150.0, 125.0]
  waypoints:
  - t_s: 40.0
    position_m: *id002
  - t_s: 151.0
    position_m: [500.0, 525.0]
  - t_s: 258.0
    position_m: [150.0, 1125.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 15.0}
- {source: fgw, sink: fap1, tx_power_dbm: 15.5}
- {source: fgw, sink: fap2, tx_power_dbm: 15.5}
- {source: fgw, sink: fap3, tx_power_dbm: 15.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 298.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
