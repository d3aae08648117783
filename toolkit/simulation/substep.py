"""The plant's motion inside one step, as Chebyshev series in the fraction of the step.

The reference simulator locates each stick, slip and relay switch inside its step
(:mod:`toolkit.simulation.kernel_events`). It needs, for any fraction ``theta`` of the
step (``tau = theta dt``, ``0 <= theta <= 1``), three functions of the exact
zero-order-hold propagation (paper eq. 4 over a partial step)::

    Cv e^{A tau}                      (n,)   velocity from the state at t_i
    Cv Gamma(tau) Be                  (m,)   velocity from the held exogenous inputs
    w(tau) = Gamma(tau) bf            (n,)   state from a unit friction held over tau
    g(tau) = Cv w(tau)                       velocity from it (g(dt) = Cv Bdf = g)

with ``Gamma(tau) = int_0^tau e^{A s} ds`` (``[e^{A tau} Gamma(tau) B; 0 I] = expm([A B;
0 0] tau)``). They are entire functions of ``theta``; each is represented by its
Chebyshev interpolant of degree K on ``x = 2 theta - 1``, fitted once per plant and step
from the matrix exponential at the K + 1 Chebyshev points and checked at K points
between them against the exponential itself: K is the smallest degree (from 6 up to
:data:`MAX_DEGREE`) whose error, beyond 16 times the exponential's own rounding (about
``eps ||E||`` in every entry of the block exponential), is below :data:`FIT_TOLERANCE`
of the size of the terms each value is computed from. With the step the simulator
allows (at least four steps per period of the fastest mode, ``|lambda| dt <= pi / 2``)
K is small: 8 on the GBT-like model at 1 ms, 6 on it at 0.1 ms. A plant whose fit does
not converge (a step far beyond its fastest mode, run with ``check_step=False``)
has no series, and its runs step the friction at the step boundaries (the law of
:mod:`toolkit.simulation.kernel`).

With these, the velocity inside a step under friction T held from t_i is a Chebyshev
series whose coefficients cost (K + 1) (n + m) multiply-adds, and a switch of the
friction from T1 to T2 at ``tau`` gives the state at t_{i+1} exactly as
``Ad x_i + Bde u_i + Bdf T1 + w(dt - tau) (T2 - T1)``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg

from toolkit.core.signature import keywords

__all__ = ["SubstepSeries", "substep_series", "FIT_TOLERANCE", "MAX_DEGREE",
           "chebyshev_values", "derivative_coefficients"]

#: error of the fitted series, relative to the size of the terms of each value
FIT_TOLERANCE = 1e-11
#: the highest degree tried
MAX_DEGREE = 40


class SubstepSeries(NamedTuple):
    """Chebyshev coefficients (rows: degree 0 .. K) of the functions of the module
    docstring, on ``x = 2 theta - 1``.

    Parameters
    ----------
    vx, vu, w, g, gd, dvx, dvu, dg, degree, error
        The attributes of the same names.

    Attributes
    ----------
    vx : ndarray
        (K + 1, n): ``Cv e^{A tau}``.
    vu : ndarray
        (K + 1, m): ``Cv Gamma(tau) Be``.
    w : ndarray
        (K + 1, n): ``Gamma(tau) bf``.
    g : ndarray
        (K + 1,): ``Cv Gamma(tau) bf``.
    gd : ndarray
        (K + 1,): the derivative of ``g`` in ``theta``.
    dvx, dvu : ndarray
        (n,), (m,): the derivatives in ``theta`` of ``vx`` and ``vu`` at ``theta = 1``
        (the velocity's rate at the end of a step, one dot product).
    dg : float
        The derivative of ``g`` at ``theta = 1``.
    degree : int
        K.
    error : float
        The largest error of the fit at the check points beyond 16 times the
        exponential's own rounding, relative to the size of the terms each value is
        computed from.
    """

    vx: np.ndarray
    vu: np.ndarray
    w: np.ndarray
    g: np.ndarray
    gd: np.ndarray
    dvx: np.ndarray
    dvu: np.ndarray
    dg: float
    degree: int
    error: float


@keywords
def chebyshev_values(coef: np.ndarray, x) -> np.ndarray:
    """Values of the Chebyshev series with coefficients ``coef`` (rows: degree) at ``x``.

    Parameters
    ----------
    coef : ndarray
        (K + 1, ...) coefficients.
    x : float or ndarray
        Points in [-1, 1].

    Returns
    -------
    ndarray
        Shape ``x.shape + coef.shape[1:]``.
    """
    x = np.asarray(x, dtype=float)
    T = np.polynomial.chebyshev.chebvander(x, coef.shape[0] - 1)
    return np.tensordot(T, coef, axes=(-1, 0))


@keywords
def derivative_coefficients(coef: np.ndarray) -> np.ndarray:
    """Coefficients of the derivative in ``theta = (x + 1) / 2`` (twice that in ``x``).

    Parameters
    ----------
    coef : ndarray
        (K + 1, ...) coefficients.

    Returns
    -------
    ndarray
        (K + 1, ...), the last row zero.
    """
    d = np.zeros_like(coef)
    d[:-1] = 2.0 * np.polynomial.chebyshev.chebder(coef, axis=0)
    return d


def _samples(A, B, Cv, jf, exo, dt, thetas):
    n, m = A.shape[0], B.shape[1]
    # each input column scaled to the size of A, so that the exponential of the block
    # matrix keeps the digits of a small column beside a large one (a drive torque in
    # N m beside a rate in rad/s: 1e-5 of the largest column lost without it)
    size = max(float(np.abs(A).sum(axis=0).max(initial=0.0)), 1.0 / dt)
    cols = np.abs(B).sum(axis=0)
    scale = np.where(cols > 0.0, size / np.where(cols > 0.0, cols, 1.0), 1.0)
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B * scale
    rows, mags = [], []
    ac = np.abs(Cv)
    cv1 = float(ac.sum())
    for th in thetas:
        E = scipy.linalg.expm(M * (th * dt))
        ea, gb = E[:n, :n], E[:n, n:] / scale
        w = gb[:, jf]
        rows.append(np.concatenate([Cv @ ea, Cv @ gb[:, exo], w, [Cv @ w]]))
        # the size of each value's terms, and the exponential's own rounding (normwise:
        # about eps ||E|| in every entry of the scaled block), as a floor
        e_norm = float(np.abs(E).max()) * np.finfo(float).eps * (n + m)
        mags.append(np.concatenate([
            ac @ np.abs(ea), ac @ np.abs(gb[:, exo]),
            np.full(n, float(np.abs(w).max(initial=0.0))), [float(ac @ np.abs(w))],
            np.full(n, e_norm * cv1), e_norm * cv1 / scale[exo],
            np.full(n, e_norm / scale[jf]), [e_norm * cv1 / scale[jf]]]))
    return np.array(rows), np.array(mags)


@keywords
def substep_series(A, B, Cv, *, jf: int, exo, dt: float) -> SubstepSeries | None:
    """Fit the series of the module docstring for one plant and step.

    Parameters
    ----------
    A, B : ndarray
        The continuous plant's matrices (n, n), (n, inputs).
    Cv : ndarray
        The velocity row of C (n,).
    jf : int
        Column of the friction in B.
    exo : sequence of int
        Columns of the exogenous inputs, in the simulator's order.
    dt : float
        Step, s.

    Returns
    -------
    SubstepSeries or None
        None when no degree up to :data:`MAX_DEGREE` meets :data:`FIT_TOLERANCE` (or
        the exponential is not finite).
    """
    n = A.shape[0]
    exo = list(exo)
    m = len(exo)
    K = 6
    with np.errstate(all="ignore"):
        while K <= MAX_DEGREE:
            xk = np.cos(np.pi * np.arange(K + 1) / K)  # Chebyshev points, 1 .. -1
            vals, mags = _samples(A, B, Cv, jf, exo, dt, (xk + 1.0) / 2.0)
            if not np.all(np.isfinite(vals)):
                return None
            coef = np.polynomial.chebyshev.chebfit(xk, vals, K)
            xm = np.cos(np.pi * (np.arange(K) + 0.5) / K)
            check, cmags = _samples(A, B, Cv, jf, exo, dt, (xm + 1.0) / 2.0)
            err = np.abs(chebyshev_values(coef, xm) - check)
            # each value against the size of its terms (a value that is zero but for
            # rounding, an input without a path to the velocity, is measured against
            # the terms it is rounded from, or against the exponential's rounding)
            q = vals.shape[1]
            terms = np.maximum(np.abs(vals).max(axis=0),
                               np.maximum(mags[:, :q].max(axis=0), cmags[:, :q].max(axis=0)))
            floor = np.maximum(mags[:, q:].max(axis=0), cmags[:, q:].max(axis=0))
            over = np.maximum(err.max(axis=0) - 16.0 * floor, 0.0)
            live = terms > 0.0
            worst = float((over[live] / terms[live]).max(initial=0.0))
            if worst <= FIT_TOLERANCE:
                break
            K += 2
        else:
            return None
    vx = np.ascontiguousarray(coef[:, :n])
    vu = np.ascontiguousarray(coef[:, n:n + m])
    w = np.ascontiguousarray(coef[:, n + m:2 * n + m])
    g = np.ascontiguousarray(coef[:, 2 * n + m])
    k2 = 2.0 * np.arange(K + 1) ** 2  # T_k'(1) = k^2, d/dtheta = 2 d/dx
    return SubstepSeries(vx=vx, vu=vu, w=w, g=g, gd=derivative_coefficients(g),
                         dvx=np.ascontiguousarray(k2 @ vx), dvu=np.ascontiguousarray(k2 @ vu),
                         dg=float(k2 @ g), degree=K, error=worst)
