# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 11 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-011
description: 'generated: 3 FAPs (1 moving), relayed traffic, Backhaul 21 dBm, FGW 20.5 dBm'
venue: {width_m: 1025.0, height_m: 825.0, altitude_m: 60.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [25.0, 200.0]
- name: fgw
  role: fgw
  position_m: [675.0, 25.0]
- name: fap1
  role: fap
  position_m: &id001 [250.0, 625.0]
  waypoints:
  - t_s: 34.0
    position_m: *id001
  - t_s: 52.0
    position_m: [375.0, 575.0]
- name: fap2
  role: fap
  position_m: [500.0, 75.0]
- name: fap3
  role: fap
  position_m: [250.0, 775.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 21.0}
- {source: fgw, sink: fap1, tx_power_dbm: 20.5}
- {source: fgw, sink: fap2, tx_power_dbm: 20.5}
- {source: fgw, sink: fap3, tx_power_dbm: 20.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
