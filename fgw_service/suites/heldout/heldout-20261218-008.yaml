# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 8 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-008
description: 'generated: 3 FAPs (0 moving), per_link traffic, Backhaul 19 dBm, FGW 21 dBm'
venue: {width_m: 925.0, height_m: 625.0, altitude_m: 60.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [425.0, 0.0]
- name: fgw
  role: fgw
  position_m: [300.0, 200.0]
- name: fap1
  role: fap
  position_m: [800.0, 250.0]
- name: fap2
  role: fap
  position_m: [225.0, 100.0]
- name: fap3
  role: fap
  position_m: [25.0, 175.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 19.0}
- {source: fgw, sink: fap1, tx_power_dbm: 21.0}
- {source: fgw, sink: fap2, tx_power_dbm: 21.0}
- {source: fgw, sink: fap3, tx_power_dbm: 21.0}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
