"""The ``fgw_quad`` JSBSim model: loading it quietly, and the airframe figures the position
controller needs, read from the model file itself (mass, rotors, their thrust ceiling, the skids)
so that the controller and the dynamics cannot disagree about the airframe."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import jsbsim

__all__ = [
    "MODEL_NAME",
    "MODELS_DIR",
    "MODEL_FILE",
    "Airframe",
    "airframe",
    "new_fdm",
    "FT_PER_M",
    "M_PER_FT",
]

#: The package's JSBSim root: ``aircraft/fgw_quad/fgw_quad.xml`` lives under it.
MODELS_DIR = Path(__file__).resolve().parent / "models"
MODEL_NAME = "fgw_quad"
MODEL_FILE = MODELS_DIR / "aircraft" / MODEL_NAME / f"{MODEL_NAME}.xml"

M_PER_FT = 0.3048
FT_PER_M = 1.0 / M_PER_FT
# JSBSim's own unit factors (FGJSBBase) for the units the airframe file may use
_KG_PER_UNIT = {"KG": 1.0, "LBS": 0.45359237}
_M_PER_UNIT = {"M": 1.0, "FT": M_PER_FT, "IN": 0.0254}


@dataclass(frozen=True)
class Airframe:
    """What the position controller must know of the airframe JSBSim flies.

    Attributes:
        mass_kg: the empty weight (``mass_balance/emptywt``; the model carries no point masses).
        rotor_max_n: one rotor's thrust ceiling (the FCS property ``fcs/fgw/rotor-max-n``).
        rotors: the rotors' short names (``fr`` for the force ``rotor_fr``), whose thrusts are
            the FCS properties ``fcs/fgw/<name>-thrust-n``.
        skid_height_m: height of the centre of gravity above the lowest ground contact.
    """

    mass_kg: float
    rotor_max_n: float
    rotors: tuple[str, ...]
    skid_height_m: float

    @property
    def thrust_max_n(self) -> float:
        """All rotors at their ceiling."""
        return len(self.rotors) * self.rotor_max_n


def _number(element: ET.Element | None, what: str, units: dict[str, float], path: Path) -> float:
    if element is None or element.text is None:
        raise ValueError(f"{path}: {what} is missing")
    unit = element.get("unit", next(iter(units)))
    if unit not in units:
        raise ValueError(f"{path}: {what} in unit {unit!r}, expected one of {sorted(units)}")
    value = float(element.text) * units[unit]
    if not math.isfinite(value):
        raise ValueError(f"{path}: {what} must be finite, got {element.text!r}")
    return value


@cache
def airframe(path: Path = MODEL_FILE) -> Airframe:
    """The airframe figures of a JSBSim model file (read once; ValueError names what is
    missing)."""
    root = ET.parse(path).getroot()
    mass = _number(root.find("mass_balance/emptywt"), "mass_balance/emptywt", _KG_PER_UNIT, path)
    rotor_max = None
    for prop in root.iter("property"):
        if (prop.text or "").strip() == "fcs/fgw/rotor-max-n":
            rotor_max = float(prop.get("value", "nan"))
    if rotor_max is None or not rotor_max > 0.0:
        raise ValueError(f"{path}: the property fcs/fgw/rotor-max-n needs a value > 0")
    rotors = tuple(
        f.get("name", "")[len("rotor_") :]
        for f in root.iterfind("external_reactions/force")
        if f.get("name", "").startswith("rotor_")
    )
    if not rotors:
        raise ValueError(f"{path}: no external_reactions/force named rotor_*")
    cg = root.find("mass_balance/location[@name='CG']/z")
    cg_z = _number(cg, "the CG's z", _M_PER_UNIT, path)
    contacts = root.findall("ground_reactions/contact")
    if not contacts:
        raise ValueError(f"{path}: no ground_reactions/contact")
    feet = []
    for c in contacts:
        loc = c.find("location")
        units = {loc.get("unit", "M"): _M_PER_UNIT.get(loc.get("unit", "M"), math.nan)}
        feet.append(_number(loc.find("z"), f"contact {c.get('name')}'s z", units, path))
    return Airframe(
        mass_kg=mass, rotor_max_n=rotor_max, rotors=rotors, skid_height_m=cg_z - min(feet)
    )


def new_fdm(dt_s: float) -> jsbsim.FGFDMExec:
    """A fresh FGFDMExec with ``fgw_quad`` loaded, its output silenced, stepping ``dt_s``.

    JSBSim prints a banner and load notices unless its static debug level is 0 *before* the
    executive is built; it also has an Output object we never enable.
    """
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(MODELS_DIR))
    fdm.set_debug_level(0)
    if not fdm.load_model(MODEL_NAME):
        raise RuntimeError(f"JSBSim could not load {MODEL_NAME!r} from {MODELS_DIR}")
    fdm.set_dt(dt_s)
    return fdm
