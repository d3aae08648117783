"""Choose a dither (amplitude, frequency, waveform) from linear analysis, and check it
against the reference simulator.
"""

from toolkit.design.selection import (
    HARMONICS,
    MARGIN,
    MIN_FREQUENCY,
    N_PHASE,
    TIE,
    Conflict,
    Constraint,
    DesignChart,
    DesignSettings,
    DitherDesign,
    DitherPredictor,
    Evaluation,
    Relaxation,
    WaveformVerdict,
    delivery,
    design_chart,
    dither_needed,
    select_dither,
    structural_mode_frequency,
)

__all__ = [
    "HARMONICS", "MARGIN", "MIN_FREQUENCY", "N_PHASE", "TIE", "Conflict", "Constraint",
    "DesignChart", "DesignSettings", "DitherDesign", "DitherPredictor", "Evaluation",
    "Relaxation", "WaveformVerdict", "delivery", "design_chart", "dither_needed",
    "select_dither", "structural_mode_frequency",
]
