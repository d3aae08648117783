"""Compiled step loops of the reference simulator (numba, cached to disk, fastmath off).

Nothing here validates its input: :mod:`toolkit.simulate` builds the dense arrays and
calls these functions. Importing this module compiles nothing; the first call does (and
writes the cache next to this file).

Arrays (n states, m exogenous inputs, p plant outputs, N steps). The state update,
the zero-friction velocity prediction and the outputs come from one stacked matrix, so
that each step is a single pass of contiguous axpy operations (which vectorise without
reassociating any sum: every element is summed in the same order, j = 0 .. n-1)::

    z = [Ad; Cv Ad; Cy; 0] x_i + [Bde; Cv Bde; Dye; 0] u_i        (R rows, R = n + 1 + p
                                                                   rounded up to 4)
    x_{i+1} = z[:n] + Bdf T_i
    v0      = z[n] + Dve u_{i+1}
    y_i     = z[n+1 : n+1+p] + Dyf T_i

- ``MT`` (n, R): the transpose of the stacked state/velocity/output matrix;
  ``NT`` (m, R): the same for the exogenous inputs; ``bdf`` (n,): friction column of
  Bd; ``dv`` (m,): velocity feedthrough of the exogenous inputs; ``dyf`` (p,): friction
  feedthrough into the outputs; ``iv``: index of the velocity among the outputs (its
  value is replaced by the law's exact one).
- ``U`` (m, N + 1): exogenous inputs at t_0 .. t_N (the stick prediction at step i needs
  the input at i + 1).
- ``params`` (6,): Tc, Ts, vc, Tb (friction after breakaway from the band), g = Cv Bdf
  (> 0) and the velocity at t_0.

Status codes written to ``info[0]`` (an int64 array of 5): 0 finished; 1 a state left
``[-bound, bound]`` or became NaN, at step ``info[1]`` (the state at t_{info[1] + 1}),
state index ``info[2]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

SLIDING = 0
STUCK = 1
BREAKAWAY = 2


@njit(cache=True, nogil=True, fastmath=False)
def friction_step(v, v0, g, Tc, Ts, vc, Tb):
    """One step of the law (paper eq. 1a, 5-7). Returns (T, Td, v_next, mode).

    ``v`` is the velocity at t_i, ``v0`` the velocity at t_{i+1} with zero friction over
    the step, ``g`` the velocity gained at t_{i+1} per unit friction torque held over
    the step (Cd Bdf, > 0). The applied torque of eq. 7 is ``Td = v0 / g``: the friction
    ``-Td`` makes v(t_{i+1}) = 0.
    """
    Td = v0 / g
    if abs(v) > vc:
        s = 1.0 if v > 0.0 else -1.0
        T = -Tc * s
        vs = v0 + g * T
        if vs * s > 0.0:
            return T, Td, vs, SLIDING
        # The sliding motion reaches zero within the step: it has entered the band.
    if abs(Td) <= Ts:
        return -Td, Td, 0.0, STUCK
    T = -Tb if Td > 0.0 else Tb
    return T, Td, v0 + g * T, BREAKAWAY


@njit(cache=True, nogil=True, fastmath=False)
def window_update(stats, y, p, Ti, Tdi):
    """Running minimum (column 0) and maximum (column 1) of the outputs ``y[:p]``
    (rows 0 .. p-1), the friction ``Ti`` (row p) and the applied torque ``Tdi`` (row
    p + 1) over the statistics window."""
    for k in range(p):
        if y[k] < stats[k, 0]:
            stats[k, 0] = y[k]
        if y[k] > stats[k, 1]:
            stats[k, 1] = y[k]
    if Ti < stats[p, 0]:
        stats[p, 0] = Ti
    if Ti > stats[p, 1]:
        stats[p, 1] = Ti
    if Tdi < stats[p + 1, 0]:
        stats[p + 1, 0] = Tdi
    if Tdi > stats[p + 1, 1]:
        stats[p + 1, 1] = Tdi


@njit(cache=True, nogil=True, fastmath=False)
def stacked_product(MT, NT, x, U, i, z):
    """z = M x + N u_i, column by column in the order j = 0 .. n-1, then the inputs.

    Four columns are fused per pass (each element keeps its running sum in a register
    across them); the additions are the same, in the same order, as one axpy per
    column, so the result is bitwise that of the plain loop.
    """
    n = MT.shape[0]
    R = MT.shape[1]
    m = NT.shape[0]
    n4 = n - n % 4
    for k in range(R):
        z[k] = 0.0
    for j in range(0, n4, 4):
        x0 = x[j]
        x1 = x[j + 1]
        x2 = x[j + 2]
        x3 = x[j + 3]
        for k in range(R):
            acc = z[k] + MT[j, k] * x0
            acc = acc + MT[j + 1, k] * x1
            acc = acc + MT[j + 2, k] * x2
            z[k] = acc + MT[j + 3, k] * x3
    for j in range(n4, n):
        xj = x[j]
        for k in range(R):
            z[k] += MT[j, k] * xj
    for j in range(m):
        uj = U[j, i]
        for k in range(R):
            z[k] += NT[j, k] * uj


@njit(cache=True, nogil=True, fastmath=False)
def run_case(MT, NT, bdf, dv, dyf, iv, U, x0, params, bound,
             Y, V, T, TD, STUCK_OUT, X, store, lo, hi, stats, info):
    """Integrate one case. ``store`` 1 writes Y (p, N), V, T, TD, STUCK_OUT (N); 2 also X.

    ``stats`` (p + 2, 2) receives min and max over steps lo <= i < hi of every output
    (velocity being the exact carried one), of T and of Td; ``info[3]`` counts stuck
    steps in that window and ``info[4]`` is the longest run of consecutive stuck steps
    in it.
    """
    n = MT.shape[0]
    R = MT.shape[1]
    m = NT.shape[0]
    p = dyf.shape[0]
    N = U.shape[1] - 1
    Tc = params[0]
    Ts = params[1]
    vc = params[2]
    Tb = params[3]
    g = params[4]  # Cv Bdf
    x = x0.copy()
    z = np.empty(R)
    y = np.empty(p)
    for q in range(p + 2):
        stats[q, 0] = np.inf
        stats[q, 1] = -np.inf
    nstuck = 0
    run = 0
    longest = 0
    info[0] = 0
    info[1] = -1
    info[2] = -1
    v = params[5]  # velocity at t_0
    for i in range(N):
        stacked_product(MT, NT, x, U, i, z)
        v0 = z[n]
        for j in range(m):
            v0 += dv[j] * U[j, i + 1]
        Ti, Tdi, vn, mode = friction_step(v, v0, g, Tc, Ts, vc, Tb)
        inwin = i >= lo and i < hi
        if store > 0 or inwin:
            for k in range(p):
                y[k] = z[n + 1 + k] + dyf[k] * Ti
            if iv >= 0:
                y[iv] = v
            if store > 0:
                for k in range(p):
                    Y[k, i] = y[k]
                V[i] = v
                T[i] = Ti
                TD[i] = Tdi
                STUCK_OUT[i] = mode == STUCK
                if store > 1:
                    for k in range(n):
                        X[i, k] = x[k]
            if inwin:
                window_update(stats, y, p, Ti, Tdi)
                if mode == STUCK:
                    nstuck += 1
                    run += 1
                    if run > longest:
                        longest = run
                else:
                    run = 0
        # state at t_{i+1}
        bad = False
        for k in range(n):
            xk = z[k] + bdf[k] * Ti
            x[k] = xk
            if not abs(xk) <= bound:
                bad = True
        if bad:
            info[0] = 1
            info[1] = i
            for k in range(n):
                if not abs(x[k]) <= bound:
                    info[2] = k
                    break
            info[3] = nstuck
            info[4] = longest
            return
        v = vn
    info[3] = nstuck
    info[4] = longest


@njit(cache=True, nogil=True, fastmath=False)
def run_linear(MT, NT, U, x0, Y):
    """Linear simulation of the same plant with the friction input held at zero.

    The floor the friction branch is measured against in the benchmark: the same stacked
    product as :func:`run_case` (states, velocity prediction, outputs), no law.
    """
    n = MT.shape[0]
    R = MT.shape[1]
    p = Y.shape[0]
    N = U.shape[1] - 1
    x = x0.copy()
    z = np.empty(R)
    for i in range(N):
        stacked_product(MT, NT, x, U, i, z)
        for k in range(p):
            Y[k, i] = z[n + 1 + k]
        for k in range(n):
            x[k] = z[k]
    return x
