# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 35 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-035
description: 'generated: 3 FAPs (2 moving), relayed traffic, Backhaul 18.5 dBm, FGW 14.5 dBm'
venue: {width_m: 850.0, height_m: 1125.0, altitude_m: 50.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [250.0, 625.0]
- name: fgw
  role: fgw
  position_m: [25.0, 850.0]
- name: fap1
  role: fap
  position_m: [275.0, 1050.0]
- name: fap2
  role: fap
  position_m: &id001 [675.0, 725.0]
  waypoints:
  - t_s: 10.0
    position_m: *id001
  - t_s: 52.0
    position_m: [675.0, 550.0]
  - t_s: 75.0
    position_m: [575.0, 400.0]
- name: fap3
  role: fap
  position_m: &id002 [75.0, 175.0]
  waypoints:
  - t_s: 32.0
    position_m: *id002
  - t_s: 156.0
    position_m: [475.0, 525.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 18.5}
- {source: fgw, sink: fap1, tx_power_dbm: 14.5}
- {source: fgw, sink: fap2, tx_power_dbm: 14.5}
- {source: fgw, sink: fap3, tx_power_dbm: 14.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 196.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
