# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 1 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-001
description: 'generated: 2 FAPs (1 moving), per_link traffic, Backhaul 17.5 dBm, FGW 21 dBm'
venue: {width_m: 975.0, height_m: 1125.0, altitude_m: 35.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [950.0, 1100.0]
- name: fgw
  role: fgw
  position_m: [550.0, 225.0]
- name: fap1
  role: fap
  position_m: [250.0, 775.0]
- name: fap2
  role: fap
  position_m: &id001 [800.0, 1000.0]
  waypoints:
  - t_s: 19.0
    position_m: *id001
  - t_s: 153.0
    position_m: [350.0, 50.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 17.5}
- {source: fgw, sink: fap1, tx_power_dbm: 21.0}
- {source: fgw, sink: fap2, tx_power_dbm: 21.0}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 193.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
