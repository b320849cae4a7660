"""The vehicle's one door to the world: the flight model of one UAV, as the autopilot uses it.

The world (``SitlWorld``, built on ``fgw_service.world.World``) owns and advances the flight
models; a :class:`~sitl.vehicle.CopterVehicle` only reads its airframe's state and gives it
targets, through :class:`FlightModel`. Whatever the world's vehicles become, this is the one
place that has to follow.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

__all__ = ["Airframe", "FlightModel"]


class Airframe(Protocol):
    """What the autopilot needs of a world vehicle (``fgw_service.flight.Multirotor``)."""

    @property
    def state(self) -> Any: ...  # VehicleState

    def set_position_target(self, position_m: Sequence[float]) -> None: ...

    def set_velocity_target(self, velocity_mps: Sequence[float]) -> None: ...

    def arm(self) -> None: ...

    def disarm(self) -> None: ...

    def takeoff(self, alt_m: float) -> None: ...

    def land(self) -> None: ...


class FlightModel:
    """An :class:`Airframe` with the cheap accessors the autopilot asks for every tick.

    ``Multirotor``'s ``armed``/``landed`` properties and ``position_m()`` are used when the
    airframe has them: building a full state reads ~20 JSBSim properties.

    Args:
        airframe: the world's vehicle.
        limits: the flight limits it was built with (``FlightLimits``), if known.
    """

    def __init__(self, airframe: Airframe, limits: Any = None) -> None:
        self.model = airframe
        self.initial_limits = limits

    @property
    def state(self) -> Any:
        """The full true state (position, velocity, attitude, ...)."""
        return self.model.state

    @property
    def armed(self) -> bool:
        """True when the motors are armed."""
        value = getattr(self.model, "armed", None)
        return value if isinstance(value, bool) else bool(self.model.state.armed)

    @property
    def landed(self) -> bool:
        """True when the vehicle is on the ground."""
        value = getattr(self.model, "landed", None)
        return value if isinstance(value, bool) else bool(self.model.state.landed)

    def position_m(self) -> np.ndarray:
        """The position now, venue ENU metres."""
        fast = getattr(self.model, "position_m", None)
        if callable(fast):
            return np.asarray(fast(), dtype=float)
        return np.asarray(self.model.state.position_m, dtype=float)

    def fly_to(self, xyz: Sequence[float]) -> None:
        """A position target (raises ValueError/RuntimeError when the model refuses it)."""
        self.model.set_position_target(tuple(float(v) for v in xyz))

    def fly_at(self, velocity_enu_mps: Sequence[float]) -> None:
        """A velocity target, venue ENU m/s."""
        self.model.set_velocity_target(tuple(velocity_enu_mps))

    def arm(self) -> None:
        self.model.arm()

    def disarm(self) -> None:
        self.model.disarm()

    def takeoff(self, alt_m: float) -> None:
        self.model.takeoff(alt_m)

    def land(self) -> None:
        self.model.land()

    def stop_following(self) -> None:
        """Forget a waypoint schedule the model was following (an airborne start's FAP)."""
        stop = getattr(self.model, "stop_following", None)
        if stop is not None:
            stop()

    @property
    def limits(self) -> Any:
        """The flight limits in force."""
        return getattr(self.model, "limits", self.initial_limits)

    def change_limit(self, name: str, value: float) -> str | None:
        """Set one ``FlightLimits`` field; a reason string when the model cannot take it.

        A field the limits do not have (or a model built without limits) is no change at all.
        """
        if self.initial_limits is None or not hasattr(self.initial_limits, name):
            return None
        try:
            new = dataclasses.replace(self.limits, **{name: value})
        except (TypeError, ValueError) as exc:
            return str(exc)
        setter = getattr(self.model, "set_limits", None)
        if setter is not None:
            setter(new)
        elif hasattr(self.model, "limits"):
            try:
                self.model.limits = new  # type: ignore[attr-defined]
            except AttributeError:
                return "the flight model's limits are read-only"
        else:
            return "the flight model takes no new limits"
        return None
