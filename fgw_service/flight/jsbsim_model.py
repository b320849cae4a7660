"""Loading the ``fgw_quad`` JSBSim model quietly, and the property names the vehicle uses."""

from __future__ import annotations

from pathlib import Path

import jsbsim

__all__ = ["MODEL_NAME", "MODELS_DIR", "new_fdm", "FT_PER_M", "M_PER_FT"]

#: The package's JSBSim root: ``aircraft/fgw_quad/fgw_quad.xml`` lives under it.
MODELS_DIR = Path(__file__).resolve().parent / "models"
MODEL_NAME = "fgw_quad"

M_PER_FT = 0.3048
FT_PER_M = 1.0 / M_PER_FT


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
