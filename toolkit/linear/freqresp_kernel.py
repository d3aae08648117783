"""Compiled kernel of :mod:`toolkit.linear.freqresp`: the O(n^2) solve of each frequency on
the Hessenberg form (see there). Imported on first use, so that the paths that need no
Hessenberg scan (small models, single frequencies) do not import numba.

Each frequency's ``C (j w I - H)^{-1} B`` is found in one pass down the rows, in O(n)
memory: the elimination of the subdiagonal (with the larger of the two candidate rows as
pivot, which is what partial pivoting reduces to on a Hessenberg matrix) gives the
triangular factor ``U`` one row at a time, with the right-hand sides ``y`` eliminated
alongside, and ``C U^{-1} y`` is accumulated from those rows as they come: the row
vector ``z = C U^{-1}`` is solved column by column (``z_i = (C_i - t_i) / U_ii``, then
``t += z_i U_i``), and ``z_i y_i`` summed. No factor is stored, so nothing of n x n is
written per frequency (a matrix per frequency cost its memory traffic, the elimination
its arithmetic). The rows are kept as separate real and imaginary parts, so that each
update is a contiguous loop of real operations; the rows of ``-H`` are read from ``H``
itself.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# installs the toolkit's cache locator before the @njit below (the cache folder)
import toolkit.core.numba_cache  # noqa: F401

__all__ = ["hessenberg_response"]


@njit(cache=True, fastmath=False, nogil=True)
def hessenberg_response(H, Bh, Ch, w):  # pragma: no cover - compiled
    """``Ch (j w I - H)^{-1} Bh`` for each ``w``, shape ``(w.size, p, m)``, for an upper
    Hessenberg ``H`` and real ``Bh`` (n, m), ``Ch`` (p, n)."""
    n = H.shape[0]
    m = Bh.shape[1]
    p = Ch.shape[0]
    out = np.empty((w.size, p, m), dtype=np.complex128)
    # one workspace for every frequency (a serial loop: threads bought nothing here):
    # two rows (the pivot row of U and the row carried on), the right-hand sides of
    # both, the partial sums t of each output row and the accumulated responses
    ar = np.empty((1, n))
    ai = np.empty((1, n))
    br = np.empty((1, n))
    bi = np.empty((1, n))
    ya = np.empty(m, dtype=np.complex128)
    yb = np.empty(m, dtype=np.complex128)
    tr = np.empty((p, n))
    ti = np.empty((p, n))
    acc = np.empty((p, m), dtype=np.complex128)
    for k in range(w.size):
        om = w[k]
        # the carried row starts as row 0 of j w I - H
        cr, ci, yc = ar, ai, ya
        ur, ui, yu = br, bi, yb
        for j in range(n):
            cr[0, j] = -H[0, j]
            ci[0, j] = 0.0
        ci[0, 0] = om
        for c in range(m):
            yc[c] = Bh[0, c]
        tr[:, :] = 0.0
        ti[:, :] = 0.0
        acc[:, :] = 0.0
        for i in range(n):
            if i + 1 < n:
                a = complex(cr[0, i], ci[0, i])
                b = -H[i + 1, i]  # real: the subdiagonal
                if abs(b) > abs(a):
                    # the next row is the pivot (real but on its diagonal); the carried
                    # row, minus its multiple, is carried on in place
                    _negated(ur, ui, H, i)
                    ur[0, i] = b
                    ui[0, i] = 0.0
                    ui[0, i + 1] = om
                    for c in range(m):
                        yu[c] = Bh[i + 1, c]
                    f = a / b
                    _axpy(cr, ci, 0, -f.real, -f.imag, ur, ui, i + 1)
                    for c in range(m):
                        yc[c] = yc[c] - f * yu[c]
                else:
                    # the carried row is the pivot; the next row of j w I - H, minus its
                    # multiple, is carried on (the two buffers trade places)
                    cr, ci, yc, ur, ui, yu = ur, ui, yu, cr, ci, yc
                    f = b / a if a != 0 else 0j
                    _negated_axpy(cr, ci, H, i, -f.real, -f.imag, ur, ui)
                    ci[0, i + 1] += om
                    for c in range(m):
                        yc[c] = Bh[i + 1, c] - f * yu[c]
            else:
                cr, ci, yc, ur, ui, yu = ur, ui, yu, cr, ci, yc
            # row i of U is (ur, ui) with right-hand side yu: z_i of each output row
            d = complex(ur[0, i], ui[0, i])
            for o in range(p):
                z = (Ch[o, i] - complex(tr[o, i], ti[o, i])) / d
                for c in range(m):
                    acc[o, c] += z * yu[c]
                _axpy(tr, ti, o, z.real, z.imag, ur, ui, i + 1)
        out[k] = acc
    return out


# the row loops below index with unsigned integers from ``start``: the compiler then
# knows every index to be in range (no negative-index wrap-around to test) and runs
# them on vector registers; the rows are (1, n) or (p, n) arrays, row ``o``


@njit(cache=True, fastmath=False, inline="always")
def _negated(xr, xi, H, i):  # pragma: no cover - compiled
    """``x = -H[i + 1, i + 1:]`` (real), into the entries ``i + 1:`` of row 0 of x."""
    r = i + 1
    for j in range(np.uint64(r), np.uint64(H.shape[1])):
        xr[0, j] = -H[r, j]
        xi[0, j] = 0.0


@njit(cache=True, fastmath=False, inline="always")
def _axpy(yr, yi, o, fr, fi, xr, xi, start):  # pragma: no cover - compiled
    """``y[o] += f x[0]`` on the entries ``start:`` (complex ``f = fr + j fi``, the
    parts apart)."""
    for j in range(np.uint64(start), np.uint64(yr.shape[1])):
        pr, pi = xr[0, j], xi[0, j]
        yr[o, j] += fr * pr - fi * pi
        yi[o, j] += fr * pi + fi * pr


@njit(cache=True, fastmath=False, inline="always")
def _negated_axpy(yr, yi, H, i, fr, fi, xr, xi):  # pragma: no cover - compiled
    """``y[0] = -H[i + 1] + f x[0]`` on the entries ``i + 1:``."""
    r = i + 1
    for j in range(np.uint64(r), np.uint64(H.shape[1])):
        pr, pi = xr[0, j], xi[0, j]
        yr[0, j] = -H[r, j] + (fr * pr - fi * pi)
        yi[0, j] = fr * pi + fi * pr
