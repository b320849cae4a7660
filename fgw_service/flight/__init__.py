"""Flight: JSBSim multirotors flown to position targets the way an ArduPilot Copter flies them.

Public API (shared by the training env and the SITL)::

    from fgw_service.flight import FlightLimits, Multirotor, Fleet, Waypoint, VehicleState
    v = Multirotor(name="fgw", start_m=(500, 500, 40), limits=FlightLimits(), venue=Venue())
    v.set_position_target((525, 500, 40))
    v.advance(1.0)
    v.state.position_m

See docs/flight.md for the model, the controller, its gains and the measured figures.
"""

from fgw_service.flight.controller import Mode
from fgw_service.flight.fleet import Fleet, Trajectory
from fgw_service.flight.frames import GeoFrame, enu_to_ned, ned_to_enu
from fgw_service.flight.settings import ControllerGains, FlightLimits, Venue, Waypoint, WindSettings
from fgw_service.flight.vehicle import CommandRefused, FlightModelError, Multirotor, VehicleState

__all__ = [
    "CommandRefused",
    "ControllerGains",
    "Fleet",
    "FlightLimits",
    "FlightModelError",
    "GeoFrame",
    "Mode",
    "Multirotor",
    "Trajectory",
    "Venue",
    "VehicleState",
    "Waypoint",
    "WindSettings",
    "enu_to_ned",
    "ned_to_enu",
]
