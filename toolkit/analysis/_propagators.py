"""Reusable propagators of large affine flows: the modal forms behind
:meth:`toolkit.analysis.orbit.Flow.propagator`, computed once per flow, and the
content-keyed store of the products an event search makes again on the same loop, and
of the steady states the checks of a prediction solve again (:func:`steady_ramp`).

A flow ``x' = A x + w`` whose ``A`` has a well-conditioned eigenvector basis propagates
over any ``t`` by its real modal form (:func:`real_basis`, :func:`modal_columns`): one
real matrix product instead of a Pade approximant with its squarings. A stick phase's
``A`` (the velocity held at zero) is defective at a few eigenvalues near zero; its
:func:`held_form` keeps those in one small quasi-triangular block, decoupled from the
modes of the others (:func:`held_propagator`).
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict

import numpy as np
from scipy.linalg import expm as _scipy_expm

from toolkit.linear.eigen import eigenvalues, eigenvectors, split_schur

__all__ = ["Kept", "steady_ramp", "real_basis", "distinct", "integral_factor", "modal_columns",
           "held_form", "held_propagator", "modal_samples"]

#: a large flow's eigenvalues of modulus at most this fraction of the largest form the
#: small block that propagates by its own exponential (:func:`held_form`), when all the
#: others are at least ``HELD_GAP`` of it and they are at most ``HELD_MAX``
HELD_SMALL = 1e-6
HELD_GAP = 1e-5
HELD_MAX = 16
#: samples :func:`modal_samples` draws per block (its work space: one block's modal
#: coordinates, 8 MB at 512 states)
SAMPLE_ROWS = 1024


class Kept:
    """The last few results of an O(n^3) computation on a matrix, kept under the
    matrix's exact contents and a tag (a digest of its bytes, confirmed by comparing the
    stored copy); the arrays kept are read-only.

    Parameters
    ----------
    keep : int
        How many results are kept (the least recently used one leaves first).
    """

    def __init__(self, keep):
        self.keep = int(keep)
        self._store: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def get(self, M, tag, make):
        """``make()``, the result for the matrix ``M`` and ``tag``: the one kept if any.

        Parameters
        ----------
        M : ndarray
            The matrix the result is of.
        tag : hashable
            What else it depends on.
        make : callable
            Computes it (a nested structure of lists and tuples of arrays).
        """
        data = np.ascontiguousarray(M)
        key = (tag, data.shape, data.dtype.str,
               hashlib.blake2b(data.tobytes(), digest_size=16).digest())
        with self._lock:
            hit = self._store.get(key)
            if hit is not None:
                self._store.move_to_end(key)
        if hit is not None and np.array_equal(hit[0], data):
            return hit[1]
        out = make()
        _freeze(out)
        with self._lock:
            self._store[key] = (data.copy(), out)
            while len(self._store) > self.keep:
                self._store.popitem(last=False)
        return out


#: the least-squares steady states kept (:func:`steady_ramp`)
_RAMPS = Kept(8)


def steady_ramp(A, N0, w):
    """``(x, x')`` of :meth:`toolkit.analysis.orbit.Loop.steady_ramp`: the least-squares
    solution of ``A x - N0 r = -w``, kept under the matrices' contents and ``w`` (read-only
    arrays); raises ``numpy.linalg.LinAlgError`` when there is none (nothing kept).

    Parameters
    ----------
    A : (n, n) ndarray
        The loop's state matrix.
    N0 : (n, d) ndarray
        Orthonormal basis of its translation-invariant directions.
    w : (n,) ndarray
        The constant forcing of the states.
    """
    n, d0 = A.shape[0], N0.shape[1]
    M = np.hstack([A, -N0]) if d0 else A

    def solve():
        sol = np.linalg.lstsq(M, -w, rcond=None)[0]
        resid = M @ sol + w
        if np.abs(resid).max(initial=0.0) > 1e-9 * (
                np.abs(M) @ np.abs(sol) + np.abs(w)).max():
            raise np.linalg.LinAlgError("no steady state: the input drives an integrator")
        x = sol[:n]
        if d0 == 0:
            return x, np.zeros(n)
        return x - N0 @ (N0.T @ x), N0 @ sol[n:]

    return _RAMPS.get(M, ("steady_ramp", d0, w.tobytes()), solve)


def _freeze(out):
    if isinstance(out, np.ndarray):
        out.setflags(write=False)
    elif isinstance(out, (list, tuple)):
        for x in out:
            _freeze(x)


def real_basis(lam, V):
    """The real modal basis ``Q`` of a real matrix (``A Q = Q B``, ``B`` block diagonal:
    ``[[s, w], [-w, s]]`` for each pair ``s +- j w``, the real part and imaginary part
    of the eigenvector of ``s + j w`` as its columns) and ``Q^{-1}``, with the columns of
    the real eigenvalues and of each pair; None unless every complex eigenvalue is
    followed by its exact conjugate with the conjugate eigenvector (LAPACK's order)."""
    n = lam.size
    re, lead = [], []
    j = 0
    while j < n:
        if lam[j].imag == 0.0:
            re.append(j)
            j += 1
        elif (j + 1 < n and lam[j].imag > 0 and lam[j + 1] == np.conj(lam[j])
              and np.array_equal(V[:, j + 1], np.conj(V[:, j]))):
            lead.append(j)
            j += 2
        else:
            return None
    re, lead = np.array(re, dtype=int), np.array(lead, dtype=int)
    follow = lead + 1
    Q = np.empty((n, n))
    Q[:, re] = V[:, re].real
    Q[:, lead] = V[:, lead].real
    Q[:, follow] = V[:, lead].imag
    try:
        Qinv = np.linalg.inv(Q)
    except np.linalg.LinAlgError:
        return None
    return Q, Qinv, re, lead, follow


def distinct(lam):
    """Whether the eigenvalues ``lam`` are apart by more than ``1e-8`` of the largest."""
    n = lam.size
    gaps = np.abs(lam[:, None] - lam[None, :]) + np.diag(np.full(n, np.inf))
    return n < 2 or gaps.min() > 1e-8 * max(np.abs(lam).max(), 1e-300)


def integral_factor(lam, t):
    """``(e^{lam t} - 1) / lam`` (``t`` where ``lam t`` vanishes): the factor of a
    constant forcing over ``t`` seconds in the mode of ``lam``."""
    lt = lam * t
    small = np.abs(lt) < 1e-8
    return np.where(small, t * (1.0 + 0.5 * lt), np.expm1(lt) / np.where(small, 1.0, lam))


def modal_columns(Q, lam, re, lead, follow, t):
    """``Q e^{B t}``: the real modal basis ``Q`` (columns ``re`` of the real eigenvalues,
    ``lead`` and ``follow`` the real and imaginary parts of each pair's eigenvector)
    carried ``t`` seconds along its block-diagonal ``B``."""
    QE = np.empty_like(Q)
    QE[:, re] = Q[:, re] * np.exp(lam[re].real * t)[None, :]
    m = np.exp(lam[lead].real * t)
    c, sn = m * np.cos(lam[lead].imag * t), m * np.sin(lam[lead].imag * t)
    a, b = Q[:, lead], Q[:, follow]
    QE[:, lead] = a * c[None, :] - b * sn[None, :]
    QE[:, follow] = a * sn[None, :] + b * c[None, :]
    return QE


def held_form(A, w, *, max_cond):
    """``A = Q diag(B, H) Q^{-1}`` for a matrix whose eigenvalues near zero (modulus at
    most ``HELD_SMALL`` of the largest, a few of them, possibly defective: the held
    velocity of a stick phase) are apart from all others (at least ``HELD_GAP`` of the
    largest): ``B`` the real block-diagonal modal form of the others, ``H`` the small
    quasi-triangular block of those near zero.

    From the real Schur form with those eigenvalues last (:func:`split_schur`), ``[[T1,
    T12], [0, H]]``: the Sylvester equation ``T1 Y - Y H = -T12`` (the blocks' spectra
    apart: well posed) decouples the blocks, and ``T1``'s eigenvectors give ``B``. Used
    when the basis ``Q`` has a 1-norm condition of at most ``max_cond``, the
    eigenvalues of ``T1`` are distinct and each pair comes with its conjugate; else
    None (the flow keeps the matrix exponential). Returns ``(Q, Qinv, lam, re, lead,
    follow, H, p)``: ``lam`` the eigenvalues of ``B``, ``re``/``lead``/``follow`` its
    columns (:func:`_real_basis`) and ``p = Q^{-1} w``."""
    from scipy.linalg import lapack

    n = A.shape[0]
    lam_all = eigenvalues(A)
    mag = np.abs(lam_all)
    top = mag.max(initial=0.0)
    near = mag <= HELD_SMALL * top
    k = int(near.sum())
    if top == 0.0 or not 0 < k <= HELD_MAX or np.any(mag[~near] < HELD_GAP * top):
        return None
    T, Z, s = split_schur(A, small=HELD_SMALL * top)
    if s != n - k:
        return None
    T1, T12, H = T[:s, :s], T[:s, s:], T[s:, s:]
    Y, scale, info = lapack.dtrsyl(T1, H, -T12, isgn=-1)
    if info != 0 or scale != 1.0 or not np.all(np.isfinite(Y)):
        return None
    lam, V = eigenvectors(T1)
    real = real_basis(lam, V) if distinct(lam) else None
    if real is None:
        return None
    Q1, Q1inv, re, lead, follow = real
    Zs, Zk = Z[:, :s], Z[:, s:]
    Q = np.hstack([Zs @ Q1, Zs @ Y + Zk])
    Qinv = np.vstack([Q1inv @ (Zs.T - Y @ Zk.T), Zk.T])
    cond = np.abs(Q).sum(axis=0).max() * np.abs(Qinv).sum(axis=0).max()
    if not (np.isfinite(cond) and cond <= max_cond):
        return None
    return Q, Qinv, lam, re, lead, follow, H, Qinv @ w


def held_propagator(form, t):
    """``expm(M t)`` of an affine flow from its :func:`held_form`: one real matrix
    product, the modes' exponentials and the small block's own exponential (with its
    forcing, by the augmented block ``[[H, p_H], [0, 0]]``)."""
    Q, Qinv, lam, re, lead, follow, H, p = form
    n, s = Q.shape[0], lam.size
    k = n - s
    Hw = np.zeros((k + 1, k + 1))
    Hw[:k, :k] = H
    Hw[:k, k] = p[s:]
    EH = _scipy_expm(Hw * t)
    QE = np.empty_like(Q)
    QE[:, :s] = modal_columns(Q[:, :s], lam, re, lead, follow, t)
    QE[:, s:] = Q[:, s:] @ EH[:k, :k]
    # the forcing column in modal coordinates: (e^{lam t} - 1) / lam on each mode (for a
    # pair, the real and imaginary parts of that factor mix its two columns)
    g = integral_factor(lam, t)
    r = np.empty(n)
    r[re] = g[re].real * p[re]
    gr, gi = g[lead].real, g[lead].imag
    pl, pf = p[lead], p[follow]
    r[lead] = gr * pl + gi * pf
    r[follow] = gr * pf - gi * pl
    r[s:] = EH[:k, k]
    E = np.zeros((n + 1, n + 1))
    E[:n, :n] = QE @ Qinv
    E[:n, n] = Q @ r
    E[n, n] = 1.0
    return E


def modal_samples(form, x0, t):
    """The states ``x(t_j)`` of an affine flow from ``x0`` at the evenly spaced times
    ``t`` (``t[0] = 0``), one row each, from its modal form (as :func:`held_form`
    returns it; an empty held block for a flow with an eigenvector basis): each mode
    evolves on its own, ``e^{lam t} (y_0 + p / lam) - p / lam`` (a pair as one complex
    coordinate; ``y_0 + (e^{lam t} - 1) / lam p`` where ``lam t`` stays below 1e-3,
    against the cancellation), the exponentials of a block of ``SAMPLE_ROWS`` samples
    as those of its offsets times that of its start; the held block by the powers of
    its one-step exponential; one matrix product of a block's modal coordinates with
    the basis gives its states. O(n) per sample besides that product, instead of the
    powers of the step's exponential (O(n^3) each) and a matrix-vector product per
    block of samples; the work space is one block's."""
    Q, Qinv, lam, re, lead, follow, H, p = form
    n, s = Q.shape[0], lam.size
    k = n - s
    y0 = Qinv @ x0
    m = t.size
    dt = t[1] - t[0] if m > 1 else 0.0
    rows = min(m, SAMPLE_ROWS)
    groups, order = [], []
    for idx, pair in ((re, False), (lead, True)):
        if idx.size == 0:
            continue
        lm = lam[idx] if pair else lam[idx].real
        c0 = y0[idx] - 1j * y0[follow] if pair else y0[idx]
        cp = p[idx] - 1j * p[follow] if pair else p[idx]
        tiny = np.abs(lm) * t[-1] < 1e-3
        safe = np.where(tiny, 1.0, lm)
        groups.append((pair, lm, np.where(tiny, c0, c0 + cp / safe),
                       np.where(tiny, 0.0, cp / safe), tiny, c0, cp,
                       np.exp(np.outer(np.arange(rows) * dt, lm))))
        order += [lead, follow] if pair else [re]
    if k:
        order.append(np.arange(s, n))
        Hw = np.zeros((k + 1, k + 1))
        Hw[:k, :k] = H
        Hw[:k, k] = p[s:]
        step = _scipy_expm(Hw * dt)
        v = np.append(y0[s:], 1.0)
    # the modal coordinates side by side in the order of their groups, the basis's
    # columns in the same order: one contiguous product per block
    basis = np.ascontiguousarray(Q[:, np.concatenate(order)].T)
    out = np.empty((m, n))
    for a in range(0, m, rows):
        b = min(m, a + rows)
        parts = []
        for pair, lm, amp, shift, tiny, c0, cp, offsets in groups:
            Z = (offsets[:b - a] * np.exp(lm * (a * dt))) * amp - shift
            if np.any(tiny):
                Z[:, tiny] = c0[tiny] + integral_factor(lm[tiny], t[a:b, None]) * cp[tiny]
            parts += [Z.real, -Z.imag] if pair else [Z]
        if k:
            Yh = np.empty((b - a, k))
            for j in range(b - a):
                Yh[j] = v[:k]
                v = step @ v
            parts.append(Yh)
        np.matmul(np.concatenate(parts, axis=1), basis, out=out[a:b])
    return out
