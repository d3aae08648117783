"""Calibration of the GBT-like azimuth model to the paper's headline results.

The model calibrated is the built-in :func:`toolkit.models.telescope.gbt`, the GBT-like axis
with the stiff drive chain that the paper's dithered results need
(docs/guide/dither-error.md); ``--model gbt-soft-drive`` evaluates
:func:`toolkit.models.telescope.gbt_soft_drive`, the variant with the compliant drives of
the undithered-only calibration. Run
``python -m toolkit.calibration.paper`` to rerun the procedure and print every target with
the value reached; ``--out FILE.toml`` writes the calibrated values as an axis file on
the built-in base (tagged ``provenance = "calibrated"``; the package's own files in
``toolkit/models/data`` are never written); ``--check`` only evaluates the current model.
Stages A and C are uses of the general mechanism of :mod:`toolkit.calibration.fitting`
(``dither calibrate`` for any axis): grid searches of :func:`toolkit.calibration.fitting.fit`
with the targets of :func:`stage_a_targets` and :func:`stage_c_targets` (the dithered
quantities, ``best_dither_amplitude`` among them); stage B solves two output-only
factors on the mode signals of two runs.

The targets (paper [1]_ section IV and Figs. 4, 8, 10), on the reference simulator
:func:`toolkit.simulation.simulator.simulate`, every run one of the paper's protocol
(:data:`toolkit.simulation.protocol.PAPER_RUN`: from rest at t = 0, 40 s, statistics over
35-40 s, the dither switched on at t = 0 without a ramp; step 1 ms without dither and
the step that resolves the dither with it, :func:`toolkit.simulation.steps.resolving_step`, about
0.1 ms here), at a constant azimuth rate:

1. at 0.3 mdeg/s without dither: stick-slip; peak-to-peak cross-elevation error
   1.4 mdeg (within 30 %); maximum elevation error 0.19 mdeg (within 50 %);
2. stick-slip at 0.3 mdeg/s and below, smooth tracking (no sticking after the initial
   transient) at 0.5 mdeg/s and above;
3. with a 30 Hz sine dither: the amplitude that minimises the
   maximum cross-elevation error (the simulated Fig. 8 optimum) lies in
   0.12-0.27 deg/s, and at 0.18 deg/s the maximum cross-elevation and elevation errors
   are within 2 x of the paper's 0.08 and 0.014 mdeg;
4. the friction-free closed loop is stable, with gain margins >= 2 and phase margins
   >= 40 deg on the rate and position loops.

The procedure, in three stages run in the order A, C, B, each a grid that anyone can
rerun (from the current file's values, it returns them: the procedure is at its fixed
point):

A. Servo tuning (``rate_bandwidth``, ``rate_integral``, ``position_bandwidth``): the
   stick-slip amplitude scales like (Ts - Tc) over the servo stiffness and the onset rate
   like (Ts - Tc) over the loop's impedance, so these three set targets 1-2. Among the
   grid points that meet the margins of target 4 and the onset of target 2, take the one
   whose peak-to-peak cross-elevation error at 0.3 mdeg/s is closest to 1.4 mdeg
   (in log ratio).
B. Elevation coupling (``mode_elevation_gain``), last: the elevation error is an
   output only, linear in these gains. One factor on the first mode's gain and one on
   the others' are solved so that the maximum elevation error is 0.19 mdeg without
   dither and 0.014 mdeg with the paper's dither (runs of the model of stages A and C,
   the mode signals stored once): the slow stick-slip error is mostly the first mode's,
   the 30 Hz leakage weighs every mode by its participation, so the two factors set the
   two numbers. Of the solutions the one nearest the assumed pattern (equal factors) is
   taken.
C. Dither path (``truck_stiffness``, ``gear_stiffness``): the error a dither leaves at
   the Fig. 8 optimum is its leakage to the dish (:mod:`toolkit.studies.mechanism`), set by how
   stiffly the wheels, trucks and alidade hold together at 30 Hz (the truck
   attachment) and by how much of the drive torque reaches the wheels (the gear
   compliance, which also sets the amplitude at which the dither frees them). Grid of
   both; the fit's targets (:func:`stage_c_targets`): the simulated optimum near
   0.18 deg/s within 0.12-0.27 deg/s and the maximum cross-elevation error at
   0.18 deg/s near 0.08 mdeg within 2 x.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, section IV, Figs. 4, 8 and 10.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolkit.calibration.fitting import FreeParameter, Settings, Target, fit, write_axis_file
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.files import check_output_path
from toolkit.core.signature import keywords
from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.models.schema import is_built_in, state_names
from toolkit.models.telescope import TelescopeModel, gbt, gbt_soft_drive
from toolkit.simulation.protocol import PAPER_RUN
from toolkit.simulation.simulator import simulate_batch

__all__ = ["PAPER", "WINDOW", "DURATION", "DT", "DT_DITHER", "STICK_RATES_MDEG_S",
           "SMOOTH_RATES_MDEG_S", "AMPLITUDES_DEG_S", "TRANSIENT_END", "Evaluation", "dither",
           "no_dither_runs", "evaluate", "RATE_BANDWIDTHS", "RATE_INTEGRALS",
           "POSITION_BANDWIDTHS", "stage_a_targets", "STAGE_A_SETTINGS", "stage_a", "stage_b",
           "TRUCK_STIFFNESSES", "GEAR_STIFFNESSES", "stage_c_targets", "STAGE_C_SETTINGS",
           "stage_c", "CALIBRATED", "calibrate", "write", "write_out", "report", "markdown",
           "main"]

#: the paper's numbers (section IV)
PAPER = {"cross_elevation_pp_mdeg": 1.4, "elevation_max_mdeg": 0.19,
         "dither_amplitude_deg_s": round(PAPER_RUN.amplitude / DEG, 12),
         "dither_frequency_hz": PAPER_RUN.frequency,
         "cross_elevation_max_dither_mdeg": 0.08, "elevation_max_dither_mdeg": 0.014}
#: the protocol's window, duration and step without dither (s): those of PAPER_RUN
WINDOW, DURATION, DT = PAPER_RUN.window, PAPER_RUN.duration, PAPER_RUN.dt
#: step of the runs with the 30 Hz dither: PAPER_RUN's, the step that resolves it
#: (toolkit.simulation.steps.resolving_step: about 320 steps per period here). At 1 ms (33 steps)
#: the stick events within each dither period are resolved too coarsely and the error
#: carries step artefacts of several udeg.
DT_DITHER = PAPER_RUN.dt_dither
STICK_RATES_MDEG_S = (0.1, 0.2, 0.3)
SMOOTH_RATES_MDEG_S = (0.5, 0.7, 1.0, 2.0)
#: dither amplitudes of the sweep, deg/s (azimuth rate command)
AMPLITUDES_DEG_S = tuple(np.round(np.arange(0.03, 0.4501, 0.015), 4))
TRANSIENT_END = 20.0  # s; sticking after this counts as sticking in steady state


@keywords
@dataclass(repr=False)
class Evaluation(_summary.Summary):
    """Every calibration figure of one model (units in the names).

    Parameters
    ----------
    pp_mdeg : float
        Peak-to-peak cross-elevation error at 0.3 mdeg/s without dither, mdeg.
    xel_max_mdeg : float
        Maximum absolute cross-elevation error of the same run, mdeg.
    el_max_mdeg : float
        Maximum absolute elevation error of the same run, mdeg.
    stuck_fraction : dict of float to float
        Rate (mdeg/s) -> fraction of the steps stuck after the transient, without
        dither.
    amplitudes : ndarray
        Dither amplitudes of the sweep, deg/s.
    xel_max_dither_mdeg : ndarray
        Maximum absolute cross-elevation error at each amplitude, mdeg.
    el_max_dither_mdeg : ndarray
        Maximum absolute elevation error at each amplitude, mdeg.
    best_amplitude : float
        The sweep's amplitude of least cross-elevation error, deg/s (NaN without a
        sweep).
    xel_ratio_018 : float
        Maximum cross-elevation error without dither over that with the paper's 0.18
        deg/s dither.
    el_ratio_018 : float
        The same ratio of the elevation errors.
    margins : toolkit.models.telescope.Margins, optional
        The model's loop margins.
    pinion_max_Nm : float
        Maximum pinion torque per drive without dither at 0.3 mdeg/s, N m.
    xel_018_mdeg : float
        Maximum cross-elevation error with the paper's dither, mdeg.
    el_018_mdeg : float
        Maximum elevation error of the same run, mdeg.
    """

    pp_mdeg: float
    xel_max_mdeg: float
    el_max_mdeg: float
    stuck_fraction: dict  # rate (mdeg/s) -> fraction of steps stuck after TRANSIENT_END
    amplitudes: np.ndarray  # deg/s
    xel_max_dither_mdeg: np.ndarray
    el_max_dither_mdeg: np.ndarray
    best_amplitude: float  # deg/s
    xel_ratio_018: float
    el_ratio_018: float
    margins: object = field(repr=False, default=None)
    pinion_max_Nm: float = math.nan  # per drive, 35-40 s, 0.3 mdeg/s, no dither
    xel_018_mdeg: float = math.nan  # max cross-el, 35-40 s, 0.18 deg/s at 30 Hz
    el_018_mdeg: float = math.nan  # max el, same run

    def _summary(self):
        rows = [("p-p cross-el at 0.3 mdeg/s", self.pp_mdeg * MDEG, "mdeg"),
                ("max |cross-el| at 0.3 mdeg/s", self.xel_max_mdeg * MDEG, "mdeg"),
                ("max |elevation| at 0.3 mdeg/s", self.el_max_mdeg * MDEG, "mdeg"),
                ("best dither amplitude", self.best_amplitude * DEG, "deg/s"),
                ("cross-el reduction at 0.18 deg/s", self.xel_ratio_018, "1"),
                ("elevation reduction at 0.18 deg/s", self.el_ratio_018, "1"),
                ("dither amplitudes", np.asarray(self.amplitudes) * DEG, "deg/s"),
                ("max pinion torque", self.pinion_max_Nm, "N m")]
        if self.margins is not None:
            met = [ok for ok, _ in self.targets().values()]
            rows.insert(0, ("targets met", f"{sum(met)} of {len(met)}", ""))
        return "Evaluation: calibration figures of the GBT-like model", rows

    def targets(self) -> dict[str, tuple[bool, str]]:
        """Target name -> (met, description with the value reached)."""
        m = self.margins
        stick = [self.stuck_fraction[r] for r in STICK_RATES_MDEG_S]
        smooth = [self.stuck_fraction[r] for r in SMOOTH_RATES_MDEG_S]
        lo, hi = 0.7 * PAPER["cross_elevation_pp_mdeg"], 1.3 * PAPER["cross_elevation_pp_mdeg"]
        elo, ehi = 0.5 * PAPER["elevation_max_mdeg"], 1.5 * PAPER["elevation_max_mdeg"]
        return {
            "pp_cross_elevation": (lo <= self.pp_mdeg <= hi,
                                   f"p-p cross-el at 0.3 mdeg/s {self.pp_mdeg:.3f} mdeg "
                                   f"(paper 1.4, allowed {lo:.2f}-{hi:.2f})"),
            "max_elevation": (elo <= self.el_max_mdeg <= ehi,
                              f"max elevation at 0.3 mdeg/s {self.el_max_mdeg:.4f} mdeg "
                              f"(paper 0.19, allowed {elo:.3f}-{ehi:.3f})"),
            "stick_slip_low_rates": (all(0.0 < s < 1.0 for s in stick),
                                     "stuck fraction after 20 s at "
                                     + ", ".join(f"{r} mdeg/s: {s:.3f}"
                                                 for r, s in zip(STICK_RATES_MDEG_S, stick,
                                                                 strict=True))),
            "smooth_high_rates": (all(s == 0.0 for s in smooth),
                                  "stuck fraction after 20 s at "
                                  + ", ".join(f"{r} mdeg/s: {s:.3f}"
                                              for r, s in zip(SMOOTH_RATES_MDEG_S, smooth,
                                                              strict=True))),
            "best_dither_amplitude": (0.12 <= self.best_amplitude <= 0.27,
                                      f"amplitude minimising max cross-el "
                                      f"{self.best_amplitude:.3f} deg/s (paper 0.18, "
                                      f"allowed 0.12-0.27)"),
            "dithered_cross_elevation": (
                0.5 <= self.xel_018_mdeg / PAPER["cross_elevation_max_dither_mdeg"] <= 2.0,
                f"max cross-el with 0.18 deg/s at 30 Hz {self.xel_018_mdeg:.4f} mdeg "
                f"(paper 0.08, allowed 0.04-0.16); {self.xel_ratio_018:.1f} x smaller than "
                f"without (paper 18 x)"),
            "dithered_elevation": (
                0.5 <= self.el_018_mdeg / PAPER["elevation_max_dither_mdeg"] <= 2.0,
                f"max el with 0.18 deg/s at 30 Hz {self.el_018_mdeg:.4f} mdeg "
                f"(paper 0.014, allowed 0.007-0.028); {self.el_ratio_018:.1f} x smaller "
                f"than without (paper 14 x)"),
            "linear_loop": (bool(m.instability is None and m.rate_gain_margin >= 2
                                 and m.position_gain_margin >= 2
                                 and m.rate_phase_margin >= 40
                                 and m.position_phase_margin >= 40),
                            f"unstable: {m.instability}" if m.instability is not None else
                            f"stable={m.stable}, rate loop GM {m.rate_gain_margin:.3g} "
                            f"PM {m.rate_phase_margin:.1f} deg at {m.rate_crossover:.3f} Hz, "
                            f"position loop GM {m.position_gain_margin:.3g} "
                            f"PM {m.position_phase_margin:.1f} deg at "
                            f"{m.position_crossover:.3f} Hz, min damping "
                            f"{m.min_damping:.3f}"),
        }

    @property
    def met(self) -> bool:
        return all(ok for ok, _ in self.targets().values())


@keywords
def dither(*, amplitude_deg_s: float) -> Dither:
    """The paper's 30 Hz sine dither of the given amplitude, as the protocol
    (:data:`toolkit.simulation.protocol.PAPER_RUN`) switches it on.

    Parameters
    ----------
    amplitude_deg_s : float
        Commanded azimuth rate amplitude, deg/s.
    """
    return PAPER_RUN.dither(amplitude=amplitude_deg_s * DEG)


@keywords
def no_dither_runs(model: TelescopeModel, *, rates_mdeg_s, window=WINDOW):
    """Window statistics of runs from rest at the given rates, no dither.

    Parameters
    ----------
    model : TelescopeModel
        The axis.
    rates_mdeg_s : sequence of float
        Tracking rates, mdeg/s.
    window : (float, float)
        Window of the statistics, s.

    See Also
    --------
    evaluate
    """
    cases = [{"inputs": {"rate": r * MDEG}} for r in rates_mdeg_s]
    return simulate_batch(model.plant, cases, DURATION, dt=DT, friction=model.friction,
                          summary=window)


@keywords
def evaluate(model: TelescopeModel, *, amplitudes=AMPLITUDES_DEG_S,
             dither_sweep: bool = True) -> Evaluation:
    """Run every calibration case on ``model`` and collect the figures.

    Parameters
    ----------
    model : TelescopeModel
        The axis.
    amplitudes : sequence of float
        Dither amplitudes of the sweep, deg/s.
    dither_sweep : bool
        Run the sweep (else only the paper's amplitude).

    See Also
    --------
    report, markdown
    """
    rates = sorted(set(STICK_RATES_MDEG_S) | set(SMOOTH_RATES_MDEG_S))
    main = no_dither_runs(model, rates_mdeg_s=[0.3])
    late = no_dither_runs(model, rates_mdeg_s=rates, window=(TRANSIENT_END, DURATION))
    stuck = {r: float(late.stuck_fraction[i]) for i, r in enumerate(rates)}
    pp = float(main.peak_to_peak("cross_elevation_error")[0]) / MDEG
    xmax = float(main.max_abs("cross_elevation_error")[0]) / MDEG
    emax = float(main.max_abs("elevation_error")[0]) / MDEG
    amps = np.asarray(amplitudes if dither_sweep else (), dtype=float)
    amps_all = np.concatenate([amps, [PAPER["dither_amplitude_deg_s"]]])
    cases = [{"inputs": {"rate": 0.3 * MDEG, "dither": dither(amplitude_deg_s=a)}}
             for a in amps_all]
    S = simulate_batch(model.plant, cases, DURATION, dt=DT_DITHER, friction=model.friction,
                       summary=WINDOW)
    xd = S.max_abs("cross_elevation_error") / MDEG
    ed = S.max_abs("elevation_error") / MDEG
    best = float(amps[int(np.argmin(xd[:-1]))]) if amps.size else math.nan
    return Evaluation(pp, xmax, emax, stuck, amps, xd[:-1], ed[:-1], best,
                      xmax / xd[-1], emax / ed[-1], model.margins(),
                      float(main.max_abs("pinion_torque")[0]), float(xd[-1]), float(ed[-1]))


# ---------------------------------------------------------------------------- stages
RATE_BANDWIDTHS = (0.35, 0.4, 0.45, 0.5, 0.55)
RATE_INTEGRALS = (0.08, 0.1, 0.12, 0.15)
POSITION_BANDWIDTHS = (0.12, 0.15, 0.18)


@keywords
def stage_a_targets() -> list:
    """Stage A as targets of :func:`toolkit.calibration.fitting.fit`: the p-p cross-elevation
    error at 0.3 mdeg/s near 1.4 mdeg (cost in log ratio), subject to target 4's margins
    and target 2's onset (stuck after 20 s at 0.3 mdeg/s, never at 0.5 mdeg/s and
    above)."""
    lin = [Target(q, bounds={"at_least": b}) for q, b in (
        ("min_damping", 0.0), ("rate_gain_margin", 2.0), ("position_gain_margin", 2.0),
        ("rate_phase_margin", math.radians(40.0)), ("position_phase_margin",
                                                     math.radians(40.0)))]
    lin[0] = Target("min_damping", bounds={"above": 0.0})
    onset = [Target("stuck_fraction", rate=0.3 * MDEG, bounds={"above": 0.0})]
    onset += [Target("stuck_fraction", rate=r * MDEG, bounds={"at_most": 0.0})
              for r in SMOOTH_RATES_MDEG_S]
    pp = Target("cross_elevation_pp", value=PAPER["cross_elevation_pp_mdeg"] * MDEG,
                rate=0.3 * MDEG, tolerance=0.3)
    return lin + onset + [pp]


#: the runs of stage A (those of :func:`evaluate` without dither)
STAGE_A_SETTINGS = dict(duration=DURATION, window=WINDOW, transient=TRANSIENT_END, dt=DT,
                        method="grid")


@keywords
def stage_a(base: dict, *, verbose=True) -> dict:
    """Servo tuning: closest p-p to 1.4 mdeg among stable, well-margined grid points
    with stick-slip at 0.3 mdeg/s and none at 0.5 mdeg/s and above; a grid search of
    :func:`toolkit.calibration.fitting.fit` (the first point of the lowest cost wins).

    Parameters
    ----------
    base : dict
        Parameter overrides of the model so far (SI).
    verbose : bool
        Print each grid point.

    See Also
    --------
    stage_a_targets, stage_b, stage_c
    """

    free = [FreeParameter("rate_bandwidth", values=RATE_BANDWIDTHS),
            FreeParameter("rate_integral", values=RATE_INTEGRALS),
            FreeParameter("position_bandwidth", values=POSITION_BANDWIDTHS)]
    try:
        res = fit(gbt(**base), free=free, targets=stage_a_targets(),
                  settings=Settings(**STAGE_A_SETTINGS), verbose=verbose)
    except ValueError:
        raise RuntimeError("stage A: no grid point meets the onset and margin "
                           "targets") from None
    return dict(base, **res.values)


def _mode_signals(model: TelescopeModel, dither_=None) -> np.ndarray:
    """Each mode's contribution to the beam elevation per unit elevation gain over the
    window (rad, shape (steps, modes)) of the run from rest at 0.3 mdeg/s, with
    ``dither_`` or without (the default step of :meth:`TelescopeModel.track`)."""
    res = model.track(0.3 * MDEG, dither=dither_, duration=DURATION, dt=None if dither_
                      else DT, states=True)
    names = state_names(len(model.value("mode_frequency")))
    iq = [names.index(f"mode{i + 1}") for i in range(len(names[8::2]))]
    sel = (res.t >= WINDOW[0]) & (res.t < WINDOW[1])
    return res.states[sel][:, iq] / model.wheel_ratio


@keywords
def stage_b(base: dict) -> dict:
    """Elevation gains: one factor on the first mode's, one on the others', so that the
    max elevation error over the window is 0.19 mdeg without dither and 0.014 mdeg with
    the paper's (0.18 deg/s, 30 Hz).

    The elevation error is an output only, linear in these gains: the mode signals of the
    two runs (:func:`_mode_signals`) give it for any factors without another run. Both
    errors scale with a common factor, so the ratio ``r`` of the second factor to the
    first is solved first (the error ratio, a function of ``r`` alone, equal to the
    paper's 0.014 / 0.19), on a grid of ``r`` in [-3, 3] refined by ``brentq``; of the
    roots the one nearest ``r = 1`` (the assumed pattern) is taken, then the common
    factor puts the undithered error on 0.19 mdeg exactly.

    Parameters
    ----------
    base : dict
        Parameter overrides of the model of stages A and C (SI).
    """
    from scipy.optimize import brentq  # scipy.optimize: heavy, only for this stage

    m = gbt(**base)
    g0 = np.asarray(m.value("mode_elevation_gain"), dtype=float)
    Qu = _mode_signals(m) @ np.diag(g0)
    Qd = _mode_signals(m, dither(amplitude_deg_s=PAPER["dither_amplitude_deg_s"])) \
        @ np.diag(g0)
    first = np.zeros(g0.size)
    first[0] = 1.0

    def gains(r):
        return first + r * (1.0 - first)

    want = PAPER["elevation_max_dither_mdeg"] / PAPER["elevation_max_mdeg"]

    def excess(r):
        g = gains(r)
        return math.log(np.abs(Qd @ g).max() / np.abs(Qu @ g).max() / want)

    grid = np.linspace(-3.0, 3.0, 121)
    vals = [excess(r) for r in grid]
    roots = [brentq(excess, a, b, xtol=1e-10) for a, b, fa, fb in
             zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True) if fa * fb < 0]
    if not roots:
        raise RuntimeError("stage B: no elevation factors give the paper's dithered / "
                           "undithered elevation ratio 0.014 / 0.19")
    r = min(roots, key=lambda x: abs(x - 1.0))
    scale = PAPER["elevation_max_mdeg"] * MDEG / np.abs(Qu @ gains(r)).max()
    return dict(base, mode_elevation_gain=[round(float(g), 4)
                                           for g in g0 * gains(r) * scale])


#: the grid of stage C, N m/rad (wheel coordinate: truck total, gear per drive)
TRUCK_STIFFNESSES = (1.0e10, 1.5e10, 2.0e10, 2.5e10)
GEAR_STIFFNESSES = (4.0e8, 4.5e8, 5.0e8, 5.5e8, 6.0e8)


@keywords
def stage_c_targets() -> list:
    """Stage C as targets of :func:`toolkit.calibration.fitting.fit`: the simulated Fig. 8
    optimum (30 Hz) near 0.18 deg/s, within 0.12-0.27 deg/s, and the max cross-elevation
    error with 0.18 deg/s near the paper's 0.08 mdeg, within 2 x (cost in log ratio, a
    factor 2 costing 1)."""
    f0, d0 = PAPER["dither_frequency_hz"], PAPER["dither_amplitude_deg_s"] * DEG
    x = PAPER["cross_elevation_max_dither_mdeg"] * MDEG
    return [Target("best_dither_amplitude", value=d0, rate=0.3 * MDEG, dither_frequency=f0,
                   tolerance=0.5, bounds={"at_least": 0.12 * DEG, "at_most": 0.27 * DEG}),
            Target("cross_elevation_max", value=x, rate=0.3 * MDEG, dither_amplitude=d0,
                   dither_frequency=f0, tolerance=1.0,
                   bounds={"at_least": 0.5 * x, "at_most": 2.0 * x})]


#: the runs of stage C (those of :func:`evaluate` with dither)
STAGE_C_SETTINGS = dict(STAGE_A_SETTINGS, dither_ramp=PAPER_RUN.ramp, dither_dt=DT_DITHER,
                        dither_amplitudes=tuple(a * DEG for a in AMPLITUDES_DEG_S))


@keywords
def stage_c(base: dict, *, verbose=True) -> dict:
    """Truck and gear stiffness: a grid search of :func:`toolkit.calibration.fitting.fit` with
    the targets of :func:`stage_c_targets` (the first point of the lowest cost wins).

    Parameters
    ----------
    base : dict
        Parameter overrides of the model of stage A (SI).
    verbose : bool
        Print each grid point.

    See Also
    --------
    stage_c_targets, stage_a, stage_b
    """

    free = [FreeParameter("truck_stiffness", values=TRUCK_STIFFNESSES),
            FreeParameter("gear_stiffness", values=GEAR_STIFFNESSES)]
    try:
        res = fit(gbt(**base), free=free, targets=stage_c_targets(),
                  settings=Settings(**STAGE_C_SETTINGS), verbose=verbose)
    except ValueError:
        raise RuntimeError("stage C: no grid point meets the dithered targets") from None
    return dict(base, **res.values)


CALIBRATED = ("rate_bandwidth", "rate_integral", "position_bandwidth", "mode_elevation_gain",
              "truck_stiffness", "gear_stiffness")


@keywords
def calibrate(*, verbose=True) -> dict:
    """Run stages A, C, B (in that order) from the file's values; return the calibrated
    values. Stage B goes last because the elevation gains enter no dynamics: it takes
    the runs of the model that stages A and C made.

    Parameters
    ----------
    verbose : bool
        Print the stages and their grid points.

    See Also
    --------
    stage_a, stage_b, stage_c, write, write_out
    """
    base: dict = {}
    if verbose:
        print("stage A: servo tuning")
    base = stage_a(base, verbose=verbose)
    if verbose:
        print("stage C: dither path")
    base = stage_c(base, verbose=verbose)
    if verbose:
        print("stage B: elevation coupling (last: it changes no dynamics)")
    base = stage_b(base)
    return {k: base[k] for k in CALIBRATED if k in base}


_TARGETS = {
    "rate_bandwidth": "stage A: stick-slip amplitude and onset (targets 1-2)",
    "rate_integral": "stage A: stick-slip amplitude and onset (targets 1-2)",
    "position_bandwidth": "stage A: stick-slip amplitude and onset (targets 1-2)",
    "mode_elevation_gain": "stage B: max elevation error 0.19 mdeg at 0.3 mdeg/s without "
                           "dither and 0.014 mdeg with 0.18 deg/s at 30 Hz (targets 1, 3)",
    "truck_stiffness": "stage C: Fig. 8 optimum near 0.18 deg/s and max cross-elevation "
                       "error 0.08 mdeg with it (target 3)",
    "gear_stiffness": "stage C: Fig. 8 optimum near 0.18 deg/s and max cross-elevation "
                      "error 0.08 mdeg with it (target 3)",
}


@keywords
def write(values: dict, *, path) -> None:
    """Store ``values`` in a complete parameter file of the schema of gbt.toml (a copy),
    tagged ``provenance = "calibrated"`` with the target that set them; the parameter's
    reason (what it means) is kept. The built-in file itself is never written: use
    ``--out`` (:func:`write_out`) for an axis file on the built-in base.

    Parameters
    ----------
    values : dict
        Calibration parameters (:data:`CALIBRATED`) -> value, SI.
    path : path
        A copy of gbt.toml, rewritten in place.

    See Also
    --------
    write_out
    """
    path = Path(path)
    if is_built_in(path):
        raise check.ParameterError(
            "path", f"path: the package's own {path.name} is never written; "
                    "write a copy or an axis file (--out)")
    check_output_path(path, parameter="path")
    bad = sorted(set(values) - set(_TARGETS))
    if bad:
        raise check.ParameterError(
            "values", f"values: {bad[0]!r} is not a calibration parameter; allowed: "
                      f"{', '.join(_TARGETS)}")
    text = path.read_text()
    for key, val in values.items():
        sval = (f"[{', '.join(repr(float(v)) for v in val)}]" if isinstance(val, list | tuple)
                else repr(float(val)))
        pat = re.compile(rf"(?m)^\[{key}\]\n(?:[^\[\n][^\n]*\n?)*")
        mt = pat.search(text)
        if mt is None:
            raise RuntimeError(f"cannot find parameter {key} in {path}")
        lines = [ln for ln in mt.group(0).splitlines() if not ln.startswith("target =")
                 and ln.strip()]
        out = []
        for ln in lines:
            if ln.startswith("value ="):
                ln = f"value = {sval}"
            elif ln.startswith("provenance ="):
                ln = 'provenance = "calibrated"'
            out.append(ln)
        out.append(f'target = "{_TARGETS[key]} (python -m toolkit.calibration.paper)"')
        text = text[:mt.start()] + "\n".join(out) + "\n\n" + text[mt.end():].lstrip("\n")
    path.write_text(text.rstrip("\n") + "\n")


@keywords
def write_out(values: dict, *, out) -> None:
    """Write ``values`` as an axis file on the built-in base (``base = "gbt"``), each
    tagged calibrated with the stage and target that set it.

    Parameters
    ----------
    values : dict
        Calibration parameters -> value, SI.
    out : path
        The new axis file.

    See Also
    --------
    write, toolkit.calibration.fitting.write_axis_file
    """
    write_axis_file(out, values=values,
                    targets={k: f"{_TARGETS[k]} (python -m toolkit.calibration.paper)"
                             for k in values},
                    base=None, name="GBT-like azimuth (recalibrated)",
                    source="python -m toolkit.calibration.paper",
                    header="the paper's targets, section IV (python -m toolkit.calibration.paper)")


@keywords
def report(ev: Evaluation, *, out=sys.stdout) -> None:
    """Print every target of an evaluation, met or missed, and its dither sweep.

    Parameters
    ----------
    ev : Evaluation
        Of :func:`evaluate`.
    out : file
        Where to print.

    See Also
    --------
    markdown
    """
    for name, (ok, text) in ev.targets().items():
        print(f"  [{'met' if ok else 'MISSED'}] {name}: {text}", file=out)
    print("  dither sweep at 0.3 mdeg/s (amplitude deg/s: max cross-el, max el, mdeg):",
          file=out)
    for a, x, e in zip(ev.amplitudes, ev.xel_max_dither_mdeg, ev.el_max_dither_mdeg,
                       strict=True):
        print(f"    {a:6.3f}: {x:8.4f} {e:8.4f}", file=out)


def _fmt(v) -> str:
    if isinstance(v, tuple | list):
        return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"
    return f"{v:.6g}"


@keywords
def markdown(model: TelescopeModel, *, ev: Evaluation) -> str:
    """The parameter table, loop margins and the headline table, as Markdown.

    Parameters
    ----------
    model : TelescopeModel
        The axis evaluated.
    ev : Evaluation
        Its :func:`evaluate`.

    See Also
    --------
    report
    """
    lines = ["| parameter | value | unit | coordinate | provenance | source, reason or target |",
             "|---|---|---|---|---|---|"]
    for row in model.parameter_rows():
        val, unit = row["value"], row["unit"]
        if unit == "rad/s":
            val, unit = val / MDEG, "mdeg/s"
        elif unit == "rad":
            val, unit = val / DEG, "deg"
        note = row["note"].replace("|", "/")
        lines.append(f"| `{row['name']}` | {_fmt(val)} | {unit} | {row['coordinate']} | "
                     f"{row['provenance']} | {note} |")
    fr = model.friction
    tc, ts = model.pinion_friction
    lines += ["", "Derived: wheel ratio (wheel rate per azimuth rate) "
              f"{model.wheel_ratio:.4f}; total wheel friction Tc = {fr.Tc:.5g} N m, "
              f"Ts = {fr.Ts:.5g} N m; per drive at the pinion Tc = {tc:.5g} N m, "
              f"Ts = {ts:.5g} N m (paper: below 5642 N m); inertias at the wheel "
              + ", ".join(f"{k} {v:.4g} kg m^2" for k, v in model.inertias.items())
              + "; gains " + ", ".join(f"{k} {v:.4g}" for k, v in model.gains.items())
              + " (SI)."]
    m = ev.margins
    lines += ["", "| loop | gain margin | phase margin (deg) | crossover (Hz) |",
              "|---|---|---|---|",
              f"| rate (opened at the motor torque) | {m.rate_gain_margin:.3g} | "
              f"{m.rate_phase_margin:.1f} | {m.rate_crossover:.3f} |",
              f"| position (opened at the position-PI output) | {m.position_gain_margin:.3g} | "
              f"{m.position_phase_margin:.1f} | {m.position_crossover:.3f} |"]
    p = m.poles
    p = p[p.imag >= 0]
    order = np.argsort(np.abs(p))
    lines += ["", "Closed-loop poles (friction removed), frequency (Hz) / damping: "
              + "; ".join(f"{abs(z) / (2 * math.pi):.3g} / {-z.real / abs(z):.3f}"
                          for z in p[order]) + "."]
    ix = int(np.argmin(np.abs(ev.amplitudes - PAPER["dither_amplitude_deg_s"])))
    lines += ["", "| result at 0.3 mdeg/s (window 35-40 s) | paper | this model |",
              "|---|---|---|",
              f"| peak-to-peak cross-elevation error, no dither | 1.4 mdeg | "
              f"{ev.pp_mdeg:.3f} mdeg |",
              f"| max cross-elevation error, no dither | 1.4 mdeg | {ev.xel_max_mdeg:.3f} mdeg |",
              f"| max elevation error, no dither | 0.19 mdeg | {ev.el_max_mdeg:.4f} mdeg |",
              f"| max cross-elevation error, 30 Hz 0.18 deg/s dither | 0.08 mdeg | "
              f"{ev.xel_max_dither_mdeg[ix]:.4f} mdeg |",
              f"| max elevation error, 30 Hz 0.18 deg/s dither | 0.014 mdeg | "
              f"{ev.el_max_dither_mdeg[ix]:.4f} mdeg |",
              f"| reduction of max cross-elevation error | 18 x | {ev.xel_ratio_018:.0f} x |",
              f"| reduction of max elevation error | 14 x | {ev.el_ratio_018:.0f} x |",
              f"| dither amplitude minimising max cross-elevation error | 0.18 deg/s | "
              f"{ev.best_amplitude:.3f} deg/s |",
              "| stick-slip onset | below about 0.3 mdeg/s | stick-slip at "
              + ", ".join(f"{r}" for r in STICK_RATES_MDEG_S) + "; smooth at "
              + ", ".join(f"{r}" for r in SMOOTH_RATES_MDEG_S) + " mdeg/s |",
              f"| max torque per drive at the pinion, no dither | below 5642 N m | "
              f"{ev.pinion_max_Nm:.0f} N m (Ts = {ts:.0f} N m) |"]
    return "\n".join(lines) + "\n"


@keywords
def main(argv=None) -> int:
    """``python -m toolkit.calibration.paper [--check] [--model NAME] [--out FILE.toml]
    [--markdown]``: rerun the calibration (or evaluate the model) and print the targets.

    Parameters
    ----------
    argv : list of str, optional
        The command line (default ``sys.argv[1:]``).
    """
    ap = argparse.ArgumentParser(prog="python -m toolkit.calibration.paper", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only evaluate the current model")
    ap.add_argument("--model", choices=("gbt", "gbt-soft-drive", "gbt-dithered"),
                    default="gbt",
                    help="with --check: the model evaluated (default gbt, the built-in model, "
                    "the one calibrated; gbt-soft-drive: the variant with compliant drives; "
                    "gbt-dithered: the old name of gbt)")
    ap.add_argument("--out", metavar="FILE.toml",
                    help="write the calibrated values as an axis file on the built-in base "
                    "(the built-in file itself is never written)")
    ap.add_argument("--markdown", action="store_true",
                    help="also print the parameter, margin and headline tables as Markdown")
    args = ap.parse_args(argv)
    if not args.check:
        values = calibrate()
        print("calibrated values:")
        for k, v in values.items():
            print(f"  {k} = {v}")
        if args.out:
            write_out(values, out=args.out)
            print(f"written to {args.out}")
        model = gbt(**values)
    else:
        model = gbt_soft_drive() if args.model == "gbt-soft-drive" else gbt()
    ev = evaluate(model)
    print("targets:")
    report(ev)
    if args.markdown:
        print()
        print(markdown(model, ev=ev))
    return 0 if ev.met else 1


if __name__ == "__main__":
    raise SystemExit(main())
