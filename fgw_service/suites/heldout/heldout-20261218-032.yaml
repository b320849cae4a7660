# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 32 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-032
description: 'generated: 3 FAPs (1 moving), per_link traffic, Backhaul 17.5 dBm, FGW 18.5 dBm'
venue: {width_m: 700.0, height_m: 1050.0, altitude_m: 30.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [50.0, 875.0]
- name: fgw
  role: fgw
  position_m: [100.0, 550.0]
- name: fap1
  role: fap
  position_m: [450.0, 300.0]
- name: fap2
  role: fap
  position_m: [300.0, 775.0]
- name: fap3
  role: fap
  position_m: &id001 [50.0, 100.0]
  waypoints:
  - t_s: 24.0
    position_m: *id001
  - t_s: 149.0
    position_m: [450.0, 725.0]
  - t_s: 163.0
    position_m: [450.0, 625.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 17.5}
- {source: fgw, sink: fap1, tx_power_dbm: 18.5}
- {source: fgw, sink: fap2, tx_power_dbm: 18.5}
- {source: fgw, sink: fap3, tx_power_dbm: 18.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 203.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
