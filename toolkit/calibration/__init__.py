"""Calibrate an axis model to measured numbers, and the GBT-like model to the paper.
"""

from toolkit.calibration.fitting import (
    QUANTITIES,
    FitResult,
    FreeParameter,
    Settings,
    Target,
    fit,
    measure,
    read_targets,
    stick_slip_onset,
    write_axis_file,
    write_calibrated,
)

__all__ = ["QUANTITIES", "FitResult", "FreeParameter", "Settings", "Target", "fit", "measure",
           "read_targets", "stick_slip_onset", "write_axis_file", "write_calibrated"]
