"""The position controller of a multirotor: what ArduPilot's AC_WPNav and AC_PosControl do.

A kinematic path to the target within the :class:`FlightLimits` (speed, acceleration, climb and
descent rates), tracked by position-P / velocity-PI loops whose acceleration becomes a lean
angle (at most ``max_tilt_deg``) and a collective thrust for JSBSim's attitude loops
(docs/flight.md, "Architecture"). One control step (:func:`control_step`) is a short list of
named steps, as ArduPilot's ``SIM_Multicopter::update()`` reads::

    update_follow_target   (timed waypoints: where the path's target is now)
    shape_horizontal       (square-root shaper, speed and acceleration limits)
    shape_vertical         (the same vertically; the landing descent)
    advance_path           (integrate the planned path)
    keep_on_leash          (the path never leads the vehicle far)
    keep_in_venue          (the venue bounds the path)
    track                  (position P -> velocity PI -> acceleration)
    lean_and_thrust        (acceleration -> roll, pitch, collective thrust)
    hold_until, at_rest    (settled on a target that holds: the vehicle may stop integrating)

The steps are compiled with numba (they ran interpreted until issue 15, at half the env's
cost): the controller's state, parameters, measurement and output are flat float64 arrays
whose slots are named below, in one buffer. :func:`step_holding` (and :func:`step_following`)
takes JSBSim's raw readings (ECEF feet, NED feet per second), so that a control period costs
one compiled call between the property reads and writes; :func:`venue_position` is the one
conversion of JSBSim's ECEF position to the venue frame.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np
from numba import njit

from fgw_service.flight.frames import GeoFrame
from fgw_service.flight.jsbsim_model import M_PER_FT, Airframe
from fgw_service.flight.settings import ControllerGains, FlightLimits, Venue

__all__ = [
    "Mode",
    "leg_profile",
    "new_state",
    "parameters",
    "anchor",
    "control_step",
    "buffer",
    "step_following",
    "step_holding",
    "follow_target",
    "venue_position",
]


class Mode(StrEnum):
    """What the vehicle is doing (``VehicleState.mode``)."""

    LANDED = "landed"
    TAKEOFF = "takeoff"
    POSITION = "position"
    VELOCITY = "velocity"
    FOLLOW = "follow"
    LANDING = "landing"


#: each mode's number in the controller's state (its ``MODE`` slot)
CODE = {mode: float(i) for i, mode in enumerate(Mode)}
MODES = tuple(Mode)
_TAKEOFF = CODE[Mode.TAKEOFF]
_POSITION = CODE[Mode.POSITION]
_VELOCITY = CODE[Mode.VELOCITY]
_FOLLOW = CODE[Mode.FOLLOW]
_LANDING = CODE[Mode.LANDING]

# Controller thresholds of the take-off and landing (not ArduPilot parameters).
TOUCHDOWN_AGL_M = 0.25
TOUCHDOWN_HOLD_S = 0.5
TAKEOFF_DONE_M = 0.5
TAKEOFF_LEASH_M = 0.5

# --- the state's slots -----------------------------------------------------------------------
PR = 0  # the planned path's position x, y, z (3 slots)
VR = 3  # its velocity (3)
LAG = 6  # the path through the lean lag: x, y, vx, vy (4)
INTEG = 10  # the velocity loops' integrators x, y, z (3)
TARGET = 13  # the target position (3)
TARGET_V = 16  # the target's velocity (3)
TOUCHDOWN_S = 19  # time spent below the touchdown height while landing
LANDING_SLOW = 20  # 1 once a landing has slowed to land_speed_mps
MODE = 21  # CODE[mode]
N_STATE = 22

# --- the parameters' slots -------------------------------------------------------------------
P_DT = 0  # the control period
P_A_MAX = 1  # the path's horizontal acceleration: the limit, at most 80 % of the tilt's
P_AZ_MAX = 2
P_MAX_SPEED = 3
P_CLIMB = 4
P_DESCENT = 5
P_LAND_SPEED = 6
P_LAND_SLOW_ALT = 7
P_TAN_TILT = 8
P_PATH_POS_P = 9
P_POS_XY_P = 10
P_VEL_XY_P = 11
P_VEL_XY_I = 12
P_VEL_XY_IMAX = 13
P_POS_Z_P = 14
P_VEL_Z_P = 15
P_VEL_Z_I = 16
P_VEL_Z_IMAX = 17
P_LEASH = 18
P_LEASH_Z = 19
P_LAG_ALPHA = 20
P_GRAVITY = 21
P_MASS = 22
P_THRUST_MAX = 23
P_SKID = 24
P_VENUE = 25  # 1 with a venue, 0 without
P_WIDTH = 26
P_HEIGHT = 27
P_MIN_ALT = 28
P_MAX_ALT = 29
P_ORIGIN = 30  # the venue origin in JSBSim's ECEF frame, metres (3; see anchor())
P_ROT = 33  # ECEF -> venue ENU rotation, row-major (9)
N_PARAMS = 42

# --- the measurement's slots (venue ENU) -----------------------------------------------------
M_X, M_Y, M_Z, M_VX, M_VY, M_VZ, M_PHI, M_THETA, M_PSI, M_AGL, M_TIME = range(11)
N_MEASURED = 11

# --- the outputs: roll, pitch, thrust commands; RESULT says what happened --------------------
O_ROLL, O_PITCH, O_THRUST, O_RESULT, O_REST, O_WAKE_S = range(6)
N_OUT = 6
FLYING = 0.0
TOUCHED_DOWN = 1.0  # the landing is over: the caller stops the motors
TAKEOFF_DONE = 2.0  # the take-off altitude is reached: position mode from now on

# At rest (O_REST): holding a fixed target with no waypoint due, the planned path settled on it
# (to REST_PATH_M, which it reaches exactly in practice) and the vehicle within REST_M and
# REST_MPS of it. A hovering vehicle converges to JSBSim's noise floor (~2e-8 m, ~2e-8 m/s);
# what integration would still move it from there is below these figures.
REST_M = 1e-6
REST_MPS = 1e-6
REST_PATH_M = 1e-9


# the parameters read as they are from the limits and the gains
_FROM_LIMITS = (
    (P_AZ_MAX, "max_accel_z_mps2"),
    (P_MAX_SPEED, "max_speed_mps"),
    (P_CLIMB, "climb_rate_mps"),
    (P_DESCENT, "descent_rate_mps"),
    (P_LAND_SPEED, "land_speed_mps"),
    (P_LAND_SLOW_ALT, "land_slow_altitude_m"),
)
_FROM_GAINS = (
    (P_PATH_POS_P, "path_pos_p"),
    (P_POS_XY_P, "pos_xy_p"),
    (P_VEL_XY_P, "vel_xy_p"),
    (P_VEL_XY_I, "vel_xy_i"),
    (P_VEL_XY_IMAX, "vel_xy_imax_mps2"),
    (P_POS_Z_P, "pos_z_p"),
    (P_VEL_Z_P, "vel_z_p"),
    (P_VEL_Z_I, "vel_z_i"),
    (P_VEL_Z_IMAX, "vel_z_imax_mps2"),
    (P_LEASH, "leash_m"),
    (P_LEASH_Z, "leash_z_m"),
)


def new_state(x: float, y: float, z: float, mode: Mode) -> np.ndarray:
    """A controller at rest at (x, y, z): the path there, no integral, the target there."""
    c = np.zeros(N_STATE)
    c[PR], c[PR + 1], c[PR + 2] = x, y, z
    c[LAG], c[LAG + 1] = x, y
    c[TARGET], c[TARGET + 1], c[TARGET + 2] = x, y, z
    c[MODE] = CODE[mode]
    return c


def parameters(
    limits: FlightLimits,
    gains: ControllerGains,
    venue: Venue | None,
    airframe: Airframe,
    dt_s: float,
    gravity_mps2: float,
    home: GeoFrame,
) -> np.ndarray:
    """The controller's parameters as its step functions read them (the venue frame's anchor
    still to be set by :func:`anchor`)."""
    tan_tilt = math.tan(math.radians(limits.max_tilt_deg))
    # never planned harder than 80 % of what the tilt limit can deliver, or the vehicle falls
    # behind its path and then overspeeds to catch up
    path_accel_cap = 0.8 * 9.80665 * tan_tilt
    p = np.zeros(N_PARAMS)
    p[P_DT] = dt_s
    p[P_A_MAX] = min(limits.max_accel_mps2, path_accel_cap)
    p[P_TAN_TILT] = tan_tilt
    for slot, name in _FROM_LIMITS:
        p[slot] = getattr(limits, name)
    for slot, name in _FROM_GAINS:
        p[slot] = getattr(gains, name)
    p[P_LAG_ALPHA] = 1.0 - math.exp(-dt_s / gains.lean_lag_s)
    p[P_GRAVITY] = gravity_mps2
    p[P_MASS] = airframe.mass_kg
    p[P_THRUST_MAX] = airframe.thrust_max_n
    p[P_SKID] = airframe.skid_height_m
    if venue is not None:
        p[P_VENUE] = 1.0
        p[P_WIDTH] = venue.width_m
        p[P_HEIGHT] = venue.height_m
        p[P_MIN_ALT] = venue.min_altitude_m
        p[P_MAX_ALT] = venue.max_altitude_m
    p[P_ROT : P_ROT + 9] = np.array(home._rot).ravel()  # type: ignore[attr-defined]
    return p


def anchor(p: np.ndarray, ecef_ft: tuple[float, float, float], enu_m: tuple[float, ...]) -> None:
    """Anchor the venue frame so that JSBSim's ECEF position ``ecef_ft`` reads as ``enu_m``.

    JSBSim places a vehicle from geodetic initial conditions on its own ellipsoid, whose polar
    radius in feet differs from WGS-84's by some 6e-5 m, so its ECEF position and the WGS-84
    ECEF of the same latitude and altitude differ by tens of micrometres. Anchoring each
    vehicle's frame at its initial position makes the start read exactly as asked; the frames'
    rotation is the WGS-84 one at home (the venue is small: the ellipsoids' difference varies
    by far less than a micrometre across it)."""
    rot = p[P_ROT : P_ROT + 9].reshape(3, 3)
    ecef_m = np.array(ecef_ft) * M_PER_FT
    p[P_ORIGIN : P_ORIGIN + 3] = ecef_m - rot.T @ np.array(enu_m[:3], dtype=float)


@njit(cache=True)
def venue_position(p, ex_ft: float, ey_ft: float, ez_ft: float) -> tuple[float, float, float]:
    """JSBSim's ECEF position (feet) in the venue frame (ENU metres)."""
    dx = ex_ft * M_PER_FT - p[P_ORIGIN]
    dy = ey_ft * M_PER_FT - p[P_ORIGIN + 1]
    dz = ez_ft * M_PER_FT - p[P_ORIGIN + 2]
    r = P_ROT
    return (
        p[r] * dx + p[r + 1] * dy + p[r + 2] * dz,
        p[r + 3] * dx + p[r + 4] * dy + p[r + 5] * dz,
        p[r + 6] * dx + p[r + 7] * dy + p[r + 8] * dz,
    )


