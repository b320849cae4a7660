# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 25 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-025
description: 'generated: 2 FAPs (0 moving), per_link traffic, Backhaul 18 dBm, FGW 11.5 dBm'
venue: {width_m: 675.0, height_m: 1350.0, altitude_m: 45.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [475.0, 200.0]
- name: fgw
  role: fgw
  position_m: [25.0, 175.0]
- name: fap1
  role: fap
  position_m: [275.0, 525.0]
- name: fap2
  role: fap
  position_m: [225.0, 1150.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 18.0}
- {source: fgw, sink: fap1, tx_power_dbm: 11.5}
- {source: fgw, sink: fap2, tx_power_dbm: 11.5}
traffic: {mode: per_link}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
