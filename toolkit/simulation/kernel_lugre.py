"""Compiled step loop of the LuGre law, second order, its velocity reversals located
inside the steps (numba, cached, fastmath off).

The loop of :func:`toolkit.simulation.kernel_laws.run_law_case` for the LuGre law (the
same stacked product, arrays, sub-steps and counters) with the law's step made second
order. Over a step the velocity is taken linear from ``v_i`` to the unknown ``v_{i+1}``
(``v(t) = v_i + beta t``), and the bristle equation ``dz/dt = v(t) - a z`` is solved
exactly for that forcing with the relaxation rate ``a = sigma0 |v| / g(v)`` frozen at
the speed at the middle of the interval it is applied over (an exponential integrator:
stable for any ``a dt``, second order in the step). The friction held over the step is
the step's average of ``sigma0 z + sigma1 dz/dt + sigma2 v``; it is linear in ``beta``,
which the plant's one-step response ``v_{i+1} = v0 + g T`` then fixes in closed form
(the contact spring and dampers implicit, as in :mod:`toolkit.simulation.kernel_laws`).
For a mass the plant's response depends on the friction only through its average over
the step, so that holding the average is exact; for any other plant its error is of
third order per step.

*Velocity reversals.* ``a`` has a kink in ``|v|`` at ``v = 0``: a step whose velocity
changes sign is split at the reversal, the instant ``th = v_i / (v_i - v_{i+1})`` at
which the linear velocity is zero, and the bristle is solved over each part with ``a``
frozen at that part's mean speed (``|v_i| / 2`` and ``|v_{i+1}| / 2``). The linear
velocity places the reversal to second order in the step, and the rate's kink then
costs a fourth-order error in ``int |v| dt``.

*Passes.* ``a`` and the reversal depend on ``v_{i+1}``: the step solves ``pass(x) =
x`` for the end velocity ``x`` at which they are read, ``pass`` being the closed-form
solve above, by Newton's method from the linear extrapolation ``2 v_i - v_{i-1}``
(the derivative of ``pass`` in ``x`` in closed form, through ``a``; a split step takes
the secant of its last two passes). The passes end when the error of the last one,
estimated as ``rho h / (1 - rho)`` (``h`` its correction, ``rho`` its derivative), is
below :data:`TOLERANCE` of ``g Ts`` (at most :data:`PASSES`); on the built-in model
under the paper's dither a step takes 3.04 passes on average
(``benchmarks/bench_lugre_events.py``). The bristle is kept
within the continuous model's bound ``|z| <= Ts / sigma0`` ([1] of
:mod:`toolkit.friction.laws`, property 1), which the exponential update with a linear
forcing may exceed by rounding or, at steps far beyond the contact's time scales, by
its own error.

``params`` as for the LuGre law of :mod:`toolkit.simulation.kernel_laws`.
"""

from __future__ import annotations

import math

from numba import njit

# installs the toolkit's cache locator before the @njit below (the cache folder)
import toolkit.core.numba_cache  # noqa: F401
from toolkit.simulation.kernel import (
    advance,
    free_velocity,
    input_step,
    loop_start,
    stacked_product,
    step_outputs,
    store_sample,
    window_update,
)
from toolkit.simulation.kernel_laws import curve
from toolkit.simulation.kernel_stribeck import curve_slope

__all__ = ["PASSES", "TOLERANCE", "phi_functions", "relaxation_rate", "lugre_linear_step",
           "run_lugre_located"]

#: the most passes of a step (module docstring, "Passes")
PASSES = 8
#: passes end when the end velocity's estimated error is below this, relative to the
#: velocity change ``g Ts`` that the largest friction makes over a step
TOLERANCE = 1e-10

