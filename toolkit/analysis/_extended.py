"""The return map's Jacobian at a converged fixed point, again in extended precision:
the exact orbit's multipliers (:meth:`toolkit.analysis.hybrid.HybridLoop.fixed_point_jacobian`).

Why: in double precision the states along a phase carry rounding errors of about
``1e-14`` (a stick) to ``3e-11`` (a slip of a stiff drive chain) of their size, from the
grid's powers of the flow, and an event time is only as good as the event function at
those states. The breakaway torque of a stick, ``C_v (A x + B_e u_e) / (C_v B_f)``, is a
difference of terms about 1000 times larger than itself on the GBT-like model (the stiff
gear's spring torques), and it rises slowly: a relative state error of ``2e-14`` moves
the breakaway time by about ``1.4e-10`` s. The Jacobian formed at those event times and
states is that of a neighbouring path, and its largest eigenvalue was ``1.2e-9``
(relative) from that of the same start in 30-digit arithmetic on that model. And the
double-precision map closes only to its rounding: ``1e-11`` of the state in the model's
modal form (``2e-9`` in a modal form whose modes are not balanced), where the largest
multiplier moves about 12 times the closure.

Here each phase is propagated from its start by one matrix exponential in
``numpy.longdouble`` (64-bit mantissa on x86-64: ``1.1e-19``), its event time polished by
Newton's method on that exact solution, and the next phase started from the end state so
found; the transition and saltation matrices are composed in the same precision; one
Newton step on the fixed point with that map and its Jacobian takes the closure to
``1e-15``, and the Jacobian is formed again there. Measured against a 30-digit reference
(``tests/analysis/test_multiplier_reference.py``), the GBT-like model's largest
multiplier is then good to ``6e-14`` (given realisation) and ``5e-13`` (modal form),
from ``-1.3e-9`` and ``-5.5e-9``.

The orbit's period, samples and figures are left as the double-precision search found
them; only the multipliers come from here. Where ``numpy.longdouble`` is no more precise
than double (some platforms), the double-precision Jacobian serves
(``EXTENDED_AVAILABLE``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import matrix_balance

__all__ = ["EXTENDED_UPTO", "EXTENDED_AVAILABLE", "expm_extended", "extended_jacobian"]

#: loops of at most this many states get the extended-precision Jacobian (an exponential
#: in ``longdouble`` runs outside BLAS: about 1 ms for 17 x 17, growing as n^3)
EXTENDED_UPTO = 32
_LD = np.longdouble
#: whether ``numpy.longdouble`` is more precise than double here (x86-64: 64-bit
#: mantissa); where it is not, the double-precision Jacobian serves
EXTENDED_AVAILABLE = bool(np.finfo(_LD).eps < 1e-18)
#: Taylor coefficients 1/k!, k = 0..16, of the scaled exponential (norm <= 1/2: the
#: remainder is below 2e-20 of it)
_COEF = [_LD(1) / _LD(math.factorial(k)) for k in range(17)]
#: the Taylor series in the shift of the event time serves up to this shift times the
#: 1-norm of the flow's matrix (its truncation then below 1e-21); a larger shift takes a
#: new exponential at the shifted time (three at most, else the double-precision phases
#: are kept)
_MAX_SHIFT = 1e-5
_NEWTON = 4  # Newton steps on each event time (quadratic from a guess good to 1e-10)
#: a Newton step on an event time below this fraction of it ends the polish: above the
#: rounding of the event function in extended precision (about 1e-16 s on a 7 s stick of
#: the GBT-like model, whose breakaway torque is a difference of terms 1000 times larger)
_STEP_TOL = 1e-15


def expm_extended(M, t):
    """``expm(M t)`` in ``numpy.longdouble``.

    The product is balanced by a diagonal similarity in powers of two (exact), scaled
    to 1-norm at most 1/2, summed as ``F = e^X - I`` by a degree-16 Taylor polynomial
    (Paterson-Stockmeyer, six matrix products) and squared back as ``F <- 2 F + F^2``,
    which keeps the small entries that ``I + F`` would round away.

    Parameters
    ----------
    M : ndarray, shape (m, m)
        The matrix (float64 or longdouble).
    t : float or numpy.longdouble
        The time.

    Returns
    -------
    ndarray, shape (m, m), dtype longdouble
        ``e^{M t}``.
    """
    X = np.asarray(M, dtype=_LD) * _LD(t)
    _, (sc, _) = matrix_balance(X.astype(float), permute=False, separate=True)
    sc = sc.astype(_LD)
    X = X * ((1 / sc)[:, None] * sc[None, :])
    nrm = float(np.abs(X).sum(axis=0).max())
    s = max(0, int(math.ceil(math.log2(nrm / 0.5)))) if nrm > 0.5 else 0
    X = X / _LD(2.0) ** s
    m = X.shape[0]
    eye = np.eye(m, dtype=_LD)
    X2 = X @ X
    X3 = X2 @ X
    X4 = X2 @ X2
    c = _COEF

    def block(j):  # c_4j I + c_4j+1 X + c_4j+2 X^2 + c_4j+3 X^3 (no I in F: c_0 = 0)
        B = c[4 * j + 1] * X + c[4 * j + 2] * X2 + c[4 * j + 3] * X3
        return B if j == 0 else B + c[4 * j] * eye

    H = block(3) + c[16] * X4
    for j in (2, 1, 0):
        H = block(j) + X4 @ H
    F = H
    for _ in range(s):
        F = 2 * F + F @ F
    return (F + eye) * (sc[:, None] / sc[None, :])


def _flows(hyb):
    """The phases' augmented matrices and event rows formed in extended precision from
    the loop's matrices (kept on ``hyb``): ``{(kind, sign): (M, rows)}`` and the section
    reset ``(u, v, dv)`` (``x <- x - u (v @ x + dv - level)``). The stick flow's ``P A``
    (``P = I - B_f C_v / (C_v B_f)``) formed in double holds the velocity at zero only to
    the rounding of ``C_v P``, which is not exact in a dense realisation: in the GBT-like
    model's modal form ``C_v P A`` is 4.8e-16 of its scale formed in double, 2.0e-19
    here (the largest multiplier moves by 7e-11 between the two)."""
    kept = hyb.__dict__.get("_extended_flows")
    if kept is not None:
        return kept
    lp = hyb.loop
    n = lp.n
    A, B, C = (np.asarray(X, dtype=_LD) for X in (lp.A, lp.B, lp.C))
    b, c = B[:, lp.i_f], C[lp.i_v]
    g = B @ lp.u_e.astype(_LD)
    dv = lp.D[lp.i_v].astype(_LD) @ lp.u_e.astype(_LD)
    Tc, Ts = _LD(hyb.Tc), _LD(hyb.Ts)

    def aug(As, w):
        M = np.zeros((n + 1, n + 1), dtype=_LD)
        M[:n, :n] = As
        M[:n, n] = w
        return M

    flows = {}
    for s in (1, -1):
        row = np.append(s * c, s * dv - _LD(hyb.band) + _LD(hyb.hysteresis))[None, :]
        flows["slip", s] = (aug(A, g - s * Tc * b), row)
    if hyb.switching:
        reset = (c / (c @ c), c, dv)
    else:
        cb = c @ b
        P = np.eye(n, dtype=_LD) - np.outer(b, c) / cb
        q, q0 = (c @ A) / cb, (c @ g) / cb
        rows = np.array([np.append(-q, Ts - q0), np.append(q, Ts + q0)])
        flows["stick", 0] = (aug(P @ A, P @ g), rows)
        reset = (b / cb, c, dv)
    kept = (flows, reset)
    hyb.__dict__["_extended_flows"] = kept
    return kept


def _event_row(flows, segs, i):
    """The event function's row that ends phase ``i``: a slip's (its velocity level),
    or a stick's breakaway row towards the sign of the slip that follows."""
    sg = segs[i]
    _, rows = flows[sg.kind, sg.sign]
    if sg.kind == "slip":
        return rows[0]
    return rows[0 if segs[i + 1].sign > 0 else 1]


