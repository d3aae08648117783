"""The dither waveforms the toolkit knows: one registry for every module and the CLI.

``sine``, ``triangle`` and ``square`` are periodic (amplitude = peak value); ``gaussian``
is a random dither held for one sample interval (amplitude = standard deviation), see
:class:`toolkit.friction.dither.Dither`. The names are those of the sympy derivations
(``theory.smooth_image.WAVEFORMS``), which generate the friction formulas of
``toolkit.friction.generated``; a test checks that both lists agree. This module
imports nothing, so that the command line can offer the names without loading numpy.
"""

from __future__ import annotations

#: every dither waveform, in the order the documentation lists them
WAVEFORMS: tuple[str, ...] = ("sine", "triangle", "square", "gaussian")

#: the random waveform (a Gaussian sample held per interval): no period, no harmonics
RANDOM_WAVEFORMS: tuple[str, ...] = ("gaussian",)

#: the periodic waveforms: a fundamental and odd harmonics (the design's leakage model)
PERIODIC_WAVEFORMS: tuple[str, ...] = tuple(w for w in WAVEFORMS if w not in RANDOM_WAVEFORMS)

__all__ = ["WAVEFORMS", "PERIODIC_WAVEFORMS", "RANDOM_WAVEFORMS"]