# --- timed waypoints -------------------------------------------------------------------------


def leg_profile(distance_m: float, span_s: float, accel_mps2: float) -> tuple[float, float, float]:
    """A leg's speed profile that starts and ends at rest: (1, cruise speed, time to reach it)
    for ``distance_m`` in ``span_s`` at ``accel_mps2``, or (0, 0, 0) for constant speed when
    the leg is a hover or too fast for the braking to fit."""
    if distance_m < 1e-6 or span_s <= 0.0 or accel_mps2 <= 0.0:
        return (0.0, 0.0, 0.0)
    disc = (accel_mps2 * span_s) ** 2 - 4.0 * accel_mps2 * distance_m
    if disc < 0.0:
        return (0.0, 0.0, 0.0)
    cruise = 0.5 * (accel_mps2 * span_s - math.sqrt(disc))
    return (1.0, cruise, cruise / accel_mps2)


@njit(cache=True)
def leg_progress(profile, tau_s: float, span_s: float) -> tuple[float, float]:
    """The fraction of a leg done ``tau_s`` into it, and its rate of change (1/s)."""
    if profile[0] == 0.0:
        return tau_s / span_s, 1.0 / span_s
    cruise, ramp = profile[1], profile[2]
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


@njit(cache=True)
def follow_target(c, path, legs, t: float) -> None:
    """Set the target (and its velocity) to where the waypoint path is at time ``t``: ``path``
    rows are (t_s, x, y, z), ``legs`` the :func:`leg_profile` of each leg."""
    last = len(path) - 1
    if t >= path[last][0] or last == 0:
        c[TARGET], c[TARGET + 1], c[TARGET + 2] = path[last][1], path[last][2], path[last][3]
        c[TARGET_V] = c[TARGET_V + 1] = c[TARGET_V + 2] = 0.0
        return
    for k in range(1, last + 1):
        if t < path[k][0]:
            t0, x0, y0, z0 = path[k - 1][0], path[k - 1][1], path[k - 1][2], path[k - 1][3]
            t1, x1, y1, z1 = path[k][0], path[k][1], path[k][2], path[k][3]
            f, rate = leg_progress(legs[k - 1], t - t0, t1 - t0)
            c[TARGET] = x0 + f * (x1 - x0)
            c[TARGET + 1] = y0 + f * (y1 - y0)
            c[TARGET + 2] = z0 + f * (z1 - z0)
            c[TARGET_V] = rate * (x1 - x0)
            c[TARGET_V + 1] = rate * (y1 - y0)
            c[TARGET_V + 2] = rate * (z1 - z0)
            return


