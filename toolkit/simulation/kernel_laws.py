"""Compiled step loops for the Stribeck and LuGre laws (numba, cached, fastmath off).

The same discretisation as :mod:`toolkit.simulation.kernel` (one stacked product per step, the
plant exact under a zero-order hold, the friction held over each step); only the law
differs. The parts of a step that do not depend on the law (the work arrays, the
zero-friction velocity, the outputs, a stored sample, the state update) are the helpers
of :mod:`toolkit.simulation.kernel`, inlined into the loop (``inline="always"``: no call per
step). Nothing here validates input: :mod:`toolkit.simulation.simulate_laws` prepares it.

``kind`` selects the law: 1 Stribeck, 2 LuGre. ``params``:

- Stribeck (8): Tc, Ts, vs, delta, sigma2, vc, g = Cv Bdf, v at t_0;
- LuGre (10): sigma0, sigma1, sigma2, Tc, Ts, vs, delta, vc, g, v at t_0;
  ``z0`` the bristle deflection at t_0.

The inputs come from the input program of :mod:`toolkit.simulation.kernel`
(:func:`~toolkit.simulation.kernel.input_value`), and the status codes and counters in ``info``
are those of :mod:`toolkit.simulation.kernel`.
"""

from __future__ import annotations

import math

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

__all__ = ["STRIBECK", "LUGRE", "curve", "stribeck_step",
           "lugre_step", "run_law_case"]

STRIBECK = 1
LUGRE = 2


@njit(cache=True, nogil=True, fastmath=False)
def curve(av, Tc, Ts, vs, delta):
    """Stribeck curve g at speed ``av`` >= 0."""
    r = av / vs
    if delta == 2.0:
        e = r * r
    else:
        e = r ** delta
    if e > 745.0:  # exp underflows to 0 (and is slow there)
        return Tc
    return Tc + (Ts - Tc) * math.exp(-e)


@njit(cache=True, nogil=True, fastmath=False)
def _decay(av, dt, s0, Tc, Ts, vs, delta):
    """Bristle relaxation rate a = sigma0 |v| / g(v) and exp(-a dt)."""
    a = s0 * av / curve(av, Tc, Ts, vs, delta)
    ad = a * dt
    return a, (math.exp(-ad) if ad < 745.0 else 0.0)


@njit(cache=True, nogil=True, fastmath=False)
def stribeck_step(v, v0, g, Tc, Ts, vs, delta, sigma2, vc):
    """One step of the Stribeck law. Returns (T, Td, v_next, mode).

    Sliding: the curve is read at the velocity at t_i, the viscous term implicitly at
    t_{i+1} (stable for any sigma2): ``v' = (v0 - g s g(v)) / (1 + g sigma2)``. A
    motion that would reach or cross zero within the step has entered the band, as in
    :func:`toolkit.simulation.kernel.friction_step`; there the stick test uses Ts, and breakaway
    holds ``-Ts sgn(Td)`` (the curve at zero speed) over the step.
    """
    Td = v0 / g
    if abs(v) > vc:
        s = 1.0 if v > 0.0 else -1.0
        gs = curve(abs(v), Tc, Ts, vs, delta)
        vn = (v0 - g * s * gs) / (1.0 + g * sigma2)
        if vn * s > 0.0:
            return -(s * gs + sigma2 * vn), Td, vn, SLIDING
    if abs(Td) <= Ts:
        return -Td, Td, 0.0, STUCK
    T = -Ts if Td > 0.0 else Ts
    return T, Td, v0 + g * T, BREAKAWAY


@njit(cache=True, nogil=True, fastmath=False)
def _lugre_pass(a, e, z, v0, g, dt, s0, s1, s2):
    """Friction held over a step and end velocity with the bristle rate frozen at a
    (e = exp(-a dt))."""
    ad = a * dt
    if ad > 1e-6:
        phi = (1.0 - e) / a  # int_0^dt exp(-a s) ds
        psi = (dt - phi) / a  # int_0^dt (1 - exp(-a s)) / a ds
    else:  # series, relative error below 1e-18
        e = 1.0 - ad + 0.5 * ad * ad
        phi = dt * (1.0 - 0.5 * ad + ad * ad / 6.0)
        psi = dt * dt * (0.5 - ad / 6.0 + ad * ad / 24.0)
    # F = F0 + K v' with v' the velocity held for the bristle over the step
    F0 = (s0 * phi + s1 * (e - 1.0)) * z / dt
    K = (s0 * psi + s1 * phi) / dt + s2
    vn = (v0 - g * F0) / (1.0 + g * K)
    return -(F0 + K * vn), vn


