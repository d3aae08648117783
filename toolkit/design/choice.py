"""The dither design's entry points: :func:`select_dither` (the choice of amplitude,
frequency and waveform from linear analysis, with the waveform comparison, a friction
law's own constraint and the no-dither check) and :func:`dither_needed`.

:mod:`toolkit.design.selection` is their public face.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from toolkit.analysis.limitcycle import predict_limit_cycle, shared_loops
from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.threads import single_blas
from toolkit.design.engine import waveform_coefficients
from toolkit.design.predictor import DitherPredictor, friction_of
from toolkit.design.results import DitherDesign, WaveformVerdict
from toolkit.design.search import gaussian_design, periodic_design
from toolkit.design.settings import DesignSettings, with_options
from toolkit.errors import ParameterError
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.linear.averaged import WAVEFORMS, as_loop, coulomb_torque, exogenous_vector
from toolkit.linear.plant import plant_of
from toolkit.models.ranges import friction_ranges as model_ranges

__all__ = ["select_dither", "dither_needed"]


@keywords
@single_blas
def select_dither(model_or_plant, friction=None, *, rate=None,
                  settings: DesignSettings | None = None, **options) -> DitherDesign:
    """Choose dither amplitude and frequency from linear analysis (no simulation).

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        A model (``.plant``, ``.friction``, ``.sample_rate``, ``.params``) or a plant
        following the plant convention (docs/conventions.md) with an exogenous input
        ``dither`` (rad/s, added to the rate command) and the outputs
        ``cross_elevation_error`` and, if present, ``elevation_error`` (rad).
    friction : Karnopp, optional
        Friction law (N m); default the model's. The only other positional argument:
        everything after it is keyword-only, and a number here (a rate meant as
        ``select_dither(model, r)``) is a :class:`~toolkit.errors.ParameterTypeError`
        saying to pass ``rate=`` by name.
    rate : float
        Tracking rate at the input ``rate``, rad/s, within the magnitudes the numerics
        hold, 1e-30 to 1e30 (required for a plant with a ``rate`` input).
    settings : DesignSettings, optional
        The design's options (waveform, candidate frequencies and amplitudes, budget,
        margins, sampling, ``check_need``, ``law``); default ``DesignSettings()``.
    **options
        Fields of :class:`~toolkit.design.settings.DesignSettings` by keyword
        (``margin=2.0``, ``waveform="square"``, ...), set on ``settings``; an unknown
        one is a :class:`~toolkit.errors.ParameterError` naming it. With
        ``choose_waveform=True`` the sine, triangle, square and held Gaussian designs
        are compared (see :func:`toolkit.design.search.gaussian_design`), the comparison in
        ``DitherDesign.waveforms``; with ``check_need`` the answer of
        :func:`dither_needed` is in ``DitherDesign.needed`` and ``undithered`` (the
        design is returned either way); with ``law`` a LuGre law adds the
        ``"lugre_sliding"`` constraint; with ``friction_range`` (or ranges in the model's
        axis file) the design minimises the worst predicted error over the range.

    Returns
    -------
    DitherDesign

    Notes
    -----
    For each candidate (amplitude d0, frequency f0), with friction removed, the loop's
    responses H at the odd harmonics of f0 from the ``dither`` and ``friction`` inputs to
    velocity and pointing are evaluated once (one batched complex solve).

    1. *Wheel motion*: the wheel-rate fundamental ``a`` solves
       ``a |1 + H_fv N(a, v_s)| = |H_dv| |c_1| d0`` (``c_1`` the waveform's fundamental
       per unit amplitude, N the bias-plus-sinusoid DF of the Coulomb relay, v_s the slow
       wheel rate of the averaged system); see :func:`toolkit.linear.averaged.averaged_system`.
    2. *Continuous motion*: the wheel must reverse every dither cycle without sticking.
       For a wheel that acts as an inertia at f0, driven by an applied torque of
       amplitude A_T against Coulomb friction Tc, the periodic non-stop motion reverses
       at a phase where the applied torque is ``sqrt(A_T^2 - (pi Tc / 2)^2)`` (half-period
       balance of the impulse, after Den Hartog, 1931); it must exceed Ts there, so
       ``A_T >= sqrt(Ts^2 + (pi Tc / 2)^2)`` (constraint ``breakaway``;
       :func:`toolkit.friction.reversal_torque`, derived in :mod:`theory.breakaway`).
       For a general loop the applied torque ``T_a = J v' - T`` (J = 1/(C_v B_f), the
       continuous form of eq. 7) has the fundamental ``(j w0 J + N) V``, worth
       ``w0 J a`` where the wheel's oscillation crosses zero; for an inertia the
       describing-function balance gives ``(w0 J a)^2 = A_T^2 - (4 Tc/pi)^2``, so the
       constraint compares ``w0 J a`` scaled by ``reversal_torque / reversal_fundamental``
       (:func:`toolkit.friction.reversal_fundamental`,
       ``sqrt(Ts^2 + (pi Tc/2)^2 - (4 Tc/pi)^2)``). With the describing function's ``a``
       this is exactly the bound on ``A_T`` for the inertia, and it also counts the
       damping of the rate loop and drives, which the held-wheel torque
       ``|H_dv / H_fv| d0`` does not. And the slow wheel rate must stay in the smooth
       image's 5 % linear band, ``v_s / a <= linear_band(0.05)`` (``linear_band``).
    3. *Leakage*: the pointing error is synthesised over one period from the dither's
       harmonics through ``H_d->y``, the friction's fundamental ``-N V_1`` and its odd
       harmonics ``-(4 Tc / (pi k)) e^{j k phi}`` (a square wave in phase with the wheel
       motion) through ``H_f->y`` at ``k f0``, plus the steady output of the averaged
       system at the tracking rate; the prediction is the maximum of its magnitude.
    4. *Settling*: the smooth image acts on the slow motion as a viscous gain
       ``k = linear_gain(Tc, a)`` (eq. 13), large when the wheel amplitude is small. The
       averaged loop (eq. 15) must be stable (constraint ``settling``; for a sampled
       controller the averaged loop at its sampling instants, hold and delay included,
       its poles ``z`` read as ``log |z| / Ts``). The run starts at
       rest with the dither on at full amplitude (the paper's protocol): the wheel moves
       from the first cycle, and the slow motion is the averaged loop's step response to
       the tracking rate; its largest remainder over the assessment window
       (``transient_time`` to 5 s later) is added to the prediction
       (``transient_model="averaged"``; ``"breakaway"``: the error of a stuck start
       decayed with the slowest pole, the earlier model, which overstated the remainder
       up to ten times). A dither too weak for this leaves a slow, poorly damped (or
       growing) error, the left branch of the paper's Fig. 8.
    5. *Quench*: the commanded amplitude must be at least ``quench_margin`` times the
       predicted quench amplitude at the frequency (constraint ``quench``): by default
       (``quench_rule="dwell"``) the smallest whose wheel is held at its reversals for
       at most 5 % of the dither period, the hold predicted from the loop's own
       reversal with the friction's square wave and the rise of the held wheel's
       torque (:mod:`toolkit.design.dwell`); with ``quench_rule="breakaway"`` (a LuGre
       law's default) the smallest whose wheel motion meets the breakaway bound of 2,
       which then bounds the torque itself (with the dwell rule the breakaway bound is
       the torque at the quench amplitude). The margin is on the amplitude: the
       wheel's amplitude rises steeply just above the quench, so a torque margin is a
       different amplitude margin on every axis.
    6. *Frequency and drive*: ``f0 >= min_mode_ratio`` times the highest significant
       structural mode (:func:`~toolkit.design.predictor.structural_mode_frequency`), a
       delivery (roll-off) ``|H_dv(j w0)| / max |H_dv| >= min_delivery``,
       ``sample_rate / f0 >= samples_per_period``, and the commanded amplitude at most
       ``max_amplitude`` (constraint ``drive``); a candidate at or above the Nyquist
       frequency is a ValueError.

    7. *Friction range*: with the friction known only within a range
       (``friction_range``, or an axis file's ``mu = { min = ..., max = ... }``), the
       prediction is made at the corners of the (mu, a) box and the nominal point;
       a candidate must meet every constraint at each, the score is the worst over
       them, the range is scanned at the choice for a worse interior point, and
       ``DitherDesign.robust`` has the worst case, its corner and the quench margin
       there (:mod:`toolkit.design.robust`, which says what is checked and why); a
       LuGre law's sliding check is made at the corner of the largest mu and a.

    Among the candidates that meet every constraint, the one with the smallest predicted
    maximum cross-elevation error, its start-up remainder weighted by
    ``transient_weight`` (3: near the knee of the error curve the simulated remainder
    was up to 3 times the predicted), is chosen (with a budget, the budget is one more
    constraint); scores within 1 % of the best are ties, broken towards the
    smallest amplitude, then the lowest frequency. The predicted error has the shape of
    the paper's Fig. 8: the start-up transient falls steeply with the amplitude (a
    larger wheel amplitude, a smaller viscous gain, a faster slow loop) and the leakage
    grows with it, so the optimum is interior. Assumptions: a single-harmonic wheel
    motion for the switching of the friction, a slow rate treated as a constant bias,
    the odd harmonics of an unbiased square wave for the friction torque, and a
    continuous-time loop (the reference simulator's friction switches are quantised to
    its step; see :func:`toolkit.design.validation.validate`). The accuracy of all this
    against the reference simulator, on the GBT model and twelve other axes, is in
    docs/guide/design-accuracy.md; ``DitherDesign.notes`` says what a design cannot
    check or misses.

    Raises
    ------
    ValueError
        Unstable linear loop, rate <= 0, a candidate frequency at or above the Nyquist
        frequency (naming ``frequency``), a plant not following the convention, or an
        unknown waveform.

    Examples
    --------
    >>> from toolkit.design.selection import select_dither
    >>> from toolkit.models.telescope import gbt
    >>> from toolkit.core.units import DEG, MDEG
    >>> d = select_dither(gbt(), rate=0.3 * MDEG)
    >>> d.feasible, d.waveform, f"{d.amplitude / DEG:.3f} deg/s at {d.frequency:.1f} Hz"
    (True, 'sine', '0.988 deg/s at 94.0 Hz')
    >>> [c.name for c in d.constraints]  # doctest: +NORMALIZE_WHITESPACE
    ['breakaway', 'quench', 'linear_band', 'structure', 'settling', 'delivery', 'drive',
     'sampling']

    See Also
    --------
    dither_needed : whether the axis needs a dither at all.
    toolkit.design.selection.design_chart : the predicted error over a grid around it.
    toolkit.design.selection.DitherPredictor : the prediction it is made from.
    toolkit.design.validation.validate : the design against the reference simulator.
    """
    if rate is not None:  # a rate below 1e-30 rad/s makes the loop's transients singular
        rate = check.magnitude("rate", rate, unit="rad/s")
    friction = friction_of(model_or_plant, friction)
    settings = with_options(settings, **options)
    with shared_loops():  # the rate check and the no-dither check split the plant once
        design = _select_dither(model_or_plant, friction, rate, settings)
        if settings.law is not None:  # a law that changes the answer (law_validation)
            # imported here: it loads the simulator, which a design without a law never runs
            from toolkit.design.law_validation import (
                PRESLIDING_SLIDE_MARGIN,
                SLIDE_MARGIN,
                design_for_law,
            )

            law, fr, where = _hardest_slide(model_or_plant, friction, settings)

            def wheel(amps, f):  # the predicted wheel amplitude at the frequency
                return DitherPredictor(model_or_plant, fr, rate=rate,
                                       settings=settings).at_frequencies(
                    [f]).engine.balance(amps)["a"][0]

            def share(f):  # the contact's share of the held-wheel torque there
                return float(DitherPredictor(model_or_plant, fr, rate=rate,
                                             settings=settings).contact_ratio([f])[0])

            design = design_for_law(design, law=law, redesign=lambda amps: (
                _select_dither(model_or_plant, friction, rate,
                               replace(settings, amplitudes=amps))), wheel_amplitudes=wheel,
                where=where, contact_ratio=share if settings.lugre_contact else None,
                slide_margin=(PRESLIDING_SLIDE_MARGIN if settings.lugre_presliding
                              else SLIDE_MARGIN))
        if not settings.check_need:
            return replace(design, notes=_notes(design, model_or_plant, friction, rate))
        needed, verdict = dither_needed(model_or_plant, friction, rate=rate)
    design = replace(design, needed=needed, undithered=verdict)
    return replace(design, notes=_notes(design, model_or_plant, friction, rate))


#: Another waveform replaces the sine only when its predicted error is this many times
#: smaller: the accuracy study (docs/guide/design-accuracy.md) checked the sine only,
#: and under the drive limit on the compliant-drive GBT variant (``gbt_soft_drive()``,
#: with ``min_delivery=0.02``) a square wave predicted at 0.224 udeg (0.976 deg/s at
#: 47.4 Hz) simulated at 54.1 udeg, where the sine's 0.261 udeg predicted simulated at
#: 0.549 udeg
WAVEFORM_TIE = 1.5

#: The design's promise, which it cannot check without the reference simulator: the
#: chosen dither's simulated maximum error within this factor of the minimum of a
#: simulated amplitude sweep at the chosen frequency (docs/guide/design-accuracy.md)
TARGET = 1.5

#: How far above the predicted quench amplitude the simulated one lay on the axes of
#: docs/guide/design-accuracy.md, per quench rule (largest excess; the dwell rule:
#: Karnopp laws 5 %, Stribeck laws 20 %; the breakaway rule: 8 % and 19 %): a chosen
#: amplitude closer than this to the predicted quench may still let the wheel stick
QUENCH_SPREAD = {"dwell": 0.05, "breakaway": 0.08}
STRIBECK_QUENCH_SPREAD = {"dwell": 0.20, "breakaway": 0.19}


def _notes(design: DitherDesign, model_or_plant, friction, rate) -> tuple[str, ...]:
    """What the design cannot check or misses, in words with its numbers (rad, rad/s:
    the command line converts them)."""
    if not design.feasible:
        return ()
    notes = [
        f"target: the chosen dither's simulated maximum "
        f"{design.error_output.removesuffix('_error').replace('_', '-')} error within "
        f"{TARGET:g} x the minimum of a simulated amplitude sweep at {design.frequency:.4g} "
        f"Hz; not checked here (linear analysis, no simulation): the design document "
        f"(make report) runs the sweep and states whether the target is met"]
    q, where = design.quench_amplitude, ""
    if design.robust is not None:  # the case of the range nearest its quench
        least = min((c for c in design.robust.cases if c.quench_amplitude is not None),
                    key=lambda c: c.quench_margin, default=None)
        if least is not None:
            q, where = least.quench_amplitude, f" at {least.label}"
    spread = (STRIBECK_QUENCH_SPREAD if isinstance(design.settings.law, Stribeck)
              else QUENCH_SPREAD)[design.settings.quench_rule]
    if q is not None and design.amplitude < (1.0 + spread) * q:
        notes.append(
            f"the chosen amplitude {design.amplitude:.4g} rad/s is {design.amplitude / q:.3g}"
            f" x the predicted quench amplitude {q:.4g} rad/s{where}; the simulated quench "
            f"lay up to {spread:.0%} above the predicted on the axes studied, so the wheel "
            f"may still stick at this amplitude: simulate it (dither simulate)")
    if isinstance(design.settings.law, LuGre) and design.settings.lugre_presliding:
        notes.append(
            "LuGre law, presliding prediction: the quench is where the averaged loop with "
            "the contact's smooth image under the dither turns stable, the dither's "
            "response below the sliding amplitude that of the contact's spring-damper, a "
            "sliding dither's wheel amplitude from the contact's describing function. On "
            "the six LuGre axes of the accuracy study the chosen dither's simulated error "
            "was 1.00 to 1.36 x the minimum of the sweep at its frequency and the "
            "predicted quench 1.06 and 1.19 x the simulated on the two family axes: "
            "simulate before use")
    elif isinstance(design.settings.law, LuGre):
        notes.append(
            "LuGre law: the quench amplitude and the error curve are predicted from its "
            "Coulomb and stiction levels; the contact's pre-sliding lets the simulated "
            "wheel move below that quench (on the two LuGre axes of the accuracy study the "
            "predicted quench was 5.4 and 3.2 x the simulated). The chosen dither's "
            "simulated error was 1.33 x the minimum of the sweep at its frequency on one "
            "(where the check that the dither slides the contact binds) and 7.82 x on the "
            "other (where the predicted quench binds, on an axis that slides without a "
            "dither): the target is not assured for this law; simulate before use")
    if design.needed is False:
        still = _sliding_error(model_or_plant, friction, rate)
        pred = design.predicted_error
        ratio = (f"{pred / still:.3g} x that" if still > 0 else "more than that")
        notes.append(
            f"no dither needed at this rate: without one the axis slides steadily (exact "
            f"method), with a steady cross-elevation error of {still:.3g} rad; the dither's "
            f"predicted maximum {pred:.3g} rad is {ratio}")
    return tuple(notes)


def _sliding_error(model_or_plant, friction, rate) -> float:
    """|cross-elevation error| (rad) of steady sliding without dither: the linear loop
    with the friction at its Coulomb level against the slow wheel rate."""
    loop = as_loop(model_or_plant, name="model_or_plant")
    Tc, _ = coulomb_torque(friction)
    y0 = loop.steady_outputs(exogenous_vector(loop, rate=rate))
    e_f = np.zeros(len(loop.inputs))
    e_f[loop.i_f] = 1.0
    yf = loop.steady_outputs(e_f)
    v = y0[loop.o_v] - yf[loop.o_v] * Tc  # sliding forward: T = -Tc
    torque = -Tc if v > 0 else Tc
    e = loop.out(loop.error_output)  # cross-elevation for an azimuth axis
    return float(abs(y0[e] + yf[e] * torque))


@keywords
@single_blas
def dither_needed(model_or_plant, friction=None, *, rate=None) -> tuple[bool | None, str]:
    """Whether the axis, tracking at ``rate`` without dither, needs one at all.

    Runs the exact stick-slip analysis (:func:`toolkit.analysis.limitcycle.predict_limit_cycle`,
    from rest, the paper's start) with every exogenous input but ``rate`` at zero.

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        As for :func:`select_dither`.
    friction : Karnopp, optional
        Friction law (N m); default the model's.
    rate : float, optional
        Tracking rate at the input ``rate``, rad/s, > 0.

    Returns
    -------
    needed : bool or None
        False when steady sliding attracts; True when the axis stick-slips (a stable
        cycle, or irregular stick-slip with no stable cycle of few events) or stays
        stuck; None when the analysis cannot decide (for example a plant without a
        ``rate`` input, or an orbit that is not found).
    verdict : str
        The analysis's verdict in words.

    Notes
    -----
    Sliding and stick-slip can coexist below the onset (docs/paper.md, pitfalls): the
    answer is for the start at rest. A plant whose own limit-cycle analysis rejects it
    gives ``None`` with the reason, never an exception, so that the design still comes
    back.

    See Also
    --------
    select_dither : records this answer in ``DitherDesign.needed`` (``check_need``).
    toolkit.analysis.limitcycle.predict_limit_cycle : the analysis behind it.
    """
    plant = plant_of(model_or_plant)
    friction = friction_of(model_or_plant, friction)
    try:
        inputs = {"rate": rate} if rate is not None else None
        # the verdict only: the orbit is not sampled (its samples give the
        # peak-to-peak figures, which are not used here)
        lc = predict_limit_cycle(plant, friction, inputs=inputs, samples=None)
    except ValueError as exc:
        return None, f"not decided: {exc}"
    if lc.motion == "sliding":
        return False, f"no dither needed: {lc.reason}"
    if lc.motion in ("cycle", "irregular", "stuck"):
        what = {"cycle": "stick-slip limit cycle", "irregular": "irregular stick-slip",
                "stuck": "the axis stays stuck"}[lc.motion]
        detail = f": {lc.reason}" if lc.reason else ""
        return True, f"dither needed: {what} without it{detail}"
    return None, f"not decided: {lc.reason}"


def friction_ranges(model_or_plant, settings: DesignSettings) -> tuple:
    """The friction's ranges a design takes the worst case over: the settings'
    ``friction_range``, or (None there) the model's axis file's.

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        The axis.
    settings : DesignSettings
        The design's options.

    Returns
    -------
    tuple of (str, float, float)
        Empty without ranges.
    """
    if settings.friction_range is not None:
        ranges = settings.friction_range
    else:
        given = model_ranges(model=model_or_plant)
        ranges = tuple((k, float(lo), float(hi)) for k, (lo, hi) in given.items())
    if ranges and not hasattr(model_or_plant, "normal_force"):
        raise ParameterError(
            "friction_range", "friction_range needs a telescope model (its mu, a and vc "
                              "set the friction at a point of the range), got a plant")
    if ranges and settings.choose_waveform:
        raise ParameterError(
            "choose_waveform", "choose_waveform=True is not available with a friction "
                               "range (the robust design is made for one waveform): give "
                               "waveform= instead, or friction_range={} for the nominal "
                               "friction")
    return ranges


def _hardest_slide(model_or_plant, friction, settings: DesignSettings):
    """The law, design friction and place where a LuGre design's sliding check is
    hardest: the law itself without a friction range; with one, the corner of the
    largest mu and a (the sliding amplitude ``2 pi f Ts / sigma0`` grows with Ts, and the
    wheel's amplitude falls as the friction grows)."""
    law = settings.law
    ranges = friction_ranges(model_or_plant, settings)
    if not isinstance(law, LuGre) or not any(k in ("mu", "a") for k, _, _ in ranges):
        return law, friction, ""
    from toolkit.design.robust import law_at  # the robust design's own rule

    values = {k: model_or_plant.params[k].value for k in ("mu", "a")}
    values.update({k: hi for k, _, hi in ranges if k in values})
    where = ", ".join(f"{k}={v:.4g}" for k, v in values.items())
    return (law_at(model_or_plant, law, values), law_at(model_or_plant, friction, values),
            f"the range's corner {where}")


def _select_dither(model_or_plant, friction, rate, settings: DesignSettings) -> DitherDesign:
    """The linear-analysis design behind :func:`select_dither`."""
    ranges = friction_ranges(model_or_plant, settings)
    if ranges:
        from toolkit.design.robust import robust_design

        return robust_design(DitherPredictor(model_or_plant, friction, rate=rate,
                                             settings=settings), model_or_plant,
                             ranges=ranges)
    if not settings.choose_waveform:
        return periodic_design(DitherPredictor(model_or_plant, friction, rate=rate,
                                               settings=settings))
    designs, verdicts, predictors = {}, [], {}
    for wf in WAVEFORMS:
        if wf == "gaussian":
            sine = designs.get("sine")
            scale = sine.amplitude if sine is not None and sine.feasible else 1e-3
            d = gaussian_design(predictors["sine"], scale=scale)
            designs[wf] = d
            verdicts.append(WaveformVerdict(
                "gaussian", d.feasible, d.amplitude, d.predicted_error, None,
                (f"held Gaussian sequence (standard deviation {d.amplitude:.3g} rad/s, "
                 f"new sample at {d.frequency:.3g} Hz): predicted max cross-elevation error "
                 f"{d.predicted_error:.3g} rad (Rice peak of a Gaussian "
                 f"error); its spectrum A^2/f sinc^2(F/f) reaches 0 Hz, so part of it "
                 f"passes the loop to the pointing" if d.feasible else d.reason),
                d.frequency))
            continue
        first = next(iter(predictors.values()), None)  # the responses built once
        predictors[wf] = (DitherPredictor(model_or_plant, friction, rate=rate,
                                          settings=replace(settings, waveform=wf))
                          if first is None else first.with_waveform(wf))
        d = periodic_design(predictors[wf])
        designs[wf] = d
        coef = abs(waveform_coefficients(wf)[0])
        verdicts.append(WaveformVerdict(
            wf, d.feasible, d.amplitude, d.predicted_error, coef,
            (f"fundamental {coef:.3f} of the peak; predicted max cross-elevation error "
             f"{d.predicted_error:.3g} rad at {d.amplitude:.3g} rad/s, "
             f"{d.frequency:.3g} Hz" if d.feasible else d.reason), d.frequency))
    ok = [d for d in designs.values() if d.feasible]
    if not ok:
        return replace(designs["sine"], waveforms=tuple(verdicts))
    best = min(ok, key=lambda d: d.predicted_error)
    sine = designs["sine"]
    if sine.feasible and sine.predicted_error <= (
            best.predicted_error * WAVEFORM_TIE):
        best = sine
        why = (f"sine: the periodic waveforms tie within {WAVEFORM_TIE:g} x in predicted "
               "error (only the fundamental breaks the wheel free and the wheel's inertia "
               "and the structure filter the harmonics; the accuracy study checked the sine "
               "only), so the sine wins by having no harmonics to leak and by the simplest "
               "smooth image; the Gaussian sequence leaks its low-frequency content")
    else:
        why = (f"{best.waveform}: smallest predicted maximum "
               f"{best.error_output.removesuffix('_error').replace('_', '-')} error")
    e_best = best.predicted_error
    ratios = ", ".join(
        f"{v.waveform} {v.predicted_cross_elevation_error / e_best:.4g}x "
        f"at peak {v.amplitude / best.amplitude:.3g}x"
        for v in verdicts if v.feasible and v.waveform != best.waveform)
    if ratios:
        why += f" (relative error and amplitude: {ratios})"
    return replace(best, waveforms=tuple(verdicts), reason=best.reason + ". Waveform: " + why)