# --- the control step ------------------------------------------------------------------------


@njit(cache=True)
def _square_root_speed(distance: float, accel: float, gain: float) -> float:
    """The speed that stops in ``distance`` at ``accel``, linear (``gain``) close in."""
    lin = accel / (gain * gain)
    return math.sqrt(2.0 * accel * (distance - 0.5 * lin)) if distance > lin else gain * distance


@njit(cache=True)
def shape_horizontal(c, p) -> tuple[float, float]:
    """The path's horizontal acceleration towards the target (the square-root shaper within the
    speed and acceleration limits; velocity mode only follows the target velocity)."""
    dt = p[P_DT]
    a_max = p[P_A_MAX]
    if c[MODE] == _VELOCITY:
        ex = ey = 0.0
    else:
        ex = c[TARGET] - c[PR]
        ey = c[TARGET + 1] - c[PR + 1]
    d = math.hypot(ex, ey)
    vdx, vdy = c[TARGET_V], c[TARGET_V + 1]
    if d > 1e-9:
        s = _square_root_speed(d, a_max, p[P_PATH_POS_P])
        vdx += s * ex / d
        vdy += s * ey / d
    sp = math.hypot(vdx, vdy)
    if sp > p[P_MAX_SPEED]:
        vdx *= p[P_MAX_SPEED] / sp
        vdy *= p[P_MAX_SPEED] / sp
    dvx = vdx - c[VR]
    dvy = vdy - c[VR + 1]
    dv = math.hypot(dvx, dvy)
    if dv > a_max * dt:
        dvx *= a_max * dt / dv
        dvy *= a_max * dt / dv
    return dvx / dt, dvy / dt


