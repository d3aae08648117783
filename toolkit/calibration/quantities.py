"""The model's values of the calibration quantities
(:data:`~toolkit.calibration.targets.QUANTITIES`): window statistics and stuck fractions
of batched runs on the reference simulator, the stick-slip onset, the breakaway torque and
the linear loop's margins.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from toolkit.calibration.targets import KIND_ORDER, QUANTITIES, Settings, Target
from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.dither import Dither
from toolkit.simulation.simulator import simulate_batch

__all__ = ["measure", "stick_slip_onset"]

#: the window statistic and output of each window quantity
_WINDOW_STATISTIC = {"cross_elevation_pp": ("peak_to_peak", "cross_elevation_error"),
                     "cross_elevation_max": ("max_abs", "cross_elevation_error"),
                     "elevation_max": ("max_abs", "elevation_error")}


@keywords
def measure(model, *, targets: Sequence[Target], settings: Settings | None = None,
            stop_on_violation: bool = False) -> list[float]:
    """The model's value of each target's quantity (SI), in the targets' order.

    Runs sharing a rate and window are simulated once, in one batch.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    targets : sequence of Target
        What to measure.
    settings : Settings, optional
        How the runs are made (default ``Settings()``).
    stop_on_violation : bool
        The cheap quantities first and, once a constraint is violated, the rest NaN (a
        grid search skips the point).

    See Also
    --------
    stick_slip_onset
    toolkit.calibration.optimiser.fit : moves the model until these match the targets.
    """
    settings = Settings() if settings is None else settings
    out = [math.nan] * len(targets)
    order = sorted(range(len(targets)),
                   key=lambda i: KIND_ORDER[QUANTITIES[targets[i].quantity][2]])
    margins = None
    runs: dict = {}

    def batch(kind: str, keys) -> None:
        """Simulate the runs ``keys`` (rate, dither amplitude, dither frequency; None
        for no dither) not yet run: the undithered ones at ``settings.dt``, the
        dithered ones in one batch at ``settings.dither_dt``."""
        win = settings.window if kind == "window" else (settings.transient,
                                                         settings.duration)
        need = [k for k in keys if (kind, k) not in runs]
        for dithered in (False, True):
            group = [k for k in need if (k[1] is not None) == dithered]
            if not group:
                continue
            S = simulate_batch(model.plant, [{"inputs": _run_inputs(k, settings)}
                                             for k in group],
                               settings.duration,
                               dt=settings.dither_dt if dithered else settings.dt,
                               friction=model.friction, summary=win)
            for i, k in enumerate(group):
                runs[(kind, k)] = (S, i)

    def keys_of(kind: str):
        return sorted({_key(x) for x in targets if QUANTITIES[x.quantity][2] == kind},
                      key=_sort_key)

    for i in order:
        t = targets[i]
        kind = QUANTITIES[t.quantity][2]
        if kind == "closed":
            val = model.pinion_friction[1]
        elif kind == "linear":
            if margins is None:
                margins = model.margins()
            val = _linear_value(model, margins, t.quantity)
        elif kind == "window":
            batch("window", keys_of("window"))
            S, j = runs[("window", _key(t))]
            stat, output = _WINDOW_STATISTIC[t.quantity]
            val = getattr(S, stat)(output)[j]
        elif kind == "late":
            batch("late", keys_of("late"))
            S, j = runs[("late", _key(t))]
            val = S.stuck_fraction[j]
        elif kind == "sweep":
            amps = settings.dither_amplitudes
            if amps is None:
                raise check.ParameterError(
                    "settings.dither_amplitudes",
                    f"target {t.quantity}: needs settings.dither_amplitudes, the "
                    f"amplitudes to sweep (rad/s)")
            keys = [(t.rate, a, t.dither_frequency) for a in amps]
            batch("window", keys)
            xel = [runs[("window", k)][0].max_abs("cross_elevation_error")[
                runs[("window", k)][1]] for k in keys]
            val = amps[int(np.argmin(xel))]
        else:
            val = stick_slip_onset(model, settings=settings)
        out[i] = float(val)
        if stop_on_violation and t.bounds and not t.met(out[i]) and t.value is None:
            break
    return out


def _key(target: Target) -> tuple:
    """The run of a target: (rate, dither amplitude, dither frequency)."""
    return (target.rate, target.dither_amplitude, target.dither_frequency)


def _linear_value(model, margins, quantity: str) -> float:
    """A quantity of the friction-free linear loop from the model's margins: NaN (a
    target never met) for a margin or bandwidth of a loop whose closure is unstable; the
    lowest damping ratio always, from the poles (negative when unstable, so that a fit
    sees how far from stable a trial is)."""
    loop, what = quantity.split("_", 1)
    if quantity == "min_damping":
        p = margins.poles
        return float((-p.real / np.abs(p)).min())
    if getattr(margins, f"{loop}_crossover") is None:
        return math.nan
    if what == "bandwidth":
        return _crossover(model, loop, getattr(margins, f"{loop}_crossover"))
    if what == "gain_margin":
        return getattr(margins, f"{loop}_gain_margin")
    return math.radians(getattr(margins, f"{loop}_phase_margin"))


def _sort_key(k):
    return tuple(-1.0 if v is None else v for v in k)


def _run_inputs(key, settings: Settings) -> dict:
    """Inputs of the run ``key`` = (rate, dither amplitude, dither frequency)."""
    rate, amp, freq = key
    if amp is None:
        return {"rate": rate}
    return {"rate": rate, "dither": Dither(amp, freq, ramp=settings.dither_ramp)}


def _crossover(model, loop: str, f_grid: float) -> float:
    """The loop's lowest gain crossover (Hz), refined from the 0.2 % frequency grid of
    TelescopeModel.margins to 1e-9 relative by root-finding ln|L(f)| = 0."""
    from scipy.optimize import brentq  # scipy.optimize: heavy, only for a bandwidth

    if not math.isfinite(f_grid):
        return f_grid
    k = 0 if loop == "rate" else 1

    def g(lf):
        return math.log(abs(complex(model.loop_responses(np.array([math.exp(lf)]))[k][0])))

    a, b = math.log(f_grid) - 0.01, math.log(f_grid) + 0.01
    if g(a) * g(b) > 0:
        return f_grid
    return math.exp(brentq(g, a, b, xtol=1e-10))


@keywords
def stick_slip_onset(model, *, settings: Settings | None = None, rounds: int = 4,
                     points: int = 7) -> float:
    """The tracking rate (rad/s) above which a run from rest stops sticking after
    ``settings.transient``.

    Geometric search in ``settings.onset_bracket``: each round simulates ``points``
    rates spaced evenly in log between the last sticking and the first smooth rate
    (one batch), shrinking the bracket ``points + 1`` times; 4 rounds of 7 take the
    default 1000 x bracket to 0.2 %. The onset is assumed unique (sticking below,
    smooth above). Returns the bracket's end when the axis sticks at its top (onset
    above it) or is smooth at its bottom (below it); the geometric mean of the final
    bracket otherwise.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    settings : Settings, optional
        The runs (``duration``, ``dt``, ``transient``) and ``onset_bracket`` (default
        ``Settings()``).
    rounds : int
        Rounds of the search.
    points : int
        Rates simulated per round.

    See Also
    --------
    measure : the quantity ``stick_slip_onset`` among the others.
    """
    settings = Settings() if settings is None else settings
    lo, hi = settings.onset_bracket

    def sticks(rates):
        S = simulate_batch(model.plant, [{"inputs": {"rate": r}} for r in rates],
                           settings.duration, dt=settings.dt, friction=model.friction,
                           summary=(settings.transient, settings.duration))
        return [bool(s > 0.0) for s in S.stuck_fraction]

    ends = sticks([lo, hi])
    if not ends[0]:
        return lo
    if ends[1]:
        return hi
    for _ in range(rounds):
        rates = list(np.geomspace(lo, hi, points + 2)[1:-1])
        st = sticks(rates)
        for r, s in zip(rates, st, strict=True):
            if s:
                lo = r
            else:
                hi = r
                break
    return math.sqrt(lo * hi)
