"""The daemon that flies the FGW over MAVLink with the trained policy (``fgw-service run``).

Modules: :mod:`~fgw_service.service.mavlink` (the typed pymavlink adapter),
:mod:`~fgw_service.service.metrics` (link-metrics sources ``sitl``, ``model``, ``iface``),
:mod:`~fgw_service.service.safety` (geofence, altitude, authority),
:mod:`~fgw_service.service.record` (the JSON-lines flight record),
:mod:`~fgw_service.service.daemon` (the loop), :mod:`~fgw_service.service.live` (the live view),
:mod:`~fgw_service.service.run` (wiring), :mod:`~fgw_service.service.report` (figures from a
record), :mod:`~fgw_service.service.demo` (the SITL plus the daemon, end to end).
"""