@njit(cache=True, nogil=True, fastmath=False)
def lugre_step(a, e, z, v0, g, dt, s0, s1, s2, Tc, Ts, vs, delta):
    """One step of the LuGre law. Returns (T, v_next, z_next, a_next, e_next).

    Over the step the bristle equation ``dz/dt = v' - a z`` (``a = sigma0 |v'| / g(v')``) is
    solved exactly for the velocity held at its end value v' (exponential update, stable
    for any a dt), and the friction held over the step is the step's average of
    ``sigma0 z + sigma1 dz/dt + sigma2 v'``, which is linear in v'; v' = v0 + g T then
    gives v' in closed form (the contact spring and dampers are implicit: no step limit).
    ``a`` is first frozen at v_i (``a``, ``e`` from the previous step), then recomputed
    once at the v' this gives; the bristle is finally advanced with ``a`` at the final
    v', so that z_{i+1} is a convex combination of z_i and the steady deflection
    ``g(v') sgn(v') / sigma0`` and ``|z| <= Ts / sigma0`` holds at every step (as in the
    continuous model, [1] of :mod:`toolkit.friction.laws`, property 1). That last ``a`` is the
    next step's first.
    """
    T, vn = _lugre_pass(a, e, z, v0, g, dt, s0, s1, s2)
    a1, e1 = _decay(abs(vn), dt, s0, Tc, Ts, vs, delta)
    T, vn = _lugre_pass(a1, e1, z, v0, g, dt, s0, s1, s2)
    an, en = _decay(abs(vn), dt, s0, Tc, Ts, vs, delta)
    if an * dt > 1e-6:
        zn = en * z + (1.0 - en) * (vn / an)
    else:
        zn = z + vn * dt * (1.0 - 0.5 * an * dt) - an * dt * z
    return T, vn, zn, an, en


@njit(cache=True, nogil=True, fastmath=False)
def run_law_case(MT, NT, bdf, dv, dyf, iv, kinds, par, U, G, dt, N, x0, kind, params, z0,
                 bound, Y, V, T, TD, Z, STUCK_OUT, X, UO, store, sub, every, lo, hi, stats,
                 info):
    """Integrate ``N`` law steps of one case with the Stribeck (kind 1) or LuGre (kind 2)
    law, ``dt`` being the law's (sub-)step.

    Arguments as :func:`toolkit.simulation.kernel.run_case`, plus ``Z`` the bristle deflection at
    the stored samples (zeros for Stribeck) and ``sub``, the law steps per reported
    step: a stored sample is taken every ``every`` law steps (a multiple of ``sub``),
    its friction ``T`` is the mean over the ``sub`` law steps that follow it, and the
    window statistics read only the steps lo, lo + sub, ... below hi (the reported
    samples). ``stats`` rows: the outputs, T, Td.
    """
    n = MT.shape[0]
    R = MT.shape[1]
    m = NT.shape[0]
    p = dyf.shape[0]
    if kind == STRIBECK:
        Tc, Ts, vs, delta, s2, vc, g = (params[0], params[1], params[2], params[3],
                                        params[4], params[5], params[6])
        s0 = 0.0
        s1 = 0.0
        v = params[7]
    else:
        s0, s1, s2, Tc, Ts, vs, delta, vc, g = (params[0], params[1], params[2], params[3],
                                                params[4], params[5], params[6], params[7],
                                                params[8])
        v = params[9]
    zb = z0
    a_b, e_b = _decay(abs(v), dt, s0, Tc, Ts, vs, delta)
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
        if kind == STRIBECK:
            Ti, Tdi, vn, mode = stribeck_step(v, v0, g, Tc, Ts, vs, delta, s2, vc)
            zn = 0.0
            stuck = mode == STUCK
        else:
            Ti, vn, zn, a_b, e_b = lugre_step(a_b, e_b, zb, v0, g, dt, s0, s1, s2, Tc, Ts,
                                              vs, delta)
            stuck = abs(vn) <= vc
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
        v = vn
        zb = zn
        for j in range(m):
            ua[j] = ub[j]
