"""Compiled step loops of the reference simulator (numba, cached to disk, fastmath off).

Nothing here validates its input: :mod:`toolkit.simulate` builds the dense arrays and
calls these functions. Importing this module compiles nothing; the first call does (and
writes the cache next to this file).

Arrays (n states, m exogenous inputs, p plant outputs, N steps):

- ``AdT`` (n, n): transpose of the discrete state matrix, so that row j is column j of
  Ad and the product Ad x is a sequence of contiguous axpy operations (which vectorise
  without reassociating any sum: every element is summed in the same order j = 0..n-1).
- ``bdf`` (n,): friction input column of Bd; ``BeT`` (m, n): exogenous columns of Bd,
  transposed.
- ``cv`` (n,), ``dv`` (m,): velocity row of C and its exogenous feedthrough.
- ``CyT`` (n, p), ``DyT`` (m, p), ``dyf`` (p,): all outputs, transposed, and the
  friction feedthrough into them.
- ``U`` (N + 1, m): exogenous inputs at t_0 .. t_N (the stick prediction at step i needs
  the input at i + 1).
- ``law`` (4,): Tc, Ts, vc, Tb (friction after breakaway from the band).

Status codes written to ``info[0]``: 0 finished; 1 a state left ``[-bound, bound]`` or
became NaN, at step ``info[1]`` (the state at t_{info[1] + 1}), state index ``info[2]``.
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
def run_case(AdT, bdf, BeT, cv, dv, CyT, DyT, dyf, iv, U, x0, law, bound,
             Y, V, T, TD, STUCK_OUT, X, store, lo, hi, stats, info):
    """Integrate one case. ``store`` 1 writes Y, V, T, TD, STUCK_OUT (length N); 2 also X.

    ``stats`` (p + 2, 2) receives min and max over steps lo <= i < hi of every output
    (velocity being the exact carried one), of T and of Td; ``info[3]`` counts stuck
    steps in that window.
    """
    n = AdT.shape[0]
    m = BeT.shape[0]
    p = CyT.shape[1]
    N = U.shape[0] - 1
    Tc = law[0]
    Ts = law[1]
    vc = law[2]
    Tb = law[3]
    g = 0.0
    for k in range(n):
        g += cv[k] * bdf[k]
    x = x0.copy()
    z = np.empty(n)
    y = np.empty(p)
    for q in range(p + 2):
        stats[q, 0] = np.inf
        stats[q, 1] = -np.inf
    nstuck = 0
    info[0] = 0
    info[1] = -1
    info[2] = -1
    # velocity at t_0
    v = 0.0
    for k in range(n):
        v += cv[k] * x[k]
    for j in range(m):
        v += dv[j] * U[0, j]
    for i in range(N):
        # z = Ad x + Bde u(i)
        for k in range(n):
            z[k] = 0.0
        for j in range(n):
            xj = x[j]
            for k in range(n):
                z[k] += AdT[j, k] * xj
        for j in range(m):
            uj = U[i, j]
            for k in range(n):
                z[k] += BeT[j, k] * uj
        # velocity at t_{i+1} with zero friction
        v0 = 0.0
        for k in range(n):
            v0 += cv[k] * z[k]
        for j in range(m):
            v0 += dv[j] * U[i + 1, j]
        Ti, Tdi, vn, mode = friction_step(v, v0, g, Tc, Ts, vc, Tb)
        # outputs at t_i
        if store > 0 or (i >= lo and i < hi):
            for k in range(p):
                y[k] = dyf[k] * Ti
            for j in range(n):
                xj = x[j]
                for k in range(p):
                    y[k] += CyT[j, k] * xj
            for j in range(m):
                uj = U[i, j]
                for k in range(p):
                    y[k] += DyT[j, k] * uj
            if iv >= 0:
                y[iv] = v
            if store > 0:
                for k in range(p):
                    Y[i, k] = y[k]
                V[i] = v
                T[i] = Ti
                TD[i] = Tdi
                STUCK_OUT[i] = mode == STUCK
                if store > 1:
                    for k in range(n):
                        X[i, k] = x[k]
            if i >= lo and i < hi:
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
                if mode == STUCK:
                    nstuck += 1
        # state at t_{i+1}
        bad = False
        for k in range(n):
            xk = z[k] + bdf[k] * Ti
            z[k] = xk
            if not abs(xk) <= bound:
                bad = True
        if bad:
            info[0] = 1
            info[1] = i
            for k in range(n):
                if not abs(z[k]) <= bound:
                    info[2] = k
                    break
            info[3] = nstuck
            return
        x, z = z, x
        v = vn
    info[3] = nstuck


@njit(cache=True, nogil=True, fastmath=False)
def run_linear(AdT, bdf, BeT, CyT, DyT, U, x0, Y):
    """Linear simulation of the same plant with the friction input held at zero.

    The floor the friction branch is measured against in the benchmark: the same
    arithmetic as :func:`run_case` without the law.
    """
    n = AdT.shape[0]
    m = BeT.shape[0]
    p = CyT.shape[1]
    N = U.shape[0] - 1
    x = x0.copy()
    z = np.empty(n)
    for i in range(N):
        for k in range(p):
            Y[i, k] = 0.0
        for j in range(n):
            xj = x[j]
            for k in range(p):
                Y[i, k] += CyT[j, k] * xj
        for j in range(m):
            uj = U[i, j]
            for k in range(p):
                Y[i, k] += DyT[j, k] * uj
        for k in range(n):
            z[k] = 0.0
        for j in range(n):
            xj = x[j]
            for k in range(n):
                z[k] += AdT[j, k] * xj
        for j in range(m):
            uj = U[i, j]
            for k in range(n):
                z[k] += BeT[j, k] * uj
        x, z = z, x
    return x