def _polished(M, xa, row, base):
    """``(E, y, tau, base)``: the flow's exponential, end state and event time of one
    phase from the augmented state ``xa`` (longdouble), the event time polished by
    Newton's method on ``row @ y(tau)`` from ``base = (tau0, E0)`` (``E0`` its
    exponential, or None to form it), and the base the series was expanded about (for
    a later polish of the same phase); None when it does not converge."""
    ML = np.asarray(M, dtype=_LD)
    r = np.asarray(row, dtype=_LD)
    bound = _MAX_SHIFT / max(float(np.abs(ML).sum(axis=0).max()), 1e-300)
    tau0, E0 = base
    for _restart in range(3):
        if E0 is None:
            E0 = expm_extended(M, tau0)
        y = E0 @ xa
        m1 = ML @ y
        m2 = ML @ m1
        m3 = ML @ m2
        m4 = ML @ m3
        d, done = _LD(0), False
        for _ in range(_NEWTON):  # y(tau0 + d) by its Taylor series in d (|M d| <= 1e-5)
            G = r @ (y + d * (m1 + d / 2 * (m2 + d / 3 * (m3 + d / 4 * m4))))
            Gp = r @ (m1 + d * (m2 + d / 2 * (m3 + d / 3 * m4)))
            if not (np.isfinite(G) and np.isfinite(Gp)) or Gp == 0:
                return None
            step = G / Gp
            d -= step
            if abs(d) > bound:
                break
            if abs(step) <= _STEP_TOL * abs(tau0):
                done = True
                break
        if done:
            P1 = ML @ E0
            P2 = ML @ P1
            P3 = ML @ P2
            E = E0 + d * (P1 + d / 2 * (P2 + d / 3 * P3))
            y = y + d * (m1 + d / 2 * (m2 + d / 3 * (m3 + d / 4 * m4)))
            return E, y, tau0 + d, (tau0, E0)
        # a guess farther off than the series reaches: a new exponential from there
        tau0, E0 = tau0 + d, None
        if not (np.isfinite(tau0) and tau0 > 0):
            return None
    return None


