"""Compiled kernels of :mod:`toolkit.linear.rankone`: the roots of the secular equation of
a diagonal matrix plus a rank-one update and the closed loop's modal factors (see
there). Imported on first use.

The poles of a real matrix come in conjugate pairs, and so do the roots anchored at
them: each kernel computes the root (and factors) of one pole of a pair and takes the
conjugate for its partner (``partner[j]``, -1 for a real pole or a pole computed on its
own), halving the work.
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
    for it in range(maxiter):
        left = 0
        for j in range(n):
            if not active[j]:
                continue
            dj = delta[j]
            F = 1.0 + 0j
            Fp = 0j
            s1 = 0j
            ab = 0j
            for i in range(n):
                if i == j:
                    continue
                base = lam[j] - lam[i]
                inv = _inv(base + dj)
                t = k * r[i] * inv
                F -= t
                Fp += t * inv
                s1 += inv
                ab += _inv(base + dj - delta[i])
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
            if partner[j] >= 0:
                delta[partner[j]] = np.conj(delta[j])
            if abs(corr) <= tol * abs(delta[j]) or abs(corr) <= 1e-300:
                active[j] = False
            else:
                left += 1
        if left == 0:
            return delta, True
        if it + 1 == PAIRED_PASSES:
            _split_pairs(delta, active, r, S, k, partner, follower)
    return delta, False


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
    ``lam_j + delta_j``, in one pass over ``1 / (mu_j - lam_i)`` (no n x n array):
    ``v_j = (mu_j - lam)^{-1} p``, ``w_j = q^T (mu_j - lam)^{-1}``, ``CVt = (C V)^T``
    and ``Wx = V^{-1} x`` (C and x real: a conjugate root has conjugate factors)."""
    n = lam.size
    no = CVt.shape[1]
    cv = np.zeros((no, n), dtype=np.complex128)
    wx = np.empty(n, dtype=np.complex128)
    for j in range(n):
        if follower[j]:
            continue
        s_wx = 0j
        s_nrm = 0j
        for i in range(n):
            e = _inv((lam[j] - lam[i]) + delta[j])
            ep = e * p[i]
            for o in range(no):
                cv[o, j] += ep * CVt[i, o]
            eq = e * q[i]
            s_wx += eq * Wx[i]
            s_nrm += eq * ep
        wx[j] = s_wx / s_nrm
    for j in range(n):
        if follower[j]:
            m = partner[j]
            wx[j] = np.conj(wx[m])
            for o in range(no):
                cv[o, j] = np.conj(cv[o, m])
    return cv, wx
