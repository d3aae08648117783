"""Compiled step loops that locate the friction's events inside their steps (numba,
cached, fastmath off).

The loop of :func:`toolkit.simulation.kernel.run_case` (the same stacked product, the
same law, the same arrays and counters), with each stick, slip and relay switch placed
at its instant inside the step instead of at a step boundary. The velocity inside step
i under a friction T held from t_i is the Chebyshev series of
:mod:`toolkit.simulation.substep` (the exact zero-order-hold propagation over a partial
step), the exogenous feedthrough into the velocity being interpolated linearly from
u_i to u_{i+1} (so that the series ends at the law's v_{i+1} of eq. 5). An event at the
fraction ``th`` of the step splits it: friction T1 over ``[t_i, t_i + th dt)``, T2
after, and the state at t_{i+1} is exactly ``Ad x_i + Bde u_i + Bdf T1 + w((1 - th) dt)
(T2 - T1)``. The events (:func:`located_step`):

- *Arrival at zero* (a sliding step whose velocity would reach or cross zero): the
  instant the sliding velocity ``v(th)`` under ``-Tc sgn v_i`` is zero (Newton's method
  on the series, safeguarded by bisection); over the rest of the step the law of eq.
  5-7 decides as at a step start in the band: stuck (T2 holds v_{i+1} = 0) when the
  torque needed over the rest of the step is within Ts, otherwise a reversal (T2 =
  ``-Tb sgn Td``).
- *Breakaway* (a stuck step): the instant at which the velocity's rate under the full
  stiction ``-Ts sgn Td`` held from t_i turns to the direction of the applied torque,
  i.e. at which the applied torque reaches Ts (tested at every stuck step by one dot
  product, the rate at the step's end); T1 holds v = 0 up to it, T2 = ``-Tb sgn Td``.

An event within 1e-9 of a step's end, or one the series cannot bracket, is taken at
the step boundary as :mod:`toolkit.simulation.kernel` does. One event is located per
step. The friction reported for a step (``T``) is the friction at its end (T2), the
one that acts on v_{i+1}, so that the invariants of :mod:`toolkit.simulation.simulator`
hold as they do without event location; the outputs at t_i take T1 through their
friction feedthrough.

:func:`run_relay` is the same loop for a relay with hysteresis and for a dead-zone
relay (:class:`toolkit.friction.RelayHysteresis`, :class:`toolkit.friction.DeadZoneRelay`),
switching at the instants the velocity crosses their thresholds.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# installs the toolkit's cache locator before the @njit below (the cache folder)
from toolkit.core.numba_cache import LOOP_OPTIONS
from toolkit.core.signature import keywords
from toolkit.simulation.kernel import (
    BREAKAWAY,
    INPUT_BLOCK,
    RECORD_BLOCK,
    SLIDING,
    STUCK,
    _store_fence,
    advance,
    block_inputs,
    flush_records,
    free_velocity,
    friction_step,
    keep_sample,
    loop_start,
    record_width,
    stacked_product,
    step_outputs,
    store_sample,
    window_update,
)

__all__ = ["EDGE", "cheb", "series_derivative", "velocity_series", "series_root",
           "located_step", "may_break_away", "event_step", "split_advance", "split_state",
           "step_advance",
           "scratch", "run_events", "events_loop", "run_relay", "relay_loop",
           "RELAY_HYSTERESIS", "RELAY_DEAD_ZONE"]

#: an event closer than this fraction of a step to its end is taken at the boundary
EDGE = 1e-9
#: relay kinds of :func:`run_relay`
RELAY_HYSTERESIS = 1
RELAY_DEAD_ZONE = 2


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def cheb(c, x):
    """The Chebyshev series ``sum c[k] T_k(x)`` (Clenshaw)."""
    b1 = 0.0
    b2 = 0.0
    for k in range(c.shape[0] - 1, 0, -1):
        b0 = 2.0 * x * b1 - b2 + c[k]
        b2 = b1
        b1 = b0
    return x * b1 - b2 + c[0]


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def series_derivative(c, d):
    """``d`` = the coefficients of the derivative in theta = (x + 1) / 2 of series ``c``
    (the last one zero)."""
    K = c.shape[0] - 1
    for k in range(K + 1):
        d[k] = 0.0
    if K == 0:
        return
    hi = 0.0  # d_{k+1}
    hi2 = 0.0  # d_{k+2}
    for k in range(K, 0, -1):
        dk = hi2 + 2.0 * k * c[k]  # d_{k-1} in x
        hi2 = hi
        hi = dk
        d[k - 1] = dk
    d[0] *= 0.5
    for k in range(K):
        d[k] *= 2.0


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def velocity_series(vx, vu, gs, x, ua, ub, dv, T, c):
    """``c`` = the series of the velocity inside the step under friction ``T`` held
    from t_i: the state ``x`` and inputs ``ua`` at t_i, the feedthrough ``dv`` of the
    inputs interpolated linearly to ``ub`` at t_{i+1}."""
    n = x.shape[0]
    m = ua.shape[0]
    K1 = vx.shape[0]
    # column by column (each c[k] summed in the order j = 0 .. n-1, then the inputs):
    # the K + 1 sums are independent, so they proceed side by side
    for k in range(K1):
        c[k] = gs[k] * T
    for j in range(n):
        xj = x[j]
        for k in range(K1):
            c[k] += vx[k, j] * xj
    for j in range(m):
        uj = ua[j]
        for k in range(K1):
            c[k] += vu[k, j] * uj
    fa = 0.0
    fb = 0.0
    for j in range(m):
        fa += dv[j] * ua[j]
        fb += dv[j] * ub[j]
    c[0] += 0.5 * (fa + fb)
    if c.shape[0] > 1:
        c[1] += 0.5 * (fb - fa)


@njit(cache=True, nogil=True, fastmath=False)
def series_root(c, d, fa, fb):
    """The root in (0, 1) of the series ``c`` (derivative ``d``), given its values ``fa``
    at theta = 0 and ``fb`` at 1 of opposite signs: Newton's method kept inside the
    bracket by bisection, to 1e-15 of the step."""
    a = 0.0
    b = 1.0
    t = fa / (fa - fb)
    for _ in range(60):
        f = cheb(c, 2.0 * t - 1.0)
        if f == 0.0:
            return t
        if (f > 0.0) == (fa > 0.0):
            a = t
            fa = f
        else:
            b = t
            fb = f
        fp = cheb(d, 2.0 * t - 1.0)
        tn = t - f / fp if fp != 0.0 else -1.0
        if not (tn > a and tn < b):
            tn = 0.5 * (a + b)
        if abs(tn - t) <= 1e-15 or b - a <= 1e-15:
            return tn
        t = tn
    return t


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def split_advance(z, bdf, wc, th, T1, T2, x, bound):
    """``x`` = the state at t_{i+1} with T1 over the fraction ``th`` of the step and T2
    after (``wc`` the series of w); returns the first state beyond ``bound`` (or NaN),
    -1 if none."""
    n = x.shape[0]
    dT = T2 - T1
    xr = 2.0 * (1.0 - th) - 1.0
    bad = -1
    for k in range(n):
        b1 = 0.0
        b2 = 0.0
        for q in range(wc.shape[0] - 1, 0, -1):
            b0 = 2.0 * xr * b1 - b2 + wc[q, k]
            b2 = b1
            b1 = b0
        wk = xr * b1 - b2 + wc[0, k]
        xk = z[k] + bdf[k] * T1 + wk * dT
        x[k] = xk
        if bad < 0 and not abs(xk) <= bound:
            bad = k
    return bad


@njit(cache=True, nogil=True, fastmath=False)
def split_state(z, bdf, wc, th, T1, T2, x, bound):
    """:func:`split_advance` as a call: the loops branch to it at the steps with an event
    and inline :func:`toolkit.simulation.kernel.advance` for the others (the series loops
    inlined into a loop's body cost at every step, event or not: 1.3 x the loop's time
    on the built-in model at its dithered step)."""
    return split_advance(z, bdf, wc, th, T1, T2, x, bound)


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def step_advance(z, bdf, wc, th, T1, T2, x, bound):
    """The state at t_{i+1}: :func:`split_advance` for an event at ``th`` < 1, else
    :func:`toolkit.simulation.kernel.advance` with T2 (no event: as
    :func:`toolkit.simulation.kernel.run_case`)."""
    if th < 1.0:
        return split_advance(z, bdf, wc, th, T1, T2, x, bound)
    return advance(z, bdf, T2, x, bound)


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def scratch(k):
    """Three work arrays of length ``k`` (the series' scratch space)."""
    return np.empty(k), np.empty(k), np.empty(k)


@njit(cache=True, nogil=True, fastmath=False)
def located_step(v, v0, g, Tc, Ts, vc, Tb, x, ua, ub, dv, vx, vu, gs, gd, dvx, dvu, dg,
                 c, d, e, off, q, off_end):
    """One step of the law with its event located (module docstring).

    Returns (T1, T2, Td, v_next, mode, th): the friction before and after the event at
    the fraction ``th`` of the step (1.0 and T1 = T2 when there is none), the applied
    torque of eq. 7, the velocity at t_{i+1} and the branch (that of the step's end).
    ``c``, ``d``, ``e`` are scratch arrays of the series' length; ``q off`` is a series
    added to the velocity's (an input ``q`` held over the step that is not among ``ua``,
    as the sampled controller's drive, with its velocity series ``off``; ``q`` = 0
    otherwise) and ``off_end`` its rate at the step's end.
    """
    T, Td, vn, mode = friction_step(v, v0, g, Tc, Ts, vc, Tb)
    if mode == SLIDING:
        return T, T, Td, vn, mode, 1.0
    if abs(v) > vc:  # sliding at t_i, at zero within the step
        s = 1.0 if v > 0.0 else -1.0
        T1 = -Tc * s
        vs = v0 + g * T1
        if vs == 0.0:
            return T, T, Td, vn, mode, 1.0
        velocity_series(vx, vu, gs, x, ua, ub, dv, T1, c)
        for k in range(c.shape[0]):
            c[k] += q * off[k]
        series_derivative(c, d)
        th = series_root(c, d, v, vs)
        if not (th > 0.0 and th < 1.0 - EDGE):
            return T, T, Td, vn, mode, 1.0
        gr = cheb(gs, 1.0 - 2.0 * th)  # g over the rest of the step
        if not gr > 0.0:
            return T, T, Td, vn, mode, 1.0
        Tdr = (vs - gr * T1) / gr
        if abs(Tdr) <= Ts:
            return T1, -Tdr, Td, 0.0, STUCK, th
        T2 = -Tb if Tdr > 0.0 else Tb
        return T1, T2, Td, vs + gr * (T2 - T1), BREAKAWAY, th
    # at zero at t_i: does the applied torque reach Ts within the step?
    s = 1.0 if Td > 0.0 else -1.0
    du = 0.0
    for j in range(ua.shape[0]):
        du += dv[j] * (ub[j] - ua[j])
    rate_end = du - Ts * s * dg + off_end
    for j in range(x.shape[0]):
        rate_end += dvx[j] * x[j]
    for j in range(ua.shape[0]):
        rate_end += dvu[j] * ua[j]
    fb = s * rate_end  # the velocity's rate at t_{i+1} under -Ts sgn Td, along sgn Td
    if not fb > 0.0:
        return T, T, Td, vn, mode, 1.0
    velocity_series(vx, vu, gs, x, ua, ub, dv, 0.0, c)  # free velocity
    for k in range(c.shape[0]):
        c[k] += q * off[k]
    series_derivative(c, d)
    for k in range(c.shape[0]):
        d[k] = s * d[k] - Ts * gd[k]  # rate along sgn Td under -Ts sgn Td
    series_derivative(d, e)
    fa = cheb(d, -1.0)
    if not fa < 0.0:
        return T, T, Td, vn, mode, 1.0
    th = series_root(d, e, fa, fb)
    if not (th > EDGE and th < 1.0 - EDGE):
        return T, T, Td, vn, mode, 1.0
    gth = cheb(gs, 2.0 * th - 1.0)
    if not gth > 0.0:
        return T, T, Td, vn, mode, 1.0
    T1 = -cheb(c, 2.0 * th - 1.0) / gth  # holds v = 0 up to the breakaway
    if T1 > Ts:
        T1 = Ts
    elif T1 < -Ts:
        T1 = -Ts
    T2 = -Tb * s
    gr = cheb(gs, 1.0 - 2.0 * th)
    vnew = v0 + g * T1 + gr * (T2 - T1)
    if not vnew * s > 0.0:
        return T, T, Td, vn, mode, 1.0
    return T1, T2, Td, vnew, BREAKAWAY, th


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def may_break_away(Td, Ts, dg, x, ua, ub, dv, dvx, dvu):
    """The rate test of :func:`event_step`: does the
    velocity's rate at the step's end under the full stiction ``-Ts sgn Td`` point along
    the applied torque (one dot product)?"""
    rate_end = -Ts * dg if Td > 0.0 else Ts * dg
    for j in range(x.shape[0]):
        rate_end += dvx[j] * x[j]
    for j in range(ua.shape[0]):
        rate_end += dvu[j] * ua[j] + dv[j] * (ub[j] - ua[j])
    return rate_end > 0.0 if Td > 0.0 else rate_end < 0.0


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def event_step(v, v0, g, Tc, Ts, vc, Tb, x, ua, ub, dv, vx, vu, gs, gd, dvx, dvu, dg, c, d, e,
               off, q, off_end, located):
    """One step of the law, its event located where one may lie: the law of
    :func:`toolkit.simulation.kernel.friction_step`, and (with ``located``)
    :func:`located_step` for a step that reaches zero or, stuck, whose applied torque's
    rate test (one dot product, the velocity's rate at the step's end under the full
    stiction) says it may break away. Returns what :func:`located_step` does; arguments
    as there. Inlined into the loops (no call per step)."""
    T, Td, vn, mode = friction_step(v, v0, g, Tc, Ts, vc, Tb)
    if mode == SLIDING or not located:
        return T, T, Td, vn, mode, 1.0
    if not abs(v) > vc:  # at zero at t_i: the applied torque's rate test
        rate_end = (-Ts * dg if Td > 0.0 else Ts * dg) + q * off_end
        for j in range(x.shape[0]):
            rate_end += dvx[j] * x[j]
        for j in range(ua.shape[0]):
            rate_end += dvu[j] * ua[j] + dv[j] * (ub[j] - ua[j])
        if not (rate_end > 0.0 if Td > 0.0 else rate_end < 0.0):
            return T, T, Td, vn, mode, 1.0
    return located_step(v, v0, g, Tc, Ts, vc, Tb, x, ua, ub, dv, vx, vu, gs, gd, dvx, dvu, dg,
                        c, d, e, off, q, q * off_end)


@keywords
def run_events(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, x0, params, bound,
               Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
               vx, vu, wc, gs, gd, dvx, dvu, dg):
    """Integrate ``N`` steps of one case, its events located inside the steps.

    The arguments up to ``info`` are those of :func:`toolkit.simulation.kernel.run_case`;
    then the series of :class:`toolkit.simulation.substep.SubstepSeries` (``vx``, ``vu``,
    ``wc`` = w, ``gs`` = g, ``gd``, ``dvx``, ``dvu``, ``dg``). The work arrays are made
    here (in Python, as :func:`toolkit.simulation.kernel.run_case`) and the steps run in
    :func:`events_loop`.
    """
    x, z, y, ua, ub = loop_start(kinds, par, U, G, dt, x0, MT.shape[1], dyf.shape[0], stats,
                                 info)
    K1 = vx.shape[0]
    events_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound,
                Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
                vx, vu, wc, gs, gd, dvx, dvu, dg, x, z, y, ua, ub,
                np.empty((NT.shape[0], INPUT_BLOCK)), np.empty(K1), np.empty(K1),
                np.empty(K1), np.zeros(K1),
                np.empty((RECORD_BLOCK, record_width(MT.shape[1], NT.shape[0]))),
                np.empty(RECORD_BLOCK, dtype=np.bool_))