def _extended_map(hyb, segs, x, bases):
    """One period from ``x`` (longdouble) through the phases of ``segs`` (their kinds
    and signs; ``bases`` the guesses of their durations with their exponentials, as
    :func:`_polished` takes them) in extended precision: ``(J, x_end, bases)``, the
    Jacobian (longdouble, as :meth:`toolkit.analysis.hybrid.HybridLoop.jacobian` forms
    it in double), the end state on the section and the bases for another period near
    this one; None when an event time would not polish."""
    n = hyb.loop.n
    flows, (u_r, v_r, dv) = _flows(hyb)
    J = np.eye(n, dtype=_LD)
    out = []
    for i, sg in enumerate(segs):
        ML = flows[sg.kind, sg.sign][0]
        row = _event_row(flows, segs, i)
        got = _polished(ML, np.append(x, _LD(1)), row, bases[i])
        if got is None:
            return None
        E, y, _tau, base = got
        out.append(base)
        xm = y[:n]
        fm = ML[:n, :n] @ xm + ML[:n, n]
        reset = sg.kind == "slip"
        # onto the section (HybridLoop.to_section)
        x = xm - u_r * (v_r @ xm + dv - _LD(hyb.section_level(sg.sign))) if reset else xm
        # the saltation matrix of the event, applied to Phi J
        grad = row[:n]
        den = grad @ fm
        X = E[:n, :n] @ J
        gX = grad @ X
        if i + 1 < len(segs):
            Mn = flows[segs[i + 1].kind, segs[i + 1].sign][0]
            fp = Mn[:n, :n] @ x + Mn[:n, n]  # the field where the next phase starts
            Rfm = fm - u_r * (v_r @ fm) if reset else fm
            J = X - np.outer(u_r, v_r @ X) if reset else X
            J = J + np.outer((fp - Rfm) / den, gX)
        else:
            J = X - np.outer(fm / den, gX)
            if reset:
                J = J - np.outer(u_r, v_r @ J)
    return (J, x, out) if np.all(np.isfinite(J)) else None


def extended_jacobian(hyb, segs, U, *, polish=1):
    """The return map's Jacobian at its fixed point, in extended precision.

    From the start of ``segs`` (a fixed point of the double-precision map), the period
    is propagated again in extended precision (:func:`_extended_map`), the fixed point
    polished by ``polish`` Newton steps on the section's coordinates ``U`` with that
    map and its Jacobian, and the Jacobian is formed at the polished point. The
    double-precision map closes only to its rounding (``1e-11`` of the state on the
    GBT-like model in its modal form, ``2e-9`` in a modal form without the modes
    balanced), and the largest multiplier moves about 12 times as much as the closure
    (relative); one step takes the closure to ``1e-15``.

    Parameters
    ----------
    hyb : HybridLoop
        The stick-slip flow whose affine phases ``segs`` are.
    segs : list of Segment
        The phases of one period, from a state on the section to the next.
    U : ndarray, shape (n, m)
        Orthonormal coordinates on the section (modulo the invariant directions).
    polish : int
        Newton steps on the fixed point.

    Returns
    -------
    ndarray, shape (n, n), or None
        The Jacobian (double), or None when an event time would not polish (the caller
        keeps its own).
    """
    x0 = np.asarray(segs[0].x0, dtype=_LD)
    bases = [(_LD(sg.duration), None) for sg in segs]
    best = None
    UL = np.asarray(U, dtype=_LD)
    for step in range(polish + 1):
        got = _extended_map(hyb, segs, x0, bases)
        if got is None:
            break
        J, xe, bases = got
        best = J
        if step == polish:
            break
        F = np.asarray(UL.T @ (xe - x0), dtype=float)
        Jr = U.T @ np.asarray(J, dtype=float) @ U
        try:
            dz = np.linalg.solve(Jr - np.eye(Jr.shape[0]), -F)
        except np.linalg.LinAlgError:
            break
        x0 = x0 + UL @ dz.astype(_LD)
    return None if best is None else np.asarray(best, dtype=float)