#: 1 / (k + 4)! for k = 13 .. 0: the series of P4 of :func:`phi_functions`
_P4_SERIES = tuple(1.0 / math.factorial(k + 4) for k in range(13, -1, -1))


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def phi_functions(y):
    """``(e^{-y}, P1, P2, P3, P4)`` for ``y = a h >= 0``: ``P1 = (1 - e^{-y}) / y`` and
    ``P(k+1) = (1/k! - Pk) / y`` (the integrals of the module's exponential update over
    an interval h are ``h P1``, ``h^2 P2``, ``h^3 P3``; ``dPk/dy = k P(k+1) - Pk``), by
    the series of P4 below y = 0.5 (terms to y^13: relative error below 1e-19) and in
    closed form above (against 40-digit values at y = 1e-3 .. 50: P1 .. P3 within 4e-16
    relative, P4, used for a derivative only, within 2e-15)."""
    if y < 0.5:
        p4 = _P4_SERIES[0]  # Horner, from the highest term
        for k in range(1, 14):
            p4 = _P4_SERIES[k] - y * p4
        p3 = 1.0 / 6.0 - y * p4
        p2 = 0.5 - y * p3
        p1 = 1.0 - y * p2
        return 1.0 - y * p1, p1, p2, p3, p4
    e = math.exp(-y) if y < 745.0 else 0.0
    p1 = (1.0 - e) / y
    p2 = (1.0 - p1) / y
    p3 = (0.5 - p2) / y
    return e, p1, p2, p3, (1.0 / 6.0 - p3) / y


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def relaxation_rate(av, s0, Tc, Ts, vs, delta):
    """The bristle's relaxation rate ``sigma0 |v| / g(|v|)`` at speed ``av`` >= 0."""
    return s0 * av / curve(av, Tc, Ts, vs, delta)


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def _close(z, v, v0, g, dt, s0, s1, s2, zc, zb, ic, ib):
    """The friction's step average ``F = Fc + Fb beta`` (``z_end = zc + zb beta``, ``int
    z dt = ic + ib beta``) and ``beta`` from ``v_{i+1} = v0 - g F``. Returns (T, v_next,
    z_next, beta, fb)."""
    fc = (s0 * ic + s1 * (zc - z)) / dt + s2 * v
    fb = (s0 * ib + s1 * zb) / dt + s2 * 0.5 * dt
    beta = (v0 - g * fc - v) / (dt + g * fb)
    T = -(fc + fb * beta)
    return T, v0 + g * T, zc + zb * beta, beta, fb


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def lugre_linear_step(z, v, v0, g, dt, s0, s1, s2, a):
    """One pass of the step with ``a`` frozen over the whole step (module docstring).
    Returns (T, v_next, z_next, dv_next/da)."""
    e, p1, p2, p3, p4 = phi_functions(a * dt)
    d2 = dt * dt
    d3 = d2 * dt
    ph = dt * p1
    zb = d2 * p2
    zc = e * z + v * ph
    ic = z * ph + v * zb
    ib = d3 * p3
    T, vn, zn, beta, fb = _close(z, v, v0, g, dt, s0, s1, s2, zc, zb, ic, ib)
    # d/da of the above (d/da = dt d/dy)
    dph = d2 * (p2 - p1)
    dzb = d3 * (2.0 * p3 - p2)
    dib = d3 * dt * (3.0 * p4 - p3)
    dfc = (s0 * (z * dph + v * dzb) + s1 * (v * dph - dt * e * z)) / dt
    dfb = (s0 * dib + s1 * dzb) / dt
    return T, vn, zn, -g * dt * (dfc + beta * dfb) / (dt + g * fb)


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def lugre_split_step(z, v, v0, g, dt, s0, s1, s2, th, a1, a2):
    """One pass of a step split at the reversal ``th``: ``a1`` over ``[0, th dt)``,
    ``a2`` after (module docstring). Returns (T, v_next, z_next)."""
    h1 = th * dt
    h2 = dt - h1
    e1, q1, q2, q3, _ = phi_functions(a1 * h1)
    e2, r1, r2, r3, _ = phi_functions(a2 * h2)
    ph1 = h1 * q1
    ps1 = h1 * h1 * q2
    ph2 = h2 * r1
    ps2 = h2 * h2 * r2
    z1c = e1 * z + v * ph1  # the bristle at the reversal: z1c + ps1 beta
    ic = z * ph1 + v * ps1 + z1c * ph2 + v * ps2
    ib = h1 * h1 * h1 * q3 + ps1 * ph2 + h1 * ps2 + h2 * h2 * h2 * r3
    zc = e2 * z1c + v * ph2
    zb = e2 * ps1 + h1 * ph2 + ps2
    T, vn, zn, _, _ = _close(z, v, v0, g, dt, s0, s1, s2, zc, zb, ic, ib)
    return T, vn, zn


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def lugre_pass(z, v, x, v0, g, dt, s0, s1, s2, Tc, Ts, vs, delta):
    """A pass with ``a`` (and the reversal) read at the velocities ``v`` and ``x`` at
    the step's ends. Returns (T, v_next, z_next, rho), ``rho`` the derivative of
    ``v_next`` in ``x`` (NaN for a split step)."""
    if v * x < 0.0:
        a1 = relaxation_rate(0.5 * abs(v), s0, Tc, Ts, vs, delta)
        a2 = relaxation_rate(0.5 * abs(x), s0, Tc, Ts, vs, delta)
        T, vn, zn = lugre_split_step(z, v, v0, g, dt, s0, s1, s2, v / (v - x), a1, a2)
        return T, vn, zn, math.nan
    u = 0.5 * abs(v + x)
    gu, dgu = curve_slope(u, Tc, Ts, vs, delta)
    a = s0 * u / gu
    T, vn, zn, dvda = lugre_linear_step(z, v, v0, g, dt, s0, s1, s2, a)
    dadx = 0.5 * s0 * (gu - u * dgu) / (gu * gu)
    return T, vn, zn, dvda * (dadx if v + x >= 0.0 else -dadx)


