"""Closed loops that are rank-one updates of one matrix: ``A + k b c^T`` for many gains k.

Closing a scalar loop ``u = k y`` around ``(A, b, c)`` changes ``A`` by the rank-one
matrix ``k b c^T``. A dense eigenvalue problem per gain costs O(n^3); here ``A`` is
diagonalised once, ``A = V diag(lam) V^{-1}`` (O(n^3), once), and in its modal
coordinates every closed loop is ``diag(lam) + k p q^T`` with ``p = V^{-1} b`` and
``q = c V``. Its eigenvalues are the roots of the secular equation

    ``f(s) = 1 - k sum_i r_i / (s - lam_i) = 0``,   ``r_i = p_i q_i``

(``det(sI - A - k b c^T) = det(sI - A) f(s)``), found for all roots at once by the
Aberth-Ehrlich iteration started from first-order perturbation of each pole (its
gain-free sums ``sum_{i != j} r_i / (lam_j - lam_i)`` computed once for all gains), O(n)
per root and iteration, each root kept as an offset from its own pole so that a root that
hardly moves (a structural mode the loop barely excites) keeps its relative precision.
The eigenvectors follow in closed form, ``(mu - diag(lam))^{-1} p`` (right) and
``q^T (mu - diag(lam))^{-1}`` (left), so that the modal expansions of the closed loop's
responses cost O(n) per mode too: O(n^2) per gain in all, memory O(n^2).

The diagonalisation is refused (:attr:`RankOneLoops.usable` false; callers then use a
dense eigenvalue problem per gain) when ``A`` is far from normal (eigenvector basis of
1-norm condition above 1e8), has eigenvalues that nearly coincide, or when the iteration does
not converge for a gain (:meth:`RankOneLoops.poles` returns None). Every root is also
checked against the trace of the closed loop.

A real ``A``'s complex poles come in conjugate pairs, and so do the roots and modal
factors anchored at them: each pair is solved once (the inverse basis's rows of a pair
made exact conjugates first, :func:`_conjugate_rows`), and a pair whose roots are two
real ones (slow poles pulled onto the real axis by a large gain) is split and its roots
found on their own (:meth:`RankOneLoops.pairs_at` says which pairs hold at a gain).

The eigenvalues agree with those of the dense problem to about 1e-12 of the largest
(``tests/linear/test_rankone.py`` compares both on lightly damped structural models and
small example axes).
"""

from __future__ import annotations

import numpy as np

from toolkit.core.signature import keywords
from toolkit.linear.eigen import eigenbasis

__all__ = ["RankOneLoops"]

#: largest condition number of the eigenvector basis of A accepted
MAX_CONDITION = 1e8
#: relative change of a root's offset at which it is converged
_TOL = 1e-14
_MAXITER = 100


