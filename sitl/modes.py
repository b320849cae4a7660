"""Flight modes, one class each, as ArduCopter's ``mode.h`` has them: enter, run, exit.

The vehicle switches modes through :meth:`sitl.vehicle.CopterVehicle.set_mode` (ArduCopter's
``Copter::set_mode``): the new mode may refuse (:meth:`Mode.refuse_entry`), the old one exits,
the new one enters; every step the current mode runs. What a mode allows is said by its class
attributes (``allows_arming``, ``has_user_takeoff``, ``guided_enabled``), as ArduCopter's
virtual methods say it.

There is no RC transmitter: the pilot modes (STABILIZE, ALT_HOLD, LOITER, POSHOLD) hold position
and altitude as LOITER does with centred sticks. GUIDED is in :mod:`sitl.mode_guided`, AUTO in
:mod:`sitl.mode_auto`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from sitl.ardupilot import CopterMode

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = [
    "Mode",
    "HoldingMode",
    "ModeStabilize",
    "ModeAltHold",
    "ModeLoiter",
    "ModePosHold",
    "ModeBrake",
    "ModeLand",
    "ModeRTL",
    "ReturnHome",
]


class Mode:
    """One flight mode of one vehicle (ArduCopter's ``Mode``)."""

    #: the mode's number (heartbeat ``custom_mode``)
    number: CopterMode
    #: a ground station may arm in it (``Mode::allows_arming``)
    allows_arming = True
    #: NAV_TAKEOFF is accepted in it (``Mode::has_user_takeoff(must_navigate=true)``)
    has_user_takeoff = False
    #: its heartbeat carries MAV_MODE_FLAG_GUIDED_ENABLED (``GCS_MAVLINK_Copter::base_mode``)
    guided_enabled = False

    def __init__(self, vehicle: CopterVehicle) -> None:
        self.v = vehicle

    @property
    def name(self) -> str:
        return self.number.name

    def refuse_entry(self) -> str | None:
        """Why the mode cannot be entered now (said in a STATUSTEXT), or None."""
        return None

    def enter(self) -> None:
        """Take over the vehicle (ArduCopter's ``init``)."""

    def run(self, p: np.ndarray) -> None:
        """One step with the vehicle at ``p`` (venue ENU, m)."""

    def exit(self) -> None:
        """Hand the vehicle over to another mode."""
        self.v.airframe.stop_following()

    def on_touchdown(self) -> None:
        """The vehicle has landed and disarmed in this mode."""

    def suspends_auto_disarm(self) -> bool:
        """True while a landed, armed vehicle must not disarm itself (AUTO about to take off)."""
        return False


class HoldingMode(Mode):
    """A mode that, entered in flight, stops and holds where it is (and ends a landing)."""

    def enter(self) -> None:
        if self.v.airborne:
            self.v.landing = False
            self.v.hold_here()


class ModeStabilize(HoldingMode):
    number = CopterMode.STABILIZE


class ModeAltHold(HoldingMode):
    number = CopterMode.ALT_HOLD


class ModeLoiter(HoldingMode):
    number = CopterMode.LOITER
    has_user_takeoff = True
    guided_enabled = True


class ModePosHold(HoldingMode):
    number = CopterMode.POSHOLD
    has_user_takeoff = True
    guided_enabled = True


class ModeBrake(HoldingMode):
    """Stop and hold (MAVSDK's ``hold``); the flight model decelerates at its own limit."""

    number = CopterMode.BRAKE
    allows_arming = False
    guided_enabled = True


class ModeLand(Mode):
    """Land where it is; the touchdown disarms."""

    number = CopterMode.LAND
    allows_arming = False

    def enter(self) -> None:
        if self.v.airborne:
            self.v.start_landing()


class ReturnHome:
    """RTL's path: climb to RTL_ALT (or stay higher), fly home at that altitude, land there.

    Used by RTL and by AUTO's NAV_RETURN_TO_LAUNCH (as ArduCopter's AUTO runs ``mode_rtl``).
    """

    def __init__(self, vehicle: CopterVehicle) -> None:
        self.v = vehicle
        self.phase: str | None = None  # "climb", "return", "land"
        self.alt_m = 0.0

    def start(self, p: np.ndarray) -> None:
        self.alt_m = max(self.v.params.si("RTL_ALT"), float(p[2]))
        self.phase = "climb"
        self.v.fly_to((p[0], p[1], self.alt_m))

    def stop(self) -> None:
        self.phase = None

    def step(self, p: np.ndarray) -> None:
        v = self.v
        if self.phase is None or v.landed:
            return
        home = v.home_enu
        if self.phase == "climb" and p[2] >= self.alt_m - 1.0:
            self.phase = "return"
            v.fly_to((home[0], home[1], self.alt_m))
        elif self.phase == "return":
            if math.hypot(p[0] - home[0], p[1] - home[1]) <= v.params.si("WPNAV_RADIUS"):
                self.phase = "land"
                v.start_landing()


class ModeRTL(Mode):
    """Return to launch: climb, fly home, land, disarm."""

    number = CopterMode.RTL
    allows_arming = False
    guided_enabled = True

    def __init__(self, vehicle: CopterVehicle) -> None:
        super().__init__(vehicle)
        self.path = ReturnHome(vehicle)

    def enter(self) -> None:
        if self.v.airborne:
            self.v.landing = False
            self.path.start(self.v.position_m())

    def run(self, p: np.ndarray) -> None:
        self.path.step(p)

    def exit(self) -> None:
        self.path.stop()
        super().exit()
