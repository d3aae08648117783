"""Eigenvalues of a matrix, computed once and shared by the analyses that ask again.

The analyses of one loop ask for the eigenvalues of the same matrices several times
(the friction-free loop, its sliding and stuck flows: by the limit-cycle search, its
stability checks and its result). :func:`eigenvalues` keeps the last few answers, keyed
by the matrix's exact contents (a digest of its bytes, confirmed by comparing the
stored copy), so a repeated question costs a digest instead of an O(n^3) problem; the
answer is that of ``numpy.linalg.eigvals`` on the same matrix, bit for bit.
:func:`eigenvectors`, :func:`eigenbasis` (with the inverse of the basis: the modal
forms of the flows and of the closed loops), :func:`complex_schur` (the stability
checks' Schur form) and
:func:`split_schur` (a real Schur form whose eigenvalues near zero come last, for the
flows whose held velocity makes them defective there) are kept the same way.
"""

from __future__ import annotations

import hashlib
import math
import threading
from collections import OrderedDict

import numpy as np

from toolkit.core.signature import keywords

__all__ = ["eigenvalues", "eigenvectors", "eigenbasis", "split_schur", "complex_schur"]

#: answers kept (the least recently used one leaves first): a design on a large loop
#: asks for about 14 (eigenvalues, eigenvectors, inverse bases, Schur forms of the loop
#: and of its flows), kept for the next design on it
_KEEP = 16
#: below this many entries a digest costs about what the problem does: not kept
_MIN_SIZE = 16 * 16

_store: OrderedDict = OrderedDict()
_lock = threading.Lock()


def _shared(A, what, solve):
    """``solve(A)``, kept under the matrix's contents and ``what``."""
    data = np.ascontiguousarray(A)
    key = (what, data.shape, data.dtype.str,
           hashlib.blake2b(data.tobytes(), digest_size=16).digest())
    with _lock:
        hit = _store.get(key)
        if hit is not None:
            _store.move_to_end(key)
    if hit is not None and np.array_equal(hit[0], data):
        return tuple(x.copy() for x in hit[1])
    out = solve(data)
    with _lock:
        _store[key] = (data.copy(), tuple(x.copy() for x in out))
        while len(_store) > _KEEP:
            _store.popitem(last=False)
    return out


@keywords
def eigenvectors(A) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.linalg.eig(A)`` (eigenvalues and unit right eigenvectors), shared between
    calls on the same matrix.

    Parameters
    ----------
    A : (n, n) array_like
        The matrix.

    Returns
    -------
    tuple of ndarray
        ``(lam, V)``: copies the caller may change.
    """
    A = np.asarray(A)
    if A.size < _MIN_SIZE:
        return tuple(np.linalg.eig(A))
    return _shared(A, "eig", lambda M: tuple(np.linalg.eig(M)))


@keywords
def eigenbasis(A) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`eigenvectors` and the inverse of the basis, ``numpy.linalg.inv(V)``, shared
    between calls on the same matrix (the modal forms of the analyses of one loop are
    made again by every prediction on it).

    Parameters
    ----------
    A : (n, n) array_like
        The matrix.

    Returns
    -------
    tuple of ndarray
        ``(lam, V, W)``, ``W = V^{-1}``: copies the caller may change.

    Raises
    ------
    numpy.linalg.LinAlgError
        When the eigenvector basis is singular (nothing is kept then).
    """
    A = np.asarray(A)
    lam, V = eigenvectors(A)
    if A.size < _MIN_SIZE:
        return lam, V, np.linalg.inv(V)
    # only the inverse under its own entry (the eigenvectors have theirs)
    W = _shared(A, "inverse_basis", lambda M: (np.linalg.inv(eigenvectors(M)[1]),))[0]
    return lam, V, W


@keywords
def eigenvalues(A) -> np.ndarray:
    """``numpy.linalg.eigvals(A)``, shared between calls on the same matrix.

    Parameters
    ----------
    A : (n, n) array_like
        The matrix.

    Returns
    -------
    ndarray
        Its eigenvalues (a copy the caller may change).
    """
    A = np.asarray(A)
    if A.size < _MIN_SIZE:
        return np.linalg.eigvals(A)
    return _shared(A, "eigvals", lambda M: (np.linalg.eigvals(M),))[0]


@keywords
def split_schur(A, *, small) -> tuple[np.ndarray, np.ndarray, int]:
    """The real Schur form ``A = Z T Z^T`` with the eigenvalues of modulus above ``small``
    first (``scipy.linalg.schur``'s ordering), shared between calls on the same matrix
    and threshold.

    Parameters
    ----------
    A : (n, n) array_like
        The matrix (real).
    small : float
        The modulus up to which an eigenvalue goes to the trailing block.

    Returns
    -------
    tuple
        ``(T, Z, s)``: ``T`` quasi upper triangular, ``Z`` orthogonal, ``s`` the number
        of eigenvalues above ``small`` (the leading block ``T[:s, :s]``); copies the
        caller may change.
    """
    from scipy.linalg import schur

    small = float(small)

    def solve(M):
        T, Z, s = schur(M, output="real",
                        sort=lambda re, im: math.hypot(re, im) > small)
        return T, Z, np.array(s)

    T, Z, s = _shared(np.asarray(A, dtype=float), ("schur", small), solve)
    return T, Z, int(s)


@keywords
def complex_schur(A) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.linalg.schur(A.astype(complex), output="complex")``, shared between calls
    on the same matrix.

    Parameters
    ----------
    A : (n, n) array_like
        The matrix.

    Returns
    -------
    tuple of ndarray
        ``(T, Z)``: ``A = Z T Z^H``, ``T`` upper triangular; copies the caller may
        change.
    """
    from scipy.linalg import schur

    A = np.asarray(A)

    def solve(M):
        return tuple(schur(M.astype(complex), output="complex"))

    if A.size < _MIN_SIZE:
        return solve(A)
    return _shared(A, "complex_schur", solve)
