"""Compiled step loop of the Stribeck law with its events located inside the steps
(numba, cached, fastmath off).

The loop of :func:`toolkit.simulation.kernel_laws.run_law_case` for the Stribeck law
(the same stacked product, arrays and counters) with the law's step made second order:

- *Sliding*: the friction held over the step is the law's value at the step's mean
  velocity ``v_m = (1 - w) v_i + w v_{i+1}``, the curve linearised about ``|v_i|``
  (``g(|v_m|) ~ g(|v_i|) + g'(|v_i|) sgn(v_i) (v_m - v_i)``), so that ``v_{i+1} = v0 + g
  T`` is linear in ``v_{i+1}`` and solved in closed form. ``w = 1/2`` (the midpoint:
  second order) while the step resolves the viscous time, ``g sigma2 <= 1``; beyond
  that ``w = 1`` (the implicit viscous term of :mod:`toolkit.simulation.kernel_laws`:
  stable for any sigma2, first order). Where the curve falls so steeply that the linear
  solve would lose its damping (``1 + w g (g' + sigma2) < 1/2``) the curve is read at
  ``|v_i|`` alone.
- *Arrival at zero* (a sliding step whose end velocity would reach or cross zero): the
  instant the velocity under the friction of the motion's last part (the law at
  ``v_i / 2``, the mean of a velocity falling linearly to zero) is zero, found on the
  series of :mod:`toolkit.simulation.substep` as in
  :func:`toolkit.simulation.kernel_events.located_step`; over the rest of the step the
  stick test with Ts decides: stuck, or a reversal under ``-Ts sgn Td`` (the curve's
  value at zero speed, the law's breakaway friction).
- *Breakaway* (a stuck step): the instant the applied torque reaches Ts, located as for
  the Karnopp law with ``Tc = Tb = Ts``
  (:func:`toolkit.simulation.kernel_events.event_step`).

An event the series cannot bracket is taken at the step boundary, by the law of
:func:`toolkit.simulation.kernel_laws.stribeck_step`. The friction reported for a step
is the friction at its end (as in :mod:`toolkit.simulation.kernel_events`); the outputs
at t_i take the friction at the step's start through their feedthrough. With ``Ts =
Tc`` and ``sigma2 = 0`` (a flat curve) every branch reduces to the Karnopp law's with
its events located, operation for operation.

Cost: the loop inlines the sliding step and the band's stick test (scalars, and the
rate test's one dot product) and calls out for the located events only (an arrival at
zero, a breakaway the rate test admits). No array is handed on through a function
inlined into the loop's branches to a call: on the GBT-like model a branch that is
never taken but hands the arrays on that way made the loop 40 % slower (measured),
as numba then keeps their references at every step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# installs the toolkit's cache locator before the @njit below (the cache folder)
import toolkit.core.numba_cache  # noqa: F401
from toolkit.simulation.kernel import (
    BREAKAWAY,
    SLIDING,
    STUCK,
    advance,
    free_velocity,
    input_step,
    loop_start,
    stacked_product,
    step_outputs,
    store_sample,
    window_update,
)
from toolkit.simulation.kernel_events import (
    EDGE,
    cheb,
    located_step,
    may_break_away,
    series_derivative,
    series_root,
    split_advance,
    velocity_series,
)
from toolkit.simulation.kernel_laws import curve

__all__ = ["curve_slope", "sliding_step", "arrival_step", "band_step", "stribeck_event_step",
           "located_advance", "run_stribeck_events"]


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def curve_slope(av, Tc, Ts, vs, delta):
    """The Stribeck curve g at speed ``av`` > 0 and its slope dg/d|v|."""
    r = av / vs
    if delta == 2.0:
        e = r * r
    else:
        e = r ** delta
    if e > 745.0 or not r > 0.0:
        return (Tc if e > 745.0 else Ts), 0.0
    x = math.exp(-e)
    return Tc + (Ts - Tc) * x, -(Ts - Tc) * x * delta * e / av


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def sliding_step(v, v0, g, Tc, Ts, vs, delta, s2):
    """The sliding branch of the module docstring: returns (T, v_next)."""
    s = 1.0 if v > 0.0 else -1.0
    gs, dgs = curve_slope(abs(v), Tc, Ts, vs, delta)
    w = 0.5 if g * s2 <= 1.0 else 1.0
    den = 1.0 + g * w * (dgs + s2)
    if den < 0.5:
        dgs = 0.0
        den = 1.0 + g * w * s2
    vn = (v0 - g * s * gs + g * w * dgs * v - g * s2 * (1.0 - w) * v) / den
    vm = (1.0 - w) * v + w * vn
    return -(s * (gs + dgs * s * (vm - v)) + s2 * vm), vn


@njit(cache=True, nogil=True, fastmath=False)
def arrival_step(v, v0, g, Tc, Ts, vs, delta, s2, x, ua, ub, dv, vx, vu, gs, c, d):
    """A sliding step whose motion reaches zero within it: the arrival located (module
    docstring). Returns what :func:`stribeck_event_step` does. Called only for such
    steps (not inlined)."""
    Td = v0 / g
    s = 1.0 if v > 0.0 else -1.0
    T1 = -(s * curve(0.5 * abs(v), Tc, Ts, vs, delta) + s2 * 0.5 * v)
    vsl = v0 + g * T1
    if vsl * s < 0.0:
        velocity_series(vx, vu, gs, x, ua, ub, dv, T1, c)
        series_derivative(c, d)
        th = series_root(c, d, v, vsl)
        if th > 0.0 and th < 1.0 - EDGE:
            gr = cheb(gs, 1.0 - 2.0 * th)  # g over the rest of the step
            if gr > 0.0:
                Tdr = (vsl - gr * T1) / gr
                if abs(Tdr) <= Ts:
                    return T1, -Tdr, Td, 0.0, STUCK, th
                T2 = -Ts if Tdr > 0.0 else Ts
                return T1, T2, Td, vsl + gr * (T2 - T1), BREAKAWAY, th
    # not bracketed: the band's law at the step boundary
    if abs(Td) <= Ts:
        return -Td, -Td, Td, 0.0, STUCK, 1.0
    T = -Ts if Td > 0.0 else Ts
    return T, T, Td, v0 + g * T, BREAKAWAY, 1.0


@njit(cache=True, nogil=True, fastmath=False)
def band_step(v, v0, g, Ts, vc, x, ua, ub, dv, vx, vu, gs, gd, dvx, dvu, dg, c, d, e, off):
    """A step that starts in the band whose applied torque's rate test says that it may
    break away: :func:`toolkit.simulation.kernel_events.located_step` with ``Tc = Tb =
    Ts``. Returns what :func:`stribeck_event_step` does. A call (not inlined)."""
    return located_step(v, v0, g, Ts, Ts, vc, Ts, x, ua, ub, dv, vx, vu, gs, gd, dvx, dvu, dg,
                        c, d, e, off, 0.0, 0.0)


@njit(cache=True, nogil=True, fastmath=False)
def stribeck_event_step(v, v0, g, Tc, Ts, vs, delta, s2, vc, x, ua, ub, dv, vx, vu, gs, gd,
                        dvx, dvu, dg, c, d, e, off):
    """One step of the Stribeck law, its event located (module docstring).

    Returns (T1, T2, Td, v_next, mode, th) as
    :func:`toolkit.simulation.kernel_events.located_step`: the friction before and
    after the event at the fraction ``th`` of the step (1.0 when there is none), the
    applied torque, the velocity at t_{i+1} and the branch at the step's end. The loop
    of :func:`run_stribeck_events` takes the same branches, written out in it (module
    docstring, "Cost").
    """
    Td = v0 / g
    if not abs(v) > vc:
        if may_break_away(Td, Ts, dg, x, ua, ub, dv, dvx, dvu):
            return band_step(v, v0, g, Ts, vc, x, ua, ub, dv, vx, vu, gs, gd, dvx, dvu, dg,
                             c, d, e, off)
        if abs(Td) <= Ts:
            return -Td, -Td, Td, 0.0, STUCK, 1.0
        T = -Ts if Td > 0.0 else Ts
        return T, T, Td, v0 + g * T, BREAKAWAY, 1.0
    T, vn = sliding_step(v, v0, g, Tc, Ts, vs, delta, s2)
    if vn * v > 0.0:
        return T, T, Td, vn, SLIDING, 1.0
    return arrival_step(v, v0, g, Tc, Ts, vs, delta, s2, x, ua, ub, dv, vx, vu, gs, c, d)


@njit(cache=True, nogil=True, fastmath=False)
def located_advance(z, bdf, wc, th, T1, T2, x, bound):
    """:func:`toolkit.simulation.kernel_events.split_advance`, as a call (for the event
    steps only)."""
    return split_advance(z, bdf, wc, th, T1, T2, x, bound)


@njit(cache=True, nogil=True, fastmath=False)
def run_stribeck_events(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, x0, params,
                        bound, Y, V, T, TD, Z, STUCK_OUT, X, UO, store, every, lo, hi, stats,
                        info, vx, vu, wc, gs, gd, dvx, dvu, dg):
    """Integrate ``N`` steps of one case with the Stribeck law, its events located.

    Arguments as :func:`toolkit.simulation.kernel_laws.run_law_case` with one law step
    per reported step (``params`` the Stribeck row there; ``Z`` is left zero), then the
    series of :class:`toolkit.simulation.substep.SubstepSeries` as for
    :func:`toolkit.simulation.kernel_events.run_events`. ``info[5]`` counts the changes
    of the stuck flag.
    """
    n = MT.shape[0]
    R = MT.shape[1]
    m = NT.shape[0]
    p = dyf.shape[0]
    Tc, Ts, vs, delta, s2, vc, g = (params[0], params[1], params[2], params[3], params[4],
                                    params[5], params[6])
    v = params[7]
    x, z, y, ua, ub = loop_start(kinds, par, U, G, dt, x0, R, p, stats, info)
    K1 = vx.shape[0]
    c = np.empty(K1)
    d = np.empty(K1)
    e = np.empty(K1)
    off = np.zeros(K1)
    run = 0
    last = False
    flips = 0
    cs = 0
    due = 0
    for i in range(N):
        input_step(kinds, par, U, G, i + 1, dt, ub)
        stacked_product(MT, NT, x, ua, z)
        v0 = free_velocity(z, n, dv, ub)
        # the branches of stribeck_event_step, the events called
        Tdi = v0 / g
        th = 1.0
        Ti = 0.0
        mode = SLIDING
        if abs(v) > vc:
            T1, vn = sliding_step(v, v0, g, Tc, Ts, vs, delta, s2)
            if not vn * v > 0.0:
                T1, Ti, Tdi, vn, mode, th = arrival_step(v, v0, g, Tc, Ts, vs, delta, s2, x,
                                                         ua, ub, dv, vx, vu, gs, c, d)
        elif may_break_away(Tdi, Ts, dg, x, ua, ub, dv, dvx, dvu):
            T1, Ti, Tdi, vn, mode, th = band_step(v, v0, g, Ts, vc, x, ua, ub, dv, vx, vu,
                                                  gs, gd, dvx, dvu, dg, c, d, e, off)
        elif abs(Tdi) <= Ts:
            T1, vn, mode = -Tdi, 0.0, STUCK
        else:
            T1 = -Ts if Tdi > 0.0 else Ts
            vn, mode = v0 + g * T1, BREAKAWAY
        if th >= 1.0:
            Ti = T1
        stuck = mode == STUCK
        if stuck != last and i > 0:
            flips += 1
        last = stuck
        keep = store > 0 and i == due
        inwin = i >= lo and i < hi
        if keep or inwin:
            step_outputs(z, n, dyf, iv, v, T1, y)
            if keep:
                Z[cs] = 0.0
                cs = store_sample(cs, store, y, v, Ti, Tdi, stuck, ua, x, Y, V, T, TD,
                                  STUCK_OUT, X, UO)
                due += every
            if inwin:
                run = window_update(stats, info, y, p, Ti, Tdi, stuck, run)
        if th < 1.0:
            bad = located_advance(z, bdf, wc, th, T1, Ti, x, bound)
        else:
            bad = advance(z, bdf, Ti, x, bound)
        if bad >= 0:
            info[0] = 1
            info[1] = i
            info[2] = bad
            info[5] = flips
            return
        v = vn
        for j in range(m):
            ua[j] = ub[j]
    info[5] = flips
