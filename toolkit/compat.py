"""Old import paths of the modules that moved into the subpackages, kept for one release.

``toolkit.telescope`` (say) is an alias: importing it warns once (``DeprecationWarning``)
and gives the module at its new place, the same object, so that attributes read or
patched through either name are the same. :data:`MOVED` lists every old path.
"""

import importlib
import sys
import warnings

__all__ = ["MOVED", "alias"]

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
    "toolkit.resources": "toolkit.simulation.resources",
    "toolkit.simulate": "toolkit.simulation.simulator",
    "toolkit.simulate_laws": "toolkit.simulation.simulate_laws",
    "toolkit.steps": "toolkit.simulation.steps",
    "toolkit.sweep": "toolkit.studies.sweeps",
    "toolkit.telescope": "toolkit.models.telescope",
    "toolkit.units": "toolkit.core.units",
    "toolkit.validation": "toolkit.design.validation",
    "toolkit.waveforms": "toolkit.friction.waveforms",
}


def alias(old: str) -> None:
    """Make module ``old`` (a key of :data:`MOVED`) the module at its new place, with a
    deprecation warning."""
    new = MOVED[old]
    warnings.warn(f"{old} moved to {new}; import it from there (the old path goes in the "
                  "next release)", DeprecationWarning, stacklevel=3)
    sys.modules[old] = importlib.import_module(new)
