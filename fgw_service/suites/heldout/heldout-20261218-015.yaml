# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 15 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-015
description: 'generated: 1 FAP (0 moving), relayed traffic, Backhaul 19.5 dBm, FGW 16 dBm'
venue: {width_m: 975.0, height_m: 975.0, altitude_m: 40.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [200.0, 400.0]
- name: fgw
  role: fgw
  position_m: [625.0, 525.0]
- name: fap1
  role: fap
  position_m: [950.0, 525.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 19.5}
- {source: fgw, sink: fap1, tx_power_dbm: 16.0}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 120.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
