"""The simulator step that resolves a dither: the default of every dithered run.

The reference simulator (:mod:`toolkit.simulation.simulator`) locates each stick, slip
and reversal of the wheel inside its step by default (``events=True``,
:mod:`toolkit.simulation.kernel_events`); with ``events=False`` it switches the friction
only at its steps and treats a sign change of the wheel rate within a step as reaching
zero (paper eq. 5-7). Under a dither the wheel reverses twice per period, and with the
switches at the step boundaries it may be held for up to one step at each reversal,
depending on where in the step the reversal falls. These one-step sticks are
first-order in the step: over a period they replace the sliding friction ``-Tc sgn v``
by the stick torque for a fraction ``2 dt f`` of the time, which biases the averaged
friction, and a biased smooth image is a slow error that is an artefact of the step.
The rules below keep it small. With the events located the one-step sticks are gone:
rule 1 alone applies, and rule 2, which exists only for them, applies to runs with
``events=False`` (measured below). The rules:

1. *Steps per period.* At least :data:`STEPS_PER_PERIOD` (320.618) steps per dither
   period, a golden-ratio fraction so that the reversals sample every position within
   their steps evenly (a whole number of steps per period locks them in place).
2. *Band ratio.* The smooth image's restoring torque at the slow wheel rate ``v_s`` is
   about ``(2 Tc / pi) v_s / a`` (``a`` the wheel's dither amplitude, paper eq. 13),
   while the one-step sticks perturb it by a fraction of about ``pi dt f a / v_s`` of
   itself; the step is therefore also kept below ``(v_s / a) / (BAND_STEPS f)`` with
   :data:`BAND_STEPS` = 10, i.e. at least ``10 a / v_s`` steps per period. ``a`` and
   ``v_s`` come from the averaged system (:func:`toolkit.linear.averaged.averaged_system`) at
   the run's constant ``rate``; where that analysis does not apply (no constant rate
   input, a non-sine waveform, a plant it rejects) only rule 1 is used. The rule asks
   for at most :data:`MAX_STEPS_PER_PERIOD` (10260) steps per period. With the events
   at the step boundaries only (``events=False``).

Rule 2 left out with the events located, measured (``python -m benchmarks.run
step_rule``, benchmarks/bench_step_rule.py): on the ten axes of the design family
(tests/design/family.py, none the GBT model) at their nominal designs, under the
protocol below, the error at rule 1's step is within 2.2 % of the error at the step of
both rules (rule 2 decided on five of them, on the 34-m axis with ten times as many
steps: 695.70 against 695.72 udeg) and within 13 % of a reference at half that step,
as the step of both rules is. A plant whose motion in a step has no series
(:mod:`toolkit.simulation.substep`: a step far beyond its fastest mode, run with
``check_step=False``) switches at the step boundaries even with ``events=True``, at
rule 1's step.

Without a dither the default step is :data:`UNDITHERED_STEP` (1 ms), which resolves
the stick-slip of the GBT-like model (halving it moves the peak-to-peak error by
0.03 %); a dithered step is never longer than that.

Measured with the events located (the default; the max cross-elevation error over 35-40
s of a 40 s run from rest at 0.3 mdeg/s, dither switched on at t = 0, ``N`` steps per
dither period):

- GBT-like model with compliant drives (:func:`toolkit.models.telescope.gbt_soft_drive`),
  the design of
  :func:`toolkit.design.selection.select_dither`, 0.7859 deg/s at 41.89 Hz: 0.5223,
  0.5274, 0.5018, 0.5015 (the default, N = 320.618, 0.0745 ms), 0.4960 and 0.5090 udeg
  at N = 32.6, 80.6, 160.6, 320.6, 640.6 and 1280.6; with the events at the step
  boundaries 1.3801, 0.5952, 0.6613, 0.5153, 0.5093 and 0.4693 udeg. The step and half
  of it: 0.5015 and 0.4937 udeg (1.6 %; 3.3 % with the boundary law). The error itself
  moves by about 1 % when the dither amplitude changes by 1e-6 of itself at N = 2565,
  so a few per cent is the resolution of the quantity, not of the step: any N >= 32
  gives it to about 4 % with the events located.
- The two-mass test axis (tests/design/test_design_plants.py; 0.2807 deg/s at 100 Hz,
  where rule 2 asks for N = 2832.9; over 15-20 s of a 20 s run, ramp 2 s): 19.97, 19.62,
  18.95 (the default, rule 1), 19.30, 19.52 and 19.39 udeg at N = 40.6, 160.6, 320.6,
  1280.6, 2832.9 and 11331.6 with the events located; 19.02 udeg at N = 2832.9 with them
  at the step boundaries.

Measured with the events at the step boundaries (``events=False``; the same protocol,
the dither of an earlier design with a 5 s ramp):

- The compliant-drive variant, 0.2833 deg/s at 30.70 Hz (``a / v_s`` = 25.6, so rule 1 decides):
  4.006, 2.239, 1.661, 1.214, 1.080 and 1.069 udeg at N = 32.6 (1 ms), 65.1, 130.3,
  160.6, 320.6 (the default, 0.1016 ms) and 1282.5; predicted 1.091 udeg.
- That model with a 2.7e6 kg moving mass on a 19.8 m track, 0.0706 deg/s at
  32.67 Hz (``a / v_s`` = 8.9, rule 1): 0.668, 0.336, 0.229, 0.163, 0.146, 0.154,
  0.155 and 0.102 udeg at N = 30.6 (1 ms), 61.2, 80.6, 160.6, 320.6 (default), 640.6,
  1282.5 and 2560.6. At the last the step, 0.012 ms, is shorter than the time the
  wheel takes to cross the law's band ``|v| <= vc`` at a reversal (about 0.057 ms), so
  the band itself starts to hold the wheel: a property of the law, not of the step.
- The two-mass test axis (tests/design/test_design_plants.py; Tc = 1e8 N m, 0.2807 deg/s at 100 Hz,
  ``a / v_s`` = 283, so rule 2 decides, N = 2832.9): 115.7, 67.7, 38.0, 15.8 and 2.96
  udeg at N = 40.6, 80.6, 160.6, 320.6 and 1282.5; then 1.58, 1.78 and 1.45 udeg at
  N = 2560.6, 5120.6 and 10240.6; predicted 2.26 udeg. With rule 1 alone this axis
  would have been simulated ten times too coarsely. Over 15-20 s of a 20 s run (ramp
  2 s) the default step gives 21.09 udeg against 19.66 udeg at a quarter of it.

- The built-in GBT-like model (:func:`toolkit.models.telescope.gbt`, stiff drives), with
  the events at the step boundaries, 0.988 deg/s at 93.97 Hz (``a / v_s`` = 19, rule 1):
  1.300, 1.352, 1.874 and 1.926 udeg at N = 320.6 (default), 641.2, 1282.5 and 2565;
  without the ramp (the paper's run) 1.036, 1.028, 1.293 and 1.186 udeg: here the
  default resolves the error to about 25 %, not 10 %.

The tests (tests/simulation/test_steps.py) hold the default to within 10 % of a quarter of it on
the compliant-drive GBT variant and the two-mass axis; tests/simulation/test_events.py holds
the built-in model's default within 2 % of half of it. Both rules are kept for the law
with its events at the step boundaries (``events=False``), which needs them.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import warnings
from collections.abc import Mapping

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.errors import StepWarning
from toolkit.friction.dither import Dither
from toolkit.linear import averaged

__all__ = ["resolving_step", "step_for", "given_steps", "StepWarning", "STEPS_PER_PERIOD",
           "BAND_STEPS", "UNDITHERED_STEP", "MAX_STEPS_PER_PERIOD"]

#: reference-simulator steps per dither period, at least: about 320, with the golden
#: ratio's fractional part so that the step never locks to the dither period
STEPS_PER_PERIOD = 320.0 + (math.sqrt(5.0) - 1.0) / 2.0
#: steps per dither period per unit of the wheel's band ratio a / v_s, at least
BAND_STEPS = 10.0
#: default step of a run without dither, s
UNDITHERED_STEP = 1e-3
#: the band-ratio rule never asks for more steps per dither period than this (32 x
#: STEPS_PER_PERIOD, a wheel swinging over 1000 times its slow rate): a dither that
#: large is far outside any design, and the step must stay affordable
MAX_STEPS_PER_PERIOD = 32.0 * STEPS_PER_PERIOD


def _dithers(inputs: Mapping | None) -> dict:
    if not isinstance(inputs, Mapping):
        return {}
    return {k: v for k, v in inputs.items() if isinstance(v, Dither)}


def _band_ratio(plant, friction, dither, rate) -> float | None:
    """``a / v_s`` of the averaged system, or None where it does not apply."""
    if rate is None or friction is None or dither.waveform != "sine":
        return None
    try:
        av = averaged.averaged_system(plant, friction, dither, rate=float(rate))
    except Exception:  # the refinement is optional: any plant it rejects keeps rule 1
        return None
    a, vs = float(av.wheel_amplitude), abs(float(av.slow_wheel_rate))
    if not (math.isfinite(a) and math.isfinite(vs)) or a <= 0.0 or vs <= 0.0:
        return None
    return a / vs


@keywords
def resolving_step(plant=None, friction=None, *, inputs: Mapping | None = None,
                   rate=None, events: bool | None = True) -> tuple[float, str]:
    """The step a run needs, s, and the rule that set it.

    Parameters
    ----------
    plant : control.StateSpace, optional
        The plant (for the band-ratio rule; without it only the steps-per-period rule).
    friction : Karnopp, optional
        The friction law, N m.
    inputs : dict, optional
        The run's exogenous inputs as for :func:`toolkit.simulation.simulator.simulate`; every
        :class:`~toolkit.friction.dither.Dither` among them is resolved, and a constant
        ``"rate"`` (rad/s) enables the band-ratio rule.
    rate : float, optional
        The tracking rate, rad/s, as ``inputs["rate"]`` (not both).
    events : bool or None
        Whether the run locates its events inside the steps (the simulator's default,
        True or None: rule 1 alone) or switches at the step boundaries (False: rules 1
        and 2).

    Returns
    -------
    dt : float
        :data:`UNDITHERED_STEP` without a dither, else the smallest of it and the rules
        of the module docstring that apply, over every dither.
    rule : str
        Which rule decided, with its numbers.

    See Also
    --------
    step_for : the step of a run, given or not.
    toolkit.linear.averaged.averaged_system : the wheel's dither amplitude and slow rate.
    """
    if rate is not None:
        if isinstance(inputs, Mapping) and "rate" in inputs:
            raise check.ParameterError(
                "rate", "the rate is given twice, as rate= and as inputs['rate']; give one")
        inputs = {**(inputs if isinstance(inputs, Mapping) else {}), "rate": rate}
    dithers = _dithers(inputs)
    if not dithers:
        return UNDITHERED_STEP, f"no dither: {UNDITHERED_STEP * 1e3:g} ms"
    rate = inputs.get("rate") if isinstance(inputs, Mapping) else None
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not rate > 0:
        rate = None
    dt, rule = UNDITHERED_STEP, f"{UNDITHERED_STEP * 1e3:g} ms (the undithered step)"
    for d in dithers.values():
        f = float(d.frequency)
        n = STEPS_PER_PERIOD
        why = f"{STEPS_PER_PERIOD:.6g} steps per period of the {f:.4g} Hz dither"
        boundary = events is not None and not events  # the one-step holds: rule 2
        ratio = (_band_ratio(plant, friction, d, rate)
                 if plant is not None and boundary else None)
        if ratio is not None and BAND_STEPS * ratio > n:
            n = min(math.floor(BAND_STEPS * ratio) + STEPS_PER_PERIOD % 1.0,
                    MAX_STEPS_PER_PERIOD)
            why = (f"{n:.6g} steps per period of the {f:.4g} Hz dither ({BAND_STEPS:g} x the "
                   f"wheel's dither amplitude / slow rate, {ratio:.4g}"
                   + (", capped" if n == MAX_STEPS_PER_PERIOD else "") + ")")
        step = 1.0 / (n * f)
        if step < dt:
            dt, rule = step, why
    return dt, rule


#: True inside :func:`given_steps`: a given step is used without working it out again
_UNCHECKED = contextvars.ContextVar("toolkit_steps_unchecked", default=False)


@keywords
@contextlib.contextmanager
def given_steps():
    """Within this block :func:`step_for` takes a given step as it is, without working
    out the resolving step to compare it with (with the events at the step boundaries,
    an averaged-system analysis per dithered run): for callers that chose the step
    themselves and have warned already, as a sweep does for each of its cases."""
    token = _UNCHECKED.set(True)
    try:
        yield
    finally:
        _UNCHECKED.reset(token)


@keywords
def step_for(plant=None, friction=None, *, dt, inputs: Mapping | None = None, rate=None,
             events: bool | None = True, stacklevel: int = 3) -> float:
    """The step to run with: ``dt`` if given (with a :class:`StepWarning` naming the
    step needed when it is longer than :func:`resolving_step`), else the resolving step.

    Parameters
    ----------
    plant, friction
        As for :func:`resolving_step`.
    dt : float or None
        The step given, s (None: the resolving step).
    inputs : dict, optional
        As for :func:`resolving_step`.
    rate : float, optional
        The tracking rate, rad/s, as for :func:`resolving_step`.
    events : bool or None
        Whether the run locates its events inside the steps, as for
        :func:`resolving_step` (None: the simulator's default, located).
    stacklevel : int
        Of the warning, counted from this function's caller: 3 names the caller of the
        function that calls this one.

    Returns
    -------
    float
        The step to run with, s.

    See Also
    --------
    resolving_step, given_steps
    """
    if dt is None:
        return resolving_step(plant, friction, inputs=inputs, rate=rate, events=events)[0]
    dt = check.positive("dt", dt)
    if _dithers(inputs) and not _UNCHECKED.get():
        need, rule = resolving_step(plant, friction, inputs=inputs, rate=rate, events=events)
        if dt > need * (1.0 + 1e-9):
            warnings.warn(
                f"dt={dt!r} s cannot resolve the dither: it needs dt <= {need:.4g} s ({rule}); "
                f"longer steps add a slow error that is an artefact of the step (see "
                f"toolkit.simulation.steps). Leave dt unset to use that step.",
                StepWarning, stacklevel=stacklevel + 1)  # + the keywords check's frame
    return dt
