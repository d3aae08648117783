"""Compiled kernels of :mod:`toolkit.linear.rankone`: the roots of the secular equation of
a diagonal matrix plus a rank-one update and the closed loop's modal factors (see
there). Imported on first use.

The poles of a real matrix come in conjugate pairs, and so do the roots anchored at
them: each kernel computes the root (and factors) of one pole of a pair and takes the
conjugate for its partner (``partner[j]``, -1 for a real pole or a pole computed on its
own), halving the work. The sums over the poles that every root needs run over the real
and imaginary parts apart, with unsigned indices and the numpy error model (no
negative-index or zero-division tests in the loop) and in any order of summation, so
that the compiler puts them on vector registers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# installs the toolkit's cache locator before the @njit below (the cache folder)
import toolkit.core.numba_cache  # noqa: F401

__all__ = ["start_sums", "secular_offsets", "modal_factors"]


@njit(cache=True, fastmath=False, inline="always")
def _inv(z):  # pragma: no cover - compiled
    """1 / z with one real division (the arguments here are far from overflow)."""
    zr, zi = z.real, z.imag
    s = 1.0 / (zr * zr + zi * zi)
    return complex(zr * s, -zi * s)


@njit(cache=True, fastmath=False, nogil=True)
def start_sums(lam, r, follower):  # pragma: no cover - compiled
    """``S_j = sum_{i != j} r_i / (lam_j - lam_i)``, the same for every gain: the
    first-order start of the secular roots is ``k r_j / (1 - k S_j)``."""
    n = lam.size
    S = np.zeros(n, dtype=np.complex128)
    for j in range(n):
        if follower[j]:
            continue
        acc = 0j
        for i in range(n):
            if i != j:
                acc += r[i] * _inv(lam[j] - lam[i])
        S[j] = acc
    return S


@njit(cache=True, fastmath=False, nogil=True)
def secular_offsets(lam, r, S, k, partner, follower, tol, maxiter):  # pragma: no cover
    """Offsets ``delta_j`` of the roots ``lam_j + delta_j`` of
    ``1 - k sum_i r_i / (s - lam_i) = 0`` (Aberth-Ehrlich, in place, each root anchored
    at its own pole so that a root close to its pole keeps its relative precision), and
    whether every root converged. ``follower[j]`` marks the second pole of a conjugate
    pair, whose root is the conjugate of its partner's; ``S`` is :func:`start_sums`.

    A pair whose roots are still moving after ``PAIRED_PASSES`` passes is split: the two
    roots of a conjugate pair of poles may be two real ones (a pair of slow poles
    pulled onto the real axis by a large gain), which a conjugate iterate cannot reach.
    Its two roots then start again from their first-order starts and are iterated on
    their own, as every root is without pairs: the in-place (Gauss-Seidel) updates make
    the second one's iterate differ from the first's conjugate."""
    n = lam.size
    delta = np.empty(n, dtype=np.complex128)
    active = np.ones(n, dtype=np.bool_)
    partner = partner.copy()  # the pairs split below are this gain's own
    follower = follower.copy()
    # first-order start: delta_j = k r_j / F_j(lam_j), F_j = 1 - k S_j the secular
    # function without the j-th pole (O(n) per gain: S from start_sums, once)
    for j in range(n):
        if follower[j]:
            continue
        F = 1.0 - k * S[j]
        delta[j] = k * r[j] / F if F != 0 else k * r[j]
        if r[j] == 0:
            active[j] = False  # the pole itself stays a root
    for j in range(n):
        if follower[j]:
            delta[j] = np.conj(delta[partner[j]])
            active[j] = False
    # the parts apart (vector registers): the poles, residues and offsets
    lr, li = lam.real.copy(), lam.imag.copy()
    rr, ri = r.real.copy(), r.imag.copy()
    dr, di = delta.real.copy(), delta.imag.copy()
    for it in range(maxiter):
        left = 0
        for j in range(n):
            if not active[j]:
                continue
            dj = delta[j]
            # sums over the other poles, i < j and i > j
            a = _secular_sums(lr, li, rr, ri, dr, di, lr[j], li[j], dj.real, dj.imag, 0, j)
            b = _secular_sums(lr, li, rr, ri, dr, di, lr[j], li[j], dj.real, dj.imag,
                              j + 1, n)
            F = 1.0 - k * complex(a[0] + b[0], a[1] + b[1])
            Fp = k * complex(a[2] + b[2], a[3] + b[3])
            s1 = complex(a[4] + b[4], a[5] + b[5])
            ab = complex(a[6] + b[6], a[7] + b[7])
            # P'/P of the characteristic polynomial P = prod(s - lam) f, with the j-th
            # pole's terms combined: 1/d + f'/f = (F + d F') / (d F - k r_j)
            den = dj * F - k * r[j]
            if den == 0:
                active[j] = False
                continue
            g = s1 + (F + dj * Fp) / den
            N = 1.0 / g
            corr = N / (1.0 - N * ab)
            delta[j] = dj - corr
            dr[j], di[j] = delta[j].real, delta[j].imag
            if partner[j] >= 0:
                m = partner[j]
                delta[m] = np.conj(delta[j])
                dr[m], di[m] = delta[m].real, delta[m].imag
            if abs(corr) <= tol * abs(delta[j]) or abs(corr) <= 1e-300:
                active[j] = False
            else:
                left += 1
        if left == 0:
            return delta, True
        if it + 1 == PAIRED_PASSES:
            _split_pairs(delta, active, r, S, k, partner, follower)
            dr[:], di[:] = delta.real, delta.imag
    return delta, False


@njit(cache=True, fastmath={"reassoc", "nsz"}, error_model="numpy")
def _secular_sums(lr, li, rr, ri, dr, di, ljr, lji, djr, dji, lo, hi):  # pragma: no cover
    """Over the poles ``lo <= i < hi``, with ``x_i = (lam_j - lam_i) + d_j``: the real and
    imaginary parts of ``sum r_i / x_i``, ``sum r_i / x_i^2``, ``sum 1 / x_i`` and
    ``sum 1 / (x_i - d_i)`` (the secular function's terms, its derivative's, and
    Aberth's), summed in any order (the loop runs on vector registers; unsigned
    indices: no negative-index test)."""
    tr = ti = pr = pi = sr = si = ar = ai = 0.0
    for i in range(np.uint64(lo), np.uint64(hi)):
        xr = (ljr - lr[i]) + djr
        xi = (lji - li[i]) + dji
        s = 1.0 / (xr * xr + xi * xi)
        vr, vi = xr * s, -xi * s  # 1 / x_i
        ur = rr[i] * vr - ri[i] * vi  # r_i / x_i
        ui = rr[i] * vi + ri[i] * vr
        tr += ur
        ti += ui
        pr += ur * vr - ui * vi
        pi += ur * vi + ui * vr
        sr += vr
        si += vi
        yr = xr - dr[i]
        yi = xi - di[i]
        q = 1.0 / (yr * yr + yi * yi)
        ar += yr * q
        ai -= yi * q
    return tr, ti, pr, pi, sr, si, ar, ai


#: passes of :func:`secular_offsets` after which a conjugate pair still moving is split
PAIRED_PASSES = 4


@njit(cache=True, fastmath=False, inline="always")
def _split_pairs(delta, active, r, S, k, partner, follower):  # pragma: no cover
    """Split every conjugate pair whose leading root is still active, in place: both
    roots restart from their first-order starts (the follower's sum the conjugate of
    its partner's) and are iterated on their own from then on."""
    for j in range(delta.size):
        m = partner[j]
        if m < 0 or follower[j] or not active[j]:
            continue
        partner[j] = -1
        partner[m] = -1
        follower[m] = False
        F = 1.0 - k * S[j]
        delta[j] = k * r[j] / F if F != 0 else k * r[j]
        delta[m] = np.conj(delta[j])
        active[m] = r[m] != 0


@njit(cache=True, fastmath=False, nogil=True)
def modal_factors(lam, delta, p, q, CVt, Wx, partner, follower):  # pragma: no cover
    """``(C v_j, w_j x / (w_j v_j))`` of ``diag(lam) + k p q^T`` at its roots
    ``lam_j + delta_j``, in one pass over ``e_i = 1 / (mu_j - lam_i)`` (no n x n
    array): ``v_j = (mu_j - lam)^{-1} p``, ``w_j = q^T (mu_j - lam)^{-1}``, ``CVt = (C
    V)^T`` and ``Wx = V^{-1} x`` (C and x real: a conjugate root has conjugate factors).
    The products that do not depend on the root (``p_i (C V)_i``, ``q_i (V^{-1} x)_i``,
    ``q_i p_i``) are formed once; each root's sums run on vector registers."""
    n = lam.size
    no = CVt.shape[1]
    cv = np.zeros((no, n), dtype=np.complex128)
    wx = np.empty(n, dtype=np.complex128)
    lr, li = lam.real.copy(), lam.imag.copy()
    pc = np.empty((no, n), dtype=np.complex128)
    for o in range(no):
        pc[o] = p * CVt[:, o]
    pcr, pci = pc.real.copy(), pc.imag.copy()
    qw, qp = q * Wx, q * p
    qwr, qwi, qpr, qpi = qw.real.copy(), qw.imag.copy(), qp.real.copy(), qp.imag.copy()
    er, ei = np.empty(n), np.empty(n)
    e2r, e2i = np.empty(n), np.empty(n)
    for j in range(n):
        if follower[j]:
            continue
        _reciprocals(er, ei, e2r, e2i, lr, li, lr[j], li[j], delta[j].real, delta[j].imag)
        for o in range(no):
            sr, si = _cdot(er, ei, pcr[o], pci[o])
            cv[o, j] = complex(sr, si)
        sr, si = _cdot(er, ei, qwr, qwi)
        nr, ni = _cdot(e2r, e2i, qpr, qpi)
        wx[j] = complex(sr, si) / complex(nr, ni)
    for j in range(n):
        if follower[j]:
            m = partner[j]
            wx[j] = np.conj(wx[m])
            for o in range(no):
                cv[o, j] = np.conj(cv[o, m])
    return cv, wx


@njit(cache=True, fastmath=False, error_model="numpy")
def _reciprocals(er, ei, e2r, e2i, lr, li, ljr, lji, djr, dji):  # pragma: no cover
    """``e_i = 1 / ((lam_j - lam_i) + d_j)`` and ``e_i^2``, the parts apart."""
    for i in range(np.uint64(er.size)):
        xr = (ljr - lr[i]) + djr
        xi = (lji - li[i]) + dji
        s = 1.0 / (xr * xr + xi * xi)
        vr, vi = xr * s, -xi * s
        er[i], ei[i] = vr, vi
        e2r[i], e2i[i] = vr * vr - vi * vi, 2.0 * vr * vi


@njit(cache=True, fastmath={"reassoc", "nsz"})
def _cdot(ar, ai, br, bi):  # pragma: no cover - compiled
    """``sum a_i b_i`` (complex, the parts apart), summed in any order."""
    sr = 0.0
    si = 0.0
    for i in range(np.uint64(ar.size)):
        sr += ar[i] * br[i] - ai[i] * bi[i]
        si += ar[i] * bi[i] + ai[i] * br[i]
    return sr, si
