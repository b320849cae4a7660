# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 13 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-013
description: 'generated: 2 FAPs (1 moving), per_link traffic, Backhaul 17 dBm, FGW 22.5 dBm'
venue: {width_m: 1175.0, height_m: 625.0, altitude_m: 30.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [800.0, 575.0]
- name: fgw
  role: fgw
  position_m: [1000.0, 175.0]
- name: fap1
  role: fap
  position_m: [175.0, 475.0]
- name: fap2
  role: fap
  position_m: &id001 [175.0, 25.0]
  waypoints:
  - t_s: 27.0
    position_m: *id001
  - t_s: 276.0
    position_m: [1075.0, 500.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 17.0}
- {source: fgw, sink: fap1, tx_power_dbm: 22.5}
- {source: fgw, sink: fap2, tx_power_dbm: 22.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 316.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
