# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 5 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-005
description: 'generated: 3 FAPs (3 moving), relayed traffic, Backhaul 16 dBm, FGW 22.5 dBm'
venue: {width_m: 900.0, height_m: 700.0, altitude_m: 30.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [675.0, 25.0]
- name: fgw
  role: fgw
  position_m: [675.0, 175.0]
- name: fap1
  role: fap
  position_m: &id001 [750.0, 400.0]
  waypoints:
  - t_s: 15.0
    position_m: *id001
  - t_s: 53.0
    position_m: [500.0, 350.0]
- name: fap2
  role: fap
  position_m: &id002 [875.0, 125.0]
  waypoints:
  - t_s: 31.0
    position_m: *id002
  - t_s: 120.0
    position_m: [200.0, 250.0]
  - t_s: 233.0
    position_m: [725.0, 425.0]
- name: fap3
  role: fap
  position_m: &id003 [375.0, 0.0]
  waypoints:
  - t_s: 38.0
    position_m: *id003
  - t_s: 92.0
    position_m: [600.0, 225.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 16.0}
- {source: fgw, sink: fap1, tx_power_dbm: 22.5}
- {source: fgw, sink: fap2, tx_power_dbm: 22.5}
- {source: fgw, sink: fap3, tx_power_dbm: 22.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 273.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
