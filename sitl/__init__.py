"""MAVLink vehicles backed by the fgw-service world: ArduPilot-Copter-like SITL (issue 6).

Public pieces (see docs/sitl.md)::

    from sitl.cli import build_server, main      # fgw-sitl; build_server(scenario, ...) -> server
    from sitl.server import SitlServer, radio_names
    from sitl.vehicle import CopterVehicle, VehicleConfig
    from sitl.world import SitlWorld, RadioSecond
    from sitl.codec import MavEncoder, MavParser, SigningConfig, signing_key_from_text
    from sitl.mission import MissionItem, schedule_mission
    from sitl.ardupilot import CopterMode, Cmd, PARAM_SPECS

The package imports pymavlink's MAVLink 2 dialect (``sitl.codec`` sets ``MAVLINK20=1`` first).
"""
