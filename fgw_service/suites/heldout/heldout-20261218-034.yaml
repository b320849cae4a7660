# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 34 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-034
description: 'generated: 2 FAPs (0 moving), relayed traffic, Backhaul 20.5 dBm, FGW 13 dBm'
venue: {width_m: 1200.0, height_m: 1125.0, altitude_m: 55.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [775.0, 500.0]
- name: fgw
  role: fgw
  position_m: [1050.0, 625.0]
- name: fap1
  role: fap
  position_m: [75.0, 725.0]
- name: fap2
  role: fap
  position_m: [100.0, 375.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 20.5}
- {source: fgw, sink: fap1, tx_power_dbm: 13.0}
- {source: fgw, sink: fap2, tx_power_dbm: 13.0}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
