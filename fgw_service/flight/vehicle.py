"""A JSBSim multirotor flown to position, velocity or timed-waypoint targets.

The split (docs/flight.md, "Architecture"): JSBSim integrates the six-degree-of-freedom
dynamics of ``fgw_quad`` at ``sim_rate_hz`` and runs, in C++ at that rate, the attitude and
body-rate loops, the mixer and the rotor lags. This module runs, in Python at
``control_rate_hz``, what ArduPilot's AC_WPNav and AC_PosControl do: a kinematic path to the
target within the :class:`FlightLimits` (speed, acceleration, climb and descent rates), tracked
by position-P / velocity-PI loops whose acceleration becomes a lean angle (at most
``max_tilt_deg``) and a collective thrust.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fgw_service.flight.frames import GeoFrame
from fgw_service.flight.jsbsim_model import FT_PER_M, M_PER_FT, new_fdm
from fgw_service.flight.settings import (
    ControllerGains,
    FlightLimits,
    OutOfVenue,
    Venue,
    WindSettings,
)

__all__ = ["Multirotor", "VehicleState", "Waypoint", "CommandRefused", "FlightModelError"]

# fgw_quad's figures (models/aircraft/fgw_quad/fgw_quad.xml); the controller needs mass and the
# thrust ceiling.
_MASS_KG = 1.4
_ROTOR_MAX_N = 8.0
_THRUST_MAX_N = 4.0 * _ROTOR_MAX_N
# Centre of gravity above the skids when resting on the ground (settled, springs compressed).
_GROUND_CG_HEIGHT_M = 0.15
_TOUCHDOWN_AGL_M = 0.25
_TOUCHDOWN_HOLD_S = 0.5
_TAKEOFF_DONE_M = 0.5
_TAKEOFF_LEASH_M = 0.5


class CommandRefused(RuntimeError):
    """A command the vehicle cannot carry out in its present state (the reason is the message)."""


class FlightModelError(RuntimeError):
    """The flight model's state stopped being finite: the vehicle cannot be flown on."""


@dataclass(frozen=True)
class Waypoint:
    """Be at ``position_m`` (venue ENU, metres) at simulation time ``t_s`` (ns-3 waypoint mobility).

    ``position_m`` has 3 components, or 2 (x, y), in which case the altitude is the vehicle's
    altitude target when :meth:`Multirotor.follow` is called.
    """

    t_s: float
    position_m: tuple[float, ...]

    def __post_init__(self) -> None:
        if isinstance(self.t_s, bool) or not isinstance(self.t_s, int | float):
            raise TypeError(f"t_s must be a number, got {self.t_s!r}")
        if not math.isfinite(self.t_s) or self.t_s < 0.0:
            raise ValueError(f"t_s must be finite and >= 0, got {self.t_s!r}")
        pos = tuple(float(v) for v in self.position_m)
        if len(pos) not in (2, 3):
            raise ValueError(f"position_m must have 2 or 3 components, got {self.position_m!r}")
        if not all(math.isfinite(v) for v in pos):
            raise ValueError(f"position_m must be finite, got {self.position_m!r}")
        object.__setattr__(self, "position_m", pos)


@dataclass(frozen=True)
class VehicleState:
    """The true state of one vehicle.

    Attributes:
        time_s: simulation time.
        position_m: venue ENU position (x east, y north, z up), metres, shape (3,).
        velocity_mps: ENU velocity, m/s, shape (3,).
        attitude_rad: (roll, pitch, yaw); yaw is the heading, clockwise from north, in
            [-pi, pi] (MAVLink's ATTITUDE convention), roll right-wing-down and pitch nose-up
            positive.
        angular_rate_rps: body rates (p, q, r), rad/s.
        armed: motors armed.
        landed: resting on the ground.
        mode: "landed", "takeoff", "position", "velocity", "follow" or "landing".
        altitude_agl_m: height of the centre of gravity above the ground.
        target_m: the position the vehicle is flying to (ENU), or None in velocity mode/landed.
        geodetic: (lat_deg, lon_deg, alt_m above the WGS-84 ellipsoid).
        airspeed_mps: speed relative to the air (differs from ground speed in wind).
        throttle: collective thrust as a fraction of the rotors' maximum, 0..1 (VFR_HUD's).
    """

    time_s: float
    position_m: np.ndarray
    velocity_mps: np.ndarray
    attitude_rad: tuple[float, float, float]
    angular_rate_rps: tuple[float, float, float]
    armed: bool
    landed: bool
    mode: str
    altitude_agl_m: float
    target_m: np.ndarray | None
    geodetic: tuple[float, float, float]
    airspeed_mps: float = 0.0
    throttle: float = 0.0

    @property
    def speed_mps(self) -> float:
        """Horizontal ground speed."""
        return float(math.hypot(self.velocity_mps[0], self.velocity_mps[1]))

    @property
    def tilt_rad(self) -> float:
        """Angle between the body's up axis and the vertical."""
        roll, pitch, _ = self.attitude_rad
        return math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))


