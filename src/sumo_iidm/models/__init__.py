"""The car-following models, by the names the CLI and scenario files use.

Each model is a module with a `Params` dataclass and njit kernels: `acceleration`,
`switch_probability` and `new_time_gap` (the time-gap process), plus the array version
`accelerations`. The engine and the SUMO controller call the same compiled kernels.
"""

from types import ModuleType

from ..errors import InputError
from . import idm, idm2d, iidm, iidm2d
from .base import with_overrides

MODELS: dict[str, tuple[ModuleType, dict]] = {
    "2d-idm": (idm2d, {}),
    "2d-iidm": (iidm2d, {}),
    # Section 4: the floating-car-data calibration only lowers v_max to 60 km/h.
    "2d-iidm-fcd": (iidm2d, {"v_max_kmh": 60.0}),
    "idm": (idm, {}),
    "iidm": (iidm, {}),
}

# SUMO's built-in models, run by the SUMO backend only (see sumo_iidm.sumo).
SUMO_MODELS = ("sumo-krauss", "sumo-idm", "sumo-eidm", "sumo-bkerner")


def module(name: str) -> ModuleType:
    try:
        return MODELS[name][0]
    except KeyError:
        known = ", ".join([*MODELS, *SUMO_MODELS])
        raise InputError(f"unknown model {name!r} (known: {known})") from None


def parameters(name: str, overrides: dict | None = None):
    """The validated parameter set of model `name`: preset values, then `overrides`."""
    if name in SUMO_MODELS:
        # SUMO's models are parameterised from the 2D-IIDM names (mapped in sumo_iidm.sumo).
        return with_overrides(iidm2d.Params(), overrides or {})
    mod = module(name)
    return with_overrides(mod.Params(), {**MODELS[name][1], **(overrides or {})})
