# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 14 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-014
description: 'generated: 3 FAPs (1 moving), per_link traffic, Backhaul 13 dBm, FGW 16 dBm'
venue: {width_m: 1100.0, height_m: 1075.0, altitude_m: 35.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [850.0, 800.0]
- name: fgw
  role: fgw
  position_m: [975.0, 525.0]
- name: fap1
  role: fap
  position_m: [1025.0, 325.0]
- name: fap2
  role: fap
  position_m: &id001 [525.0, 1000.0]
  waypoints:
  - t_s: 11.0
    position_m: *id001
  - t_s: 148.0
    position_m: [225.0, 225.0]
- name: fap3
  role: fap
  position_m: [275.0, 625.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 13.0}
- {source: fgw, sink: fap1, tx_power_dbm: 16.0}
- {source: fgw, sink: fap2, tx_power_dbm: 16.0}
- {source: fgw, sink: fap3, tx_power_dbm: 16.0}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 188.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