@njit(cache=True, nogil=True, fastmath=False, **LOOP_OPTIONS)
def events_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound,
                Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
                vx, vu, wc, gs, gd, dvx, dvu, dg, x, z, y, ua, ub, ib, c, d, e, off, rec, sb):
    """The steps of :func:`run_events`, given its work arrays (:func:`loop_start`'s, the
    inputs' block ``ib``, the series' scratch ``c``, ``d``, ``e``, ``off`` and the block
    of stored samples ``rec``, ``sb`` of :func:`toolkit.simulation.kernel.record_sample`).

    Compiled without numba's reference counts (``_nrt=False``): with them, every array
    handed to a helper, inlined or called, has its count raised and lowered at every
    step, a third of the loop's time on the built-in model at its dithered step (15
    arrays handed on per step). The loop allocates nothing, and every array it is
    handed is owned by its caller for the length of the call; the compiled functions
    it calls count as usual.
    """
    n = MT.shape[0]
    m = NT.shape[0]
    p = dyf.shape[0]
    Tc = params[0]
    Ts = params[1]
    vc = params[2]
    Tb = params[3]
    g = params[4]
    start = -INPUT_BLOCK
    run = 0
    last = False
    flips = 0
    cs = 0  # samples written to the outputs
    cb = 0  # samples in the block rec
    due = 0
    v = params[5]
    for i in range(N):
        start = block_inputs(kinds, par, U, G, dt, i + 1, N, ib, start, ub)
        stacked_product(MT, NT, x, ua, z)
        v0 = free_velocity(z, n, dv, ub)
        # event_step written out: the law inlined, the location a call (an array handed
        # through an inlined function to a call costs at every step)
        T1, Tdi, vn, mode = friction_step(v, v0, g, Tc, Ts, vc, Tb)
        Ti = T1
        th = 1.0
        if mode != SLIDING and (abs(v) > vc or may_break_away(Tdi, Ts, dg, x, ua, ub, dv,
                                                              dvx, dvu)):
            T1, Ti, Tdi, vn, mode, th = located_step(v, v0, g, Tc, Ts, vc, Tb, x, ua, ub, dv,
                                                     vx, vu, gs, gd, dvx, dvu, dg, c, d, e,
                                                     off, 0.0, 0.0)
        stuck = mode == STUCK
        if stuck != last and i > 0:
            flips += 1
        last = stuck
        if store > 0 and i == due:
            cb, cs = keep_sample(store, x, X, rec, sb, cb, cs, z, v, T1, Ti, Tdi, stuck, ua, n,
                                 dyf, iv, Y, V, T, TD, STUCK_OUT, UO)
            due += every
        if i >= lo and i < hi:
            step_outputs(z, n, dyf, iv, v, T1, y)
            run = window_update(stats, info, y, p, Ti, Tdi, stuck, run)
        if th < 1.0:  # an event inside the step: the series (a call)
            bad = split_state(z, bdf, wc, th, T1, Ti, x, bound)
        else:
            bad = advance(z, bdf, Ti, x, bound)
        if bad >= 0:
            info[0] = 1
            info[1] = i
            info[2] = bad
            break
        v = vn
        for j in range(m):
            ua[j] = ub[j]
    flush_records(rec, sb, cb, cs, n, dyf, iv, Y, V, T, TD, STUCK_OUT, UO)
    _store_fence()
    info[5] = flips


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def relay_level(kind, br, v, c):
    """The relay's branch after reading ``v`` on branch ``br``: with hysteresis, +1
    above ``c`` and -1 below ``-c`` (kept in between); with a dead zone, ``sgn v``
    beyond ``c`` and 0 within."""
    if kind == RELAY_HYSTERESIS:
        if v > c:
            return 1.0
        if v < -c:
            return -1.0
        return br
    if v > c:
        return 1.0
    if v < -c:
        return -1.0
    return 0.0


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def relay_threshold(kind, br, vend, c):
    """The threshold crossed on the way from branch ``br`` to the branch of ``vend``."""
    if kind == RELAY_HYSTERESIS:
        return -c if br > 0.0 else c
    if br > 0.0:
        return c
    if br < 0.0:
        return -c
    return c if vend > c else -c


