# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 17 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-017
description: 'generated: 3 FAPs (2 moving), relayed traffic, Backhaul 16.5 dBm, FGW 18.5 dBm'
venue: {width_m: 1075.0, height_m: 1125.0, altitude_m: 60.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [275.0, 725.0]
- name: fgw
  role: fgw
  position_m: [500.0, 700.0]
- name: fap1
  role: fap
  position_m: &id001 [400.0, 875.0]
  waypoints:
  - t_s: 12.0
    position_m: *id001
  - t_s: 97.0
    position_m: [175.0, 500.0]
- name: fap2
  role: fap
  position_m: [725.0, 275.0]
- name: fap3
  role: fap
  position_m: &id002 [850.0, 825.0]
  waypoints:
  - t_s: 15.0
    position_m: *id002
  - t_s: 103.0
    position_m: [875.0, 250.0]
  - t_s: 296.0
    position_m: [400.0, 900.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 16.5}
- {source: fgw, sink: fap1, tx_power_dbm: 18.5}
- {source: fgw, sink: fap2, tx_power_dbm: 18.5}
- {source: fgw, sink: fap3, tx_power_dbm: 18.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 336.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
