# The paper's asymmetric-links scenario: the Backhaul transmits at lower power than the FGW.
# Radio powers are provisional until the radio model's calibration (docs/radio.md) fixes them.
name: asymmetric
description: Backhaul (0, 0) at low power, FAP (1000, 1000); FGW starts at (500, 500)
venue: {width_m: 1000, height_m: 1000, altitude_m: 40}
nodes:
  - {name: backhaul, role: backhaul, position_m: [0, 0]}
  - {name: fgw, role: fgw, position_m: [500, 500]}
  - {name: fap, role: fap, position_m: [1000, 1000]}
radio:
  friis_frequency_ghz: 2.412
  min_rssi_dbm: -82
links:
  - {source: backhaul, sink: fgw, tx_power_dbm: 10}
  - {source: fgw, sink: fap, tx_power_dbm: 16.0206}
episode: {decision_interval_s: 1.0, step_m: 25, length_s: 100}
reward: {kind: snr_balance, imbalance_weight: 2.0}
