"""Check a dither design against the reference simulator (the paper's Fig. 8 sweep).

:func:`toolkit.design.selection.select_dither` predicts the dither from linear analysis; here the
reference simulator (:mod:`toolkit.simulation.simulator`, the raw friction law of eq. 1, 4-7, no
averaging) runs the chosen point and an amplitude sweep at the chosen frequency, and
the predicted errors are set against the simulated ones.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, section IV and Fig. 8 (cross-elevation error against dither
   amplitude over the window 35-40 s), Fig. 10 (maximum errors over 35-40 s).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.core.threads import single_blas
from toolkit.core.units import ANGLE_UNITS, DEG, MDEG
from toolkit.design.predictor import DitherPredictor
from toolkit.design.results import DitherDesign
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.simulation import steps as _steps
from toolkit.simulation.protocol import PAPER_RUN
from toolkit.simulation.simulator import simulate_batch

__all__ = ["Validation", "validate", "STEPS_PER_PERIOD", "REFINE"]


@keywords
@dataclass(frozen=True, repr=False)
class Validation(_summary.Summary):
    """Predicted against simulated errors of a dither design.

    All errors are maxima of the absolute value over ``window`` (rad); amplitudes are
    commanded dither amplitudes (rad/s) at the design's frequency.

    Parameters
    ----------
    amplitudes, simulated_cross_elevation_error, simulated_elevation_error
        The attributes of the same names.
    simulated_stuck_fraction, predicted_cross_elevation_error, predicted_feasible
        The attributes of the same names.
    chosen_amplitude, frequency, chosen_simulated_cross_elevation_error
        The attributes of the same names.
    chosen_simulated_elevation_error, chosen_predicted_cross_elevation_error
        The attributes of the same names.
    chosen_predicted_elevation_error, undithered_cross_elevation_error
        The attributes of the same names.
    undithered_elevation_error, sweep_minimum, sweep_best_amplitude, ratio_to_sweep_minimum
        The attributes of the same names.
    prediction_ratio, window, dt, law
        The attributes of the same names.
    coarse_minimum, minimum_spread, refined_amplitudes, refined_cross_elevation_error
        The attributes of the same names.
    error_output, predicted_elevation_error
        The attributes of the same names.

    Attributes
    ----------
    amplitudes : numpy.ndarray
        The sweep, shape (n,), sorted; it contains the chosen amplitude.
    simulated_cross_elevation_error, simulated_elevation_error : numpy.ndarray
        Reference simulator, shape (n,).
    simulated_stuck_fraction : numpy.ndarray
        Fraction of window steps with the wheel stuck, shape (n,).
    predicted_cross_elevation_error : numpy.ndarray
        Linear prediction, shape (n,); NaN where the prediction does not apply (the
        dither cannot reverse the wheel).
    predicted_feasible : numpy.ndarray of bool
        Where the design constraints hold.
    chosen_amplitude, frequency : float
        The design's amplitude (rad/s) and frequency (Hz).
    chosen_simulated_cross_elevation_error, chosen_simulated_elevation_error : float
    chosen_predicted_cross_elevation_error, chosen_predicted_elevation_error : float
        The prediction for this protocol (the start-up error decayed over
        ``window[0] - ramp``; equal to the design's own when that is its
        ``transient_time``).
    undithered_cross_elevation_error, undithered_elevation_error : float
        The same run without dither.
    sweep_minimum : float
        Smallest simulated judged error (``error_output``: the cross-elevation error of
        an azimuth axis, the elevation error of an elevation axis) over the sweep and
        its refinement around the minimum (``refined_amplitudes``).
    sweep_best_amplitude : float
        Where it occurs, rad/s.
    coarse_minimum : float
        The smallest over the sweep's own amplitudes only (``amplitudes``); NaN when
        the sweep was not refined.
    minimum_spread : float
        ``(max - min) / min`` of the simulated cross-elevation error over the
        refinement's bracket (the refined amplitudes and the two sweep amplitudes that
        bracket the minimum): how much the minimum depends on where it is sampled at
        this step. NaN when the sweep was not refined.
    refined_amplitudes, refined_cross_elevation_error : numpy.ndarray
        The amplitudes added around the sweep's minimum (rad/s) and their simulated
        maximum judged errors (rad; the elevation error of an elevation axis, despite
        the name); empty when not refined.
    ratio_to_sweep_minimum : float
        ``chosen_simulated / sweep_minimum`` of the judged error (>= 1; the target is
        <= 1.5).
    prediction_ratio : float
        ``chosen_predicted / chosen_simulated`` of the judged error (the target is
        within [1/2, 2]).
    error_output : str
        The error judged: the design's ``error_output`` (``"cross_elevation_error"``
        or ``"elevation_error"``).
    predicted_elevation_error : numpy.ndarray
        The predicted elevation error over the sweep, rad (empty when not kept: an
        azimuth axis's validation).
    window : tuple of float
    dt : float
        The simulator step used, s.
    law : Karnopp, Stribeck, LuGre or None
        The law the runs were simulated with when ``validate(..., law=...)`` was given
        (the prediction is the design's, for the paper's law); None: the model's.
    """

    amplitudes: np.ndarray
    simulated_cross_elevation_error: np.ndarray
    simulated_elevation_error: np.ndarray
    simulated_stuck_fraction: np.ndarray
    predicted_cross_elevation_error: np.ndarray
    predicted_feasible: np.ndarray
    chosen_amplitude: float
    frequency: float
    chosen_simulated_cross_elevation_error: float
    chosen_simulated_elevation_error: float
    chosen_predicted_cross_elevation_error: float
    chosen_predicted_elevation_error: float
    undithered_cross_elevation_error: float
    undithered_elevation_error: float
    sweep_minimum: float
    sweep_best_amplitude: float
    ratio_to_sweep_minimum: float
    prediction_ratio: float
    window: tuple = field(default=(35.0, 40.0))
    dt: float = 1e-3
    law: object = None
    coarse_minimum: float = float("nan")
    minimum_spread: float = float("nan")
    refined_amplitudes: np.ndarray = field(default_factory=lambda: np.zeros(0))
    refined_cross_elevation_error: np.ndarray = field(default_factory=lambda: np.zeros(0))
    error_output: str = "cross_elevation_error"
    predicted_elevation_error: np.ndarray = field(default_factory=lambda: np.zeros(0))

    # the judged error: the design's (cross-elevation for an azimuth axis, elevation for
    # an elevation axis, whose cross-elevation error is its cross-coupling)
    @property
    def judged(self) -> str:
        """The error the sweep judges, ``"cross_elevation"`` or ``"elevation"``."""
        return self.error_output.removesuffix("_error")

    @property
    def other(self) -> str:
        """The other pointing error, reported beside it."""
        return "elevation" if self.judged == "cross_elevation" else "cross_elevation"

    def _pick(self, stem: str, which: str):
        return getattr(self, stem.format(getattr(self, which)))

    @property
    def simulated_error(self) -> np.ndarray:
        """The simulated judged error over the sweep, rad."""
        return self._pick("simulated_{}_error", "judged")

    @property
    def predicted_error(self) -> np.ndarray:
        """The predicted judged error over the sweep, rad (NaN where none applies)."""
        if self.judged == "cross_elevation":
            return self.predicted_cross_elevation_error
        if self.predicted_elevation_error.size != self.amplitudes.size:
            return np.full(self.amplitudes.shape, np.nan)
        return self.predicted_elevation_error

    @property
    def chosen_simulated_error(self) -> float:
        """The judged error simulated at the chosen amplitude, rad."""
        return self._pick("chosen_simulated_{}_error", "judged")

    @property
    def chosen_predicted_error(self) -> float:
        """The judged error predicted at the chosen amplitude, rad."""
        return self._pick("chosen_predicted_{}_error", "judged")

    @property
    def undithered_error(self) -> float:
        """The judged error without dither, rad."""
        return self._pick("undithered_{}_error", "judged")

    def _label(self, which: str) -> str:
        return {"cross_elevation": "cross-el", "elevation": "elevation"}[getattr(self, which)]

    def _summary(self):
        w = f"{self.window[0]:g}-{self.window[1]:g} s"
        own, other = self._label("judged"), self._label("other")
        return (f"Validation: max errors over {w}, {self.amplitudes.size} amplitudes at "
                f"{self.frequency:.4g} Hz", [
                    ("chosen amplitude", self.chosen_amplitude, "deg/s"),
                    (f"simulated max |{own}|", self.chosen_simulated_error, "mdeg"),
                    (f"predicted max |{own}|", self.chosen_predicted_error, "mdeg"),
                    ("prediction ratio", self.prediction_ratio, "1"),
                    (f"simulated max |{other}|", self._pick("chosen_simulated_{}_error",
                                                            "other"), "mdeg"),
                    (f"without dither, max |{own}|", self.undithered_error, "mdeg"),
                    ("sweep minimum", self.sweep_minimum, "mdeg"),
                    ("at amplitude", self.sweep_best_amplitude, "deg/s"),
                    ("spread about the minimum", self.minimum_spread, "1"),
                    ("ratio to sweep minimum", self.ratio_to_sweep_minimum, "1"),
                    ("step", self.dt, "ms"),
                    ("law", None if self.law is None else type(self.law).__name__, "")])

    def plot(self, ax=None, *, error_unit: str = "mdeg"):
        """The paper's Fig. 8: max judged error (cross-elevation; elevation for an
        elevation axis) against dither amplitude;
        returns a ``matplotlib.figure.Figure``.

        Simulated points, the predicted curve (dashed where a constraint fails) and the
        chosen amplitude, on log scales: amplitudes in deg/s, errors in ``error_unit``
        (``"mdeg"`` or ``"arcsec"``, ``dither --units``). ``ax``: an axes to draw on.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            An axes to draw on (default a new figure).
        error_unit : {"mdeg", "arcsec"}
            The unit of the errors drawn.
        """
        from toolkit.plotting import figures  # matplotlib: loaded when a figure is drawn

        ue = figures.unit_factor("error_unit", error_unit, ANGLE_UNITS)
        fig, (a,) = figures.result_axes(ax, 1, height=4.0)
        amp = self.amplitudes / DEG
        own = self.judged.replace("_", "-")
        a.plot(amp, self.simulated_error / ue, "o-", color="C0",
               label="reference simulator")
        pred_all = np.where(np.isfinite(self.predicted_error),
                            self.predicted_error / ue, np.nan)
        a.plot(amp, pred_all, "--", color="C1", alpha=0.6,
               label="prediction (constraint not met)")
        a.plot(amp, np.where(self.predicted_feasible, pred_all, np.nan), "-", color="C1",
               lw=2, label="prediction (feasible)")
        if self.refined_amplitudes.size:
            a.plot(self.refined_amplitudes / DEG, self.refined_cross_elevation_error / ue, ".",
                   color="C0", label="refined about the minimum")
        a.plot([self.chosen_amplitude / DEG], [self.chosen_simulated_error / ue],
               "r*", ms=14, label=f"chosen {self.chosen_amplitude / DEG:.3g} deg/s")
        a.axhline(self.undithered_error / ue, color="0.5", ls=":",
                  label="no dither")
        a.set_xscale("log")
        a.set_yscale("log")
        figures.plain_log_ticks(a.xaxis, amp)
        a.set_xlabel("commanded dither amplitude [deg/s]")
        a.set_ylabel(f"max |{own} error| [{error_unit}]")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
        w = f"{self.window[0]:g}-{self.window[1]:g} s"
        return figures.titled(fig, f"Validation at {self.frequency:.3g} Hz: max "
                                   f"{own} error over {w}, predicted against "
                                   f"simulated (step {self.dt * 1e3:.3g} ms)", ax)

    def table(self) -> str:
        """Predicted against simulated at the chosen point, as plain text (mdeg)."""
        return "\n".join([
            f"dither {self.chosen_amplitude / DEG:.4g} deg/s at {self.frequency:.4g} Hz",
            f"{'':28}{'predicted':>12}{'simulated':>12}{'no dither':>12}",
            f"{'max cross-elevation (mdeg)':28}"
            f"{self.chosen_predicted_cross_elevation_error / MDEG:>12.4g}"
            f"{self.chosen_simulated_cross_elevation_error / MDEG:>12.4g}"
            f"{self.undithered_cross_elevation_error / MDEG:>12.4g}",
            f"{'max elevation (mdeg)':28}"
            f"{self.chosen_predicted_elevation_error / MDEG:>12.4g}"
            f"{self.chosen_simulated_elevation_error / MDEG:>12.4g}"
            f"{self.undithered_elevation_error / MDEG:>12.4g}",
            f"sweep minimum{'' if self.judged == 'cross_elevation' else ' (elevation)'} "
            f"{self.sweep_minimum / MDEG:.4g} mdeg at "
            f"{self.sweep_best_amplitude / DEG:.4g} deg/s; chosen / minimum = "
            f"{self.ratio_to_sweep_minimum:.3f}; predicted / simulated = "
            f"{self.prediction_ratio:.3f}",
            *([] if not self.refined_amplitudes.size else [
                f"refined with {self.refined_amplitudes.size} amplitudes about the minimum "
                f"(sweep's own {self.coarse_minimum / MDEG:.4g} mdeg); spread of the "
                f"error there {self.minimum_spread:.3f} (max - min) / min"]),
        ])


#: a refinement about the sweep's minimum that keeps the cost modest
#: (``validate(..., refine=REFINE)``): six amplitudes, a third more simulator runs than
#: the default 17-amplitude sweep and the chosen point
REFINE = 6

#: reference-simulator steps per dither period, at least, when ``dt`` is not given
#: (:data:`toolkit.simulation.steps.STEPS_PER_PERIOD`)
STEPS_PER_PERIOD = _steps.STEPS_PER_PERIOD


@keywords
@single_blas
def validate(design, model, *, amplitudes=None, duration=PAPER_RUN.duration, dt=None,
             window=PAPER_RUN.window, friction=None, ramp=PAPER_RUN.ramp, workers=2,
             law=None, refine=0) -> Validation:
    """Run the reference simulator at a design's point and over an amplitude sweep.

    Parameters
    ----------
    design : DitherDesign
        A feasible result of :func:`toolkit.design.selection.select_dither` (it carries the rate).
    model : TelescopeModel or control.StateSpace
        The model the design was made for (``.plant`` and ``.friction``) or its plant.
    amplitudes : array_like, optional
        Commanded amplitudes of the sweep, rad/s; default 17 log-spaced from 1/4 to 4
        times the chosen one. The chosen amplitude is always added.
    duration : float
        Simulated time, s (default the paper's protocol,
        :data:`toolkit.simulation.protocol.PAPER_RUN`:
        40 s).
    dt : float, optional
        Simulator step, s, of every run of the sweep. Default: the step that resolves the
        chosen dither (:func:`toolkit.simulation.steps.resolving_step`: 1 ms, shortened to at least
        ``STEPS_PER_PERIOD`` (320.618) steps per dither period and to the band-ratio
        rule; see Notes). The larger amplitudes of the sweep run at the same step.
    window : (float, float)
        Window of the statistics, s (the paper's protocol: 35-40 s).
    friction : Karnopp, optional
        Friction law for a bare plant; default the model's.
    ramp : float
        Raised-cosine ramp-in of the dither, s, <= window[0]; default the paper's
        protocol's, 0 (switched on at t = 0, which leaves the window nearest its
        stationary result: :mod:`toolkit.simulation.protocol`).
    workers : int
        Threads for :func:`toolkit.simulation.simulator.simulate_batch` (both cores by default).
    law : Stribeck, LuGre or Karnopp, optional
        Simulate with this law instead (:mod:`toolkit.friction.laws`, e.g.
        ``toolkit.friction.laws.lugre_gbt_like(model)``), to check a design made for the paper's
        law under another one; the prediction stays the design's (made with the Tc and
        Ts of ``friction`` or the model's law).
        :func:`toolkit.design.law_validation.check_laws` does this over a set of variants.
    refine : int, optional
        Amplitudes added between the two sweep amplitudes that bracket the sweep's
        minimum (log-spaced), so that the minimum reported does not depend on the
        sweep's grid: at a fixed step the simulated error is not a smooth function of
        the amplitude (see Notes), and the sweep's own minimum moves with its grid.
        Default 0 (none: the sweep's own minimum, as before); :data:`REFINE` (6) adds a
        third to the cost of the default sweep. The result then reports the spread of
        the error about the minimum.

    Returns
    -------
    Validation

    See Also
    --------
    toolkit.design.selection.select_dither : the design validated.
    toolkit.design.law_validation.check_laws : the design under several friction laws.

    Notes
    -----
    Every run starts at rest on the commanded trajectory (all states zero), as in the
    paper, tracks at ``design.rate`` and has the dither ramped in over ``ramp`` s (0:
    switched on at t = 0); the window must start after the ramp has ended.

    *Step.* The simulator switches the friction only at its steps, and treats a sign
    change within a step as reaching zero (eq. 5-7): at each of the dither's velocity
    reversals the wheel may then be held for one step, depending on where in the step
    the reversal falls. At 1 ms and 30 Hz (33 steps per period) these one-step sticks
    add a slow, erratic error that is an artefact of the step: on the GBT-like model with
    compliant drives (:func:`~toolkit.models.telescope.gbt_soft_drive`) at 0.3
    mdeg/s and 0.28 deg/s, 30.7 Hz, the maximum cross-elevation error over 35-40 s was
    2.80, 2.13, 1.14 and 1.10 udeg at dt = 1, 0.5, 0.25 and 0.1 ms, against 1.09 udeg
    predicted. When a whole number of steps nearly fits one dither period, the reversals
    fall at the same place in their steps cycle after cycle, the one-step sticks lock in
    and can sustain a slow oscillation: at 256.02 steps per period (dt = 0.127 ms) the
    same case gave 5.24 udeg, against 1.18 and 1.22 udeg at 166.8 and 320.04 steps per
    period. The default step therefore resolves the period with about 320 steps and a
    golden-ratio fraction (320.618), so that the reversals sample every position in
    their steps evenly; with 160.618 steps (0.203 ms) one of seven variants of that
    model (mu = 0.002) still missed the 1.5 x target (1.58 x), with 0.1 ms it met it (1.19
    x).

    *Minimum.* For the same reason the simulated error changes erratically from one
    amplitude to the next (on the compliant-drive GBT variant up to 46 % between
    amplitudes 0.01 deg/s apart), and a sweep's minimum depends on its grid. With
    ``refine`` the sweep is refined by that many amplitudes between the neighbours of
    its minimum; ``sweep_minimum`` is the smallest over both, ``coarse_minimum`` the sweep's own and
    ``minimum_spread`` the relative range of the error over the refined bracket.
    Measured with ``refine=6`` (24 runs instead of 18, 17.5 s on one core): on that
    variant at 0.3 mdeg/s the sweep's minimum of 0.809 udeg at 0.238 deg/s becomes
    0.743 udeg at 0.211 deg/s (spread 0.48; the chosen point's ratio 1.30 becomes 1.41);
    with mu = 0.002 it falls from 1.05 to 0.866 udeg (spread 2.3), and the chosen
    point's ratio rises from 1.32 to 1.60, beyond the 1.5 x target that the sweep's own
    grid met.
    """
    _check_design(design)
    plant, law_model = _plant_and_law(model, friction)
    duration = check.positive("duration", duration)
    chosen = {"rate": design.rate, "dither": Dither(float(design.amplitude), design.frequency,
                                                     design.waveform)}
    dt = _steps.step_for(plant, law_model, dt=dt, inputs=chosen)
    ramp = check.nonnegative("ramp", ramp)
    t0, t1 = check.time_window("window", window, ramp, duration)
    d_chosen = float(design.amplitude)
    if amplitudes is None:
        amps = d_chosen * np.geomspace(0.25, 4.0, 17)
    else:
        amps = check.finite_array("amplitudes", amplitudes, positive_=True).ravel()
    amps = np.unique(np.append(amps, d_chosen))
    i_chosen = int(np.argmin(np.abs(amps - d_chosen)))
    if law is not None and not isinstance(law, Karnopp | Stribeck | LuGre):
        raise check.ParameterTypeError(
            "law", f"law must be a Karnopp, Stribeck or LuGre law, got {type(law).__name__}")
    refine = check.integer("refine", refine, minimum=0)
    sim_law = law_model if law is None else law
    xel, el, stuck = _simulate(plant, design, amps, duration, dt, (t0, t1), ramp=ramp,
                               workers=workers, friction=sim_law)
    pxel, pel, feasible = _predict(design, model, law_model, amps, t0 - ramp)
    # the error judged: the design's own (an elevation axis's elevation error)
    judged = getattr(design, "error_output", "cross_elevation_error")
    on_el = judged == "elevation_error"
    sw = (el if on_el else xel)[1:]
    p_judged = pel if on_el else pxel
    j = int(np.argmin(sw))
    c_sim = float(sw[i_chosen])
    refined = _refine(plant, design, amps, sw, j, refine, duration, dt, (t0, t1), ramp=ramp,
                      workers=workers, friction=sim_law, judged=1 if on_el else 0)
    best, best_amp = float(sw[j]), float(amps[j])
    if refined:
        r_amps, r_err, coarse, spread = refined
        k = int(np.argmin(r_err))
        if r_err[k] < best:
            best, best_amp = float(r_err[k]), float(r_amps[k])
        refined_fields = dict(coarse_minimum=coarse, minimum_spread=spread,
                              refined_amplitudes=r_amps, refined_cross_elevation_error=r_err)
    else:
        refined_fields = {}
    return Validation(
        amplitudes=amps, simulated_cross_elevation_error=xel[1:],
        simulated_elevation_error=el[1:],
        simulated_stuck_fraction=stuck[1:], predicted_cross_elevation_error=pxel,
        predicted_feasible=feasible, chosen_amplitude=d_chosen,
        frequency=float(design.frequency), chosen_simulated_cross_elevation_error=c_sim,
        chosen_simulated_elevation_error=float(el[1:][i_chosen]),
        chosen_predicted_cross_elevation_error=float(pxel[i_chosen]),
        chosen_predicted_elevation_error=float(pel[i_chosen]),
        undithered_cross_elevation_error=float(xel[0]),
        undithered_elevation_error=float(el[0]), sweep_minimum=best,
        sweep_best_amplitude=best_amp, ratio_to_sweep_minimum=c_sim / best,
        prediction_ratio=float(p_judged[i_chosen]) / c_sim,
        window=(t0, t1), dt=dt, law=law, error_output=judged,
        predicted_elevation_error=np.asarray(pel, dtype=float) if on_el else np.zeros(0),
        **refined_fields)


def _refine(plant, design, amps, sw, j, refine, duration, dt, window, *, ramp, workers,
            friction, judged=0):
    """``refine`` log-spaced amplitudes strictly between the sweep amplitudes that bracket
    its minimum ``sw[j]`` (at an end of the sweep: between it and its one neighbour),
    simulated: ``(amplitudes, errors, coarse minimum, spread)``, or None; ``judged`` 0
    for the cross-elevation error, 1 for the elevation error."""
    if refine == 0 or amps.size < 2:
        return None
    lo, hi = amps[max(j - 1, 0)], amps[min(j + 1, amps.size - 1)]
    r_amps = np.geomspace(lo, hi, refine + 2)[1:-1]
    r_amps = r_amps[~np.isin(r_amps, amps)]
    xel = _simulate(plant, design, r_amps, duration, dt, window, ramp=ramp,
                    workers=workers, friction=friction, undithered=False)[judged]
    inside = (amps >= lo) & (amps <= hi)
    around = np.concatenate([xel, sw[inside]])
    m = float(around.min())
    return r_amps, xel, float(sw[j]), float((around.max() - m) / m)


def _check_design(design) -> None:
    """A feasible design with a tracking rate, or a ParameterError naming ``design``."""
    if not isinstance(design, DitherDesign):
        raise check.ParameterTypeError(
            "design", f"design must be a DitherDesign from select_dither, got "
                      f"{type(design).__name__}")
    if not design.feasible:
        raise check.ParameterError(
            "design", f"design is not feasible ({design.reason}); nothing to validate")
    if design.rate is None:
        raise check.ParameterError(
            "design", "design has no tracking rate; select_dither needs rate=")


def _plant_and_law(model, friction):
    """The plant to simulate and the friction law of the design (``friction`` or the
    model's)."""
    import control as ct  # python-control costs a second: loaded when a run is validated

    plant = model if isinstance(model, ct.StateSpace) else getattr(model, "plant", None)
    if plant is None:
        raise check.ParameterTypeError(
            "model", f"model must be a TelescopeModel or a control.StateSpace, got "
                     f"{type(model).__name__}")
    law = friction if friction is not None else getattr(model, "friction", None)
    if law is None:
        raise check.ParameterError(
            "friction", "friction must be given for a bare plant")
    return plant, law


def _simulate(plant, design, amps, duration, dt, window, *, ramp, workers, friction,
              undithered=True):
    """The reference simulator without dither (first, unless ``undithered`` is False) and
    at each amplitude of the sweep: max |cross-elevation| and |elevation| errors and the
    stuck fraction over ``window``."""
    cases = [{"inputs": {"rate": design.rate}}] if undithered else []
    cases += [{"inputs": {"rate": design.rate,
                          "dither": Dither(float(a), design.frequency, design.waveform,
                                           ramp=ramp)}} for a in amps]
    with warnings.catch_warnings():
        # one step for the whole sweep, the chosen point's (checked above): the larger
        # amplitudes would ask for finer steps by the band-ratio rule
        warnings.simplefilter("ignore", _steps.StepWarning)
        summ = simulate_batch(plant, cases, duration, dt=dt, workers=workers,
                              friction=friction, summary=window)
    xel = summ.max_abs("cross_elevation_error")
    el = (summ.max_abs("elevation_error") if "elevation_error" in summ.names
          else np.zeros_like(xel))
    return xel, el, np.asarray(summ.stuck_fraction)


def _predict(design, model, friction, amps, transient_time):
    """The prediction over ``amps`` at the design's frequency, with the design's own
    settings and this protocol's time from full dither to the window: max
    |cross-elevation| (NaN where it does not apply) and |elevation| errors, feasibility."""
    settings = replace(design.settings, waveform=design.waveform,
                       frequencies=(design.frequency,), transient_time=transient_time)
    pred = DitherPredictor(model, friction, rate=design.rate, settings=settings)
    # few amplitudes: the averaged loop's poles for each
    grid = pred.evaluate(amps, exact_decay=True)
    pxel = np.where(grid.predicted[0], grid.cross_elevation_error[0], np.nan)
    pel = (grid.elevation_error[0] if grid.elevation_error is not None
           else np.zeros(amps.size))
    return pxel, pel, np.array(grid.feasible[0])