@njit(cache=True)
def shape_vertical(c, p, agl: float) -> float:
    """The path's vertical acceleration: the same shaper, or the landing's descent."""
    dt = p[P_DT]
    az_max = p[P_AZ_MAX]
    if c[MODE] == _LANDING:
        if c[LANDING_SLOW] == 0.0 and agl < p[P_LAND_SLOW_ALT]:
            c[LANDING_SLOW] = 1.0
        vdz = -(p[P_LAND_SPEED] if c[LANDING_SLOW] != 0.0 else p[P_DESCENT])
    else:
        vdz = c[TARGET_V + 2]
        if c[MODE] != _VELOCITY:
            ez = c[TARGET + 2] - c[PR + 2]
            s = _square_root_speed(abs(ez), az_max, p[P_POS_Z_P])
            vdz += s if ez > 0 else -s
    vdz = min(max(vdz, -p[P_DESCENT]), p[P_CLIMB])
    dvz = vdz - c[VR + 2]
    if abs(dvz) > az_max * dt:
        dvz = az_max * dt if dvz > 0 else -az_max * dt
    return dvz / dt


@njit(cache=True)
def advance_path(c, p, arx: float, ary: float, arz: float) -> None:
    """Integrate the planned path one control period at its acceleration."""
    dt = p[P_DT]
    c[PR] += (c[VR] + 0.5 * arx * dt) * dt
    c[PR + 1] += (c[VR + 1] + 0.5 * ary * dt) * dt
    c[PR + 2] += (c[VR + 2] + 0.5 * arz * dt) * dt
    c[VR] += arx * dt
    c[VR + 1] += ary * dt
    c[VR + 2] += arz * dt


