"""SITL tests; MAVLink 2 is chosen before any test module imports pymavlink's mavutil."""

import os

os.environ["MAVLINK20"] = "1"