@dataclass
class _Bounds:
    """Where setpoints may go: the venue box, or only an altitude band without a venue."""

    venue: Venue | None
    policy: OutOfVenue
    z_min_m: float = field(init=False)
    z_max_m: float = field(init=False)

    def __post_init__(self) -> None:
        self.z_min_m = self.venue.min_altitude_m if self.venue else 1.0
        self.z_max_m = self.venue.max_altitude_m if self.venue else 10_000.0

    def apply(self, x: float, y: float, z: float, name: str) -> tuple[float, float, float]:
        if self.venue is not None:
            problem = self.venue.violation(x, y, z)
            if problem is None:
                return (x, y, z)
            if self.policy == "error":
                raise ValueError(f"{name} outside the venue: {problem}")
            return self.venue.clamp(x, y, z)
        if self.z_min_m <= z <= self.z_max_m:
            return (x, y, z)
        if self.policy == "error":
            raise ValueError(
                f"{name}: z = {z:g} m lies outside [{self.z_min_m:g}, {self.z_max_m:g}]"
            )
        return (x, y, min(max(z, self.z_min_m), self.z_max_m))


def _finite3(value: object, name: str, allow_two: bool = False) -> tuple[float, ...]:
    try:
        items = [float(v) for v in value]  # type: ignore[attr-defined]
    except TypeError as exc:
        raise TypeError(f"{name} must be a sequence of numbers, got {value!r}") from exc
    except ValueError as exc:
        raise ValueError(f"{name} must hold numbers, got {value!r}") from exc
    sizes = (2, 3) if allow_two else (3,)
    if len(items) not in sizes:
        wanted = " or ".join(map(str, sizes))
        raise ValueError(f"{name} must have {wanted} components, got {value!r}")
    for axis, v in zip("xyz", items, strict=False):
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {axis} = {v!r}")
    return tuple(items)