@njit(cache=True)
def keep_on_leash(c, p, x: float, y: float, z: float, vz: float) -> None:
    """The path never leads the vehicle by more than the leash; vertically the leash is short
    (thrust, not tilt, closes it), and during a take-off the path waits for the vehicle to
    leave the ground."""
    lx, ly, lz = c[PR] - x, c[PR + 1] - y, c[PR + 2] - z
    lead = math.sqrt(lx * lx + ly * ly + lz * lz)
    if lead > p[P_LEASH]:
        f = p[P_LEASH] / lead
        c[PR], c[PR + 1], c[PR + 2] = x + lx * f, y + ly * f, z + lz * f
    zl = TAKEOFF_LEASH_M if c[MODE] == _TAKEOFF else p[P_LEASH_Z]
    if c[PR + 2] - z > zl:
        c[PR + 2] = z + zl
        c[VR + 2] = min(c[VR + 2], max(vz, 0.0))
    elif z - c[PR + 2] > zl:
        c[PR + 2] = z - zl


@njit(cache=True)
def keep_in_venue(c, p) -> None:
    """The venue bounds the path (velocity mode can push at its edge); its altitude floor
    applies to setpoints, not to take-off and landing."""
    if p[P_VENUE] == 0.0:
        return
    for axis, top in ((0, p[P_WIDTH]), (1, p[P_HEIGHT])):
        if not 0.0 <= c[PR + axis] <= top:
            c[PR + axis] = min(max(c[PR + axis], 0.0), top)
            c[VR + axis] = 0.0
    floor = -math.inf if c[MODE] == _TAKEOFF or c[MODE] == _LANDING else p[P_MIN_ALT]
    if not floor <= c[PR + 2] <= p[P_MAX_ALT]:
        c[PR + 2] = min(max(c[PR + 2], floor), p[P_MAX_ALT])
        c[VR + 2] = 0.0