@njit(cache=True, nogil=True, fastmath=False, inline="always")
def lugre_located_step(z, v, v0, g, dt, s0, s1, s2, Tc, Ts, vs, delta, x):
    """The passes of the module docstring from the predicted end velocity ``x``.
    Returns (T, v_next, z_next, passes)."""
    tol = TOLERANCE * g * Ts
    T, fx, zn, rho = lugre_pass(z, v, x, v0, g, dt, s0, s1, s2, Tc, Ts, vs, delta)
    npass = 1
    xl = x
    fl = fx
    while npass < PASSES:
        h = fx - x
        if rho == rho:  # the error of fx is about rho (x* - x), x* - x = h / (1 - rho)
            err = abs(rho * h / (1.0 - rho))
        else:  # a split step: the secant of the last two passes, else none
            rho = (fx - fl) / (x - xl) if x != xl else 0.0
            if not abs(1.0 - rho) >= 0.1:
                rho = 0.0
            err = abs(h)
        if err <= tol:
            break
        xl = x
        fl = fx
        x = x + h / (1.0 - rho)  # Newton's step on pass(x) - x
        T, fx, zn, rho = lugre_pass(z, v, x, v0, g, dt, s0, s1, s2, Tc, Ts, vs, delta)
        npass += 1
    zmax = Ts / s0
    if zn > zmax:
        zn = zmax
    elif zn < -zmax:
        zn = -zmax
    return T, fx, zn, npass


@njit(cache=True, nogil=True, fastmath=False)
def run_lugre_located(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, x0, params, z0,
                      bound, Y, V, T, TD, Z, STUCK_OUT, X, UO, store, sub, every, lo, hi,
                      stats, info):
    """Integrate ``N`` law steps of one case with the LuGre law, second order (module
    docstring).

    Arguments as :func:`toolkit.simulation.kernel_laws.run_law_case` without ``kind``
    (``params`` the LuGre row there); ``info[5]`` counts the passes (module docstring)
    over all steps.
    """
    n = MT.shape[0]
    R = MT.shape[1]
    m = NT.shape[0]
    p = dyf.shape[0]
    s0, s1, s2, Tc, Ts, vs, delta, vc, g = (params[0], params[1], params[2], params[3],
                                            params[4], params[5], params[6], params[7],
                                            params[8])
    v = params[9]
    zb = z0
    vp = v  # the velocity at t_{i-1}
    x, z, y, ua, ub = loop_start(kinds, par, U, G, dt, x0, R, p, stats, info)
    run = 0
    c = 0  # next stored sample
    due = 0  # law step of the next stored sample
    tsum = 0.0  # friction summed over the sub-steps of the last stored sample
    tleft = 0  # sub-steps still to add to it
    for i in range(N):
        input_step(kinds, par, U, G, i + 1, dt, ub)
        stacked_product(MT, NT, x, ua, z)
        v0 = free_velocity(z, n, dv, ub)
        Tdi = v0 / g
        Ti, vn, zn, npass = lugre_located_step(zb, v, v0, g, dt, s0, s1, s2, Tc, Ts, vs,
                                               delta, 2.0 * v - vp)
        stuck = abs(vn) <= vc
        info[5] += npass
        keep = store > 0 and i == due
        inwin = i >= lo and i < hi and (i - lo) % sub == 0
        if keep or inwin:
            step_outputs(z, n, dyf, iv, v, Ti, y)
            if keep:
                Z[c] = zb
                # T[c], written here as Ti, becomes the mean over the sub-steps below
                c = store_sample(c, store, y, v, Ti, Tdi, stuck, ua, x, Y, V, T, TD,
                                 STUCK_OUT, X, UO)
                due += every
            if inwin:
                run = window_update(stats, info, y, p, Ti, Tdi, stuck, run)
        if keep:
            tsum = Ti
            tleft = sub - 1
            if tleft == 0:
                T[c - 1] = tsum / sub
        elif tleft > 0:
            tsum += Ti
            tleft -= 1
            if tleft == 0:
                T[c - 1] = tsum / sub
        bad = advance(z, bdf, Ti, x, bound)  # the state at t_{i+1}
        if bad >= 0 or not abs(zn) <= bound:
            info[0] = 1
            info[1] = i
            info[2] = max(bad, 0)  # the bristle alone: state 0
            return
        vp = v
        v = vn
        zb = zn
        for j in range(m):
            ua[j] = ub[j]
