# The paper's asymmetric-links scenario: the Backhaul transmits at lower power than the FGW, so
# the best FGW position is nearer the Backhaul. Radio powers: see docs/radio.md ("Settings for
# the paper's scenarios"); provisional until that deduction lands.
name: asymmetric
description: Backhaul (0, 0) at low power, FAP (1000, 1000); FGW starts at (500, 500)
venue: {width_m: 1000, height_m: 1000, altitude_m: 40}
nodes:
  - {name: backhaul, role: backhaul, position_m: [0, 0]}
  - {name: fgw, role: fgw, position_m: [500, 500]}
  - {name: fap, role: fap, position_m: [1000, 1000]}
radio:
  min_rssi_dbm: null
links:
  - {source: backhaul, sink: fgw, tx_power_dbm: 16.0206}
  - {source: fgw, sink: fap, tx_power_dbm: 20.77}
episode: {decision_interval_s: 1.0, step_m: 25, length_s: 80, random_start: true}
observation: {include_throughput: true}
reward: {kind: snr_balance, imbalance_weight: 2.0}
