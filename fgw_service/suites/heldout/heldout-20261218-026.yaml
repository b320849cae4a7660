# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 26 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-026
description: 'generated: 3 FAPs (2 moving), per_link traffic, Backhaul 21.5 dBm, FGW 17 dBm'
venue: {width_m: 900.0, height_m: 1150.0, altitude_m: 50.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [350.0, 1000.0]
- name: fgw
  role: fgw
  position_m: [250.0, 800.0]
- name: fap1
  role: fap
  position_m: &id001 [75.0, 625.0]
  waypoints:
  - t_s: 11.0
    position_m: *id001
  - t_s: 121.0
    position_m: [750.0, 1100.0]
  - t_s: 245.0
    position_m: [500.0, 300.0]
- name: fap2
  role: fap
  position_m: [900.0, 325.0]
- name: fap3
  role: fap
  position_m: &id002 [375.0, 300.0]
  waypoints:
  - t_s: 31.0
    position_m: *id002
  - t_s: 167.0
    position_m: [625.0, 1150.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 21.5}
- {source: fgw, sink: fap1, tx_power_dbm: 17.0}
- {source: fgw, sink: fap2, tx_power_dbm: 17.0}
- {source: fgw, sink: fap3, tx_power_dbm: 17.0}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 285.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