@njit(cache=True)
def track(c, p, m, arx: float, ary: float, arz: float) -> tuple[float, float, float]:
    """Position P -> velocity PI -> acceleration; returns the horizontal acceleration and the
    vertical specific thrust ``up`` (m/s^2), both within the tilt and thrust limits.

    Horizontally the path's acceleration is fed forward and the vehicle is compared with the
    path passed through the lean lag (what an ideal airframe, fed that acceleration, flies), so
    the loops do not mistake the lag for an error, integrate it and overshoot; the velocity
    demand itself respects the speed, climb and descent limits."""
    dt = p[P_DT]
    x, y, z = m[M_X], m[M_Y], m[M_Z]
    al = p[P_LAG_ALPHA]
    c[LAG] += al * (c[PR] - c[LAG])
    c[LAG + 1] += al * (c[PR + 1] - c[LAG + 1])
    c[LAG + 2] += al * (c[VR] - c[LAG + 2])
    c[LAG + 3] += al * (c[VR + 1] - c[LAG + 3])
    vcx = c[LAG + 2] + p[P_POS_XY_P] * (c[LAG] - x)
    vcy = c[LAG + 3] + p[P_POS_XY_P] * (c[LAG + 1] - y)
    vc = math.hypot(vcx, vcy)
    if vc > p[P_MAX_SPEED]:
        vcx *= p[P_MAX_SPEED] / vc
        vcy *= p[P_MAX_SPEED] / vc
    vcz = c[VR + 2] + p[P_POS_Z_P] * (c[PR + 2] - z)
    vcz = min(max(vcz, -p[P_DESCENT]), p[P_CLIMB])
    evx = vcx - m[M_VX]
    evy = vcy - m[M_VY]
    evz = vcz - m[M_VZ]
    acx = arx + p[P_VEL_XY_P] * evx + c[INTEG]
    acy = ary + p[P_VEL_XY_P] * evy + c[INTEG + 1]
    acz = arz + p[P_VEL_Z_P] * evz + c[INTEG + 2]

    grav = p[P_GRAVITY]
    up = grav + acz
    up = min(max(up, 0.3 * grav), 0.9 * p[P_THRUST_MAX] / p[P_MASS])
    ah_max = up * p[P_TAN_TILT]
    ah = math.hypot(acx, acy)
    if ah > ah_max:  # saturated: no integration
        acx *= ah_max / ah
        acy *= ah_max / ah
    else:
        imax = p[P_VEL_XY_IMAX]
        c[INTEG] = min(max(c[INTEG] + p[P_VEL_XY_I] * evx * dt, -imax), imax)
        c[INTEG + 1] = min(max(c[INTEG + 1] + p[P_VEL_XY_I] * evy * dt, -imax), imax)
    izmax = p[P_VEL_Z_IMAX]
    if m[M_AGL] > 2.0 * p[P_SKID]:  # no wind-up while the skids still touch
        c[INTEG + 2] = min(max(c[INTEG + 2] + p[P_VEL_Z_I] * evz * dt, -izmax), izmax)
    return acx, acy, up


@njit(cache=True)
def lean_and_thrust(p, m, acx: float, acy: float, up: float) -> tuple[float, float, float]:
    """The acceleration as lean angles in the heading frame and a collective thrust (N)."""
    phi, theta, psi = m[M_PHI], m[M_THETA], m[M_PSI]
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    a_fwd = acy * cpsi + acx * spsi
    a_rgt = -acy * spsi + acx * cpsi
    pitch_cmd = math.atan2(-a_fwd, up)
    roll_cmd = math.atan2(a_rgt * math.cos(pitch_cmd), up)
    tilt_c = max(math.cos(phi) * math.cos(theta), 0.5)
    thrust = p[P_MASS] * up / tilt_c
    return roll_cmd, pitch_cmd, min(thrust, p[P_THRUST_MAX])


@njit(cache=True)
def hold_until(c, path, t: float) -> float:
    """Until when the target stays where it is: for ever (inf) in position mode or past the
    last waypoint, the end of a hover leg (a leg between two equal waypoints), or -1 when the
    target moves (a leg, a velocity, a take-off or a landing)."""
    if c[MODE] == _POSITION:
        return math.inf
    if c[MODE] != _FOLLOW:
        return -1.0
    last = len(path) - 1
    if t >= path[last][0] or last == 0:
        return math.inf
    for k in range(1, last + 1):
        if t < path[k][0]:
            for axis in range(1, 4):
                if path[k][axis] != path[k - 1][axis]:
                    return -1.0
            return path[k][0]
    return -1.0


@njit(cache=True)
def at_rest(c, m) -> bool:
    """Whether the vehicle sits on a target that holds still (see REST_M)."""
    for k in range(3):
        if (
            c[TARGET_V + k] != 0.0
            or abs(c[PR + k] - c[TARGET + k]) > REST_PATH_M
            or abs(c[VR + k]) > REST_PATH_M
            or abs(m[M_X + k] - c[TARGET + k]) > REST_M
            or abs(m[M_VX + k]) > REST_MPS
        ):
            return False
    for k in range(2):
        if abs(c[LAG + k] - c[PR + k]) > REST_PATH_M or abs(c[LAG + 2 + k]) > REST_PATH_M:
            return False
    return True


