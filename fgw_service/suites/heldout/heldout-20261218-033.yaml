# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 33 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-033
description: 'generated: 1 FAP (1 moving), relayed traffic, Backhaul 16.5 dBm, FGW 14.5 dBm'
venue: {width_m: 900.0, height_m: 1100.0, altitude_m: 40.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [800.0, 675.0]
- name: fgw
  role: fgw
  position_m: [75.0, 550.0]
- name: fap1
  role: fap
  position_m: &id001 [575.0, 475.0]
  waypoints:
  - t_s: 18.0
    position_m: *id001
  - t_s: 103.0
    position_m: [125.0, 975.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 16.5}
- {source: fgw, sink: fap1, tx_power_dbm: 14.5}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 143.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
