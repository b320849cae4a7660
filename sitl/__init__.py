"""MAVLink vehicles backed by the fgw-service world: ArduPilot-Copter-like SITL (issue 6).

The rooms (see docs/sitl.md)::

    cli.py               fgw-sitl: parse, build_server(scenario, ...), run
    server.py            UDP endpoints, the one simulation clock, the radio published
    world.py             the scenario's vehicles and links on the SITL's cadence
    vehicle.py           CopterVehicle: one autopilot, its message table and its step
    airframe.py          FlightModel: the vehicle's one door to the world's flight model
    modes.py             a class per flight mode (enter/run/exit); mode_guided.py, mode_auto.py
    commands.py          COMMAND_LONG/INT and SET_MODE through one dispatch table
    params.py            parameters and their protocol
    mission.py           mission items, a vehicle's mission, a schedule as a mission
    mission_protocol.py  upload, download, clear, set current
    fence.py             the venue geofence
    streams.py           heartbeat, streams, one-shots; telemetry.py builds the messages
    frames.py, ftp.py    global frames to the venue; MAVLink FTP's NAK
    codec.py             MavEncoder, MavParser, signing: the adapter over pymavlink
    ardupilot.py         ArduPilot Copter's numbers and parameters, with their sources

The package imports pymavlink's MAVLink 2 dialect (``sitl.codec`` sets ``MAVLINK20=1`` first).
"""
