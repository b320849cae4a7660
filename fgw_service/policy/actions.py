"""The action shim: a discrete action becomes the FGW's next position setpoint.

Shared by the gymnasium env and the daemon, so a policy commands in the air exactly what it
commanded in training.

The paper's actions move the FGW 25 m on a grid once per decision (Left = -x, Right = +x,
Up = +y, Down = -y, Same). A real multirotor needs about 6 s to fly 25 m from a hover at
ArduPilot's default acceleration, so a policy that repeats an action every second would push the
setpoint ever further ahead of the vehicle. Two rules keep the setpoint honest:

* **Runaway rule.** A move is taken only if the new setpoint stays within ``max_lead_m``
  (default two steps, 50 m) of the position the vehicle actually has, or brings the setpoint
  nearer to it; otherwise the setpoint holds and the step is reported as ``held``. Repeating an
  action therefore flies the vehicle at the speed it can sustain, and a change of mind takes
  effect within two cells.
* **Venue edge.** A move that would leave the venue holds the setpoint (reported as
  ``blocked``); the vehicle never receives a setpoint outside the venue.

Setpoints stay on the ``step_m`` grid anchored at the venue origin; the first setpoint is the
grid cell nearest to the vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum, StrEnum

import numpy as np

from fgw_service.config import Scenario
from fgw_service.policy.geometry import as_xy

__all__ = ["Action", "MoveOutcome", "ActionShim", "ShimResult"]


class Action(IntEnum):
    """The paper's five actions, numbered as the policy's discrete outputs."""

    LEFT = 0
    RIGHT = 1
    UP = 2
    DOWN = 3
    SAME = 4

    @property
    def direction(self) -> tuple[int, int]:
        """The unit grid move (dx, dy) in the venue frame (x east, y north)."""
        return _DIRECTIONS[self]


_DIRECTIONS = {
    Action.LEFT: (-1, 0),
    Action.RIGHT: (1, 0),
    Action.UP: (0, 1),
    Action.DOWN: (0, -1),
    Action.SAME: (0, 0),
}


class MoveOutcome(StrEnum):
    """What the shim did with an action."""

    MOVED = "moved"
    STAYED = "stayed"  # the action was Same
    HELD = "held"  # the runaway rule refused the move: the vehicle lags its setpoint
    BLOCKED = "blocked"  # the move would have left the venue


@dataclass(frozen=True)
class ShimResult:
    """The setpoint after one action, and why it is what it is."""

    setpoint_m: tuple[float, float]
    outcome: MoveOutcome


class ActionShim:
    """Turns actions into grid setpoints inside a venue, with the runaway rule.

    Args:
        width_m, height_m: the venue, x in [0, width_m], y in [0, height_m].
        step_m: the grid step and move length (the paper: 25 m).
        max_lead_m: how far a new setpoint may lie from the vehicle's flown position;
            ``None`` disables the runaway rule (the paper's teleporting FGW).
    """

    def __init__(
        self, width_m: float, height_m: float, step_m: float = 25.0, max_lead_m: float | None = 50.0
    ) -> None:
        for name, value in (("width_m", width_m), ("height_m", height_m), ("step_m", step_m)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if max_lead_m is not None and not (math.isfinite(max_lead_m) and max_lead_m >= step_m):
            raise ValueError(f"max_lead_m must be at least step_m ({step_m}), got {max_lead_m!r}")
        self.width_m = float(width_m)
        self.height_m = float(height_m)
        self.step_m = float(step_m)
        self.max_lead_m = max_lead_m
        self._cells = (int(self.width_m // self.step_m), int(self.height_m // self.step_m))
        self._cell: tuple[int, int] | None = None

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> ActionShim:
        """The shim a scenario's policy was trained with (the env and the daemon use this)."""
        v, e = scenario.venue, scenario.episode
        return cls(v.width_m, v.height_m, step_m=e.step_m, max_lead_m=e.max_lead_m)

    @property
    def setpoint_m(self) -> tuple[float, float] | None:
        """The current setpoint, or ``None`` before :meth:`reset`."""
        if self._cell is None:
            return None
        return (self._cell[0] * self.step_m, self._cell[1] * self.step_m)

    def reset(self, position_m: tuple[float, float] | np.ndarray) -> tuple[float, float]:
        """Start from the grid cell nearest to the vehicle's position; returns that setpoint."""
        x, y = as_xy(position_m, "position_m")
        i = min(max(round(x / self.step_m), 0), self._cells[0])
        j = min(max(round(y / self.step_m), 0), self._cells[1])
        self._cell = (i, j)
        return self.setpoint_m  # type: ignore[return-value]

    def apply(
        self, action: int | Action, position_m: tuple[float, float] | np.ndarray
    ) -> ShimResult:
        """Apply one action given the vehicle's flown position (venue frame, metres)."""
        if self._cell is None:
            raise RuntimeError("ActionShim.apply before reset(): call reset(position) first")
        try:
            act = Action(int(action))
        except (ValueError, TypeError):
            choices = [a.value for a in Action]
            raise ValueError(f"action must be one of {choices}, got {action!r}") from None
        x, y = as_xy(position_m, "position_m")
        if act is Action.SAME:
            return ShimResult(self.setpoint_m, MoveOutcome.STAYED)  # type: ignore[arg-type]
        dx, dy = act.direction
        i, j = self._cell[0] + dx, self._cell[1] + dy
        if not (0 <= i <= self._cells[0] and 0 <= j <= self._cells[1]):
            return ShimResult(self.setpoint_m, MoveOutcome.BLOCKED)  # type: ignore[arg-type]
        new = (i * self.step_m, j * self.step_m)
        if self.max_lead_m is not None:
            lead = math.hypot(new[0] - x, new[1] - y)
            old = self.setpoint_m
            if lead > self.max_lead_m and lead > math.hypot(old[0] - x, old[1] - y):
                return ShimResult(old, MoveOutcome.HELD)
        self._cell = (i, j)
        return ShimResult(new, MoveOutcome.MOVED)