@njit(cache=True)
def control_step(c, p, m, path, legs, out) -> None:
    """One control period: the named steps, in order, on the state ``c`` with parameters ``p``
    and the measurement ``m``; the commands (and what happened) go to ``out``."""
    if c[MODE] == _FOLLOW:
        follow_target(c, path, legs, m[M_TIME])
    arx, ary = shape_horizontal(c, p)
    arz = shape_vertical(c, p, m[M_AGL])
    advance_path(c, p, arx, ary, arz)
    keep_on_leash(c, p, m[M_X], m[M_Y], m[M_Z], m[M_VZ])
    keep_in_venue(c, p)
    acx, acy, up = track(c, p, m, arx, ary, arz)
    out[O_ROLL], out[O_PITCH], out[O_THRUST] = lean_and_thrust(p, m, acx, acy, up)
    out[O_RESULT] = FLYING
    out[O_REST] = 0.0
    if c[MODE] == _LANDING and m[M_AGL] < TOUCHDOWN_AGL_M:
        c[TOUCHDOWN_S] += p[P_DT]
        if c[TOUCHDOWN_S] >= TOUCHDOWN_HOLD_S and abs(m[M_VZ]) < 0.3:
            out[O_RESULT] = TOUCHED_DOWN
            return
    if c[MODE] == _TAKEOFF and abs(c[TARGET + 2] - m[M_Z]) < TAKEOFF_DONE_M:
        c[MODE] = _POSITION
        out[O_RESULT] = TAKEOFF_DONE
    else:
        out[O_WAKE_S] = hold_until(c, path, m[M_TIME])
        if out[O_WAKE_S] >= 0.0 and at_rest(c, m):
            out[O_REST] = 1.0


# --- one buffer for the state, parameters, measurement and output (one array to pass) -------
W_C = 0
W_P = W_C + N_STATE
W_M = W_P + N_PARAMS
W_OUT = W_M + N_MEASURED
N_W = W_OUT + N_OUT


def buffer() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The controller's buffer and its views: (buffer, state, parameters, measurement, out)."""
    w = np.zeros(N_W)
    return w, w[W_C:W_P], w[W_P:W_M], w[W_M:W_OUT], w[W_OUT:N_W]


@njit(cache=True)
def _step(w, path, legs, ex, ey, ez, vn, ve, vd, phi, theta, psi, agl_ft, time_s) -> bool:
    c, p, m, out = w[W_C:W_P], w[W_P:W_M], w[W_M:W_OUT], w[W_OUT:N_W]
    x, y, z = venue_position(p, ex, ey, ez)
    m[M_X], m[M_Y], m[M_Z] = x, y, z
    m[M_VX] = ve * M_PER_FT
    m[M_VY] = vn * M_PER_FT
    m[M_VZ] = -vd * M_PER_FT
    m[M_PHI], m[M_THETA], m[M_PSI] = phi, theta, psi
    m[M_AGL] = agl_ft * M_PER_FT
    m[M_TIME] = time_s
    for k in range(M_AGL):
        if not math.isfinite(m[k]):
            return False
    control_step(c, p, m, path, legs, out)
    return True


@njit(cache=True)
def step_following(w, path, legs, ex, ey, ez, vn, ve, vd, phi, theta, psi, agl_ft, t) -> bool:
    """One control period on the buffer ``w`` from JSBSim's raw readings: ECEF position (ft),
    NED velocity (ft/s), roll, pitch, heading (rad), height above ground (ft), the time; the
    waypoint path and its legs as :func:`follow_target` takes them. False, with nothing
    changed, when the readings are not finite (the flight model has broken down)."""
    return _step(w, path, legs, ex, ey, ez, vn, ve, vd, phi, theta, psi, agl_ft, t)


@njit(cache=True)
def step_holding(w, ex, ey, ez, vn, ve, vd, phi, theta, psi, agl_ft, t) -> bool:
    """:func:`step_following` in the modes without waypoints (one array less to pass)."""
    none = np.zeros((1, 4))
    return _step(w, none, none[:0, :3], ex, ey, ez, vn, ve, vd, phi, theta, psi, agl_ft, t)
