"""Choose a dither (amplitude, frequency, waveform) from linear analysis, without a sweep.

The paper chose its 0.18 deg/s, 30 Hz dither by sweeping nonlinear simulations (its Fig.
8). This module predicts the same choice from the linear loop: the wheel's dither motion
by harmonic balance with the friction's describing function (:mod:`toolkit.linear.averaged`),
the slow motion from the averaged system of eq. 15, and the pointing error that the
dither leaves behind: the dither's own leakage through the loop plus the friction's
harmonics at the dither frequency. The amplitude and frequency minimise the predicted
maximum cross-elevation error subject to the constraints of continuous motion, the
smooth image's linear band, the structure, the drives and the controller's sampling.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 8 (dither), eq. 12-15 (smooth image, averaged system), section
   IV (choice of 30 Hz above the structure, and of 0.18 deg/s by the Fig. 8 sweep).
.. [2] J. P. Den Hartog, "Forced vibrations with combined Coulomb and viscous
   friction", Trans. ASME 53 (1931) 107-115: steady non-stop motion of a mass under a
   harmonic force and dry friction.

The design is split by concern, and this module gathers its public names:
:mod:`toolkit.design.settings` (the options), :mod:`toolkit.design.results` (the
design, its constraints and conflicts), :mod:`toolkit.design.engine` and
:mod:`toolkit.design.predictor` (the vectorised prediction), :mod:`toolkit.design.search`
and :mod:`toolkit.design.conflicts` (the choice on the grid and why none may be
feasible), :mod:`toolkit.design.choice` (:func:`select_dither`) and
:mod:`toolkit.design.chart` (:func:`design_chart`).

Examples
--------
>>> from toolkit.core.units import DEG, MDEG
>>> from toolkit.design.selection import select_dither
>>> from toolkit.models.telescope import gbt
>>> d = select_dither(gbt(), rate=0.3 * MDEG, check_need=False)
>>> f"{d.amplitude / DEG:.3f} deg/s at {d.frequency:.1f} Hz"
'0.988 deg/s at 94.0 Hz'
"""

from toolkit.design.chart import DesignChart, design_chart
from toolkit.design.choice import dither_needed, select_dither
from toolkit.design.engine import HARMONICS, N_PHASE
from toolkit.design.predictor import (
    MIN_FREQUENCY,
    DitherPredictor,
    Evaluation,
    delivery,
    structural_mode_frequency,
)
from toolkit.design.results import (
    Conflict,
    Constraint,
    DitherDesign,
    Relaxation,
    WaveformVerdict,
)
from toolkit.design.search import TIE
from toolkit.design.settings import MARGIN, DesignSettings

__all__ = [
    "HARMONICS", "N_PHASE", "MARGIN", "MIN_FREQUENCY", "TIE",
    "DesignSettings", "Constraint", "Relaxation", "Conflict", "WaveformVerdict",
    "DitherDesign", "Evaluation", "DitherPredictor", "DesignChart",
    "select_dither", "dither_needed", "design_chart", "structural_mode_frequency",
    "delivery",
]