@keywords
class RankOneLoops:
    """The closed loops ``A + k b c^T`` from one eigendecomposition of ``A``.

    Parameters
    ----------
    A : (n, n) array_like
        Real state matrix of the open loop.
    b : (n,) array_like
        Input column of the loop closed.
    c : (n,) array_like
        Output row of the loop closed.

    Notes
    -----
    Assumption (checked): ``A`` is diagonalisable with a well-conditioned eigenvector basis
    and distinct eigenvalues; otherwise :attr:`usable` is false.
    """

    def __init__(self, A, b, c):
        A = np.asarray(A, dtype=float)
        self.n = n = A.shape[0]
        self.usable = False
        if n < 2 or not np.all(np.isfinite(A)):
            return
        try:
            # shared with the other analyses of this matrix, the inverse too
            lam, V, W = eigenbasis(A)
        except np.linalg.LinAlgError:
            return
        cond = np.linalg.norm(V, 1) * np.linalg.norm(W, 1)  # the 1-norm condition, O(n^2)
        gaps = np.abs(lam[:, None] - lam[None, :]) + np.diag(np.full(n, np.inf))
        scale = max(np.abs(lam).max(), 1e-300)
        if not np.isfinite(cond) or cond > MAX_CONDITION or gaps.min() <= 1e-10 * scale:
            return
        _conjugate_rows(lam, V, W)
        self.lam, self.V, self.W = lam, V, W
        self.p = W @ np.asarray(b, dtype=float)
        self.q = np.asarray(c, dtype=float) @ V
        self.r = np.ascontiguousarray(self.p * self.q)
        self.trace = float(np.trace(A))
        # conjugate pairs: the pole of positive imaginary part leads, its conjugate
        # (where the eigensolver put it next, and exactly conjugate) follows
        self.partner = np.full(n, -1, dtype=np.int64)
        self.follower = np.zeros(n, dtype=np.bool_)
        for j in range(n - 1):
            if (lam[j].imag > 0 and not self.follower[j] and lam[j + 1] == np.conj(lam[j])
                    and self.r[j + 1] == np.conj(self.r[j])
                    and self.p[j + 1] == np.conj(self.p[j])
                    and self.q[j + 1] == np.conj(self.q[j])):
                self.partner[j], self.partner[j + 1] = j + 1, j
                self.follower[j + 1] = True
        self._offsets = {}
        self._sums = None
        self.usable = True

    def poles(self, k: float) -> np.ndarray | None:
        """Eigenvalues of ``A + k b c^T`` (in the order of the poles of ``A`` they start
        from), or None when the iteration does not settle (use a dense problem then).

        Parameters
        ----------
        k : float
            The loop gain.
        """
        if not self.usable:
            return None
        from toolkit.linear.rankone_kernel import secular_offsets, start_sums  # numba

        if self._sums is None:  # the gain-free part of every gain's start, once
            self._sums = start_sums(self.lam, self.r, self.follower)
        delta, ok = secular_offsets(self.lam, self.r, self._sums, float(k), self.partner,
                                    self.follower, _TOL, _MAXITER)
        mu = self.lam + delta
        if not ok or not np.all(np.isfinite(mu)):
            return None
        # the sum of the roots is the closed loop's trace, trace(A) + k c^T b
        expect = self.trace + k * float(np.sum(self.r).real)
        if abs(mu.sum().real - expect) > 1e-9 * (np.abs(mu).sum() + abs(expect)):
            return None
        self._offsets[float(k)] = delta  # for modes(): one entry per gain (thread-safe)
        return mu

    def modes(self, k: float, mu: np.ndarray, C, x):
        """Modal factors of ``A + k b c^T`` at its eigenvalues ``mu`` (from :meth:`poles`):
        ``(C v_j)`` and ``(w_j x)`` with right and left eigenvectors normalised so that
        ``w_j v_j = 1``; shapes ``(p, n)`` and ``(n,)``.

        Parameters
        ----------
        k : float
            The loop gain.
        mu : ndarray
            The closed loop's eigenvalues, from :meth:`poles` at this ``k``.
        C : (p, n) array_like
            Output rows.
        x : (n,) array_like
            A vector in the original coordinates.
        """
        lam = self.lam
        delta = self._offsets.get(float(k))
        if delta is None or not np.array_equal(lam + delta, mu):
            delta = mu - lam  # roots from elsewhere: their offsets from the poles
        from toolkit.linear.rankone_kernel import modal_factors  # numba, on first use

        CVt, Wx = self._projections(C, x)
        partner, follower = self.pairs_at(lam + delta)
        # the offsets kept from each root's anchor pole give 1 / (mu_j - lam_j) to full
        # relative precision
        return modal_factors(lam, np.ascontiguousarray(delta), self.p, self.q, CVt, Wx,
                             partner, follower)

    def pairs_at(self, mu):
        """The conjugate pairs of poles whose roots are exact conjugates too, at one
        gain: the secular iteration splits a pair whose roots are two real ones.

        Parameters
        ----------
        mu : ndarray
            The closed loop's eigenvalues, from :meth:`poles`.

        Returns
        -------
        partner : ndarray of int
            The other pole of each pair (-1 for a pole on its own).
        follower : ndarray of bool
            The second pole of each pair, whose root and modal factors are the
            conjugates of its partner's (the partner is the pole before it).
        """
        f = self.follower
        if not f.any():
            return self.partner, f
        lead = self.partner[f]
        keep = mu[f] == np.conj(mu[lead])
        if keep.all():
            return self.partner, f
        partner, follower = self.partner.copy(), f.copy()
        gone = np.flatnonzero(f)[~keep]
        partner[gone] = -1
        partner[lead[~keep]] = -1
        follower[gone] = False
        return partner, follower

    def _projections(self, C, x):
        """``((C V)^T, V^{-1} x)``, the same for every gain: O(n^2) products kept for
        the last ``(C, x)`` asked (compared by value)."""
        C = np.asarray(C, dtype=float)
        x = np.asarray(x, dtype=float)
        kept = self.__dict__.get("_kept")
        if kept is not None and np.array_equal(kept[0], C) and np.array_equal(kept[1], x):
            return kept[2], kept[3]
        CVt = np.ascontiguousarray((C @ self.V).T)
        Wx = self.W @ x
        self._kept = (C.copy(), x.copy(), CVt, Wx)
        return CVt, Wx

    def vectors(self, k: float, mu: np.ndarray, which, scale=None) -> np.ndarray:
        """Unit right eigenvectors of ``A + k b c^T`` at the roots ``mu[which]``, in the
        coordinates ``x / scale`` (a balancing's, default the original), one per column.

        Parameters
        ----------
        k : float
            The loop gain.
        mu : ndarray
            The closed loop's eigenvalues, from :meth:`poles` at this ``k``.
        which : array_like of int
            The roots wanted.
        scale : (n,) array_like, optional
            A diagonal similarity: the vectors are those of ``diag(scale)^{-1} (A + k b
            c^T) diag(scale)``.
        """
        which = np.atleast_1d(np.asarray(which, dtype=int))
        delta = self._offsets.get(float(k))
        if delta is None or not np.array_equal(self.lam + delta, mu):
            delta = mu - self.lam
        diff = (self.lam[which, None] - self.lam[None, :]) + delta[which, None]
        X = self.V @ (self.p[:, None] / diff.T)  # (n, len(which))
        if scale is not None:
            X = X / np.asarray(scale, dtype=float)[:, None]
        return X / np.linalg.norm(X, axis=0)[None, :]


def _conjugate_rows(lam, V, W) -> None:
    """Make the rows of ``W = V^{-1}`` of each conjugate pair of poles exact conjugates,
    in place.

    The eigensolver returns a real matrix's complex eigenvalues and eigenvectors in
    exactly conjugate adjacent pairs, but the inverse of the basis, computed by an LU
    solve, has the rows of a pair conjugate only to rounding (1e-14 relative on the
    structural models). Exact conjugates let the secular roots, the modal factors and
    their sums be computed for one pole of each pair and conjugated for the other, half
    the work (:mod:`toolkit.linear.rankone_kernel`); the row of the pole of positive
    imaginary part is kept, its partner's replaced by the conjugate, a change within the
    rounding of the inverse itself.
    """
    j = np.flatnonzero((lam[:-1].imag > 0) & (lam[1:] == np.conj(lam[:-1])))
    if j.size == 0:
        return
    # a pole that leads one pair cannot follow another (its imaginary part is positive)
    j = j[np.all(V[:, j + 1] == np.conj(V[:, j]), axis=0)]
    W[j + 1] = np.conj(W[j])