def _positive_rate(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _trapezoid(distance_m: float, span_s: float, accel_mps2: float) -> tuple[float, float] | None:
    """A leg's speed profile that starts and ends at rest: (cruise speed, time to reach it) for
    ``distance_m`` in ``span_s`` at ``accel_mps2``, or None (constant speed) when the leg is a
    hover or too fast for the braking to fit."""
    if distance_m < 1e-6 or span_s <= 0.0 or accel_mps2 <= 0.0:
        return None
    disc = (accel_mps2 * span_s) ** 2 - 4.0 * accel_mps2 * distance_m
    if disc < 0.0:
        return None
    cruise = 0.5 * (accel_mps2 * span_s - math.sqrt(disc))
    return cruise, cruise / accel_mps2


def _leg_progress(
    profile: tuple[float, float] | None, tau_s: float, span_s: float
) -> tuple[float, float]:
    """The fraction of a leg done ``tau_s`` into it, and its rate of change (1/s)."""
    if profile is None:
        return tau_s / span_s, 1.0 / span_s
    cruise, ramp = profile
    accel = cruise / ramp
    distance = cruise * (span_s - ramp)
    if tau_s < ramp:
        s, v = 0.5 * accel * tau_s**2, accel * tau_s
    elif tau_s <= span_s - ramp:
        s, v = cruise * (tau_s - 0.5 * ramp), cruise
    else:
        rest = span_s - tau_s
        s, v = distance - 0.5 * accel * rest**2, accel * rest
    return s / distance, v / distance


class Multirotor:
    """One quadcopter flown by JSBSim, with an ArduPilot-like position controller.

    Args:
        name: a label (used in messages).
        start_m: start position, venue ENU metres. Airborne: hovering there. Landed: on the
            ground below (x, y); z is then ignored.
        limits: autopilot limits (ArduPilot Copter defaults).
        airborne: start hovering, armed (True), or landed and disarmed like a vehicle on its pad.
        venue: the box setpoints must stay in, or None for no horizontal bound.
        out_of_venue: what a setpoint outside the venue does: "clamp" it to the box, or "error"
            (ValueError naming the setpoint).
        wind: steady wind and turbulence, or None for still air.
        seed: seeds the vehicle's ``numpy.random.Generator`` (JSBSim's turbulence seed is drawn
            from it); an ``np.random.Generator`` is used as given.
        home: the geodetic anchor of the venue frame.
        gains: the Python loops' gains.
        sim_rate_hz: JSBSim's integration rate (docs/flight.md, "Integration rate").
        control_rate_hz: the Python position/velocity loop's rate; must divide ``sim_rate_hz``.
        heading_deg: the heading held, clockwise from north.
    """

    def __init__(
        self,
        name: str = "uav",
        start_m: Sequence[float] = (0.0, 0.0, 40.0),
        limits: FlightLimits | None = None,
        airborne: bool = True,
        venue: Venue | object | None = None,
        out_of_venue: OutOfVenue = "clamp",
        wind: WindSettings | object | None = None,
        seed: int | np.random.Generator | None = None,
        home: GeoFrame | None = None,
        gains: ControllerGains | None = None,
        sim_rate_hz: float = 80.0,
        control_rate_hz: float = 40.0,
        heading_deg: float = 0.0,
    ) -> None:
        if not isinstance(name, str) or not name:
            raise TypeError(f"name must be a non-empty string, got {name!r}")
        if out_of_venue not in ("clamp", "error"):
            raise ValueError(f"out_of_venue must be 'clamp' or 'error', got {out_of_venue!r}")
        if limits is not None and not isinstance(limits, FlightLimits):
            raise TypeError(f"limits must be a FlightLimits, got {type(limits).__name__}")
        if gains is not None and not isinstance(gains, ControllerGains):
            raise TypeError(f"gains must be a ControllerGains, got {type(gains).__name__}")
        if home is not None and not isinstance(home, GeoFrame):
            raise TypeError(f"home must be a GeoFrame, got {type(home).__name__}")
        sim_rate_hz = _positive_rate(sim_rate_hz, "sim_rate_hz")
        control_rate_hz = _positive_rate(control_rate_hz, "control_rate_hz")
        ratio = sim_rate_hz / control_rate_hz
        if ratio < 1.0 or abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(
                f"control_rate_hz ({control_rate_hz:g}) must divide sim_rate_hz ({sim_rate_hz:g})"
            )
        self.name = name
        self._limits = limits or FlightLimits()
        self.gains = gains or ControllerGains()
        self.venue = Venue.from_settings(venue) if venue is not None else None
        self.out_of_venue: OutOfVenue = out_of_venue
        self.wind = WindSettings.from_settings(wind) if wind is not None else WindSettings()
        self.home = home or GeoFrame()
        self.sim_rate_hz = sim_rate_hz
        self.control_rate_hz = control_rate_hz
        self._steps_per_control = int(round(ratio))
        self._dt_sim = 1.0 / sim_rate_hz
        self._dt_ctrl = self._dt_sim * self._steps_per_control
        self._bounds = _Bounds(self.venue, out_of_venue)
        self.limits = self._limits  # derived caps (see the setter)
        self._lag_alpha = 1.0 - math.exp(-self._dt_ctrl / self.gains.lean_lag_s)
        self._fdm = new_fdm(self._dt_sim)
        self._run = self._fdm.run
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.reset(start_m=start_m, airborne=airborne, heading_deg=heading_deg)

    # ------------------------------------------------------------------ set-up and reset

    def reset(
        self,
        start_m: Sequence[float] | None = None,
        airborne: bool | None = None,
        seed: int | np.random.Generator | None = None,
        heading_deg: float | None = None,
    ) -> None:
        """Put the vehicle back at a start, re-using the loaded JSBSim model (~0.3 ms, against
        ~2-3 ms for a new vehicle; docs/flight.md, "Speed").

        Arguments left None keep their previous values; ``seed`` re-seeds the generator.
        """
        if start_m is None:
            start_m = self._start_m
        start = _finite3(start_m, "start_m")
        if airborne is None:
            airborne = self._airborne
        if not isinstance(airborne, bool):
            raise TypeError(f"airborne must be a bool, got {airborne!r}")
        if heading_deg is None:
            heading_deg = getattr(self, "_heading_deg", 0.0)
        if isinstance(heading_deg, bool) or not isinstance(heading_deg, int | float):
            raise TypeError(f"heading_deg must be a number, got {heading_deg!r}")
        if not math.isfinite(heading_deg):
            raise ValueError(f"heading_deg must be finite, got {heading_deg!r}")
        if seed is not None:
            self._rng = (
                seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
            )
        x, y, z = start
        if airborne:
            x, y, z = self._bounds.apply(x, y, z, "start_m")
        else:  # on the pad: (x, y) must be in the venue, z is the ground
            x, y, _ = self._bounds.apply(x, y, self._bounds.z_min_m, "start_m")
            z = _GROUND_CG_HEIGHT_M
        self._start_m = (x, y, z)
        self._airborne = airborne
        self._heading_deg = float(heading_deg)
        self._heading_rad = math.radians(heading_deg)

        fdm = self._fdm
        # Still air while the initial conditions are set and JSBSim re-initialises, so that the
        # previous episode's wind cannot enter the new initial state.
        fdm["atmosphere/turb-type"] = 0
        for prop in (
            "atmosphere/wind-north-fps",
            "atmosphere/wind-east-fps",
            "atmosphere/wind-down-fps",
        ):
            fdm[prop] = 0.0
        lat_deg, lon_deg, alt_m = (float(v) for v in self.home.enu_to_geodetic((x, y, z)))
        # JSBSim derives each initial-condition setting from the ones before, so round-off
        # depends on the previous episode's values: first a fixed point, then the start.
        for prop in (
            "ic/lat-geod-deg",
            "ic/long-gc-deg",
            "ic/terrain-elevation-ft",
            "ic/h-agl-ft",
            "ic/psi-true-rad",
            "ic/phi-rad",
            "ic/theta-rad",
        ):
            fdm[prop] = 0.0
        fdm["ic/lat-geod-deg"] = lat_deg
        fdm["ic/long-gc-deg"] = lon_deg
        fdm["ic/terrain-elevation-ft"] = self.home.alt_m * FT_PER_M
        fdm["ic/h-agl-ft"] = (alt_m - self.home.alt_m) * FT_PER_M
        fdm["ic/psi-true-rad"] = self._heading_rad
        fdm["ic/phi-rad"] = 0.0
        fdm["ic/theta-rad"] = 0.0
        for prop in (
            "ic/vn-fps",
            "ic/ve-fps",
            "ic/vd-fps",
            "ic/p-rad_sec",
            "ic/q-rad_sec",
            "ic/r-rad_sec",
        ):
            fdm[prop] = 0.0
        fdm.reset_to_initial_conditions(0)
        self._gravity_mps2 = fdm["accelerations/gravity-ft_sec2"] * M_PER_FT

        # Controller state: path reference (position, velocity) and integrators.
        self._time_s = 0.0
        self._owed_steps = 0.0
        self._ctrl_countdown = 0
        self._ix = self._iy = self._iz = 0.0
        self._pr = [x, y, z]
        self._vr = [0.0, 0.0, 0.0]
        self._lagged = [x, y, 0.0, 0.0]  # the path through the lean lag: x, y, vx, vy
        self._target = [x, y, z]
        self._target_v = [0.0, 0.0, 0.0]
        self._vel_cmd_time_s = 0.0
        self._waypoints: list[tuple[float, float, float, float]] = []
        self._leg_profiles: list[tuple[float, float] | None] = []
        self._touchdown_s = 0.0
        self._landing_slow = False
        if airborne:
            self._mode = "position"
            self._armed = True
            self._landed = False
            # Spin the rotors up to hover thrust without moving (integration suspended), so an
            # airborne start does not sag while the rotor lags charge.
            fdm["fcs/fgw/armed"] = 1.0
            fdm["fcs/fgw/heading-cmd-rad"] = self._heading_rad
            fdm["fcs/fgw/thrust-cmd-n"] = _MASS_KG * self._gravity_mps2
            fdm.suspend_integration()
            for _ in range(int(0.3 * self.sim_rate_hz)):
                self._run()
            fdm.resume_integration()
        else:
            self._mode = "landed"
            self._armed = False
            self._landed = True
            fdm["fcs/fgw/armed"] = 0.0
            fdm["fcs/fgw/heading-cmd-rad"] = self._heading_rad
            # Let the skids settle on their springs.
            for _ in range(int(1.0 * self.sim_rate_hz)):
                self._run()
        # Wind and turbulence only now: JSBSim's turbulence filters turn to NaN when stepped
        # with integration suspended (a zero time step).
        self._apply_wind()

    def _apply_wind(self) -> None:
        fdm = self._fdm
        vn, ve, vd = self.wind.velocity_ned_mps()
        fdm["atmosphere/wind-north-fps"] = vn * FT_PER_M
        fdm["atmosphere/wind-east-fps"] = ve * FT_PER_M
        fdm["atmosphere/wind-down-fps"] = vd * FT_PER_M
        w20_mps, severity = self.wind.turbulence_parameters()
        if severity:
            fdm["atmosphere/randomseed"] = int(self._rng.integers(1, 2**31 - 1))
            fdm["atmosphere/turb-type"] = 4  # JSBSim ttTustin: MIL-F-8785C Dryden, Tustin form
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_mps * FT_PER_M
            fdm["atmosphere/turbulence/milspec/severity"] = severity
        else:
            fdm["atmosphere/turb-type"] = 0

    # ------------------------------------------------------------------ commands

    @property
    def limits(self) -> FlightLimits:
        """The autopilot limits in force; assign a new FlightLimits to change them in flight."""
        return self._limits

    @limits.setter
    def limits(self, limits: FlightLimits) -> None:
        if not isinstance(limits, FlightLimits):
            raise TypeError(f"limits must be a FlightLimits, got {type(limits).__name__}")
        self._limits = limits
        self._tan_tilt = math.tan(math.radians(limits.max_tilt_deg))
        self._path_accel_cap = 0.8 * 9.80665 * self._tan_tilt

    def set_heading_target(self, heading_deg: float) -> None:
        """Turn to and hold ``heading_deg`` (clockwise from north) at the yaw-rate limit."""
        if isinstance(heading_deg, bool) or not isinstance(heading_deg, int | float):
            raise TypeError(f"heading_deg must be a number, got {heading_deg!r}")
        if not math.isfinite(heading_deg):
            raise ValueError(f"heading_deg must be finite, got {heading_deg!r}")
        self._heading_deg = float(heading_deg)
        self._heading_rad = math.radians(heading_deg)

    @property
    def armed(self) -> bool:
        """Motors armed."""
        return self._armed

    @property
    def landed(self) -> bool:
        """Resting on the ground."""
        return self._landed

    @property
    def mode(self) -> str:
        """One of: landed, takeoff, position, velocity, follow, landing."""
        return self._mode

    @property
    def time_s(self) -> float:
        """Simulation time of this vehicle."""
        return self._time_s

    def arm(self) -> None:
        """Arm the motors (idle on the ground until :meth:`takeoff`). Idempotent."""
        if self._armed:
            return
        self._armed = True
        self._fdm["fcs/fgw/armed"] = 1.0
        self._fdm["fcs/fgw/thrust-cmd-n"] = 0.0

    def disarm(self) -> None:
        """Stop the motors; refused in flight, as ArduPilot refuses. Idempotent on the ground."""
        if not self._landed:
            raise CommandRefused(f"{self.name}: cannot disarm in flight; land first")
        self._armed = False
        self._fdm["fcs/fgw/armed"] = 0.0

    def takeoff(self, alt_m: float) -> None:
        """Climb vertically to ``alt_m`` above ground (venue z), then hold position there.

        Requires the vehicle armed and landed (ArduPilot's NAV_TAKEOFF in GUIDED); an altitude
        outside the venue's band is clamped or refused as ``out_of_venue`` says.
        """
        (alt,) = _finite3((alt_m, 0.0, 0.0), "alt_m")[:1]
        if not self._armed:
            raise CommandRefused(f"{self.name}: cannot take off: not armed")
        if not self._landed:
            raise CommandRefused(f"{self.name}: cannot take off: already flying")
        x, y, z = self._read_position()
        _, _, alt = self._bounds.apply(x, y, alt, "alt_m")
        self._reset_controller(x, y, z)
        self._target = [x, y, alt]
        self._target_v = [0.0, 0.0, 0.0]
        self._mode = "takeoff"
        self._landed = False

    def land(self) -> None:
        """Descend where the vehicle is (``descent_rate_mps``, then ``land_speed_mps`` below
        ``land_slow_altitude_m``), detect touchdown and disarm, as ArduPilot's LAND mode."""
        if self._landed:
            return
        x, y, _ = self._pr
        self._target = [x, y, 0.0]
        self._target_v = [0.0, 0.0, 0.0]
        self._mode = "landing"
        self._landing_slow = False
        self._touchdown_s = 0.0

    def set_position_target(self, position_m: Sequence[float]) -> np.ndarray:
        """Fly to ``position_m`` (venue ENU metres) and hold there; returns the target used.

        NaN or infinite components raise ValueError naming ``position_m``; a target outside the
        venue is clamped or raises ValueError, as ``out_of_venue`` says. Refused when landed;
        during a take-off or a landing the new target takes over (the landing is abandoned).
        """
        x, y, z = _finite3(position_m, "position_m")
        x, y, z = self._bounds.apply(x, y, z, "position_m")
        self._require_flying("a position target")
        self._target = [x, y, z]
        self._target_v = [0.0, 0.0, 0.0]
        self._mode = "position"
        return np.array(self._target)

    def set_velocity_target(self, velocity_mps: Sequence[float]) -> np.ndarray:
        """Fly at ``velocity_mps`` (ENU m/s), clipped to the speed and climb/descent limits.

        Like ArduPilot's GUIDED velocity control the vehicle stops after
        ``limits.velocity_timeout_s`` without a new velocity target. The venue still bounds the
        flight: the path stops at its edge. Returns the velocity used.
        """
        vx, vy, vz = _finite3(velocity_mps, "velocity_mps")
        self._require_flying("a velocity target")
        lim = self.limits
        speed = math.hypot(vx, vy)
        if speed > lim.max_speed_mps:
            vx *= lim.max_speed_mps / speed
            vy *= lim.max_speed_mps / speed
        vz = min(max(vz, -lim.descent_rate_mps), lim.climb_rate_mps)
        self._target_v = [vx, vy, vz]
        self._vel_cmd_time_s = self._time_s
        self._mode = "velocity"
        return np.array(self._target_v)

    def follow(self, waypoints: Sequence[Waypoint]) -> None:
        """Fly timed waypoints: be at each ``position_m`` at its ``t_s`` (simulation time).

        As ns-3's WaypointMobilityModel the path is piecewise linear between waypoints, at each
        waypoint at its time, and stays at the last one; before the first waypoint it runs from
        where the vehicle is now. Waypoints at or before now are allowed (they place the path's
        present point, which the vehicle then flies to). Unlike ns-3's, whose speed jumps at a
        waypoint, each leg starts and ends at rest, accelerating and braking at 80 % of the
        vehicle's horizontal acceleration limit (a trapezoid in speed, as ArduPilot's waypoint
        navigation brakes into a sharp turn under WPNAV_ACCEL), so that a vehicle does not
        overshoot a waypoint, one on the venue's edge included; a leg too short for that in its
        time is flown at constant speed. The vehicle flies that moving target with its own
        dynamics and limits, so a leg faster than ``max_speed_mps`` is flown late. Times must
        strictly increase.
        """
        if not isinstance(waypoints, Sequence) or isinstance(waypoints, str):
            raise TypeError(f"waypoints must be a sequence of Waypoint, got {waypoints!r}")
        if not waypoints:
            raise ValueError("waypoints must not be empty")
        self._require_flying("waypoints")
        path: list[tuple[float, float, float, float]] = []
        default_z = self._target[2]
        for i, wp in enumerate(waypoints):
            if not isinstance(wp, Waypoint):
                raise TypeError(f"waypoints[{i}] must be a Waypoint, got {type(wp).__name__}")
            if path and wp.t_s <= path[-1][0]:
                raise ValueError(
                    f"waypoints[{i}].t_s = {wp.t_s:g} s must exceed waypoints[{i - 1}].t_s = "
                    f"{path[-1][0]:g} s (times strictly increase)"
                )
            pos = wp.position_m if len(wp.position_m) == 3 else (*wp.position_m, default_z)
            x, y, z = self._bounds.apply(*pos, name=f"waypoints[{i}].position_m")
            path.append((wp.t_s, x, y, z))
        if path[0][0] > self._time_s:
            path.insert(0, (self._time_s, self._pr[0], self._pr[1], self._pr[2]))
        self._waypoints = path
        accel = 0.8 * min(self.limits.max_accel_mps2, self._path_accel_cap)
        self._leg_profiles = [
            _trapezoid(
                math.dist(path[k - 1][1:3], path[k][1:3]), path[k][0] - path[k - 1][0], accel
            )
            for k in range(1, len(path))
        ]
        self._mode = "follow"
        self._update_follow_target()

    def _require_flying(self, what: str) -> None:
        if self._landed:
            raise CommandRefused(f"{self.name}: {what} needs the vehicle flying; take off first")

    # ------------------------------------------------------------------ stepping

    def advance(self, dt_s: float) -> None:
        """Integrate ``dt_s`` seconds of flight.

        JSBSim advances in whole steps of ``1 / sim_rate_hz``; a remainder is carried to the next
        call, so that many calls with an arbitrary ``dt_s`` (a wall-clock-driven SITL) keep
        :attr:`time_s` within one step of the time asked for.
        """
        if isinstance(dt_s, bool) or not isinstance(dt_s, int | float):
            raise TypeError(f"dt_s must be a number, got {dt_s!r}")
        if not math.isfinite(dt_s) or dt_s < 0.0:
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
        wanted = self._owed_steps + dt_s * self.sim_rate_hz
        n = int(math.floor(wanted + 1e-6))
        self._owed_steps = wanted - n
        self._steps(n)

    def _steps(self, n: int) -> None:
        if n <= 0:
            return
        if self._landed:
            # On the ground with the rotors stopped or idling nothing moves: skip the physics.
            self._time_s += n * self._dt_sim
            return
        run = self._run
        per = self._steps_per_control
        dt = self._dt_sim
        countdown = self._ctrl_countdown
        for i in range(n):
            if countdown == 0:
                self._ctrl_countdown = 0
                self._control()
                if self._landed:
                    self._time_s += dt * (n - i)
                    return
                countdown = per
            run()
            countdown -= 1
            self._time_s += dt
        self._ctrl_countdown = countdown

    def _read_position(self) -> tuple[float, float, float]:
        fdm = self._fdm
        return self.home.geodetic_rad_to_enu(
            fdm["position/lat-geod-rad"],
            fdm["position/long-gc-rad"],
            fdm["position/geod-alt-ft"] * M_PER_FT,
        )

    def _reset_controller(self, x: float, y: float, z: float) -> None:
        self._pr = [x, y, z]
        self._vr = [0.0, 0.0, 0.0]
        self._lagged = [x, y, 0.0, 0.0]
        self._ix = self._iy = self._iz = 0.0

    def _update_follow_target(self) -> None:
        path = self._waypoints
        t = self._time_s
        if t >= path[-1][0] or len(path) == 1:
            _, x, y, z = path[-1]
            self._target = [x, y, z]
            self._target_v = [0.0, 0.0, 0.0]
            return
        for k in range(1, len(path)):
            if t < path[k][0]:
                t0, x0, y0, z0 = path[k - 1]
                t1, x1, y1, z1 = path[k]
                span = t1 - t0
                f, rate = _leg_progress(self._leg_profiles[k - 1], t - t0, span)
                self._target = [x0 + f * (x1 - x0), y0 + f * (y1 - y0), z0 + f * (z1 - z0)]
                self._target_v = [rate * (x1 - x0), rate * (y1 - y0), rate * (z1 - z0)]
                return

    def _control(self) -> None:
        """One step of the Python loops: path shaping, tracking, lean angles and thrust."""
        fdm = self._fdm
        lim = self._limits
        g = self.gains
        dt = self._dt_ctrl
        x, y, z = self._read_position()
        vx = fdm["velocities/v-east-fps"] * M_PER_FT
        vy = fdm["velocities/v-north-fps"] * M_PER_FT
        vz = -fdm["velocities/v-down-fps"] * M_PER_FT
        phi = fdm["attitude/phi-rad"]
        theta = fdm["attitude/theta-rad"]
        psi = fdm["attitude/psi-rad"]
        if not math.isfinite(x + y + z + vx + vy + vz + phi + theta + psi):
            raise FlightModelError(
                f"{self.name}: JSBSim's state is no longer finite at t = {self._time_s:.3f} s "
                f"(position {x}, {y}, {z}; velocity {vx}, {vy}, {vz})"
            )
        mode = self._mode
        pr = self._pr
        vr = self._vr

        # --- targets for this step ---------------------------------------------------------
        if mode == "follow":
            self._update_follow_target()
        elif mode == "velocity" and self._time_s - self._vel_cmd_time_s > lim.velocity_timeout_s:
            # Stale velocity command: stop at the stopping point, as ArduPilot GUIDED does.
            sp = math.hypot(vr[0], vr[1])
            k = sp / (2.0 * lim.max_accel_mps2)
            sx, sy, sz = self._bounds.apply(
                pr[0] + vr[0] * k, pr[1] + vr[1] * k, pr[2], "stopping point"
            )
            self._target = [sx, sy, sz]
            self._target_v = [0.0, 0.0, 0.0]
            self._mode = mode = "position"
        tv = self._target_v
        agl = fdm["position/h-agl-ft"] * M_PER_FT

        # --- horizontal path: square-root shaper with speed and acceleration limits ---------
        # (never planned harder than 80 % of what the tilt limit can deliver, or the vehicle
        # falls behind its path and then overspeeds to catch up)
        a_max = min(lim.max_accel_mps2, self._path_accel_cap)
        if mode == "velocity":
            ex = ey = 0.0
        else:
            ex = self._target[0] - pr[0]
            ey = self._target[1] - pr[1]
        d = math.hypot(ex, ey)
        vdx, vdy = tv[0], tv[1]
        if d > 1e-9:
            kp = g.path_pos_p
            lin = a_max / (kp * kp)
            s = math.sqrt(2.0 * a_max * (d - 0.5 * lin)) if d > lin else kp * d
            vdx += s * ex / d
            vdy += s * ey / d
        sp = math.hypot(vdx, vdy)
        if sp > lim.max_speed_mps:
            vdx *= lim.max_speed_mps / sp
            vdy *= lim.max_speed_mps / sp
        dvx = vdx - vr[0]
        dvy = vdy - vr[1]
        dv = math.hypot(dvx, dvy)
        if dv > a_max * dt:
            dvx *= a_max * dt / dv
            dvy *= a_max * dt / dv
        arx = dvx / dt
        ary = dvy / dt

        # --- vertical path ------------------------------------------------------------------
        az_max = lim.max_accel_z_mps2
        if mode == "landing":
            if not self._landing_slow and agl < lim.land_slow_altitude_m:
                self._landing_slow = True
            vdz = -(lim.land_speed_mps if self._landing_slow else lim.descent_rate_mps)
        else:
            vdz = tv[2]
            if mode != "velocity":
                ez = self._target[2] - pr[2]
                kz = g.pos_z_p
                lin = az_max / (kz * kz)
                aez = abs(ez)
                s = math.sqrt(2.0 * az_max * (aez - 0.5 * lin)) if aez > lin else kz * aez
                vdz += s if ez > 0 else -s
        vdz = min(max(vdz, -lim.descent_rate_mps), lim.climb_rate_mps)
        dvz = vdz - vr[2]
        if abs(dvz) > az_max * dt:
            dvz = az_max * dt if dvz > 0 else -az_max * dt
        arz = dvz / dt

        # integrate the path
        pr[0] += (vr[0] + 0.5 * arx * dt) * dt
        pr[1] += (vr[1] + 0.5 * ary * dt) * dt
        pr[2] += (vr[2] + 0.5 * arz * dt) * dt
        vr[0] += arx * dt
        vr[1] += ary * dt
        vr[2] += arz * dt
        # leash: the path never leads the vehicle by more than leash_m
        lx, ly, lz = pr[0] - x, pr[1] - y, pr[2] - z
        lead = math.sqrt(lx * lx + ly * ly + lz * lz)
        if lead > g.leash_m:
            f = g.leash_m / lead
            pr[0], pr[1], pr[2] = x + lx * f, y + ly * f, z + lz * f
        # vertically the leash is short (thrust, not tilt, closes it), and during a take-off
        # the path waits for the vehicle to leave the ground
        zl = _TAKEOFF_LEASH_M if mode == "takeoff" else g.leash_z_m
        if pr[2] - z > zl:
            pr[2] = z + zl
            vr[2] = min(vr[2], max(vz, 0.0))
        elif z - pr[2] > zl:
            pr[2] = z - zl
        # the venue bounds the path (velocity mode can push at its edge); its altitude floor
        # applies to setpoints, not to take-off and landing
        venue = self.venue
        if venue is not None:
            if not 0.0 <= pr[0] <= venue.width_m:
                pr[0] = min(max(pr[0], 0.0), venue.width_m)
                vr[0] = 0.0
            if not 0.0 <= pr[1] <= venue.height_m:
                pr[1] = min(max(pr[1], 0.0), venue.height_m)
                vr[1] = 0.0
            floor = -math.inf if mode in ("takeoff", "landing") else venue.min_altitude_m
            if not floor <= pr[2] <= venue.max_altitude_m:
                pr[2] = min(max(pr[2], floor), venue.max_altitude_m)
                vr[2] = 0.0

        # --- tracking: position P -> velocity PI -> acceleration ---------------------------
        # Horizontally the path's acceleration is fed forward and the vehicle is compared with
        # the path passed through the lean lag (what an ideal airframe, fed that acceleration,
        # flies), so the loops do not mistake the lag for an error, integrate it and overshoot;
        # the velocity demand itself respects the speed, climb and descent limits.
        m = self._lagged
        al = self._lag_alpha
        m[0] += al * (pr[0] - m[0])
        m[1] += al * (pr[1] - m[1])
        m[2] += al * (vr[0] - m[2])
        m[3] += al * (vr[1] - m[3])
        vcx = m[2] + g.pos_xy_p * (m[0] - x)
        vcy = m[3] + g.pos_xy_p * (m[1] - y)
        vc = math.hypot(vcx, vcy)
        if vc > lim.max_speed_mps:
            vcx *= lim.max_speed_mps / vc
            vcy *= lim.max_speed_mps / vc
        vcz = vr[2] + g.pos_z_p * (pr[2] - z)
        vcz = min(max(vcz, -lim.descent_rate_mps), lim.climb_rate_mps)
        evx = vcx - vx
        evy = vcy - vy
        evz = vcz - vz
        acx = arx + g.vel_xy_p * evx + self._ix
        acy = ary + g.vel_xy_p * evy + self._iy
        acz = arz + g.vel_z_p * evz + self._iz

        grav = self._gravity_mps2
        up = grav + acz
        up = min(max(up, 0.3 * grav), 0.9 * _THRUST_MAX_N / _MASS_KG)
        ah_max = up * self._tan_tilt
        ah = math.hypot(acx, acy)
        saturated = ah > ah_max
        if saturated:
            acx *= ah_max / ah
            acy *= ah_max / ah
        else:
            imax = g.vel_xy_imax_mps2
            self._ix = min(max(self._ix + g.vel_xy_i * evx * dt, -imax), imax)
            self._iy = min(max(self._iy + g.vel_xy_i * evy * dt, -imax), imax)
        izmax = g.vel_z_imax_mps2
        if agl > 2.0 * _GROUND_CG_HEIGHT_M:  # no wind-up while the skids still touch
            self._iz = min(max(self._iz + g.vel_z_i * evz * dt, -izmax), izmax)

        # --- acceleration -> lean angles (heading frame) and collective thrust --------------
        cpsi = math.cos(psi)
        spsi = math.sin(psi)
        a_fwd = acy * cpsi + acx * spsi
        a_rgt = -acy * spsi + acx * cpsi
        pitch_cmd = math.atan2(-a_fwd, up)
        roll_cmd = math.atan2(a_rgt * math.cos(pitch_cmd), up)
        tilt_c = max(math.cos(phi) * math.cos(theta), 0.5)
        thrust = _MASS_KG * up / tilt_c
        if mode == "landing" and agl < _TOUCHDOWN_AGL_M:
            self._touchdown_s += dt
            if self._touchdown_s >= _TOUCHDOWN_HOLD_S and abs(vz) < 0.3:
                self._touch_down()
                return
        fdm["fcs/fgw/roll-cmd-rad"] = roll_cmd
        fdm["fcs/fgw/pitch-cmd-rad"] = pitch_cmd
        fdm["fcs/fgw/heading-cmd-rad"] = self._heading_rad
        fdm["fcs/fgw/thrust-cmd-n"] = min(thrust, _THRUST_MAX_N)

        if mode == "takeoff" and abs(self._target[2] - z) < _TAKEOFF_DONE_M:
            self._mode = "position"

    def _touch_down(self) -> None:
        fdm = self._fdm
        self._landed = True
        self._armed = False
        self._mode = "landed"
        fdm["fcs/fgw/armed"] = 0.0
        fdm["fcs/fgw/thrust-cmd-n"] = 0.0
        fdm["fcs/fgw/roll-cmd-rad"] = 0.0
        fdm["fcs/fgw/pitch-cmd-rad"] = 0.0
        # Let the airframe come to rest on its skids before the physics is frozen (bookkeeping
        # outside the vehicle's clock: a landed vehicle does not move, so no one can tell).
        for _ in range(int(0.5 * self.sim_rate_hz)):
            self._run()
        x, y, z = self._read_position()
        self._reset_controller(x, y, z)
        self._target = [x, y, z]
        self._target_v = [0.0, 0.0, 0.0]

    # ------------------------------------------------------------------ state

    def position_m(self) -> tuple[float, float, float]:
        """The true venue ENU position as a tuple (cheaper than :attr:`state`)."""
        return self._read_position()

    @property
    def state(self) -> VehicleState:
        """The true state now."""
        fdm = self._fdm
        x, y, z = self._read_position()
        vel = (
            fdm["velocities/v-east-fps"] * M_PER_FT,
            fdm["velocities/v-north-fps"] * M_PER_FT,
            -fdm["velocities/v-down-fps"] * M_PER_FT,
        )
        if self._landed:
            vel = (0.0, 0.0, 0.0)
        target = None if self._mode in ("velocity", "landed") else np.array(self._target)
        return VehicleState(
            time_s=self._time_s,
            position_m=np.array((x, y, z)),
            velocity_mps=np.array(vel),
            attitude_rad=(
                fdm["attitude/phi-rad"],
                fdm["attitude/theta-rad"],
                math.remainder(fdm["attitude/psi-rad"], 2.0 * math.pi),
            ),
            angular_rate_rps=(
                fdm["velocities/p-rad_sec"],
                fdm["velocities/q-rad_sec"],
                fdm["velocities/r-rad_sec"],
            ),
            armed=self._armed,
            landed=self._landed,
            mode=self._mode,
            altitude_agl_m=fdm["position/h-agl-ft"] * M_PER_FT,
            target_m=target,
            geodetic=(
                fdm["position/lat-geod-deg"],
                fdm["position/long-gc-deg"],
                fdm["position/geod-alt-ft"] * M_PER_FT,
            ),
            airspeed_mps=0.0 if self._landed else fdm["velocities/vt-fps"] * M_PER_FT,
            throttle=sum(fdm[f"fcs/fgw/{r}-thrust-n"] for r in ("fr", "al", "fl", "ar"))
            / _THRUST_MAX_N,
        )

    def __repr__(self) -> str:
        x, y, z = self._read_position()
        return (
            f"Multirotor(name={self.name!r}, t={self._time_s:.2f} s, mode={self._mode}, "
            f"position=({x:.1f}, {y:.1f}, {z:.1f}) m)"
        )
