# The paper's preliminary study (its Figs. 3-4): no agent. The FGW jumps from (25, 25) to
# (975, 975), 25 m on x and y every second, between the Backhaul (0, 0) and the FAP (1000, 1000);
# the links keep their Minstrel-HT state from one position to the next.
# Run: fgw-service sweep configs/sweep.yaml --out DIR
name: sweep
description: FGW swept along the Backhaul-FAP diagonal, 25 m on x and y per second
venue: {width_m: 1000, height_m: 1000, altitude_m: 40}
nodes:
  - {name: backhaul, role: backhaul, position_m: [0, 0]}
  - {name: fgw, role: fgw, position_m: [25, 25]}
  - {name: fap, role: fap, position_m: [1000, 1000]}
radio:  # the paper's settings, deduced in docs/radio.md: Friis at ns-3's 5.15 GHz, no -82 dBm cliff
  min_rssi_dbm: null
  error_model: yans
links:
  - {source: backhaul, sink: fgw}
  - {source: fgw, sink: fap}
sweep: {start_m: [25, 25], step_m: [25, 25], steps: 39, dwell_s: 1.0}
