"""A JSBSim multirotor flown to position, velocity or timed-waypoint targets: its commands,
its stepping and its true state.

The split (docs/flight.md, "Architecture"): JSBSim integrates the six-degree-of-freedom
dynamics of ``fgw_quad`` at ``sim_rate_hz`` and runs, in C++ at that rate, the attitude and
body-rate loops, the mixer and the rotor lags. At ``control_rate_hz`` the position controller
(:mod:`fgw_service.flight.controller`, what ArduPilot's AC_WPNav and AC_PosControl do) turns the
target into lean angles and a collective thrust.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fgw_service.flight import controller as ctl
from fgw_service.flight.controller import Mode
from fgw_service.flight.frames import GeoFrame
from fgw_service.flight.jsbsim_model import FT_PER_M, M_PER_FT, airframe, new_fdm
from fgw_service.flight.settings import (
    ControllerGains,
    FlightLimits,
    OutOfVenue,
    Venue,
    Waypoint,
    WindSettings,
)

__all__ = [
    "Multirotor",
    "Mode",
    "VehicleState",
    "Waypoint",
    "CommandRefused",
    "FlightModelError",
]

#: fgw_quad's figures, read from its model file (models/aircraft/fgw_quad/fgw_quad.xml)
_AIRFRAME = airframe()
_THRUST_PROPS = tuple(f"fcs/fgw/{r}-thrust-n" for r in _AIRFRAME.rotors)
_VELOCITY = ctl.CODE[Mode.VELOCITY]
# Multirotor._control unpacks the controller's output in its slots' order
if (ctl.O_ROLL, ctl.O_PITCH, ctl.O_THRUST, ctl.O_RESULT, ctl.O_REST, ctl.O_WAKE_S) != tuple(
    range(ctl.N_OUT)
):
    raise ImportError("the controller's output slots are not in the order _control reads")
_FOLLOW = ctl.CODE[Mode.FOLLOW]
# A vehicle the controller finds at rest for this many control periods in a row, with its body
# rates within _REST_RPS, stops integrating until its next command (Multirotor, rest_skipping).
_REST_PERIODS = 80
_REST_RPS = 1e-6
# rounds of trimming an airborne start (read, trim, spin the rotors 0.3 s to it): one leaves
# less than 3e-7 m of start transient (docs/flight.md, "Speed")
_TRIM_ROUNDS = 1


class CommandRefused(RuntimeError):
    """A command the vehicle cannot carry out in its present state (the reason is the message)."""


class FlightModelError(RuntimeError):
    """The flight model's state stopped being finite: the vehicle cannot be flown on."""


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
        mode: what the vehicle is doing (:class:`Mode`, a string enum: "landed",
            "takeoff", "position", "velocity", "follow" or "landing").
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
    mode: Mode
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
        rest_skipping: a vehicle at rest (holding a fixed target with no waypoint due, settled
            on it to a micrometre, in still air) stops integrating until its next command:
            only its clock moves, and its state is what integration would keep within a
            micrometre (docs/flight.md, "Speed"). False integrates every step.
        trim: an airborne start hovers in trim (:meth:`_trim_hover`), not sagging by some
            millimetres while the integrators learn the Earth's rotation; False starts with
            the integrators at zero, as before issue 15.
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
        rest_skipping: bool = True,
        trim: bool = True,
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
        self.rest_skipping = bool(rest_skipping)
        self.trim = bool(trim)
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
        self._fdm = new_fdm(self._dt_sim)
        self._run = self._fdm.run
        # the controller's buffer: its state, parameters, measurement and output are views
        self._w, self._c, self._p, self._m, self._out = ctl.buffer()
        # JSBSim's properties the loop reads and writes, as nodes (no path lookup per access)
        node = self._fdm.get_property_manager().get_node
        self._ecef = tuple(node(f"position/ecef-{a}-ft", False).get_double_value for a in "xyz")
        self._ned = tuple(
            node(f"velocities/v-{a}-fps", False).get_double_value for a in ("north", "east", "down")
        )
        self._attitude = tuple(
            node(f"attitude/{a}-rad", False).get_double_value for a in ("phi", "theta", "psi")
        )
        self._agl = node("position/h-agl-ft", False).get_double_value
        self._set_roll, self._set_pitch, self._set_heading, self._set_thrust = (
            node(f"fcs/fgw/{a}", False).set_double_value
            for a in ("roll-cmd-rad", "pitch-cmd-rad", "heading-cmd-rad", "thrust-cmd-n")
        )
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
        """Put the vehicle back at a start, re-using the loaded JSBSim model (about a third of
        a new vehicle's time: ``benchmarks/flight.py``'s reset row, docs/flight.md, "Speed").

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
            z = _AIRFRAME.skid_height_m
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

        self._set_parameters()
        ctl.anchor(self._p, tuple(get() for get in self._ecef), (x, y, z))
        self._time_s = 0.0
        self._owed_steps = 0.0
        self._ctrl_countdown = 0
        # the controller's state, the measurement and output it exchanges with the vehicle,
        # the waypoint path (t_s, x, y, z) and its legs' profiles
        self._c[:] = ctl.new_state(x, y, z, Mode.POSITION if airborne else Mode.LANDED)
        self._path = np.zeros((1, 4))
        self._legs = np.zeros((0, 3))
        self._vel_cmd_time_s = 0.0
        self._may_rest = self.rest_skipping and not self.wind.enabled
        self._wake()
        if airborne:
            self._armed = True
            self._landed = False
            # Spin the rotors up to hover thrust without moving (integration suspended), so an
            # airborne start does not sag while the rotor lags charge; then trim.
            fdm["fcs/fgw/armed"] = 1.0
            fdm["fcs/fgw/heading-cmd-rad"] = self._heading_rad
            fdm["fcs/fgw/thrust-cmd-n"] = _AIRFRAME.mass_kg * self._gravity_mps2
            fdm.suspend_integration()
            for _ in range(int(0.3 * self.sim_rate_hz)):
                self._run()
            if self.trim:
                self._trim_hover()
            fdm.resume_integration()
            if self.trim:
                fdm.run_ic()
        else:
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

    def _trim_hover(self) -> None:
        """Start the hover in trim: the velocity loops' integrators at what holding still takes.

        Gravity (``accelerations/gravity-ft_sec2``) is not all a hovering vehicle feels: the
        Earth's rotation takes some 0.019 m/s^2 off it at the venue's latitude, and the rotors
        lag their command. Left to the integrators, that bias sags the vehicle by millimetres
        over its first seconds. Here JSBSim's own acceleration at the spun-up thrust (read with
        the integration suspended) gives the trim: the thrust that cancels it, and the
        integrators that command that thrust with zero errors; the rotors are then spun to it.
        """
        fdm = self._fdm
        mass = _AIRFRAME.mass_kg
        grav = self._gravity_mps2
        for _ in range(_TRIM_ROUNDS):  # the rotors converge on the trimmed thrust
            thrust = sum(fdm[prop] for prop in _THRUST_PROPS)
            fwd = fdm["accelerations/udot-ft_sec2"] * M_PER_FT
            rgt = fdm["accelerations/vdot-ft_sec2"] * M_PER_FT
            down = fdm["accelerations/wdot-ft_sec2"] * M_PER_FT
            cpsi, spsi = math.cos(self._heading_rad), math.sin(self._heading_rad)
            c = self._c
            c[ctl.INTEG] -= fwd * spsi + rgt * cpsi  # east
            c[ctl.INTEG + 1] -= fwd * cpsi - rgt * spsi  # north
            c[ctl.INTEG + 2] = (thrust + mass * down) / mass - grav
            fdm["fcs/fgw/thrust-cmd-n"] = mass * (grav + c[ctl.INTEG + 2])
            for _ in range(int(0.3 * self.sim_rate_hz)):
                self._run()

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
        if hasattr(self, "_gravity_mps2"):
            self._set_parameters()
            self._wake()

    def _set_parameters(self) -> None:
        p = ctl.parameters(
            self._limits,
            self.gains,
            self.venue,
            _AIRFRAME,
            self._dt_ctrl,
            self._gravity_mps2,
            self.home,
        )
        # the venue frame's anchor stays (set by reset)
        p[ctl.P_ORIGIN : ctl.P_ORIGIN + 3] = self._p[ctl.P_ORIGIN : ctl.P_ORIGIN + 3]
        self._p[:] = p

    def set_heading_target(self, heading_deg: float) -> None:
        """Turn to and hold ``heading_deg`` (clockwise from north) at the yaw-rate limit."""
        if isinstance(heading_deg, bool) or not isinstance(heading_deg, int | float):
            raise TypeError(f"heading_deg must be a number, got {heading_deg!r}")
        if not math.isfinite(heading_deg):
            raise ValueError(f"heading_deg must be finite, got {heading_deg!r}")
        self._heading_deg = float(heading_deg)
        self._heading_rad = math.radians(heading_deg)
        self._wake()

    @property
    def armed(self) -> bool:
        """Motors armed."""
        return self._armed

    @property
    def landed(self) -> bool:
        """Resting on the ground."""
        return self._landed

    @property
    def mode(self) -> Mode:
        """What the vehicle is doing: landed, takeoff, position, velocity, follow, landing."""
        return ctl.MODES[int(self._c[ctl.MODE])]

    def _set_mode(self, mode: Mode) -> None:
        """Every command ends in a mode: a vehicle at rest flies again."""
        self._c[ctl.MODE] = ctl.CODE[mode]
        self._wake()

    def _wake(self) -> None:
        self._resting = False
        self._rest_periods = 0
        self._wake_s = math.inf

    @property
    def resting(self) -> bool:
        """At rest and not integrating (see ``rest_skipping``)."""
        return self._resting

    def _set_target(self, x: float, y: float, z: float, mode: Mode) -> None:
        """Fly to (x, y, z) and stop there. The target held already is no new command (nothing
        would change): a vehicle settling on it, or resting on it, goes on doing so."""
        c = self._c
        if (
            c[ctl.MODE] == ctl.CODE[mode]
            and (c[ctl.TARGET], c[ctl.TARGET + 1], c[ctl.TARGET + 2]) == (x, y, z)
            and not c[ctl.TARGET_V : ctl.TARGET_V + 3].any()
        ):
            return
        c[ctl.TARGET], c[ctl.TARGET + 1], c[ctl.TARGET + 2] = x, y, z
        c[ctl.TARGET_V] = c[ctl.TARGET_V + 1] = c[ctl.TARGET_V + 2] = 0.0
        self._set_mode(mode)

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
        self._c[:] = ctl.new_state(x, y, z, Mode.TAKEOFF)
        self._set_target(x, y, alt, Mode.TAKEOFF)
        self._landed = False

    def land(self) -> None:
        """Descend where the vehicle is (``descent_rate_mps``, then ``land_speed_mps`` below
        ``land_slow_altitude_m``), detect touchdown and disarm, as ArduPilot's LAND mode."""
        if self._landed:
            return
        c = self._c
        self._set_target(c[ctl.PR], c[ctl.PR + 1], 0.0, Mode.LANDING)
        c[ctl.LANDING_SLOW] = 0.0
        c[ctl.TOUCHDOWN_S] = 0.0

    def set_position_target(self, position_m: Sequence[float]) -> np.ndarray:
        """Fly to ``position_m`` (venue ENU metres) and hold there; returns the target used.

        NaN or infinite components raise ValueError naming ``position_m``; a target outside the
        venue is clamped or raises ValueError, as ``out_of_venue`` says. Refused when landed;
        during a take-off or a landing the new target takes over (the landing is abandoned).
        """
        x, y, z = _finite3(position_m, "position_m")
        x, y, z = self._bounds.apply(x, y, z, "position_m")
        self._require_flying("a position target")
        self._set_target(x, y, z, Mode.POSITION)
        return np.array((x, y, z))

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
        c = self._c
        c[ctl.TARGET_V], c[ctl.TARGET_V + 1], c[ctl.TARGET_V + 2] = vx, vy, vz
        self._vel_cmd_time_s = self._time_s
        self._set_mode(Mode.VELOCITY)
        return np.array((vx, vy, vz))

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
        c = self._c
        default_z = c[ctl.TARGET + 2]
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
            path.insert(0, (self._time_s, c[ctl.PR], c[ctl.PR + 1], c[ctl.PR + 2]))
        accel = 0.8 * self._p[ctl.P_A_MAX]
        legs = [
            ctl.leg_profile(
                math.dist(path[k - 1][1:3], path[k][1:3]), path[k][0] - path[k - 1][0], accel
            )
            for k in range(1, len(path))
        ]
        self._path = np.array(path, dtype=float)
        self._legs = np.array(legs, dtype=float).reshape(-1, 3)
        self._set_mode(Mode.FOLLOW)
        ctl.follow_target(c, self._path, self._legs, self._time_s)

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
        t = self._time_s
        done = 0
        while done < n:
            if self._resting:  # from this step on (the last commands written, the state kept)
                self._time_s = t
                rested = self._rest(n - done)
                countdown = (countdown - rested) % per
                t = self._time_s
                done += rested
                continue
            if countdown == 0:
                self._time_s = t
                self._control()
                if self._landed:
                    self._time_s = t + dt * (n - done)
                    return
                countdown = per
                continue  # the vehicle may have come to rest
            k = min(countdown, n - done)
            for _ in range(k):
                run()
                t += dt
            countdown -= k
            done += k
        self._time_s = t
        self._ctrl_countdown = countdown

    def _rest(self, n: int) -> int:
        """Up to ``n`` steps at rest: the clock advances as integrating would advance it (step
        by step, the same float sums), the state stays. At the end of a hover leg the vehicle
        wakes (the next leg is due); returns the steps rested."""
        t = self._time_s
        dt = self._dt_sim
        wake = self._wake_s
        for i in range(n):
            if t >= wake:
                self._wake()
                self._time_s = t
                return i
            t += dt
        self._time_s = t
        return n

    def _read_position(self) -> tuple[float, float, float]:
        x, y, z = self._ecef
        return ctl.venue_position(self._p, x(), y(), z())

    def _control(self) -> None:
        """One control period: read the true state, run the position controller on it and
        command JSBSim's attitude loops (or stop the motors once landed)."""
        mode = self._c[ctl.MODE]
        if (
            mode == _VELOCITY
            and self._time_s - self._vel_cmd_time_s > self._limits.velocity_timeout_s
        ):
            self._stop_at_stopping_point()
            mode = self._c[ctl.MODE]
        ex, ey, ez = self._ecef
        vn, ve, vd = self._ned
        phi, theta, psi = self._attitude
        if mode == _FOLLOW:
            ok = ctl.step_following(
                self._w, self._path, self._legs, ex(), ey(), ez(), vn(), ve(), vd(), phi(),
                theta(), psi(), self._agl(), self._time_s
            )  # fmt: skip
        else:
            ok = ctl.step_holding(
                self._w, ex(), ey(), ez(), vn(), ve(), vd(), phi(), theta(), psi(), self._agl(),
                self._time_s
            )  # fmt: skip
        if not ok:
            s = self._fdm
            raise FlightModelError(
                f"{self.name}: JSBSim's state is no longer finite at t = {self._time_s:.3f} s "
                f"(position {self._read_position()}; velocity "
                f"{s['velocities/v-north-fps']}, {s['velocities/v-east-fps']} ft/s N, E)"
            )
        roll, pitch, thrust, result, rest, wake_s = self._out.tolist()
        if result == ctl.TOUCHED_DOWN:
            self._touch_down()
            return
        self._set_roll(roll)
        self._set_pitch(pitch)
        self._set_heading(self._heading_rad)
        self._set_thrust(thrust)
        if rest and self._may_rest:
            self._rest_periods += 1
            if self._rest_periods >= _REST_PERIODS and self._rates_at_rest():
                self._resting = True
                self._wake_s = wake_s
        else:
            self._rest_periods = 0

    def _rates_at_rest(self) -> bool:
        fdm = self._fdm
        return all(abs(fdm[f"velocities/{r}-rad_sec"]) <= _REST_RPS for r in ("p", "q", "r"))

    def _stop_at_stopping_point(self) -> None:
        """A stale velocity command: stop at the stopping point, as ArduPilot GUIDED does."""
        c = self._c
        vx, vy = c[ctl.VR], c[ctl.VR + 1]
        k = math.hypot(vx, vy) / (2.0 * self._limits.max_accel_mps2)
        x, y, z = self._bounds.apply(
            c[ctl.PR] + vx * k, c[ctl.PR + 1] + vy * k, c[ctl.PR + 2], "stopping point"
        )
        self._set_target(x, y, z, Mode.POSITION)

    def _touch_down(self) -> None:
        fdm = self._fdm
        self._landed = True
        self._armed = False
        fdm["fcs/fgw/armed"] = 0.0
        fdm["fcs/fgw/thrust-cmd-n"] = 0.0
        fdm["fcs/fgw/roll-cmd-rad"] = 0.0
        fdm["fcs/fgw/pitch-cmd-rad"] = 0.0
        # Let the airframe come to rest on its skids before the physics is frozen (bookkeeping
        # outside the vehicle's clock: a landed vehicle does not move, so no one can tell).
        for _ in range(int(0.5 * self.sim_rate_hz)):
            self._run()
        x, y, z = self._read_position()
        self._c[:] = ctl.new_state(x, y, z, Mode.LANDED)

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
        mode = self.mode
        c = self._c
        target = (
            None
            if mode in (Mode.VELOCITY, Mode.LANDED)
            else np.array(c[ctl.TARGET : ctl.TARGET + 3])
        )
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
            mode=mode,
            altitude_agl_m=fdm["position/h-agl-ft"] * M_PER_FT,
            target_m=target,
            geodetic=(
                fdm["position/lat-geod-deg"],
                fdm["position/long-gc-deg"],
                fdm["position/geod-alt-ft"] * M_PER_FT,
            ),
            airspeed_mps=0.0 if self._landed else fdm["velocities/vt-fps"] * M_PER_FT,
            throttle=sum(fdm[prop] for prop in _THRUST_PROPS) / _AIRFRAME.thrust_max_n,
        )

    def __repr__(self) -> str:
        x, y, z = self._read_position()
        return (
            f"Multirotor(name={self.name!r}, t={self._time_s:.2f} s, mode={self.mode}, "
            f"position=({x:.1f}, {y:.1f}, {z:.1f}) m)"
        )
