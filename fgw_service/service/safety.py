"""Safety rules the daemon applies to every setpoint before it is sent.

* **Geofence**: the venue rectangle grown by ``service.geofence_margin_m`` on every side.
* **Altitude limits**: ``service.min_altitude_m`` to ``service.max_altitude_m`` above the venue
  ground (ArduPilot's FENCE_ALT_MAX default, 100 m, for the ceiling).
* **Authority**: a setpoint only to a vehicle that is armed and in GUIDED; any other mode means a
  pilot (or the autopilot's own failsafe) has the vehicle, and the daemon keeps off it.

A setpoint failing a rule is refused, never clamped into a different one: the caller logs the
refusal and holds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from fgw_service.config import Scenario
from fgw_service.service.mavlink import VehicleState

__all__ = ["Geofence", "Verdict", "check_setpoint"]


@dataclass(frozen=True)
class Verdict:
    """Whether a setpoint may be sent, and why not."""

    ok: bool
    reason: str = ""


@dataclass(frozen=True)
class Geofence:
    """The box setpoints must lie in, venue ENU metres (z above the venue ground)."""

    min_x_m: float
    max_x_m: float
    min_y_m: float
    max_y_m: float
    min_z_m: float
    max_z_m: float

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> Geofence:
        """The venue plus the service's margin, between its altitude limits."""
        m = scenario.service.geofence_margin_m
        v = scenario.venue
        return cls(
            -m,
            v.width_m + m,
            -m,
            v.height_m + m,
            scenario.service.min_altitude_m,
            scenario.service.max_altitude_m,
        )

    def check(self, enu_m: Sequence[float]) -> Verdict:
        """Refuse points outside the box (or non-finite), naming the bound crossed."""
        if len(enu_m) != 3:
            raise ValueError(f"enu_m must have 3 components, got {len(enu_m)}")
        x, y, z = (float(c) for c in enu_m)
        if not all(math.isfinite(c) for c in (x, y, z)):
            return Verdict(False, f"setpoint ({x}, {y}, {z}) is not finite")
        if not (self.min_x_m <= x <= self.max_x_m and self.min_y_m <= y <= self.max_y_m):
            return Verdict(
                False,
                f"setpoint ({x:.1f}, {y:.1f}) m outside the geofence "
                f"[{self.min_x_m:g}, {self.max_x_m:g}] x [{self.min_y_m:g}, {self.max_y_m:g}] m",
            )
        if not self.min_z_m <= z <= self.max_z_m:
            return Verdict(
                False,
                f"setpoint altitude {z:.1f} m outside the limits "
                f"[{self.min_z_m:g}, {self.max_z_m:g}] m",
            )
        return Verdict(True)


def check_setpoint(fence: Geofence, state: VehicleState, enu_m: Sequence[float]) -> Verdict:
    """Every rule at once: authority (armed and GUIDED), then the geofence and altitude."""
    if not state.armed:
        return Verdict(False, "vehicle not armed")
    if not state.guided_and_armed:
        return Verdict(False, f"vehicle in {state.mode_name}, not GUIDED")
    return fence.check(enu_m)