@keywords
def run_relay(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, x0, params, bound,
              Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
              vx, vu, wc, gs, located):
    """Integrate ``N`` steps of a relay loop: friction ``-b r`` with the branch r of
    :func:`relay_level`.

    Arguments as :func:`run_events`; ``params`` = (kind, b, c, g, v at t_0, r at t_0).
    With ``located`` the switch is placed at the instant the velocity inside the step
    crosses the threshold (one switch per step); without, at the end of the step in
    which it does. ``TD`` receives the applied torque of eq. 7 (``v0 / g``) and
    ``STUCK_OUT`` is False (a relay does not stick). The work arrays are made here (in
    Python, as :func:`toolkit.simulation.kernel.run_case`) and the steps run in
    :func:`relay_loop`.
    """
    x, z, y, ua, ub = loop_start(kinds, par, U, G, dt, x0, MT.shape[1], dyf.shape[0], stats,
                                 info)
    relay_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound,
               Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
               vx, vu, wc, gs, located, x, z, y, ua, ub, np.empty((NT.shape[0], INPUT_BLOCK)),
               np.empty(vx.shape[0]), np.empty(vx.shape[0]))


@njit(cache=True, nogil=True, fastmath=False, **LOOP_OPTIONS)
def relay_loop(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, params, bound,
               Y, V, T, TD, STUCK_OUT, X, UO, store, every, lo, hi, stats, info,
               vx, vu, wc, gs, located, x, z, y, ua, ub, ib, cc, d):
    """The steps of :func:`run_relay`, given its work arrays (those of
    :func:`toolkit.simulation.kernel.loop_start`, the inputs' block ``ib`` and the
    series' scratch ``cc``, ``d``); compiled without numba's reference counts, as
    :func:`events_loop` is."""
    n = MT.shape[0]
    m = NT.shape[0]
    p = dyf.shape[0]
    kind = int(params[0])
    b = params[1]
    cw = params[2]
    g = params[3]
    start = -INPUT_BLOCK
    run = 0
    cs = 0
    due = 0
    v = params[4]
    br = params[5]
    for i in range(N):
        start = block_inputs(kinds, par, U, G, dt, i + 1, N, ib, start, ub)
        stacked_product(MT, NT, x, ua, z)
        v0 = free_velocity(z, n, dv, ub)
        T1 = -b * br
        vs = v0 + g * T1
        T2 = T1
        th = 1.0
        nb = relay_level(kind, br, vs, cw)
        if nb != br:
            if located:
                L = relay_threshold(kind, br, vs, cw)
                velocity_series(vx, vu, gs, x, ua, ub, dv, T1, cc)
                cc[0] -= L
                series_derivative(cc, d)
                fa = v - L
                fb = vs - L
                if fa != 0.0 and fb != 0.0 and (fa > 0.0) != (fb > 0.0):
                    th = series_root(cc, d, fa, fb)
                    if not (th > 0.0 and th < 1.0 - EDGE):
                        th = 1.0
                    elif kind == RELAY_DEAD_ZONE and br != 0.0:
                        nb = 0.0  # out of +-1 into the dead zone first
            T2 = -b * nb
            if th < 1.0:
                vs = vs + cheb(gs, 1.0 - 2.0 * th) * (T2 - T1)
            br = nb
        keep = store > 0 and i == due
        inwin = i >= lo and i < hi
        if keep or inwin:
            step_outputs(z, n, dyf, iv, v, T1, y)
            if keep:
                cs = store_sample(cs, store, y, v, T1 if th >= 1.0 else T2, v0 / g, False,
                                  ua, x, Y, V, T, TD, STUCK_OUT, X, UO)
                due += every
            if inwin:
                run = window_update(stats, info, y, p, T1 if th >= 1.0 else T2, v0 / g,
                                    False, run)
        if th < 1.0:
            bad = split_state(z, bdf, wc, th, T1, T2, x, bound)
        else:
            bad = advance(z, bdf, T1, x, bound)  # the switch, if any, at t_{i+1}
        if bad >= 0:
            info[0] = 1
            info[1] = i
            info[2] = bad
            return
        v = vs
        for j in range(m):
            ua[j] = ub[j]
    info[5] = 0
