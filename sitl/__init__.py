"""MAVLink vehicles backed by the fgw-service world (ArduPilot-Copter-like); see issue 6."""
