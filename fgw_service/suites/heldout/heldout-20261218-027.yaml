# Drawn by fgw-service scenarios generate --seed 20261218 (scenario 27 of the draw);
# the distribution: fgw_service/policy/scenarios.py.
name: heldout-20261218-027
description: 'generated: 1 FAP (1 moving), relayed traffic, Backhaul 14.5 dBm, FGW 16 dBm'
venue: {width_m: 800.0, height_m: 1375.0, altitude_m: 35.0}
nodes:
- name: backhaul
  role: backhaul
  position_m: [675.0, 1100.0]
- name: fgw
  role: fgw
  position_m: [175.0, 900.0]
- name: fap1
  role: fap
  position_m: &id001 [175.0, 275.0]
  waypoints:
  - t_s: 21.0
    position_m: *id001
  - t_s: 64.0
    position_m: [300.0, 475.0]
  - t_s: 118.0
    position_m: [375.0, 800.0]
radio: {min_rssi_dbm: null, error_model: yans}
links:
- {source: backhaul, sink: fgw, tx_power_dbm: 14.5}
- {source: fgw, sink: fap1, tx_power_dbm: 16.0}
traffic: {mode: relayed}
episode: {decision_interval_s: 1.0, step_m: 25.0, length_s: 158.0}
reward: {kind: throughput_balance, imbalance_weight: 2.0, scale: 0.1}
