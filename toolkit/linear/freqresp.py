"""Frequency responses of a state-space model that scale to large structural models.

``C (j w I - A)^{-1} B`` at many frequencies costs one dense complex LU per frequency,
O(n^3) each, if done directly. Here ``A`` is balanced (a diagonal similarity that
equalises row and column norms, which keeps the reduction accurate for badly scaled
models) and reduced once to upper Hessenberg form ``H = Q^T A Q`` (O(n^3), once); each
frequency then needs only the solve of the Hessenberg system ``(j w I - H) X = Q^T B``:
an elimination of the single subdiagonal, with the larger of the two rows as pivot
(partial pivoting restricted to the two candidate rows, which is what pivoting reduces
to on a Hessenberg matrix), and the triangular solve of the outputs' rows, accumulated
row by row as the elimination makes them, O(n^2) in all and no n x n work space
(:mod:`toolkit.linear.freqresp_kernel`). The compiled loop runs the frequencies one
after another (threads bought nothing on these machines), so memory is O(n^2) whatever
the number of frequencies.

The result agrees with the dense solve to 1e-10 of each response's peak, and to about
1e-5 relatively where a response is 1e-6 of its peak: the dense solve itself moves by
as much under a change of realisation (``tests/linear/test_freqresp.py`` compares both on
lightly damped structural models and badly scaled realisations). Scans use it on
models of ``MIN_STATES`` states or more; a single frequency refined to full precision
(root finding on the phase) and small models keep the dense solve.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import hessenberg, matrix_balance

from toolkit.core.signature import keywords

__all__ = ["MIN_STATES", "MIN_FREQUENCIES", "use_hessenberg", "HessenbergForm",
           "ModalForm", "frequency_response", "dense_response"]

# The dense solve is kept for small models (up to 31 states, where it is fast and
# the numbers stay those of the dense path) and for a few frequencies at a time (the
# refinement of a crossover); the Hessenberg path takes larger scans.
MIN_STATES = 32
MIN_FREQUENCIES = 8


@keywords
def use_hessenberg(n: int, n_frequencies: int) -> bool:
    """Whether a scan of ``n_frequencies`` on ``n`` states takes the Hessenberg path.

    Parameters
    ----------
    n : int
        States of the system.
    n_frequencies : int
        Frequencies of the scan.
    """
    return n >= MIN_STATES and n_frequencies >= MIN_FREQUENCIES


@keywords
class HessenbergForm:
    """``A`` balanced and reduced once: ``A = T Q H Q^T T^{-1}``; see the module notes.

    Parameters
    ----------
    A : (n, n) array_like
        Real state matrix.
    """

    def __init__(self, A):
        A = np.asarray(A, dtype=float)
        Ab, (scale, perm) = matrix_balance(A, permute=False, separate=True)
        H, Q = hessenberg(Ab, calc_q=True)
        self.n = A.shape[0]
        self.scale = scale          # T = diag(scale): Ab = T^{-1} A T
        self.Q = Q
        self.H = np.ascontiguousarray(H)

    def project(self, B, C):
        """``(Q^T T^{-1} B, C T Q)``: the input and output matrices in the reduced basis.

        Parameters
        ----------
        B : (n, m) array_like
            Input columns.
        C : (p, n) array_like
            Output rows.
        """
        B = np.asarray(B, dtype=float).reshape(self.n, -1)
        C = np.asarray(C, dtype=float).reshape(-1, self.n)
        # column by column and row by row: each input's and output's projection the
        # same whichever others come with it (a scan of a subset gives the same numbers)
        Bh = np.empty(B.shape)
        Ch = np.empty(C.shape)
        for j in range(B.shape[1]):
            Bh[:, j] = self.Q.T @ (B[:, j] / self.scale)
        for j in range(C.shape[0]):
            Ch[j] = (C[j] * self.scale) @ self.Q
        return Bh, Ch

    def response(self, w, B, C) -> np.ndarray:
        """``C (j w I - A)^{-1} B`` for every ``w`` (rad/s): shape ``(len(w), p, m)``.

        Parameters
        ----------
        w : array_like
            Angular frequencies, rad/s.
        B : (n, m) array_like
            Input columns.
        C : (p, n) array_like
            Output rows.
        """
        w = np.ascontiguousarray(np.atleast_1d(np.asarray(w, dtype=float)))
        Bh, Ch = self.project(B, C)
        from toolkit.linear.freqresp_kernel import hessenberg_response  # numba, on first use

        return hessenberg_response(self.H, np.ascontiguousarray(Bh), np.ascontiguousarray(Ch), w)


@keywords
class ModalForm:
    """``A`` diagonalised once, ``A = V diag(lam) V^{-1}``: a scalar response is then the
    modal sum ``sum_i (c V)_i (V^{-1} b)_i / (j w - lam_i)``, O(n) per frequency.

    Its rounding error is about 1e-16 times the eigenvector basis's condition times the
    sum of the moduli of the terms, so it serves where only the sign pattern of a
    response over a scan is read (the brackets of the describing-function method's
    crossovers, refined afterwards by solves); :attr:`usable` is false when the basis
    is worse conditioned than ``MAX_CONDITION`` (1-norm) or ``A`` is not diagonalisable.

    Parameters
    ----------
    A : (n, n) array_like
        Real state matrix.
    """

    MAX_CONDITION = 1e6

    def __init__(self, A):
        from toolkit.linear.eigen import eigenvectors

        A = np.asarray(A, dtype=float)
        self.usable = False
        lam, V = eigenvectors(A)
        try:
            W = np.linalg.inv(V)
        except np.linalg.LinAlgError:
            return
        cond = np.abs(V).sum(axis=0).max() * np.abs(W).sum(axis=0).max()
        if not np.isfinite(cond) or cond > self.MAX_CONDITION:
            return
        self.lam, self.V, self.W = lam, V, W
        self.usable = True

    def response(self, w, b, c) -> tuple[np.ndarray, np.ndarray]:
        """``c (j w I - A)^{-1} b`` for every ``w`` (rad/s), one input and one output, and
        the sum of the moduli of its modal terms at each (the scale of its rounding).

        Parameters
        ----------
        w : array_like
            Angular frequencies, rad/s.
        b : (n,) array_like
            Input column.
        c : (n,) array_like
            Output row.
        """
        w = np.atleast_1d(np.asarray(w, dtype=float))
        r = (np.asarray(c, dtype=float) @ self.V) * (self.W @ np.asarray(b, dtype=float))
        out = np.empty(w.size, dtype=complex)
        scale = np.empty(w.size)
        for s in range(0, w.size, 512):  # 512 frequencies at a time: memory O(512 n)
            E = 1.0 / (1j * w[s:s + 512, None] - self.lam[None, :])
            out[s:s + 512] = E @ r
            scale[s:s + 512] = np.abs(E) @ np.abs(r)
        return out, scale


@keywords
def frequency_response(A, B, C, w, *, form: HessenbergForm | None = None) -> np.ndarray:
    """``C (j w I - A)^{-1} B`` at the angular frequencies ``w`` (rad/s).

    Parameters
    ----------
    A : (n, n) array_like
        State matrix.
    B : (n, m) array_like
        Input columns.
    C : (p, n) array_like
        Output rows.
    w : array_like
        Angular frequencies, rad/s.
    form : HessenbergForm, optional
        A reduction of ``A`` made earlier, reused (it must be of this ``A``).

    Returns
    -------
    ndarray, complex, shape ``(len(w), p, m)``

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [-4.0, -0.4]]); B = np.array([[0.0], [1.0]])
    >>> H = frequency_response(A, B, np.array([[1.0, 0.0]]), [0.0, 2.0])
    >>> np.abs(H[:, 0, 0]).round(6), np.angle(H[:, 0, 0], deg=True).round(3)
    (array([0.25, 1.25]), array([  0., -90.]))
    """
    A = np.asarray(A, dtype=float)
    w = np.atleast_1d(np.asarray(w, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
    if form is None and not use_hessenberg(A.shape[0], w.size):
        return dense_response(A, B, C, w)
    form = HessenbergForm(A) if form is None else form
    return form.response(w, B, C)


@keywords
def dense_response(A, B, C, w) -> np.ndarray:
    """The reference: one dense complex LU per frequency (O(n^3) each), in chunks so
    that memory stays under about 64 MB whatever ``len(w)``.

    Parameters
    ----------
    A : (n, n) array_like
        State matrix.
    B : (n, m) array_like
        Input columns.
    C : (p, n) array_like
        Output rows.
    w : array_like
        Angular frequencies, rad/s.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    w = np.atleast_1d(np.asarray(w, dtype=float))
    B = np.asarray(B, dtype=float).reshape(n, -1)
    C = np.asarray(C, dtype=float).reshape(-1, n)
    out = np.empty((w.size, C.shape[0], B.shape[1]), dtype=complex)
    chunk = max(1, int(4e6 // max(n * n, 1)))
    eye = np.eye(n)
    for s in range(0, w.size, chunk):
        ww = w[s:s + chunk]
        M = 1j * ww[:, None, None] * eye[None] - A[None]
        X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (ww.size,) + B.shape))
        out[s:s + chunk] = np.einsum("on,wni->woi", C, X)
    return out
