# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 28 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-028
description: 'generated: 2 FAPs (1 moving), relayed traffic, Backhaul 20.5 dBm, FGW 23 dBm'
venue: {width_m: 1350.0, height_m: 950.0, altitude_m: 30.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [750.0, 750.0]
- name: fgw
  role: fgw
  position_m: [725.0, 425.0]
- name: fap1
  role: fap
  position_m: &id001 [125.0, 400.0]
  waypoints:
  - t_s: 27.0
    position_m: *id001
  - t_s: 120.0
    position_m: [850.0, 475.0]
- name: fap2
  role: fap
  position_m: [1325.0, 275.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 20.5}
- {source: fgw, sink: fap1, tx_power_dbm: 23.0}
- {source: fgw, sink: fap2, tx_power_dbm: 23.0}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 160.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
