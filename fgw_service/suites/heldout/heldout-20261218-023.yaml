# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 23 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-023
description: 'generated: 3 FAPs (2 moving), relayed traffic, Backhaul 21 dBm, FGW 21.5 dBm'
venue: {width_m: 800.0, height_m: 800.0, altitude_m: 60.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [300.0, 775.0]
- name: fgw
  role: fgw
  position_m: [50.0, 275.0]
- name: fap1
  role: fap
  position_m: &id001 [800.0, 750.0]
  waypoints:
  - t_s: 10.0
    position_m: *id001
  - t_s: 108.0
    position_m: [75.0, 775.0]
- name: fap2
  role: fap
  position_m: &id002 [600.0, 50.0]
  waypoints:
  - t_s: 24.0
    position_m: *id002
  - t_s: 132.0
    position_m: [0.0, 350.0]
  - t_s: 197.0
    position_m: [400.0, 250.0]
- name: fap3
  role: fap
  position_m: [675.0, 50.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 21.0}
- {source: fgw, sink: fap1, tx_power_dbm: 21.5}
- {source: fgw, sink: fap2, tx_power_dbm: 21.5}
- {source: fgw, sink: fap3, tx_power_dbm: 21.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 237.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
