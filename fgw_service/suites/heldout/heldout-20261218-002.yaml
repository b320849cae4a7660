# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 2 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-002
description: 'generated: 3 FAPs (2 moving), per_link traffic, Backhaul 11 dBm, FGW 20.5 dBm'
venue: {width_m: 625.0, height_m: 725.0, altitude_m: 45.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [350.0, 50.0]
- name: fgw
  role: fgw
  position_m: [175.0, 525.0]
- name: fap1
  role: fap
  position_m: [475.0, 350.0]
- name: fap2
  role: fap
  position_m: &id001 [375.0, 425.0]
  waypoints:
  - t_s: 21.0
    position_m: *id001
  - t_s: 127.0
    position_m: [625.0, 0.0]
- name: fap3
  role: fap
  position_m: &id002 [550.0, 725.0]
  waypoints:
  - t_s: 40.0
    position_m: *id002
  - t_s: 50.0
    position_m: [525.0, 700.0]
  - t_s: 132.0
    position_m: [175.0, 425.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 11.0}
- {source: fgw, sink: fap1, tx_power_dbm: 20.5}
- {source: fgw, sink: fap2, tx_power_dbm: 20.5}
- {source: fgw, sink: fap3, tx_power_dbm: 20.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 172.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
