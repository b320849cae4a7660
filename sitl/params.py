"""The parameter table and its protocol: PARAM_REQUEST_LIST, PARAM_REQUEST_READ, PARAM_SET.

ArduPilot's names and units on the wire (:data:`sitl.ardupilot.PARAM_SPECS`), SI inside through
:meth:`Params.si`. Speeds and accelerations start from the scenario's flight limits and change
the flight model's limits when set; a value outside ArduPilot's range, or a read-only parameter,
is refused with a STATUSTEXT and the old value answered.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from sitl.ardupilot import ParamSpec
from sitl.codec import mavlink2

if TYPE_CHECKING:
    from sitl.vehicle import CopterVehicle

__all__ = ["Params", "PARAMS_PER_STEP"]

#: PARAM_VALUE messages sent per simulation step while a PARAM_REQUEST_LIST is served.
PARAMS_PER_STEP = 25


class Params:
    """One vehicle's parameters.

    Args:
        vehicle: the vehicle they belong to (its flight model, its outbox).
        specs: the parameters, in the order of their indices.
    """

    def __init__(self, vehicle: CopterVehicle, specs: Sequence[ParamSpec]) -> None:
        self.v = vehicle
        self.specs = list(specs)
        self.index = {s.name: i for i, s in enumerate(self.specs)}
        self.values = [float(s.default) for s in self.specs]
        #: indices still to send for a PARAM_REQUEST_LIST
        self.queue: list[int] = []
        limits = vehicle.airframe.initial_limits
        if limits is not None:
            for spec in self.specs:
                if spec.target and hasattr(limits, spec.target):
                    self.values[self.index[spec.name]] = float(
                        getattr(limits, spec.target)
                    ) * spec.scale
        self.values[self.index["SYSID_THISMAV"]] = float(vehicle.sysid)
        self.values[self.index["SIM_SPEEDUP"]] = float(vehicle.config.speedup)

    def get(self, name: str) -> float:
        """The value in ArduPilot's units."""
        return self.values[self.index[name]]

    def si(self, name: str) -> float:
        """The value in SI units (m, m/s, s)."""
        spec = self.specs[self.index[name]]
        return self.values[self.index[name]] / spec.scale

    def set(self, name: str, value: float) -> bool:
        """Set a parameter (ArduPilot units); False, said in a STATUSTEXT, when refused."""
        idx = self.index[name]
        spec = self.specs[idx]
        if spec.read_only:
            self.v.statustext(mavlink2.MAV_SEVERITY_WARNING, f"Param {name} is read-only")
            return False
        if not (math.isfinite(value) and spec.minimum <= value <= spec.maximum):
            self.v.statustext(
                mavlink2.MAV_SEVERITY_WARNING,
                f"{name} {value:g} outside [{spec.minimum:g}, {spec.maximum:g}]"[:50],
            )
            return False
        if spec.ptype != mavlink2.MAV_PARAM_TYPE_REAL32:
            value = float(int(round(value)))
        problem = None
        if spec.target is not None:
            problem = self.v.airframe.change_limit(spec.target, value / spec.scale)
        if problem:
            self.v.statustext(mavlink2.MAV_SEVERITY_WARNING, f"{name}: {problem}"[:50])
            return False
        self.values[idx] = value
        return True

    def send(self, idx: int) -> None:
        """Queue one PARAM_VALUE."""
        spec = self.specs[idx]
        self.v.send("param_value", spec.name.encode("ascii"), float(self.values[idx]),
                    spec.ptype, len(self.specs), idx)

    def send_queued(self) -> None:
        """A step's share of a parameter list being served."""
        for _ in range(min(PARAMS_PER_STEP, len(self.queue))):
            self.send(self.queue.pop(0))

    # ------------------------------------------------------------------ handlers
    def on_param_request_list(self, msg: Any) -> None:
        self.queue = list(range(len(self.specs)))  # a repeat restarts, not adds

    def on_param_request_read(self, msg: Any) -> None:
        if msg.param_index >= 0:
            idx = int(msg.param_index)
            if idx >= len(self.specs):
                return
        else:
            name = param_name(msg.param_id)
            if name not in self.index:
                self.v.count(f"unknown parameter {name}")
                return
            idx = self.index[name]
        self.send(idx)

    def on_param_set(self, msg: Any) -> None:
        name = param_name(msg.param_id)
        if name not in self.index:
            self.v.count(f"unknown parameter {name}")
            self.v.statustext(mavlink2.MAV_SEVERITY_WARNING, f"Param {name} not found"[:50])
            return
        self.set(name, float(msg.param_value))
        self.send(self.index[name])


def param_name(raw: Any) -> str:
    """A parameter id as text (pymavlink gives str or NUL-padded bytes)."""
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\x00", 1)[0].strip()
