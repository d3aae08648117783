"""Calibrate an axis model to measured numbers: fit named parameters within bounds.

A *targets file* names the parameters to fit (with bounds) and the measured numbers::

    [parameters.rate_bandwidth]
    bounds = ["0.1 Hz", "2 Hz"]

    [[target]]
    quantity = "cross_elevation_pp"
    rate = "0.3 mdeg/s"
    value = "1.4 mdeg"
    tolerance = "10 %"

    [[target]]
    quantity = "breakaway_torque"
    value = "1400 N m"

:func:`fit` moves the free parameters until the model's values of the quantities match
the targets; :func:`write_calibrated` writes an axis file whose ``base`` is the
calibrated model's file and whose ``[parameters]`` are the fitted values, each with
``provenance = "calibrated"`` and the targets it serves. ``dither calibrate`` is the
command line of it; ``python -m toolkit.calibration.paper`` (the GBT-like model against the
paper's numbers) is one use of it.

Quantities (:data:`QUANTITIES`), all on the reference simulator from rest (every
state zero, the paper's start), without dither unless the target names one, or on the
friction-free linear loop:

=====================  ======  ===========================================================
quantity               unit    meaning
=====================  ======  ===========================================================
cross_elevation_pp     rad     peak-to-peak cross-elevation error at ``rate``, in the
                               window (default 35-40 s of a 40 s run)
cross_elevation_max    rad     max absolute cross-elevation error, same run and window
elevation_max          rad     max absolute elevation error, same run and window
best_dither_amplitude  rad/s   the dither amplitude (of ``Settings.dither_amplitudes``)
                               whose run at ``rate`` has the smallest max absolute
                               cross-elevation error in the window (the paper's Fig. 8)
stuck_fraction         1       fraction of steps stuck after ``transient`` (default 20 s)
stick_slip_onset       rad/s   the tracking rate above which a run from rest no longer
                               sticks after ``transient`` (geometric bisection of the
                               simulator, to 0.2 %, in ``onset_bracket``)
breakaway_torque       N m     stiction torque per drive at the pinion, Ts / wheels
rate_bandwidth         Hz      gain crossover of the rate loop (TelescopeModel.margins)
position_bandwidth     Hz      gain crossover of the position loop
rate_gain_margin       1       gain margins (factor) ...
position_gain_margin   1
rate_phase_margin      rad     ... and phase margins of the two loops (write "40 deg")
position_phase_margin  rad
min_damping            1       lowest damping ratio of the closed-loop poles (> 0: stable)
=====================  ======  ===========================================================

The three window quantities may name a sine dither, ``dither_amplitude`` (rad/s, added
at the plant's ``dither`` input) and ``dither_frequency`` (Hz): the run then carries it,
ramped in over ``Settings.dither_ramp`` (default the paper's protocol's, 0 s: switched on
at t = 0, :data:`toolkit.simulation.protocol.PAPER_RUN`), at the step ``Settings.dither_dt``
(default the step that resolves it, :func:`toolkit.simulation.steps.resolving_step`);
``best_dither_amplitude`` needs ``dither_frequency`` only.

A target has ``value`` (matched within ``tolerance``, relative, default 5 %) or bounds
``at_least`` / ``at_most`` / ``above`` / ``below`` (constraints). The cost of a value
target is ``(ln(measured / value) / ln(1 + tolerance))^2``, so the tolerance is the
relative error that costs 1; a measured value below 1e-3 of the target counts as 1e-3
of it (a run that does not stick has zero peak-to-peak, and the log needs a floor). A
violated constraint costs ``1e3 (1 + relative violation)``; in a grid search it
excludes the grid point.

Methods: ``"auto"`` (default): in log space for positive bounds, a coarse grid over
the box (9 points for one parameter, 5 per axis for two, 3 beyond), then a compass
search from the grid's best point, to 0.1 % in log (comparing costs only: stick-slip
statistics are piecewise smooth, which defeats finite-difference gradients);
``"grid"``: every combination of each parameter's ``values``, the lowest cost among
the feasible points, the first found winning a tie. Per-mode (list) parameters
are fitted as one factor on all entries (``scale = [lo, hi]``).

Assumptions: the simulator steps are the toolkit's converged ones for runs without
dither (1 ms, settable as ``dt``); the objective is evaluated on the same runs every
time, so it is deterministic, but stick-slip statistics are only piecewise smooth in
the parameters, and a local search can stop in a local minimum: give bounds that bracket
the answer, or a grid.

This module is the public face of the calibration: the pieces are
:mod:`toolkit.calibration.targets` (targets, free parameters, settings),
:mod:`toolkit.calibration.quantities` (the model's values),
:mod:`toolkit.calibration.optimiser` (the search), :mod:`toolkit.calibration.targetfile`
(the targets file) and :mod:`toolkit.calibration.writer` (the axis file written).
"""

from toolkit.calibration.optimiser import FitResult, fit
from toolkit.calibration.quantities import measure, stick_slip_onset
from toolkit.calibration.targetfile import read_targets
from toolkit.calibration.targets import QUANTITIES, FreeParameter, Settings, Target
from toolkit.calibration.writer import write_axis_file, write_calibrated

__all__ = ["Target", "FreeParameter", "Settings", "FitResult", "QUANTITIES", "measure",
           "fit", "read_targets", "write_calibrated", "write_axis_file", "stick_slip_onset"]
