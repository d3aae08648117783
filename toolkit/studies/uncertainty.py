"""The default uncertainty of the Monte Carlo robustness study, in a module that imports
no numpy, so that ``dither sweep --help`` prints these defaults without loading the sweep
(:mod:`toolkit.studies.sweeps` uses and re-exports them)."""

from __future__ import annotations

from toolkit.core.units import MDEG

__all__ = ["MU_RANGE", "A_RANGE", "RATE_RANGE", "VC_SCALE"]

#: default uncertainty of the Monte Carlo study (paper eq. 2-3 and section IV)
MU_RANGE = (0.0012, 0.002)  #: hard steel on steel, paper eq. 2 (published range)
A_RANGE = (1.2, 1.3)  #: stiction ratio, paper eq. 3 (published range)
RATE_RANGE = (0.06 * MDEG, 0.4 * MDEG)  #: low tracking rates, rad/s (paper section I, IV)
VC_SCALE = (0.5, 1.5)  #: vc range as multiples of the model's vc (assumed; not published)
