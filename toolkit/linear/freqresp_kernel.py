"""Compiled kernel of :mod:`toolkit.linear.freqresp`: the O(n^2) solve of each frequency on
the Hessenberg form (see there). Imported on first use, so that the paths that need no
Hessenberg scan (small models, single frequencies) do not import numba."""

from __future__ import annotations

import numpy as np
from numba import njit

# installs the toolkit's cache locator before the @njit below (the cache folder)
import toolkit.core.numba_cache  # noqa: F401

__all__ = ["hessenberg_response"]


@njit(cache=True, fastmath=False, nogil=True)
def hessenberg_response(H, Bh, Ch, w):  # pragma: no cover - compiled
    n = H.shape[0]
    m = Bh.shape[1]
    p = Ch.shape[0]
    out = np.empty((w.size, p, m), dtype=np.complex128)
    # one workspace for every frequency (a serial loop: threads bought nothing here, and
    # a matrix per frequency cost its allocation and its cache misses); only the
    # Hessenberg part j >= i - 1 of each row is written and read
    M = np.empty((n, n), dtype=np.complex128)
    X = np.empty((n, m), dtype=np.complex128)
    swap = np.zeros(n, dtype=np.bool_)
    mult = np.zeros(n, dtype=np.complex128)
    for k in range(w.size):
        jw = 1j * w[k]
        for i in range(n):
            for j in range(max(i - 1, 0), n):
                M[i, j] = -H[i, j]
            M[i, i] += jw
        for i in range(n):
            for c in range(m):
                X[i, c] = Bh[i, c]
        # LU of the Hessenberg matrix: the subdiagonal eliminated, pivoting between rows
        # i and i + 1 (swap[i]), multipliers mult[i] kept for the forward substitution
        for i in range(n - 1):
            swap[i] = False
            mult[i] = 0.0
            if abs(M[i + 1, i]) > abs(M[i, i]):
                swap[i] = True
                for j in range(i, n):
                    t = M[i, j]
                    M[i, j] = M[i + 1, j]
                    M[i + 1, j] = t
            piv = M[i, i]
            if piv != 0:
                f = M[i + 1, i] / piv
                mult[i] = f
                for j in range(i + 1, n):
                    M[i + 1, j] -= f * M[i, j]
        _lu_solve(M, swap, mult, X)
        for o in range(p):
            for c in range(m):
                s = 0j
                for i in range(n):
                    s += Ch[o, i] * X[i, c]
                out[k, o, c] = s
    return out


@njit(cache=True, fastmath=False)
def _lu_solve(M, swap, mult, X):  # pragma: no cover - compiled
    n, m = X.shape
    for i in range(n - 1):
        if swap[i]:
            for c in range(m):
                t = X[i, c]
                X[i, c] = X[i + 1, c]
                X[i + 1, c] = t
        f = mult[i]
        if f != 0:
            for c in range(m):
                X[i + 1, c] -= f * X[i, c]
    for i in range(n - 1, -1, -1):
        for c in range(m):
            s = X[i, c]
            for j in range(i + 1, n):
                s -= M[i, j] * X[j, c]
            X[i, c] = s / M[i, i]
