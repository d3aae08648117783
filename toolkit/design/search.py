"""The search for the best dither of one waveform over a predictor's candidates: the
periodic waveforms on the (frequency, amplitude) grid (:func:`periodic_design`), the
held Gaussian sequence by equivalent-gain analysis (:func:`gaussian_design`).

:func:`toolkit.design.selection.select_dither` runs them and compares the waveforms;
the method is in its Notes.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from toolkit.core.signature import keywords
from toolkit.core.units import counted
from toolkit.design import held, presliding
from toolkit.design.conflicts import infeasible_design
from toolkit.design.predictor import DitherPredictor, Evaluation
from toolkit.design.results import Constraint, DitherDesign
from toolkit.friction import linear_band, linear_gain
from toolkit.linear.averaged import averaged_system

__all__ = ["TIE", "periodic_design", "gaussian_design", "quench_amplitude",
           "chosen_design"]

#: predictions within this factor of the best count as ties (below the accuracy)
TIE = 1.01


@keywords
def gaussian_design(predictor: DitherPredictor, *, scale: float) -> DitherDesign:
    """Best held Gaussian dither by linear (equivalent-gain) analysis.

    The held sequence of standard deviation A and hold rate f has the two-sided power
    spectrum ``S(F) = A^2 / f sinc^2(F / f)`` (toolkit.friction.dither). Passed through the loop it
    stays Gaussian, and for a Gaussian wheel rate the friction's equivalent gain
    (Bussgang) equals the slope of its Gaussian smooth image, ``N = -linear_gain(Tc,
    sigma_w, "gaussian")``. The wheel's standard deviation solves
    ``sigma_w^2 = int |H_dv / (1 + H_fv N(sigma_w))|^2 S dF``; the pointing error is
    Gaussian with ``sigma_y^2 = int |H_dy - H_fy N H_dv / (1 + H_fv N)|^2 S dF``, and its
    expected maximum over the 5 s window is ``sigma_y sqrt(2 ln(nu T))`` (Rice, with
    ``nu`` twice the rms bandwidth). Added: the decayed start-up error, as for the
    periodic waveforms. The search covers every third candidate hold rate and 40
    standard deviations from 0.05 to 20 times ``scale`` (rad/s). Assumed: the friction's
    distortion beyond its equivalent gain
    is neglected, the slow rate is small against sigma_w (checked by the linear band),
    and breakaway at reversals, which a random dither does not have, is not checked.
    ``predictor`` is that of a periodic design on the same axis and settings (its
    frequency responses are not used, its start-up error and averaged loop are).

    Parameters
    ----------
    predictor : DitherPredictor
        A periodic design's predictor on the axis (its candidate frequencies are the
        hold rates searched).
    scale : float
        Amplitude scale of the search, rad/s (the sine design's amplitude).

    Returns
    -------
    DitherDesign
        The best Gaussian design, or an infeasible one when none moves the wheel with a
        stable averaged loop inside the linear band.

    See Also
    --------
    periodic_design : the same for a periodic waveform.
    """
    loop, Tc = predictor.loop, predictor.Tc
    outs = ["velocity"] + loop.pointing_outputs()  # the error output first
    freqs = predictor.frequencies[::3]
    n_unit = -float(linear_gain(Tc, 1.0, waveform="gaussian"))  # N = n_unit / sigma_w
    pred = predictor.engine
    start = predictor.start_error
    band = float(linear_band(tol=0.05, waveform="gaussian"))
    v_s = abs(float(pred.y_exo[0]))
    window = 5.0
    best = None
    for f_h in freqs:
        F = np.concatenate([np.geomspace(1e-3, 0.999 * f_h, 200),
                            np.linspace(f_h, 20.0 * f_h, 400)])
        H = loop.freqresp(2 * math.pi * F, ["dither", "friction"], outs)
        # spectrum per unit variance; np.sinc(x) is sin(pi x) / (pi x)
        S1 = np.sinc(F / f_h) ** 2 / f_h
        w2 = 2.0 * S1  # two-sided density folded onto F >= 0
        hdv, hfv = H[:, 0, 0], H[:, 0, 1]
        amps = scale * np.geomspace(0.05, 20.0, 40)
        # wheel: sigma_w^2 = A^2 int |H_dv / (1 + H_fv N)|^2 w2 dF, N = n_unit / sigma_w;
        # with sigma_w = A x, x solves x^2 = int |H_dv / (1 + H_fv n_unit / (A x))|^2 w2
        # dF, whose right side / x^2 falls with x: bisection in log x, for all A at once
        x_free = math.sqrt(np.trapezoid(np.abs(hdv) ** 2 * w2, F))

        def excess(x, amps=amps, hdv=hdv, hfv=hfv, w2=w2, F=F):
            N = n_unit / (amps * x)[:, None]
            return np.trapezoid(np.abs(hdv / (1 + hfv * N)) ** 2 * w2, F, axis=1) / x ** 2

        lo = np.full(amps.size, 1e-9 * x_free)
        hi = np.full(amps.size, x_free)
        moves = excess(lo) > 1.0
        for _ in range(40):  # 40 halvings of a 1e9 range in log: 1e-11 relative
            mid = np.sqrt(lo * hi)
            up = excess(mid) > 1.0
            lo = np.where(up, mid, lo)
            hi = np.where(up, hi, mid)
        sig_all = amps * np.sqrt(lo * hi)
        for A, sig_w, ok in zip(amps, sig_all, moves, strict=True):
            if not ok or v_s / sig_w > band:
                continue  # the wheel does not move, or the slow rate leaves the band
            N = n_unit / sig_w
            decay = float(pred.slowest_decay([-N])[0])
            if decay >= 0.0:
                continue
            res = {}
            for j, name in enumerate(outs[1:], start=1):
                Y = H[:, j, 0] - H[:, j, 1] * N * hdv / (1 + hfv * N)
                p_y = np.abs(Y) ** 2 * w2 * A ** 2
                var = np.trapezoid(p_y, F)
                bw = math.sqrt(np.trapezoid(F ** 2 * p_y, F) / max(var, 1e-300))
                crest = math.sqrt(2.0 * math.log(max(2.0 * bw * window, math.e)))
                res[name] = (math.sqrt(var) * crest
                             + start[name] * math.exp(
                                 decay * predictor.settings.transient_time))
            xel = res[outs[1]]
            if best is None or xel < best[0]:
                best = (xel, float(A), float(f_h), float(sig_w), res)
    if best is None:
        return DitherDesign(
            feasible=False, reason="no Gaussian dither on the grid moves the wheel with a "
            "stable averaged loop inside the linear band", amplitude=None, frequency=None,
            waveform="gaussian", rate=predictor.rate, predicted_cross_elevation_error=None,
            predicted_elevation_error=None, wheel_amplitude=None, dither_leakage=None,
            harmonic_leakage=None, residual=None, **predictor.recorded())
    xel, A, f_h, sig_w, res = best
    return DitherDesign(
        feasible=True, reason="equivalent-gain prediction of a held Gaussian dither",
        amplitude=float(A), frequency=float(f_h), waveform="gaussian", rate=predictor.rate,
        predicted_cross_elevation_error=(None if res.get("cross_elevation_error") is None
                                         else float(res["cross_elevation_error"])),
        predicted_elevation_error=res.get("elevation_error"), wheel_amplitude=sig_w,
        dither_leakage=None, harmonic_leakage=None, residual=None, **predictor.recorded())


@keywords
def periodic_design(predictor: DitherPredictor) -> DitherDesign:
    """The best periodic dither of ``predictor``'s waveform over its candidates.

    Among the candidates that meet every constraint, the one with the smallest predicted
    maximum cross-elevation error (ties within :data:`TIE` go to the smallest
    amplitude, then the lowest frequency); without given amplitudes, refined between the
    neighbouring grid amplitudes at the chosen frequency.

    Parameters
    ----------
    predictor : DitherPredictor
        The axis, rate, settings and candidate frequencies.

    Returns
    -------
    DitherDesign
        The chosen dither with its constraints, or an infeasible design with the
        conflicting constraints (:func:`toolkit.design.conflicts.conflicts`).

    See Also
    --------
    gaussian_design : the same for a held Gaussian sequence.
    toolkit.design.selection.select_dither : the design with every option.
    """
    freqs = predictor.frequencies
    d_break = predictor.breakaway_amplitudes()
    if predictor.settings.amplitudes is not None:
        amps = np.unique(predictor.settings.amplitudes)
        refine = False
    else:
        amps = np.geomspace(0.5 * d_break.min(), 30.0 * d_break.max(), 120)
        refine = True
    # the output waves only where every constraint holds: the search needs no more
    grid = predictor.evaluate(amps, feasible_only=True)
    feas = grid.feasible
    if not np.any(feas):
        return infeasible_design(predictor, grid)
    score = np.where(feas, _objective(grid, predictor.settings, predictor.loop), np.inf)
    i_f, i_a = _pick(score, amps)
    f0 = float(freqs[i_f])
    d0 = float(amps[i_a])
    bounds = _neighbour_bounds(grid.masks, i_f, i_a)
    if refine:
        # fine search at the chosen frequency between the neighbouring grid amplitudes
        lo = amps[max(i_a - 1, 0)]
        hi = amps[min(i_a + 1, amps.size - 1)]
        fine = np.geomspace(lo, hi, 101)
        at_f0 = predictor.at_frequencies([f0])  # one frequency's responses for both
        g1 = at_f0.evaluate(fine, feasible_only=True)
        s1 = np.where(g1.feasible, _objective(g1, predictor.settings, predictor.loop), np.inf)
        if np.isfinite(s1.min()):
            d0 = float(fine[_pick(s1, fine)[1]])
        one, row = at_f0.evaluate(np.array([d0])), 0
    else:
        one, row = predictor.evaluate([d0]), i_f
        at_f0 = predictor.at_frequencies([f0])
    what = predictor.loop.error_output.removesuffix("_error").replace("_", "-")
    head = (f"minimum predicted {what} error over "
            f"{counted(freqs.size, 'frequency', plural='frequencies')} x "
            f"{counted(amps.size, 'amplitude')}")
    return chosen_design(predictor, at_f0, one, row, d0=d0, f0=f0, head=head, bounds=bounds)


@keywords
def chosen_design(predictor: DitherPredictor, at_f0: DitherPredictor, one: Evaluation,
                  row: int, *, d0: float, f0: float, head: str, bounds: str) -> DitherDesign:
    """The design of a chosen dither: its constraints, the binding ones and the averaged
    system.

    Parameters
    ----------
    predictor : DitherPredictor
        The predictor the dither was chosen with.
    at_f0 : DitherPredictor
        The same at the chosen frequency alone (its quench amplitude is the design's).
    one : Evaluation
        The prediction at the chosen dither (column 0).
    row : int
        The row of ``one`` at the chosen frequency.
    d0, f0 : float
        The chosen amplitude (rad/s) and frequency (Hz).
    head : str
        The start of the design's ``reason`` (what was searched).
    bounds : str
        What excludes the chosen point's grid neighbours.

    Returns
    -------
    DitherDesign
    """
    waveform = predictor.settings.waveform
    d_quench = quench_amplitude(at_f0)
    cons = presliding.constraints(predictor, one=one, row=row, col=0, cons=_constraints(
        predictor, one, row, 0, quench=quench_amplitude(at_f0, contact=False)),
        quench=d_quench)
    av = None
    if waveform == "sine":
        av = averaged_system(predictor.loop, predictor.friction, SimpleNamespace(
            amplitude=d0, frequency=f0, waveform="sine"), rate=predictor.rate)
    xel = float(one.cross_elevation_error[row, 0])
    el = None if one.elevation_error is None else float(one.elevation_error[row, 0])
    binding = [c.name for c in cons if c.satisfied and _tight(c)]
    if binding:
        binds = "binds: " + ", ".join(binding)
    else:
        near = _nearest(cons)
        binds = ("no constraint binds (the minimum of the predicted error lies inside the "
                 "feasible region)" + (f"; nearest: {near}" if near else ""))
    reason = f"{head}; {binds}; neighbouring candidates excluded by: {bounds or 'none'}"
    return DitherDesign(
        feasible=True, reason=reason, amplitude=d0, frequency=f0, waveform=waveform,
        rate=predictor.rate, predicted_cross_elevation_error=xel, predicted_elevation_error=el,
        wheel_amplitude=float(one.wheel_amplitude[row, 0]),
        dither_leakage=float(one.dither_leakage[row, 0]),
        harmonic_leakage=float(one.harmonic_leakage[row, 0]),
        residual=float(one.residual[row, 0]),
        transient=float(one.transient[row, 0]), constraints=tuple(cons), averaged=av,
        binding=tuple(binding), quench_amplitude=d_quench, **predictor.recorded())


@keywords
def quench_amplitude(predictor: DitherPredictor, *, contact: bool = True) -> float | None:
    """Predicted quench amplitude (rad/s) at the predictor's first candidate frequency
    (:meth:`toolkit.design.engine.PredictionEngine.quench_amplitudes`), None where no
    amplitude quenches.

    Parameters
    ----------
    predictor : DitherPredictor
        The predictor at the frequency (:meth:`DitherPredictor.at_frequencies`).
    contact : bool
        With the presliding prediction of a LuGre contact
        (``settings.lugre_presliding``): its presliding quench
        (:class:`toolkit.design.presliding.PreslidingTerms`) where one lies below the
        sliding amplitude; False, or no such quench: the wheel's breakaway quench.

    Returns
    -------
    float or None
    """
    terms = (presliding.presliding_terms(predictor.engine, predictor.settings,
                                           Ts=predictor.Ts)
             if contact else None)
    q = math.inf if terms is None else float(terms.quench[0])
    if not np.isfinite(q):  # no presliding quench below the sliding amplitude
        q = float(predictor.engine.quench_amplitudes()[0] * predictor.contact_ratio()[0])
    return q if np.isfinite(q) else None


def _objective(grid: Evaluation, settings, loop) -> np.ndarray:
    """What the search minimises: the predicted maximum of the loop's error output
    (cross-elevation for an azimuth axis) with its start-up remainder weighted by
    ``settings.transient_weight``."""
    return (np.asarray(getattr(grid, loop.error_output))
            + (settings.transient_weight - 1.0) * np.asarray(grid.transient))


def _nearest(cons) -> str:
    """The satisfied constraint closest to its bound, as ``"name (value/bound = r)"``."""
    best = None
    for c in cons:
        if c.bound == 0 or not c.satisfied:
            continue
        r = c.value / c.bound
        slack = abs(math.log(r)) if r > 0 else math.inf
        if best is None or slack < best[0]:
            best = (slack, c.name, r)
    return "" if best is None else f"{best[1]} (value/bound = {best[2]:.3g})"


def _neighbour_bounds(masks: dict, i_f: int, i_a: int) -> str:
    """Which constraints exclude the grid neighbours of the chosen point."""
    shape = next(iter(masks.values())).shape
    out = []
    for label, (j_f, j_a) in (("lower frequency", (i_f - 1, i_a)),
                              ("higher frequency", (i_f + 1, i_a)),
                              ("smaller amplitude", (i_f, i_a - 1)),
                              ("larger amplitude", (i_f, i_a + 1))):
        if not (0 <= j_f < shape[0] and 0 <= j_a < shape[1]):
            continue
        failed = [k for k, m in masks.items() if not m[j_f, j_a]]
        if failed:
            out.append(f"{', '.join(failed)} ({label})")
    return "; ".join(out)


def _pick(score: np.ndarray, amps: np.ndarray) -> tuple[int, int]:
    """Grid index of the best score; ties within ``TIE`` go to the smallest amplitude,
    then to the lowest frequency."""
    best = score.min()
    cand = np.argwhere(score <= best * TIE)
    order = np.lexsort((cand[:, 0], amps[cand[:, 1]]))
    i_f, i_a = cand[order[0]]
    return int(i_f), int(i_a)



def _tight(c: Constraint) -> bool:
    if c.bound == 0:
        return False
    return abs(c.value / c.bound - 1.0) < 0.02


def _breakaway_constraint(pred: DitherPredictor, one: Evaluation, row, col, *,
                          dwell: bool) -> Constraint:
    """The breakaway record: the torque at the wheel's reversal against the margin times
    its bound (the no-hold bound, or with the dwell rule its value at the predicted
    quench), scaled by a LuGre contact's share (else 1)."""
    margin = pred.settings.margin
    f0 = float(one.frequencies[row])
    bound = (float(pred.at_frequencies([f0]).engine.breakaway_bounds()[0]) if dwell
             else pred.torque_required)
    against = ("its value at the predicted quench amplitude (dwell rule)" if dwell else
               "sqrt(Ts^2 + (pi Tc/2)^2), the torque that reverses an inertial wheel "
               "every cycle without sticking")
    return Constraint(
        "breakaway", float(one.breakaway[row, col]),
        margin * bound * float(pred.contact_ratio([f0])[0]), ">=",
        bool(one.masks["breakaway"][row, col]),
        (f"design margin {margin:g} x: " if margin != 1.0 else "") + (
            "torque at the wheel's reversal, w J a (J = 1/(C_v B_f), a the wheel "
            "amplitude), scaled by sqrt(Ts^2 + (pi Tc/2)^2) / sqrt(Ts^2 + (pi Tc/2)^2"
            " - (4 Tc/pi)^2) to the applied-torque amplitude of an inertial wheel "
            f"(N m), against {against}"
            if pred.inertia is not None else
            "fundamental applied torque on the held wheel, |H_dv/H_fv| |c1| d0 "
            f"(N m), against {against}"), "N m")


def _constraints(pred: DitherPredictor, one: Evaluation, row, col, *,
                 quench: float | None) -> list[Constraint]:
    st = pred.settings
    m = one.masks
    f0 = float(one.frequencies[row])
    a = float(one.wheel_amplitude[row, col])
    dwell = pred.engine.quench_rule == "dwell"
    cons = [
        _breakaway_constraint(pred, one, row, col, dwell=dwell),
        Constraint("quench", float(one.amplitudes[col]),
                   st.quench_margin * (math.inf if quench is None else quench), ">=",
                   bool(m["quench"][row, col]),
                   f"commanded amplitude (rad/s) against {st.quench_margin:g} x the "
                   f"predicted quench amplitude at {f0:.4g} Hz, " + (
                       "the smallest whose wheel is held at its reversals for at most 5 % "
                       "of the period (the predicted quench was 0.83-1.13 x the simulated "
                       "on the Karnopp and Stribeck axes of the accuracy study)" if dwell
                       else "the smallest whose wheel motion meets the breakaway bound "
                       "(the predicted quench was 0.85-1.33 x the simulated on the "
                       "Karnopp and Stribeck axes of the accuracy study)"), "rad/s"),
        Constraint("linear_band", float(one.band_ratio[row, col]), pred.band, "<=",
                   bool(m["linear_band"][row, col]),
                   f"slow wheel rate / wheel dither amplitude ({a:.4g} rad/s): the "
                   f"linearised smooth image is within 5 % below the bound", "1"),
        Constraint("structure", f0, pred.f_struct, ">=",
                   bool(m["structure"][row, col]),
                   f"dither frequency (Hz) against {st.min_mode_ratio:g} x the highest "
                   f"significant structural mode, {pred.mode_frequency:.4g} Hz, from "
                   f"{pred.mode_source}", "Hz"),
    ]
    k = float(one.viscous_gain[row, col])
    sig = float(pred.slowest_decay([k])[0])
    cons.append(Constraint(
        "settling", sig, 0.0, "<", bool(sig < 0.0),
        f"slowest pole of the averaged loop (eq. 15, friction as the viscous gain k = "
        f"{k:.4g} N m s/rad), real part in 1/s: the slow loop must "
        f"be stable; its start-up remainder, {float(one.transient[row, col]):.3g} rad at "
        f"most from {st.transient_time:g} s on ("
        + ("the averaged loop's step response from rest" if st.transient_model == "averaged"
           else f"the stuck start's {pred.start_error.get(pred.loop.error_output, 0):.3g}"
                f" rad decayed with the slowest pole") +
        "), is part of the prediction. Too small a dither "
        "makes k so large that it slows or destabilises the position loop", "1/s"))
    if "delivery" in m:
        cons.append(Constraint(
            "delivery", float(one.delivery[row]), st.min_delivery, ">=",
            bool(m["delivery"][row, col]),
            "|H_dv(j w0)| / max |H_dv| over [structural limit, w0]: roll-off of the wheel "
            "rate per commanded dither, i.e. what the rate loop and drives still deliver "
            "at the dither frequency compared with the lowest admissible frequencies", "1"))
    if "drive" in m:
        cons.append(Constraint(
            "drive", float(one.amplitudes[col]), st.max_amplitude, "<=",
            bool(m["drive"][row, col]),
            f"commanded dither amplitude (rad/s, "
            f"{'elevation' if pred.loop.error_output == 'elevation_error' else 'azimuth'} "
            f"rate) against the largest the "
            "drives are asked to add to the rate command (max_amplitude)", "rad/s"))
    if "sampling" in m and pred.sampling_rule == "held":
        cons.append(held.constraint(pred, f0, bool(m["sampling"][row, col])))
    elif "sampling" in m:
        cons.append(Constraint(
            "sampling", pred.sample_rate / f0, st.samples_per_period, ">=",
            bool(m["sampling"][row, col]),
            f"controller samples per dither period at {pred.sample_rate:g} Hz", "1"))
    if "budget" in m:
        cons.append(Constraint(
            "budget", float(one.cross_elevation_error[row, col]), st.budget, "<=",
            bool(m["budget"][row, col]),
            "predicted maximum cross-elevation (and elevation) error, rad", "rad"))
    return cons

