"""Old import paths of the modules that moved into the subpackages, kept for one release.

``toolkit.telescope`` (say) is an alias: importing it warns once (``DeprecationWarning``)
and gives the module at its new place, the same object, so that attributes read or
patched through either name are the same. :data:`MOVED` lists every old path.

A few names left their module when it moved (:data:`LEFT`): the old path of such a module
is a view of the new module that also finds those names at their new homes.
"""

import importlib
import sys
import types
import warnings

__all__ = ["MOVED", "LEFT", "alias"]

#: old module path -> its new place
MOVED = {
    "toolkit.averaged": "toolkit.linear.averaged",
    "toolkit.axisfile": "toolkit.models.axisfile",
    "toolkit.calibrate": "toolkit.calibration.paper",
    "toolkit.dither": "toolkit.friction.dither",
    "toolkit.examples": "toolkit.models.examples",
    "toolkit.figures": "toolkit.plotting.figures",
    "toolkit.karnopp": "toolkit.friction.karnopp",
    "toolkit.law_analysis": "toolkit.friction.law_analysis",
    "toolkit.law_validation": "toolkit.design.law_validation",
    "toolkit.laws": "toolkit.friction.laws",
    "toolkit.limitcycle": "toolkit.analysis.limitcycle",
    "toolkit.mechanism": "toolkit.studies.mechanism",
    "toolkit.plant": "toolkit.linear.plant",
    "toolkit.protocol": "toolkit.simulation.protocol",
    "toolkit.resources": "toolkit.core.resources",
    "toolkit.simulate": "toolkit.simulation.simulator",
    "toolkit.simulate_laws": "toolkit.simulation.simulate_laws",
    "toolkit.steps": "toolkit.simulation.steps",
    "toolkit.sweep": "toolkit.studies.sweeps",
    "toolkit.telescope": "toolkit.models.telescope",
    "toolkit.units": "toolkit.core.units",
    "toolkit.validation": "toolkit.design.validation",
    "toolkit.waveforms": "toolkit.friction.waveforms",
}


#: old module path -> {name: the module that holds it now}, for the names that did not
#: move with their module
LEFT = {
    "toolkit.axisfile": {"template": "toolkit.models.starter"},
    "toolkit.telescope": {"template": "toolkit.models.starter"},
    "toolkit.protocol": {"ramp_study": "toolkit.studies.ramp",
                         "RampStudy": "toolkit.studies.ramp"},
    "toolkit.resources": {"check_model_memory": "toolkit.models.size",
                          "model_states": "toolkit.models.size"},
}


class _View(types.ModuleType):
    """An old module path whose names now live in more than one module."""

    def __init__(self, old: str, new: types.ModuleType):
        super().__init__(old, new.__doc__)
        self.__dict__["_new"] = new

    def __getattr__(self, name):
        home = LEFT[self.__name__].get(name)
        if home is not None:
            return getattr(importlib.import_module(home), name)
        return getattr(self.__dict__["_new"], name)


def alias(old: str) -> None:
    """Make module ``old`` (a key of :data:`MOVED`) the module at its new place, with a
    deprecation warning.

    Parameters
    ----------
    old : str
        The old module path (the caller's ``__name__``).
    """
    new = MOVED[old]
    warnings.warn(f"{old} moved to {new}; import it from there (the old path goes in the "
                  "next release)", DeprecationWarning, stacklevel=3)
    module = importlib.import_module(new)
    sys.modules[old] = _View(old, module) if old in LEFT else module
