"""A dither design checked under the Karnopp, Stribeck and LuGre friction laws.

The design (:func:`toolkit.design.selection.select_dither`) and its validation
(:func:`toolkit.design.validation.validate`) rest on the paper's law. :func:`check_laws`
simulates the chosen dither, and the axis without it, with variants of the axis's
friction over plausible parameter ranges (:func:`friction_variants`): the paper's law;
a Stribeck curve (friction falling from Ts to Tc over a Stribeck speed); LuGre
(pre-sliding micro-slip and the Stribeck curve). For each it says whether the axis
limit-cycles without the dither, whether the dither quenches it, and the pointing
errors with the dither against the design's prediction; for LuGre it also compares the
predicted dither amplitude at the wheel with the amplitude that slides the contact
(:func:`toolkit.friction.law_analysis.lugre_sliding_amplitude`).

Verdicts follow :func:`toolkit.studies.sweeps.robustness`: *limit-cycling* when, without dither,
the wheel stays stuck longer than ``max_stuck_time`` (a quarter dither period by
default) at a stretch in the window; *quenched* when, with the dither, no stuck stretch
is that long and the peak-to-peak cross-elevation error is at most ``max_pp_ratio``
times the undithered one. For LuGre, which has no true stick, a step counts as stuck
when the wheel rate at its end is within the law's ``vc`` of zero (the model's zero
band).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.core.threads import single_blas
from toolkit.core.units import MDEG
from toolkit.design.results import Constraint, DitherDesign
from toolkit.design.validation import STEPS_PER_PERIOD
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, Stribeck, lugre_gbt_like, stribeck_gbt_like
from toolkit.simulation.protocol import PAPER_RUN
from toolkit.simulation.simulate_laws import simulate_law_batch
from toolkit.simulation.simulator import simulate_batch

__all__ = ["friction_variants", "check_laws", "design_for_law", "LawCheck", "STRIBECK_SPEEDS",
           "MICROSLIPS", "SLIDE_MARGIN", "PRESLIDING_SLIDE_MARGIN"]

#: Stribeck speeds at the wheel rim, m/s, of the variants (assumed plausible range for
#: steel on steel, dry to boundary-lubricated: 0.1-10 mm/s, survey of Armstrong-Helouvry
#: et al., Automatica 30(7) 1994, section 2)
STRIBECK_SPEEDS = (1e-4, 1e-3, 1e-2)
#: micro-slip distances at the wheel rim, m, of the LuGre variants (assumed plausible
#: range for steel contacts, 1-20 um; see toolkit.friction.laws.lugre_gbt_like)
MICROSLIPS = (1e-6, 5e-6, 2e-5)


@keywords
def friction_variants(model) -> dict:
    """The axis's friction as Karnopp, Stribeck and LuGre variants, by name.

    Parameters
    ----------
    model : TelescopeModel
        Supplies Tc, Ts, vc, the wheel radius and inertia (wheel coordinate).

    Returns
    -------
    dict of str to law
        ``"Karnopp"`` (the model's law), ``"Stribeck vs=<mm/s>"`` for each of
        :data:`STRIBECK_SPEEDS`, ``"LuGre z=<um>"`` for each of :data:`MICROSLIPS` (with
        the middle Stribeck speed, 1 mm/s). Every variant keeps the model's Tc and Ts.

    See Also
    --------
    check_laws : a design simulated under each of them.
    """
    out = {"Karnopp": model.friction}
    for vs in STRIBECK_SPEEDS:
        out[f"Stribeck vs={vs * 1e3:g} mm/s"] = stribeck_gbt_like(model, stribeck_speed=vs)
    for zb in MICROSLIPS:
        out[f"LuGre z={zb * 1e6:g} um"] = lugre_gbt_like(model, microslip=zb)
    return out


@keywords
@dataclass(frozen=True, repr=False)
class LawCheck(_summary.Summary):
    """Outcome of :func:`check_laws`: one entry per law, SI units (rad, rad/s, s).

    Parameters
    ----------
    names, laws, cycling, quenched, max_xel, max_el, max_xel_off, pp_xel, pp_xel_off
        The attributes of the same names.
    stuck_on, stuck_off, predicted_xel, predicted_el, wheel_amplitude, sliding_amplitude
        The attributes of the same names.
    criteria, duration, dt, window, ramp, error_output, max_el_off
        The attributes of the same names.

    Attributes
    ----------
    names : tuple of str
    laws : tuple
    cycling, quenched : numpy.ndarray of bool
        The verdicts (module docstring).
    max_xel, max_el : numpy.ndarray
        Max ``|cross-elevation|`` and ``|elevation|`` error with the dither over the window, rad.
    max_xel_off, pp_xel, pp_xel_off : numpy.ndarray
        Without the dither: max ``|cross-elevation|`` error; peak-to-peak cross-elevation
        error with and without the dither, rad (the peak-to-peak of the judged error,
        ``error_output``: an elevation axis's elevation error).
    stuck_on, stuck_off : numpy.ndarray
        Longest stuck stretch in the window with and without the dither, s.
    predicted_xel, predicted_el : float
        The design's predicted maximum errors (made for the paper's law), rad.
    wheel_amplitude : float
        The design's predicted dither amplitude at the wheel, rad/s.
    sliding_amplitude : numpy.ndarray
        For LuGre laws the wheel-rate amplitude that slides the contact at the dither
        frequency, rad/s (NaN for the others).
    criteria : dict
        ``max_stuck_time`` (s) and ``max_pp_ratio``.
    duration, dt, window, ramp
        The protocol.
    error_output : str
        The error judged: the design's (``"elevation_error"`` for an elevation axis).
    max_el_off : numpy.ndarray
        Max ``|elevation|`` error without the dither, rad (empty where not kept: an
        azimuth axis's check).
    """

    names: tuple
    laws: tuple
    cycling: np.ndarray
    quenched: np.ndarray
    max_xel: np.ndarray
    max_el: np.ndarray
    max_xel_off: np.ndarray
    pp_xel: np.ndarray
    pp_xel_off: np.ndarray
    stuck_on: np.ndarray
    stuck_off: np.ndarray
    predicted_xel: float
    predicted_el: float
    wheel_amplitude: float
    sliding_amplitude: np.ndarray
    criteria: dict = field(default_factory=dict)
    duration: float = PAPER_RUN.duration
    dt: float = PAPER_RUN.dt
    window: tuple = PAPER_RUN.window
    ramp: float = PAPER_RUN.ramp
    error_output: str = "cross_elevation_error"
    max_el_off: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def on_elevation(self) -> bool:
        """Whether the elevation error is judged (an elevation axis)."""
        return self.error_output == "elevation_error"

    @property
    def judged_max(self) -> np.ndarray:
        """Max judged error with the dither, per law, rad."""
        return self.max_el if self.on_elevation else self.max_xel

    @property
    def judged_max_off(self) -> np.ndarray:
        """Max judged error without the dither, per law, rad."""
        return self.max_el_off if self.on_elevation else self.max_xel_off

    @property
    def judged_predicted(self) -> float:
        """The design's predicted maximum judged error, rad."""
        return self.predicted_el if self.on_elevation else self.predicted_xel

    @property
    def prediction_ratio(self) -> np.ndarray:
        """Predicted / simulated max judged error (cross-elevation; an elevation axis's
        elevation) with the dither, per law."""
        return self.judged_predicted / self.judged_max

    def _summary(self):
        n = len(self.names)
        return (f"LawCheck: {n} friction laws, {int(np.sum(self.quenched))} quenched of "
                f"{int(np.sum(self.cycling))} limit-cycling", [
                    ("laws", tuple(self.names), ""),
                    ("max |cross-el| with dither", self.max_xel, "mdeg"),
                    ("max |cross-el| without", self.max_xel_off, "mdeg"),
                    ("predicted max |cross-el|", self.predicted_xel, "mdeg"),
                    ("prediction ratio", self.prediction_ratio, "1"),
                    ("longest stuck with dither", self.stuck_on, "ms"),
                    ("window", f"{self.window[0]:g}-{self.window[1]:g}", "s"),
                    ("step", self.dt, "ms")])

    def table(self) -> str:
        """Plain-text table (udeg, ms)."""
        u = 1e-3 * MDEG
        lines = [f"{'law':<22} {'cycles':>6} {'quenched':>8} {'max xel':>9} {'pred/sim':>8} "
                 f"{'stuck on':>8} {'slides?':>8}"]
        for k, nm in enumerate(self.names):
            sl = self.sliding_amplitude[k]
            slides = "-" if not np.isfinite(sl) else f"{self.wheel_amplitude / sl:.0f}x"
            lines.append(f"{nm:<22} {str(bool(self.cycling[k])):>6} "
                         f"{str(bool(self.quenched[k])):>8} {self.max_xel[k] / u:>9.3g} "
                         f"{self.prediction_ratio[k]:>8.3g} {1e3 * self.stuck_on[k]:>8.3g} "
                         f"{slides:>8}")
        return "\n".join(lines)


def _summaries(plant, cases, duration, dt, window, workers):
    kar = [c for c, case in enumerate(cases) if isinstance(case["friction"], Karnopp)]
    oth = [c for c in range(len(cases)) if c not in kar]
    out = {}
    if kar:
        s = simulate_batch(plant, [cases[c] for c in kar], duration, dt=dt, workers=workers,
                           summary=window)
        out.update({c: (s, j) for j, c in enumerate(kar)})
    if oth:
        s = simulate_law_batch(plant, [cases[c] for c in oth], duration, dt=dt, workers=workers,
                               summary=window)
        out.update({c: (s, j) for j, c in enumerate(oth)})
    return [out[c] for c in range(len(cases))]


@keywords
@single_blas
def check_laws(design, model, *, laws=None, duration: float = PAPER_RUN.duration,
               dt: float | None = None, window=PAPER_RUN.window, ramp: float = PAPER_RUN.ramp,
               max_stuck_time: float | None = None,
               max_pp_ratio: float = 0.1, workers: int = 2) -> LawCheck:
    """Simulate a design's dither, and the axis without it, under several friction laws.

    Parameters
    ----------
    design : DitherDesign
        A feasible design (it carries the rate, amplitude, frequency and waveform).
    model : TelescopeModel
        The model; its plant is simulated.
    laws : dict of str to law, optional
        Name -> Karnopp, Stribeck or LuGre law; default :func:`friction_variants`.
    duration : float, optional
        Length of every run, s; the protocol of :func:`toolkit.design.validation.validate`
        (default the paper's, :data:`toolkit.simulation.protocol.PAPER_RUN`): every run
        starts at rest.
    dt : float, optional
        Step, s; default that of :func:`toolkit.design.validation.validate` (about 320 steps per
        dither period, at most 1 ms).
    window : (float, float), optional
        The window the statistics are taken over, s (default the paper's).
    ramp : float, optional
        The time the dither is ramped in over, s (0: switched on at t = 0; default the
        paper's).
    max_stuck_time : float, optional
        Longest stuck stretch of continuous motion, s; default a quarter dither period.
    max_pp_ratio : float
        Quenched needs the dithered peak-to-peak cross-elevation error at most this
        times the undithered one (as :func:`toolkit.studies.sweeps.robustness`).
    workers : int
        Threads.

    Returns
    -------
    LawCheck

    See Also
    --------
    friction_variants : the default laws.
    toolkit.design.validation.validate : one law, with an amplitude sweep.
    design_for_law : a design adapted to a law.
    """
    # python-control, loaded with the law analysis, costs a second: kept off the import
    from toolkit.friction.law_analysis import lugre_sliding_amplitude

    if not isinstance(design, DitherDesign):
        raise check.ParameterTypeError(
            "design", f"design must be a DitherDesign, got {type(design).__name__}")
    if not design.feasible or design.rate is None:
        raise check.ParameterError(
            "design", f"design must be feasible and carry a rate, got: {design.reason}")
    plant = getattr(model, "plant", None)
    if plant is None:
        raise check.ParameterTypeError(
            "model", f"model must be a TelescopeModel, got {type(model).__name__}")
    laws = friction_variants(model) if laws is None else dict(laws)
    if not laws:
        raise check.ParameterError(
            "laws", "laws must name at least one law")
    for nm, law in laws.items():
        if not isinstance(law, Karnopp | Stribeck | LuGre):
            raise check.ParameterTypeError(
                f"laws[{nm!r}]", f"laws[{nm!r}] must be a Karnopp, Stribeck or LuGre law, got "
                                 f"{type(law).__name__}")
    duration = check.positive("duration", duration)
    if dt is None:
        dt = min(1e-3, 1.0 / (STEPS_PER_PERIOD * float(design.frequency)))
    dt = check.positive("dt", dt)
    ramp = check.nonnegative("ramp", ramp)
    t0, t1 = check.time_window("window", window, ramp, duration)
    stuck_max = (0.25 / float(design.frequency) if max_stuck_time is None
                 else check.nonnegative("max_stuck_time", max_stuck_time))
    ppr = check.positive("max_pp_ratio", max_pp_ratio)
    dither = Dither(float(design.amplitude), float(design.frequency), design.waveform,
                    ramp=ramp)
    names = tuple(laws)
    cases = []
    for nm in names:
        cases.append({"friction": laws[nm], "inputs": {"rate": design.rate}})
        cases.append({"friction": laws[nm], "inputs": {"rate": design.rate, "dither": dither}})
    res = _summaries(plant, cases, duration, dt, (t0, t1), workers)

    def stat(c, fn, name=None):
        s, j = res[c]
        return float(getattr(s, fn)(name)[j]) if name else float(getattr(s, fn)[j])

    off = range(0, 2 * len(names), 2)
    on = range(1, 2 * len(names), 2)
    max_xel = np.array([stat(c, "max_abs", "cross_elevation_error") for c in on])
    max_el = np.array([stat(c, "max_abs", "elevation_error") for c in on])
    max_xel_off = np.array([stat(c, "max_abs", "cross_elevation_error") for c in off])
    # the error judged: the design's own (an elevation axis's elevation error)
    judged = getattr(design, "error_output", "cross_elevation_error")
    on_el = judged == "elevation_error"
    pp_on = np.array([stat(c, "peak_to_peak", judged) for c in on])
    pp_off = np.array([stat(c, "peak_to_peak", judged) for c in off])
    max_el_off = (np.array([stat(c, "max_abs", "elevation_error") for c in off]) if on_el
                  else np.zeros(0))
    st_on = np.array([stat(c, "longest_stuck") for c in on])
    st_off = np.array([stat(c, "longest_stuck") for c in off])
    cycling = st_off > stuck_max
    quenched = cycling & (st_on <= stuck_max) & (pp_on <= ppr * pp_off)
    slide = np.array([lugre_sliding_amplitude(laws[nm], design.frequency)
                      if isinstance(laws[nm], LuGre) else math.nan for nm in names])
    return LawCheck(
        names=names, laws=tuple(laws[nm] for nm in names), cycling=cycling,
        quenched=quenched, max_xel=max_xel, max_el=max_el, max_xel_off=max_xel_off,
        pp_xel=pp_on, pp_xel_off=pp_off, stuck_on=st_on, stuck_off=st_off,
        predicted_xel=float(design.predicted_cross_elevation_error),
        predicted_el=float(design.predicted_elevation_error),
        wheel_amplitude=float(design.wheel_amplitude), sliding_amplitude=slide,
        criteria={"max_stuck_time": stuck_max, "max_pp_ratio": ppr}, duration=duration,
        dt=dt, window=(t0, t1), ramp=ramp, error_output=judged, max_el_off=max_el_off)


#: a design for a LuGre law needs the wheel's dither amplitude at least this many times
#: the sliding amplitude (toolkit.friction.law_analysis.lugre_sliding_amplitude). Measured on the
#: GBT-like model (docs/guide/friction-laws.md): at 3.6 times the simulated error was the
#: predicted one (ratio 1.00), at 0.89 times it was 5.9 times larger.
SLIDE_MARGIN = 3.0
#: the same with the presliding prediction (``DesignSettings.lugre_presliding``): a dither
#: below the sliding amplitude is predicted as presliding (toolkit.design.presliding),
#: so a sliding one need only slide. On the 70-m LuGre axis of
#: docs/guide/design-accuracy.md the predicted (Karnopp) error was 1.1-1.8 times the
#: simulated from 0.0197 to 0.0253 deg/s at 20 Hz (the latter 3.0 times the sliding
#: amplitude at the wheel), and the design with this margin (0.02138 deg/s, 1.98 times)
#: simulated at the minimum of its sweeps
PRESLIDING_SLIDE_MARGIN = 1.0


@keywords
def design_for_law(design, *, law, redesign, max_rounds: int = 4, wheel_amplitudes=None,
                   where: str = "", contact_ratio=None, slide_margin: float = SLIDE_MARGIN):
    """Adapt a dither design to a friction law where the law changes the answer.

    For a :class:`~toolkit.friction.laws.LuGre` law the dither must slide the contact: the design's
    predicted wheel amplitude must be at least :data:`SLIDE_MARGIN` times
    :func:`toolkit.friction.law_analysis.lugre_sliding_amplitude` at the design's frequency. The
    check is added to ``design.constraints`` as ``"lugre_sliding"``; when it fails the
    design is made again over amplitudes from the smallest that meets it at the design's
    frequency (from ``wheel_amplitudes``; without it, the amplitude scaled by the ratio of
    the wheel amplitudes, which near the quench, where the wheel's amplitude rises
    steeply, overshoots: on the 70-m LuGre axis of docs/guide/design-accuracy.md it
    gave 9.5 times the sliding amplitude for the 3 asked), at most ``max_rounds`` times.
    Other laws leave the design as it is (the linear analysis uses only Tc and Ts).

    Parameters
    ----------
    design : DitherDesign
        The design made with the Tc and Ts of ``law``.
    law : Karnopp, Stribeck or LuGre
        The friction law designed for.
    redesign : callable
        ``redesign(amplitudes) -> DitherDesign``: the same design over those commanded
        amplitudes (rad/s).
    max_rounds : int
        Most redesigns.
    wheel_amplitudes : callable, optional
        ``wheel_amplitudes(amplitudes, frequency) -> array``: the predicted wheel
        amplitude (rad/s) of each commanded amplitude (rad/s) at the frequency (Hz).
    where : str
        When given, ``law`` and ``wheel_amplitudes`` are those of a friction other
        than the design's own (the corner of a friction range where the check is
        hardest, named by ``where``): the wheel amplitude checked is then
        ``wheel_amplitudes`` at the design's dither, not ``design.wheel_amplitude``.
    contact_ratio : callable, optional
        ``contact_ratio(frequency) -> float``: the share of the held-wheel torque the
        contact takes at the frequency (Hz)
        (:meth:`toolkit.design.predictor.DitherPredictor.contact_ratio`); the amplitude
        asked is scaled by it. Without it: 1 (a contact as stiff as a held wheel).
    slide_margin : float
        The wheel amplitude asked, in sliding amplitudes (default :data:`SLIDE_MARGIN`;
        :data:`PRESLIDING_SLIDE_MARGIN` with the presliding prediction).

    Returns
    -------
    DitherDesign
        The design with the ``"lugre_sliding"`` constraint, or the design as it was.

    See Also
    --------
    toolkit.design.selection.select_dither : calls it with ``law=``.
    check_laws : the design simulated under several laws.
    """
    # python-control, loaded with the law analysis, costs a second: kept off the import
    from toolkit.friction.law_analysis import lugre_sliding_amplitude

    if not isinstance(law, Karnopp | Stribeck | LuGre):
        raise check.ParameterTypeError(
            "law", f"law must be a Karnopp, Stribeck or LuGre law, got "
                   f"{type(law).__name__}")
    if not isinstance(law, LuGre) or not design.feasible:
        return design
    if any(c.name == "presliding" and c.satisfied for c in design.constraints):
        # a dither that does not slide the contact, predicted as such
        # (toolkit.design.presliding): the sliding check does not apply
        return design
    d = design
    for _ in range(max_rounds):
        share = 1.0 if contact_ratio is None else float(contact_ratio(d.frequency))
        need = slide_margin * share * lugre_sliding_amplitude(law, d.frequency)
        wheel = (float(d.wheel_amplitude) if not where else float(
            np.asarray(wheel_amplitudes(np.array([d.amplitude]), d.frequency))[0]))
        ok = wheel >= need * (1 - 1e-9)
        con = Constraint(
            "lugre_sliding", wheel, float(need), ">=", bool(ok),
            f"dither amplitude at the wheel against {slide_margin:g} times the amplitude "
            f"that slides the LuGre contact at {d.frequency:.4g} Hz (2 pi f Ts / sigma0)"
            + ("" if share == 1.0 else f" times the contact's torque share {share:.3g}")
            + (f", at {where}" if where else "") + "; rad/s", "rad/s")
        if ok:
            note = ("" if d is design else
                    f"; amplitude raised from {design.amplitude:.4g} rad/s so that the dither "
                    f"slides the LuGre contact")
            return replace(d, constraints=tuple(d.constraints) + (con,),
                           reason=d.reason + note)
        start = float(d.amplitude) * need / max(wheel, 1e-300) * 1.01
        if wheel_amplitudes is not None:  # the smallest that meets it, on a 0.25 % grid
            grid = float(d.amplitude) * np.geomspace(1.0, 30.0, 1400)
            meets = np.flatnonzero(np.asarray(wheel_amplitudes(grid, d.frequency))
                                   >= need * (1 + 1e-9))
            if meets.size:
                start = float(grid[meets[0]])
        d = redesign(start * np.geomspace(1.0, 30.0, 61))
        if not d.feasible:
            return replace(d, reason=f"{d.reason}; the LuGre contact needs a wheel dither "
                                     f"amplitude of at least {need:.4g} rad/s")
    return replace(d, feasible=False, reason=f"no design slides the LuGre contact after "
                                             f"{max_rounds} rounds")
