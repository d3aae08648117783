"""The largest Floquet multiplier of a Karnopp stick-slip orbit in 30-digit arithmetic
(mpmath): an independent reference for the exact method's multipliers.

It shares nothing with :mod:`toolkit.analysis` but the orbit's phase sequence and a
starting state (read from a computed orbit's samples). For the plant's float matrices
taken as exact, it propagates each phase by the exponential of the augmented affine flow
(slip: ``x' = A x + B_e u_e - Tc s B_f``; stick: ``x' = P (A x + B_e u_e)`` with ``P = I -
B_f C_v / (C_v B_f)``), locates each event by Newton's method on the event function
(slip: ``C_v x = 0``; stick: the applied torque ``C_v (A x + B_e u_e) / (C_v B_f)``
reaching ``+-Ts``), composes the transition and saltation matrices into the Jacobian of
the map from the period's first zero-velocity event to its last, polishes the fixed
point of that map by Newton's method, and returns the moduli of the Jacobian's
eigenvalues at it.
"""

from __future__ import annotations

import mpmath
import numpy as np


def phases_of(orbit):
    """``(kind, sign, start, end)`` of the phases of a computed orbit, from its samples:
    kind ``"stick"`` or ``"slip"``, the slip's sign, start and end times (s)."""
    t, st, v = orbit.t, orbit.stuck, orbit.outputs["velocity"]
    out, i, n = [], 0, t.size
    while i < n - 1:
        j = i
        if st[i]:
            while j < n - 1 and st[j + 1]:
                j += 1
            out.append(("stick", 0, t[i], t[min(j + 1, n - 1)]))
        else:
            k = i + 1
            while k < n - 1 and v[k] == 0.0:
                k += 1
            s = 1 if v[k] > 0 else -1
            while j < n - 1 and not st[j + 1] and (v[j + 1] * s > 0 or j + 1 == n - 1):
                j += 1
            out.append(("slip", s, t[i], t[min(j + 1, n - 1)]))
        i = j + 1
    return [p for p in out if p[3] > p[2]]  # an event's samples repeat its instant


def multipliers(plant, law, inputs, orbit, *, dps=30, newton=1):
    """Moduli of the return map's multipliers (descending), the period (s) and the
    relative residuals of the fixed point before and after each Newton step.

    Each phase's exponential is formed once, at the computed orbit's duration; its event
    time is then located by Newton's method on the Taylor series of the solution about
    that time (the shift is about 1e-10 s, so that a few vector terms reach the working
    precision), and the transition matrix at the event is that exponential times the
    exponential of the shift (a small argument: few squarings). 30 digits leave the
    multipliers good to far below the 1e-9 the tests ask (the fixed point's residual
    reaches about 1e-21 after one Newton step from the orbit's 1e-11, and the largest
    multiplier moves about 12 times its residual).

    Parameters
    ----------
    plant : control.StateSpace
        The plant (inputs ``friction`` and the names of ``inputs``, output ``velocity``).
    law : Karnopp
        Its friction.
    inputs : dict
        Constant exogenous inputs.
    orbit : Orbit
        A computed orbit of the loop (its phases and its first state are used).
    dps : int
        Decimal digits.
    newton : int
        Newton steps on the fixed point.
    """
    A, B, C = (np.asarray(M, dtype=float) for M in (plant.A, plant.B, plant.C))
    names = list(plant.input_labels)
    ue = np.zeros(B.shape[1])
    for k, val in inputs.items():
        ue[names.index(k)] = val
    i_f, i_v = names.index("friction"), list(plant.output_labels).index("velocity")
    phases = phases_of(orbit)
    with mpmath.workdps(dps):
        n = A.shape[0]
        Am = mpmath.matrix(A.tolist())
        bf = mpmath.matrix(B[:, i_f].tolist())
        be = mpmath.matrix((B @ ue).tolist())
        cv = mpmath.matrix([C[i_v].tolist()])
        cvbf = (cv * bf)[0]
        Pm = mpmath.eye(n) - bf * cv / cvbf
        Tc, Ts = mpmath.mpf(law.Tc), mpmath.mpf(law.Ts)
        tiny = mpmath.mpf(10) ** (-dps)

        def augmented(kind, s):  # [[A_k, b_k], [0, 0]] of the phase's affine flow
            Ak = Pm * Am if kind == "stick" else Am
            bk = Pm * be if kind == "stick" else be - Tc * s * bf
            M = mpmath.zeros(n + 1)
            for r in range(n):
                for c in range(n):
                    M[r, c] = Ak[r, c]
                M[r, n] = bk[r]
            return M

        flows = {key: augmented(*key) for key in {(k, s) for k, s, _, _ in phases}}

        def shifted(M, y, d):
            """exp(M d) y and M exp(M d) y by the Taylor series in d (a small shift)."""
            term, out, dout = y, y, M * y
            k = 0
            while True:
                k += 1
                term = (M * term) * (d / k)
                out = out + term
                dout = dout + M * term
                if mpmath.norm(term) <= tiny * mpmath.norm(out):
                    return out, dout

        def event(M, xa, tau, nrm):
            """(tau, E(tau)): the first zero of nrm . exp(M t) xa near the guess tau
            (nrm over the augmented state)."""
            E = mpmath.expm(M * tau)
            y = E * xa
            d = mpmath.mpf(0)
            for _ in range(30):
                yd, fd = shifted(M, y, d)
                step = (nrm.T * yd)[0] / (nrm.T * fd)[0]
                d -= step
                if abs(step) < mpmath.mpf(10) ** (5 - dps) * abs(tau):
                    break
            return tau + d, E * mpmath.expm(M * d)

        def period_map(x):
            J, taus = mpmath.eye(n), []
            for q, (kind, s, t0, t1) in enumerate(phases):
                nxt = phases[(q + 1) % len(phases)]
                if kind == "stick":  # the applied torque nrm . x + g_off reaches +-Ts
                    nrm, g_off, off = (cv * Am / cvbf).T, (cv * be)[0] / cvbf, nxt[1] * Ts
                else:  # the velocity reaches zero
                    nrm, g_off, off = cv.T, 0, 0
                M = flows[kind, s]
                xa = mpmath.matrix(list(x) + [1])
                nrm_a = mpmath.matrix(list(nrm) + [g_off - off])
                tau, E = event(M, xa, mpmath.mpf(t1 - t0), nrm_a)
                ya = E * xa
                y, Phi = ya[:n, 0], E[:n, :n]
                taus.append(tau)
                fm = (M * ya)[:n, 0]
                den = (nrm.T * fm)[0]
                if q == len(phases) - 1:  # the map ends on the section
                    S = mpmath.eye(n) - fm * nrm.T / den
                else:
                    fp = (flows[nxt[0], nxt[1]] * ya)[:n, 0]
                    S = mpmath.eye(n) + (fp - fm) * nrm.T / den
                J = S * Phi * J
                x = y
            return x, J, taus

        x = mpmath.matrix(np.asarray(orbit.states[0], dtype=float).tolist())
        residuals = []
        for step in range(newton + 1):
            xe, J, taus = period_map(x)
            residuals.append(float(mpmath.norm(xe - x) / mpmath.norm(x)))
            if step < newton:
                x = x + mpmath.lu_solve(mpmath.eye(n) - J, xe - x)
        mods = sorted((abs(e) for e in mpmath.eig(J, left=False, right=False)), reverse=True)
        return [float(m) for m in mods], float(sum(taus)), residuals
