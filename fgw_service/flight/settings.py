"""Settings of the flight model: autopilot limits, controller gains, the venue and the wind.

Defaults that mirror ArduPilot Copter name the parameter they come from (Copter 4.x,
``libraries/AC_WPNav/AC_WPNav.h``, ``AC_PosControl``, ``ArduCopter/config.h``), converted to SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal

from fgw_service.flight.fields import Annotated, Field, Number, check_fields
from fgw_service.flight.frames import GeoFrame

__all__ = ["FlightLimits", "ControllerGains", "Venue", "WindSettings", "Waypoint", "OutOfVenue"]

OutOfVenue = Literal["clamp", "error"]


def _positive(help_text: str, **bounds: float) -> object:
    """A float setting > 0 (and within ``bounds``), with its help text."""
    return Annotated[Number, Field(gt=0, description=help_text, **bounds)]


@dataclass(frozen=True)
class FlightLimits:
    """Autopilot limits that shape how a vehicle flies to its setpoints.

    Args:
        max_speed_mps: horizontal speed limit. ArduPilot ``WPNAV_SPEED`` 1000 cm/s.
        max_accel_mps2: horizontal acceleration of the planned path. ``WPNAV_ACCEL`` 250 cm/s/s.
        max_tilt_deg: lean angle limit. ``ANGLE_MAX`` 3000 cdeg.
        climb_rate_mps: climb speed limit. ``WPNAV_SPEED_UP`` 250 cm/s (``PILOT_SPEED_UP`` too).
        descent_rate_mps: descent speed limit. ``WPNAV_SPEED_DN`` 150 cm/s.
        max_accel_z_mps2: vertical acceleration of the planned path. ``WPNAV_ACCEL_Z`` 100 cm/s/s.
        land_speed_mps: final descent speed when landing. ``LAND_SPEED`` 50 cm/s.
        land_slow_altitude_m: height above ground below which a landing slows to
            ``land_speed_mps``. ArduPilot's ``LAND_ALT_LOW`` 1000 cm.
        velocity_timeout_s: a velocity target older than this is replaced by a stop, as
            ArduPilot's GUIDED mode does after 3 s without a new velocity command.
    """

    max_speed_mps: _positive("horizontal speed limit, m/s", le=30) = 10.0
    max_accel_mps2: _positive("horizontal acceleration of the path, m/s^2", le=20) = 2.5
    max_tilt_deg: _positive("lean angle limit, degrees", lt=60) = 30.0
    climb_rate_mps: _positive("climb speed limit, m/s", le=20) = 2.5
    descent_rate_mps: _positive("descent speed limit, m/s", le=20) = 1.5
    max_accel_z_mps2: _positive("vertical acceleration of the path, m/s^2") = 1.0
    land_speed_mps: _positive("final descent speed of a landing, m/s") = 0.5
    land_slow_altitude_m: _positive("height below which a landing slows, m") = 10.0
    velocity_timeout_s: _positive("age of a velocity target that stops the vehicle, s") = 3.0

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_settings(cls, settings: object) -> FlightLimits:
        """Build from any object carrying some of these fields (e.g. config.FlightSettings)."""
        kwargs = {
            f.name: float(getattr(settings, f.name))
            for f in fields(cls)
            if hasattr(settings, f.name)
        }
        return cls(**kwargs)


@dataclass(frozen=True)
class ControllerGains:
    """Gains of the Python position/velocity loops (docs/flight.md, "Gains", says how tuned).

    The structure is ArduPilot's AC_PosControl: a kinematic path (``FlightLimits``) is tracked by
    a position P loop feeding a velocity PI loop whose output is an acceleration, added to the
    path's acceleration; the acceleration becomes a lean angle and a collective thrust.

    Args:
        pos_xy_p: horizontal position error to velocity, 1/s (``PSC_POSXY_P`` 1.0).
        vel_xy_p: horizontal velocity error to acceleration, 1/s (``PSC_VELXY_P`` 2.0).
        vel_xy_i: integral of the velocity error, 1/s^2 (``PSC_VELXY_I`` 1.0).
        vel_xy_imax_mps2: integrator limit (``PSC_VELXY_IMAX`` 1000 cm/s/s).
        pos_z_p: vertical position error to velocity, 1/s (``PSC_POSZ_P`` 1.0).
        vel_z_p: vertical velocity error to acceleration, 1/s (``PSC_VELZ_P`` 5.0).
        vel_z_i: integral of the vertical velocity error, 1/s^2.
        vel_z_imax_mps2: its limit.
        path_pos_p: gain of the square-root shaper near the target, 1/s: the planned path's
            speed is ``path_pos_p * distance`` close in and ``sqrt(2 a d)`` further out.
        leash_m: the planned path may lead the vehicle by at most this much (a leash, as
            ArduPilot's position controller keeps), so that it cannot run away in wind.
        leash_z_m: the same, vertically.
        lean_lag_s: time constant of the airframe's acceleration response: the attitude loop
            (90 % of a roll step in 0.29 s, about 0.125 s as a first-order lag) plus the rotors
            (0.03 s) and the control sampling. The horizontal loops track the path passed
            through this lag, so they do not integrate the lag as an error and then overshoot
            the speed limit; 0.2 s was chosen by a sweep (docs/flight.md).
    """

    pos_xy_p: _positive("PSC_POSXY_P, 1/s") = 1.0
    vel_xy_p: _positive("PSC_VELXY_P, 1/s") = 2.0
    vel_xy_i: _positive("PSC_VELXY_I, 1/s^2") = 1.0
    vel_xy_imax_mps2: _positive("PSC_VELXY_IMAX, m/s^2") = 10.0
    pos_z_p: _positive("PSC_POSZ_P, 1/s") = 1.0
    vel_z_p: _positive("PSC_VELZ_P, 1/s") = 5.0
    vel_z_i: _positive("vertical velocity integral gain, 1/s^2") = 2.0
    vel_z_imax_mps2: _positive("its limit, m/s^2") = 3.0
    path_pos_p: _positive("gain of the square-root shaper near the target, 1/s") = 2.0
    leash_m: _positive("how far the path may lead the vehicle, m") = 10.0
    leash_z_m: _positive("the same vertically, m") = 2.0
    lean_lag_s: _positive("time constant of the airframe's acceleration response, s") = 0.2

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class Venue:
    """The box the vehicles fly in: x in [0, width_m] east, y in [0, height_m] north, anchored
    on the ground at ``home`` (the scenario's ``venue`` block).

    Args:
        width_m: east-west extent, metres.
        height_m: north-south extent, metres.
        altitude_m: the flight altitude above ground of every UAV.
        min_altitude_m: lowest altitude a position setpoint may ask for while airborne (a floor
            above ground, so that no setpoint flies the vehicle into it).
        max_altitude_m: highest altitude a setpoint may ask for. ArduPilot ``FENCE_ALT_MAX``
            100 m.
        home: the geodetic point at the venue's origin (x = 0, y = 0, ground level).
    """

    width_m: _positive("east-west extent, m") = 1000.0
    height_m: _positive("north-south extent, m") = 1000.0
    altitude_m: _positive("flight altitude above ground of every UAV, m") = 40.0
    min_altitude_m: _positive("lowest altitude a setpoint may ask for, m") = 5.0
    max_altitude_m: _positive("highest altitude a setpoint may ask for, m") = 100.0
    home: GeoFrame = GeoFrame()

    def __post_init__(self) -> None:
        check_fields(self)
        if self.max_altitude_m <= self.min_altitude_m:
            raise ValueError(
                f"max_altitude_m ({self.max_altitude_m}) must exceed min_altitude_m "
                f"({self.min_altitude_m})"
            )

    @classmethod
    def from_settings(cls, venue: object) -> Venue:
        """The venue itself, or one built from any object with ``width_m`` and ``height_m``
        (and optionally the altitude band)."""
        if isinstance(venue, Venue):
            return venue
        try:
            width, height = float(venue.width_m), float(venue.height_m)  # type: ignore[attr-defined]
        except AttributeError as exc:
            raise TypeError(f"venue must have width_m and height_m, got {venue!r}") from exc
        kwargs: dict[str, float] = {"width_m": width, "height_m": height}
        for name in ("min_altitude_m", "max_altitude_m"):
            if hasattr(venue, name):
                kwargs[name] = float(getattr(venue, name))
        return cls(**kwargs)

    def contains(self, x_m: float, y_m: float) -> bool:
        """True when (x_m, y_m) lies inside the venue or on its edge."""
        return 0.0 <= x_m <= self.width_m and 0.0 <= y_m <= self.height_m

    def clamp(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
        """The nearest point of the venue box."""
        return (
            min(max(x_m, 0.0), self.width_m),
            min(max(y_m, 0.0), self.height_m),
            min(max(z_m, self.min_altitude_m), self.max_altitude_m),
        )

    def violation(self, x_m: float, y_m: float, z_m: float) -> str | None:
        """A sentence saying which bound the point breaks, or None when it is inside."""
        if not 0.0 <= x_m <= self.width_m:
            return f"x = {x_m:g} m lies outside [0, {self.width_m:g}]"
        if not 0.0 <= y_m <= self.height_m:
            return f"y = {y_m:g} m lies outside [0, {self.height_m:g}]"
        if not self.min_altitude_m <= z_m <= self.max_altitude_m:
            return f"z = {z_m:g} m lies outside [{self.min_altitude_m:g}, {self.max_altitude_m:g}]"
        return None


# MIL-F-8785C low-altitude turbulence: wind speed at 20 ft for light, moderate and severe
# turbulence is 15, 30 and 45 knots; the severity index is JSBSim's probability-of-exceedance
# row (3: 1e-2 light, 4: 1e-3 moderate, 6: 1e-5 severe), as FlightGear maps them.
_TURBULENCE = {
    "none": (0.0, 0),
    "light": (15.0 * 0.514444, 3),
    "moderate": (30.0 * 0.514444, 4),
    "severe": (45.0 * 0.514444, 6),
}


@dataclass(frozen=True)
class WindSettings:
    """A steady wind plus optional turbulence from JSBSim's atmosphere (off by default).

    Args:
        speed_mps: steady wind speed, m/s (>= 0).
        from_deg: direction the wind blows *from*, degrees clockwise from north (meteorological),
            in [0, 360).
        turbulence: "none", "light", "moderate" or "severe" (JSBSim's MIL-F-8785C Tustin model).
    """

    speed_mps: Annotated[Number, Field(ge=0, description="steady wind speed, m/s")] = 0.0
    from_deg: Annotated[
        Number, Field(ge=0, lt=360, description="where the wind blows from, degrees from north")
    ] = 0.0
    turbulence: Literal["none", "light", "moderate", "severe"] = "none"

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_settings(cls, wind: object) -> WindSettings:
        """Build from any object with ``speed_mps``, ``from_deg``, ``turbulence``."""
        if isinstance(wind, WindSettings):
            return wind
        try:
            return cls(float(wind.speed_mps), float(wind.from_deg), str(wind.turbulence))  # type: ignore[attr-defined,arg-type]
        except AttributeError as exc:
            raise TypeError(f"wind must have speed_mps, from_deg, turbulence: {wind!r}") from exc

    @property
    def enabled(self) -> bool:
        """True when there is any wind or turbulence."""
        return self.speed_mps > 0.0 or self.turbulence != "none"

    def velocity_ned_mps(self) -> tuple[float, float, float]:
        """The steady wind's velocity (where the air goes), north-east-down, m/s."""
        to = math.radians(self.from_deg + 180.0)
        return (self.speed_mps * math.cos(to), self.speed_mps * math.sin(to), 0.0)

    def turbulence_parameters(self) -> tuple[float, int]:
        """``(wind speed at 20 ft in m/s, JSBSim milspec severity index)``."""
        w20, severity = _TURBULENCE[self.turbulence]
        return (max(w20, self.speed_mps) if severity else 0.0, severity)


@dataclass(frozen=True)
class Waypoint:
    """Be at ``position_m`` (venue ENU, metres) at simulation time ``t_s`` (ns-3 waypoint mobility).

    ``position_m`` has 3 components, or 2 (x, y), in which case the altitude is the vehicle's
    altitude target when :meth:`Multirotor.follow` is called (in a scenario: the venue's).
    """

    t_s: Annotated[Number, Field(ge=0, description="when to be there, simulation s")]
    position_m: Annotated[
        tuple[Number, ...], Field(min_length=2, max_length=3, description="[x, y] or [x, y, z]")
    ]

    def __post_init__(self) -> None:
        check_fields(self)
