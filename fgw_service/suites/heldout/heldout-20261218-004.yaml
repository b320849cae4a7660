# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 4 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-004
description: 'generated: 2 FAPs (1 moving), relayed traffic, Backhaul 16 dBm, FGW 14.5 dBm'
venue: {width_m: 700.0, height_m: 950.0, altitude_m: 30.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [475.0, 100.0]
- name: fgw
  role: fgw
  position_m: [325.0, 575.0]
- name: fap1
  role: fap
  position_m: &id001 [325.0, 500.0]
  waypoints:
  - t_s: 39.0
    position_m: *id001
  - t_s: 53.0
    position_m: [300.0, 450.0]
- name: fap2
  role: fap
  position_m: [50.0, 850.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 16.0}
- {source: fgw, sink: fap1, tx_power_dbm: 14.5}
- {source: fgw, sink: fap2, tx_power_dbm: 14.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
