# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 10 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-010
description: 'generated: 2 FAPs (0 moving), relayed traffic, Backhaul 15 dBm, FGW 22 dBm'
venue: {width_m: 1025.0, height_m: 750.0, altitude_m: 55.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [800.0, 50.0]
- name: fgw
  role: fgw
  position_m: [925.0, 25.0]
- name: fap1
  role: fap
  position_m: [150.0, 425.0]
- name: fap2
  role: fap
  position_m: [425.0, 100.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 15.0}
- {source: fgw, sink: fap1, tx_power_dbm: 22.0}
- {source: fgw, sink: fap2, tx_power_dbm: 22.0}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
