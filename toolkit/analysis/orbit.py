"""Exact stick-slip orbits of a linear loop with Coulomb friction and stiction.

The loop is piecewise affine: in a slip phase the friction is the constant
``-Tc sgn v``; in a stick phase the velocity is held at zero and the friction balances
the applied torque. With the exogenous inputs held constant, every phase is an affine
flow ``x' = A x + w`` solved exactly by the matrix exponential of the augmented matrix
``[[A, w], [0, 0]]``; event times come from root-finding on that exact solution. There
is no time stepping anywhere. The phases joined into one hybrid flow (stick, slip and
their switching) are in :mod:`toolkit.analysis.hybrid`; the public entry points are in
:mod:`toolkit.analysis.limitcycle`.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (friction law), eq. 4 (plant), eq. 5-7 (stick torque,
   here in its continuous form).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm as _scipy_expm

from toolkit.analysis._propagators import (
    Kept,
    distinct,
    held_form,
    held_propagator,
    integral_factor,
    modal_columns,
    real_basis,
    steady_ramp,
)
from toolkit.core.roots import brentq
from toolkit.core.signature import keywords
from toolkit.linear.eigen import eigenbasis

__all__ = ["expm", "doubling_powers", "binary_power", "carried_rows", "Loop", "balance",
           "Flow"]

_CHUNK = 256  # grid points tested per vectorised step of the event search
_SUB = 64  # sub-grid points per grid step when a crossing is bracketed
_TAYLOR = 32  # Taylor terms of the exact solution on a sub-interval
_BITS = 48  # binary digits of a fraction of the grid step (resolution h / 2**48)
_PADE_FROM = 64  # states from which expm uses scipy's Pade approximant
#: largest 1-norm condition of the eigenvector basis for which a large flow propagates
#: by its eigendecomposition (Flow.propagator)
_MODAL_COND = 1e4
#: the same for the Newton steps of a search (``Flow.propagator(rough=True)``)
_ROUGH_COND = 1e8
#: states from which the looser propagators of ``Flow.propagator(rough=True)`` serve
#: (below, the matrix exponential costs little, and a stick flow's is about 100 x more
#: accurate than that form: 3e-14 against 4e-12 of the largest entry, measured on the
#: structural models); smaller flows keep the strict forms
_ROUGH_FROM = 128


@keywords
def expm(M):
    """Matrix exponential by scaling and squaring of a Taylor series (numpy only).

    The argument is scaled to 1-norm <= 1/2, where 20 Taylor terms leave a truncation
    error below 1e-25; then squared back. Used instead of ``scipy.linalg.expm`` so that
    the many small exponentials of the event search run in numpy's matrix product
    without the threaded LAPACK overhead of the Pade solver (milliseconds per call on a
    loaded machine against microseconds here). From ``_PADE_FROM`` states on, where
    the matrix products dominate, SciPy's Pade approximant (about a third of the
    products) is used.

    Parameters
    ----------
    M : array_like, shape (n, n)
        The matrix.

    Returns
    -------
    ndarray, shape (n, n)
        ``e^M``.
    """
    M = np.asarray(M, dtype=float)
    if M.shape[0] > _PADE_FROM:
        return _scipy_expm(M)
    nrm = np.abs(M).sum(axis=0).max() if M.size else 0.0
    s = max(0, int(math.ceil(math.log2(nrm / 0.5)))) if nrm > 0.5 else 0
    X = M / 2.0**s
    n = M.shape[0]
    E = np.eye(n)
    term = np.eye(n)
    for k in range(1, 21):
        term = term @ X / k
        E = E + term
        if np.abs(term).max() <= 1e-18 * np.abs(E).max():
            break
    for _ in range(s):
        E = E @ E
    return E


@keywords
def doubling_powers(E, *, K):
    """``[E, E^2, E^4, ...]`` up to ``E^(K/2)`` (``K`` a power of two): the powers for
    :func:`binary_power` below ``K`` and for :func:`carried_rows` over ``K`` steps.

    Parameters
    ----------
    E : ndarray, shape (m, m)
        One step of the flow.
    K : int
        A power of two: the number of steps the powers serve.

    Returns
    -------
    list of ndarray
        ``powers[j] = E^(2^j)``.

    See Also
    --------
    binary_power, carried_rows : their users.
    """
    powers = [E]
    while 2 ** len(powers) < K:
        powers.append(powers[-1] @ powers[-1])
    return powers


@keywords
def binary_power(powers, *, xa, k):
    """``E^k @ xa`` from ``powers[j] = E^(2^j)``, by the binary digits of k.

    Parameters
    ----------
    powers : list of ndarray
        ``E^(2^j)`` (:func:`doubling_powers`), enough for the digits of ``k``.
    xa : ndarray, shape (m,) or (m, p)
        The (augmented) state.
    k : int
        Steps, >= 0.

    Returns
    -------
    ndarray
        ``E^k @ xa``.

    See Also
    --------
    doubling_powers : the powers.
    """
    j = 0
    while k:
        if k & 1:
            xa = powers[j] @ xa
        k >>= 1
        j += 1
    return xa


@keywords
@dataclass
class Loop:
    """The plant's matrices split for the friction law (see
    :func:`toolkit.analysis.loops.loop_from_plant`).

    Parameters
    ----------
    A, B, C, D : ndarray
        The loop's state-space matrices (balanced realisation).
    input_names, output_names : list of str
        The plant's inputs and outputs.
    i_f : int
        Index of the friction input.
    i_v : int
        Index of the velocity output.
    u_e : ndarray
        The constant input vector, its friction entry zero.
    N0 : ndarray
        Orthonormal basis of the translation-invariant directions.
    scale : ndarray, optional
        Diagonal of the state scaling: the plant's state is ``scale * x``.
    basis : ndarray, optional
        The full change of coordinates of a loop in another form (the modal form of
        :func:`toolkit.analysis.loops.modal_loop`): the plant's state is ``basis @ x``.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    input_names: list
    output_names: list
    i_f: int  # index of the friction input
    i_v: int  # index of the velocity output
    u_e: np.ndarray  # constant input vector, friction entry zero
    N0: np.ndarray  # orthonormal basis of the translation-invariant directions
    #: diagonal of the state scaling: the plant's state is ``scale * x`` (see
    #: :func:`balance`); the loop's matrices are those of the balanced realisation
    scale: np.ndarray | None = None
    #: the full change of coordinates when the loop is in another form than the
    #: balanced one (:func:`toolkit.analysis.loops.modal_loop`): the plant's state is
    #: ``basis @ x``; None: ``scale * x``
    basis: np.ndarray | None = None

    def to_plant(self, X):
        """States (rows of ``X``) in the plant's own coordinates.

        Parameters
        ----------
        X : ndarray, shape (k, n)
            States of the loop, one per row.
        """
        if self.basis is not None:
            return X @ self.basis.T
        return X * self.scale[None, :] if self.scale is not None else X

    def from_plant(self, x):
        """A state of the plant in the loop's coordinates.

        Parameters
        ----------
        x : ndarray, shape (n,)
            A state in the plant's own coordinates.
        """
        if self.basis is not None:
            return np.linalg.solve(self.basis, x)
        return x / self.scale if self.scale is not None else x

    @property
    def n(self):
        return self.A.shape[0]

    @property
    def b(self):
        return self.B[:, self.i_f]

    @property
    def c(self):
        return self.C[self.i_v]

    @property
    def cb(self):
        return float(self.c @ self.b)

    @property
    def g(self):
        """Constant drive of the exogenous inputs, B_e u_e."""
        return self.B @ self.u_e

    @property
    def dv(self):
        """Velocity feedthrough of the exogenous inputs, D_e u_e."""
        return float(self.D[self.i_v] @ self.u_e)

    def applied(self, x):
        """Applied torque Td (the torque the friction must balance to hold v' = 0).

        Parameters
        ----------
        x : ndarray
            A state of the loop, in its balanced coordinates.
        """
        return (self.c @ (self.A @ x + self.g)) / self.cb

    def velocity(self, x):
        return self.c @ x + self.dv

    @property
    def autonomous(self):
        """True when no exogenous input drives the loop (rest is an equilibrium)."""
        return not np.any(self.g) and self.dv == 0.0

    def steady_ramp(self, w):
        """Steady solution of x' = A x + w: x' constant in N0. Returns (x, x').

        Raises ``numpy.linalg.LinAlgError`` when there is none (a zero eigenvalue of A
        outside N0 that ``w`` drives: the velocity itself ramps).

        Parameters
        ----------
        w : ndarray
            The constant forcing of the states.
        """
        # the checks of one prediction ask for the same forcings again: solved once
        x, xd = steady_ramp(self.A, self.N0, np.asarray(w, dtype=float))
        return x.copy(), xd.copy()


@keywords
def balance(A, B, C, *, sweeps=30):
    """Diagonal state scaling that balances the realisation, in powers of two.

    Returns ``t`` such that ``A' = A * t / t[:, None]`` (``T^-1 A T``, ``T = diag(t)``),
    ``B' = B / t[:, None]``, ``C' = C * t`` has, state by state, the row of ``[A', B']``
    as large as the column of ``[A'; C']`` (Osborne's iteration, off-diagonal 2-norms).
    Powers of two keep the transformation exact, so a realisation differing only by a
    diagonal similarity gives the same balanced matrices up to powers of two.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    B : ndarray, shape (n, m)
        Input matrix.
    C : ndarray, shape (p, n)
        Output matrix.
    sweeps : int
        Most passes of Osborne's iteration over the states.

    Returns
    -------
    ndarray, shape (n,)
        The scaling ``t``, powers of two.
    """
    n = A.shape[0]
    t = np.ones(n)
    absA = np.abs(A) * (1.0 - np.eye(n))
    cols = np.ascontiguousarray(absA.T)
    # 2-norms as sqrt(x @ x), the arithmetic of numpy.linalg.norm without its overhead
    b = [math.sqrt(B[i] @ B[i]) for i in range(n)]
    CT = np.ascontiguousarray(np.asarray(C, dtype=float).T)
    c_ = [math.sqrt(CT[i] @ CT[i]) for i in range(n)]
    for _ in range(sweeps):
        done = True
        for i in range(n):
            row = absA[i] * t / t[i]
            col = cols[i] * t[i] / t
            r = math.hypot(math.sqrt(row @ row), b[i] / t[i])
            c = math.hypot(math.sqrt(col @ col), c_[i] * t[i])
            if r == 0.0 or c == 0.0:
                continue
            f = 2.0 ** round(0.5 * math.log2(r / c))
            if f != 1.0:
                t[i] *= f
                done = False
        if done:
            break
    return t


@keywords
class Flow:
    """Affine flow x' = A x + w with exact propagation and first-event search.

    The event functions are affine, ``G_i(x) = rows[i] @ [x, 1]``; an event is the first
    ``t > 0`` at which any of them becomes <= 0. They are bracketed on a grid of step
    ``h`` of the exact solution (the grid propagates with one precomputed matrix
    exponential, no integration error) and located by Brent's method on the exact
    solution ``expm(M t) [x, 1]``.

    Parameters
    ----------
    A : (n, n) ndarray
        The state matrix.
    w : (n,) ndarray
        The constant forcing.
    rows : (k, n + 1) array_like
        The event functions' rows, one per event function.
    h : float
        The grid step of the event search, s.
    powers : tuple, optional
        The grid's powers of the flow, as :meth:`pair` makes them for flows that share
        ``A`` (default: computed here).
    """

    #: states above which the looser propagators (``propagator(rough=True)``) serve
    rough_from = _ROUGH_FROM

    def __init__(self, A, w, rows, h, *, powers=None):
        n = A.shape[0]
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = w
        self.M = M
        self.h = float(h)
        self.rows = np.atleast_2d(np.asarray(rows, dtype=float))
        self._fine = None  # expm(M h 2^-j), j = 1.._BITS: made when first needed
        # Eh^(2^j) (Eh = expm(M h)) for the binary digits of a whole number of grid steps
        # below _CHUNK, and Eh^_CHUNK; the event rows are carried along the grid on their
        # own (rows @ Eh^(k+1), m rows of n + 1), so no power of Eh is stored for each
        # step. Ed^(2^j) (Ed = expm(M delta)) for the binary digits of a whole number of
        # sub-steps below _SUB (a few squarings instead of every power: n^3 each)
        bp, EK, sp = _grid_powers(M, h) if powers is None else powers
        self.binary = tuple(bp)  # the powers themselves (kept read-only), not a copy
        self.EK = EK
        # R[k] = rows @ Eh^(k+1), kept as one (K m, n + 1) matrix: a single matrix-vector
        # product gives every grid value (a stack of K small products costs 4 x more)
        self.R = carried_rows(self.rows, powers=bp, K=_CHUNK).reshape(-1, n + 1)
        self.delta = h / _SUB
        # the event rows carried along the sub-grid on their own, as on the grid
        self.sub_binary = tuple(sp)
        # Rsub[k] = rows @ expm(M (k+1) delta), as one (_SUB m, n + 1) matrix
        self.Rsub = carried_rows(self.rows, powers=sp, K=_SUB).reshape(-1, n + 1)
        # Taylor series on a sub-interval: with ||A|| delta <= 2, 32 terms leave < 1e-25
        # (the drive column w only enters linearly: the A block decides)
        self.taylor_ok = np.abs(A).sum(axis=0).max() * self.delta <= 2.0
        # Taylor coefficients of the event functions, rows[i] @ M^k / k! (k < _TAYLOR):
        # G_i(x(tau)) = sum_k tau^k (row_taylor[i, k] @ x) on a sub-interval
        if self.taylor_ok:
            rt = np.empty((self.rows.shape[0], _TAYLOR, n + 1))
            rt[:, 0] = self.rows
            for k in range(1, _TAYLOR):
                rt[:, k] = (rt[:, k - 1] @ M) / k
            self.row_taylor = rt

    @classmethod
    def pair(cls, A, ws, rows, h):
        """Flows ``x' = A x + w`` of one ``A`` and several forcings ``ws`` (the slips of
        both directions), whose grid powers come from one augmented matrix
        ``[[A, w_1, w_2, ...], [0, 0, ...]]``: its exponential holds each flow's (the
        block of ``A`` and the column of its ``w``), so that the squarings are shared.

        Parameters
        ----------
        A : (n, n) ndarray
            The state matrix.
        ws : list of (n,) ndarray
            The constant forcings, one per flow.
        rows : list of (k, n + 1) array_like
            The event functions' rows of each flow.
        h : float
            The grid step of the event search, s.

        Returns
        -------
        list of Flow
            One per forcing, in order.
        """
        n, m = A.shape[0], len(ws)
        M = np.zeros((n + m, n + m))
        M[:n, :n] = A
        for i, w in enumerate(ws):
            M[:n, n + i] = w
        bp, EK, sp = _grid_powers(M, h)
        out = []
        for i, (w, r) in enumerate(zip(ws, rows, strict=True)):
            ix = np.ix_(np.r_[:n, n + i], np.r_[:n, n + i])
            out.append(cls(A, w, r, h, powers=([E[ix] for E in bp], EK[ix],
                                               [E[ix] for E in sp])))
        return out

    def propagator(self, t, *, rough=False):
        """``expm(M t)``, the flow over ``t`` seconds, for any number of different ``t``.

        For a large flow (more than ``_PADE_FROM`` states) whose ``A`` has a
        well-conditioned eigenvector basis (1-norm condition at most ``_MODAL_COND``)
        and distinct eigenvalues, ``A = V diag(lam) V^{-1}`` is computed once and every
        ``t`` costs two real matrix products: ``e^{A t} = V diag(e^{lam t}) V^{-1}`` and
        the forcing column ``V diag((e^{lam t} - 1) / lam) V^{-1} w``, instead of a Pade
        approximant with a dozen squarings for a long phase. Otherwise (a small flow,
        a stick phase whose held velocity makes ``A`` defective) it is :func:`expm`.
        The two agree to about ``1e-16`` times that condition number times the growth
        of the exponential's squarings (``tests/analysis/test_propagator.py``).

        ``rough`` (for the Newton steps of a search, whose fixed point the map alone
        decides): the eigendecomposition serves up to a condition of ``_ROUGH_COND``,
        and a large flow (over ``_ROUGH_FROM`` states) defective only at a few
        eigenvalues near zero (a stick phase) propagates the same way by the
        block-diagonal form of ``toolkit.analysis._propagators.held_form`` (its
        modes, and that small block by its own exponential): about ``1e-12`` of the
        largest entry instead of ``1e-14`` (measured on the structural models), each
        duration one matrix product instead of a Pade approximant.

        Parameters
        ----------
        t : float
            The duration, s.
        rough : bool
            Accept the looser forms above (Newton steps), not only the eigenvector
            basis of condition up to ``_MODAL_COND``; for flows of more than
            ``_ROUGH_FROM`` states (smaller ones keep the strict forms).
        """
        rough = rough and self.M.shape[0] - 1 > self.rough_from
        modal = self._modal(rough=rough)
        if modal is None:
            held = self._held() if rough else None
            return expm(self.M * t) if held is None else held_propagator(held, t)
        lam, V, W, Ww, real = modal
        n = lam.size
        lt = lam * t
        g = integral_factor(lam, t)
        E = np.zeros((n + 1, n + 1))
        if real is None:
            Ve = V * np.exp(lt)[None, :]
            E[:n, :n] = Ve.real @ W.real - Ve.imag @ W.imag
        else:
            # the real modal basis Q: e^{A t} = (Q e^{B t}) Q^{-1}, one real product
            Q, Qinv, re, lead, follow = real
            E[:n, :n] = modal_columns(Q, lam, re, lead, follow, t) @ Qinv
        E[:n, n] = (V @ (g * Ww)).real
        E[n, n] = 1.0
        return E

    def _modal(self, rough=False):
        """The eigendecomposition of a large flow (made once) when its basis's 1-norm
        condition is at most ``_MODAL_COND`` (``_ROUGH_COND`` if ``rough``), else None."""
        if "_modal_form" not in self.__dict__:
            # made in locals and stored whole at the end (the condition first): a phase
            # on the other thread that asks meanwhile makes the same form, instead of
            # finding a half-made one and taking another propagator
            form, best = None, math.inf
            n = self.M.shape[0] - 1
            try:
                # kept between the runs on this matrix
                lam, V, W = eigenbasis(self.M[:n, :n]) if n > _PADE_FROM else (None,) * 3
            except np.linalg.LinAlgError:
                lam = None
            if lam is not None:
                cond = np.abs(V).sum(axis=0).max() * np.abs(W).sum(axis=0).max()
                if np.isfinite(cond) and cond <= _ROUGH_COND and distinct(lam):
                    form, best = (lam, V, W, W @ self.M[:n, n], real_basis(lam, V)), cond
            self._modal_cond = best
            self._modal_form = form
        return self._modal_form if self._modal_cond <= (
            _ROUGH_COND if rough else _MODAL_COND) else None

    def sample_form(self):
        """The modal form the samples of a phase are drawn from
        (``toolkit.analysis._propagators.modal_samples``): the eigenvector basis of a
        flow of more than ``rough_from`` states (up to the condition ``_ROUGH_COND``),
        or its held form; None for a smaller flow or when neither applies."""
        n = self.M.shape[0] - 1
        if n <= self.rough_from:
            return None
        modal = self._modal(rough=True)
        if modal is None:
            return self._held()
        lam, _, _, _, real = modal
        if real is None:
            return None
        Q, Qinv, re, lead, follow = real
        if not hasattr(self, "_sample_p"):
            self._sample_p = Qinv @ self.M[:n, n]
        return Q, Qinv, lam, re, lead, follow, np.zeros((0, 0)), self._sample_p

    def _held(self):
        """The form of a large flow whose eigenvalues near zero are defective (a stick
        phase: the held velocity): ``toolkit.analysis._propagators.held_form``, made
        once; None when it does not apply."""
        if not hasattr(self, "_held_form"):
            n = self.M.shape[0] - 1
            self._held_form = (held_form(self.M[:n, :n], self.M[:n, n], max_cond=_MODAL_COND)
                               if n > _ROUGH_FROM else None)
        return self._held_form

    def _root_in(self, xl, i, width):
        """First root of event ``i``, rows[i] @ x(tau), in (0, width] from state xl, where
        it is positive (:func:`_bracketed_root`, which also takes a bracket whose ends
        differ from the grid's only by rounding)."""
        if self.taylor_ok and width <= self.delta * (1 + 1e-12):
            coef = self.row_taylor[i] @ xl
            powers = np.arange(_TAYLOR)

            def f(tau):
                return (tau**powers) @ coef

            tau = _bracketed_root(f, width, 1e-14)
            return tau, self.taylor(xl, tau)

        row = self.rows[i]

        def g(tau):
            return row @ self.at(xl, tau)

        tau = _bracketed_root(g, width, 1e-13)
        return tau, self.at(xl, tau)

    def steps(self, xa, k):
        """``Eh^k @ xa`` for 0 <= k < _CHUNK grid steps, by the binary digits of k.

        Parameters
        ----------
        xa : ndarray
            An augmented state ``[x, 1]``.
        k : int
            The number of grid steps.
        """
        return binary_power(self.binary, xa=xa, k=k)

    def sub_steps(self, xa, k):
        """``expm(M k delta) @ xa`` for 0 <= k < _SUB sub-steps, by the binary digits of k.

        Parameters
        ----------
        xa : ndarray
            An augmented state ``[x, 1]``.
        k : int
            The number of sub-steps.
        """
        return binary_power(self.sub_binary, xa=xa, k=k)

    @property
    def fine(self):
        if self._fine is None:
            self._fine = np.array([expm(self.M * (self.h * 2.0**-j))
                                   for j in range(1, _BITS + 1)])
        return self._fine

    def taylor(self, xa, tau):
        """``expm(M tau) @ xa`` by its Taylor series, for ``||A|| tau <= 2`` (32 terms
        leave < 1e-25 of the state).

        Parameters
        ----------
        xa : ndarray
            An augmented state ``[x, 1]``.
        tau : float
            The time, s.
        """
        out = np.array(xa, dtype=float)
        v = out
        for k in range(1, _TAYLOR):
            v = (self.M @ v) * (tau / k)
            out = out + v
            if v @ v <= 1e-36 * (out @ out):  # the term is below 1e-18 of the sum
                break
        return out

    def at(self, xa, t):
        """Exact state [x, 1] after time t >= 0 from xa.

        Composed from the precomputed exponentials: whole chunks and whole grid steps;
        then whole sub-steps ``delta`` and the Taylor series of the rest when the
        series converges on a sub-step, or else the binary digits of the remaining
        fraction of a step (resolution h 2**-48).

        Parameters
        ----------
        xa : ndarray
            An augmented state ``[x, 1]``.
        t : float
            The time, s, >= 0.
        """
        q = t / self.h
        nfull = int(math.floor(q))
        frac = q - nfull
        xa = np.asarray(xa, dtype=float)
        for _ in range(nfull // _CHUNK):
            xa = self.EK @ xa
        xa = self.steps(xa, nfull % _CHUNK)
        if self.taylor_ok:
            rem = max(0.0, frac * self.h)
            k = min(_SUB - 1, int(rem // self.delta))
            if k:
                xa = self.sub_steps(xa, k)
            tau = rem - k * self.delta
            return self.taylor(xa, tau) if tau > 0.0 else xa
        for j in range(_BITS):
            frac *= 2.0
            if frac >= 1.0:
                xa = self.fine[j] @ xa
                frac -= 1.0
            if frac == 0.0:
                break
        return xa

    def first_event(self, xa, tmax):
        """First event after t = 0 from the augmented state xa.

        Returns ``(t, xa_event, i)`` or ``None`` when no event occurs up to ``tmax``
        (searched in whole chunks of the grid, up to the end of the one holding tmax).

        Parameters
        ----------
        xa : ndarray
            An augmented state ``[x, 1]``.
        tmax : float
            The longest time searched, s.
        """
        h, t0 = self.h, 0.0
        xa = np.array(xa, dtype=float)
        while t0 <= tmax:
            vals = (self.R @ xa).reshape(_CHUNK, -1)  # (K, m): G at t0 + (k+1) h
            if vals.min() <= 0.0:  # (one reduction for the chunks without an event)
                j = int(np.argmax(vals.min(axis=1) <= 0.0))
                if j == 0:
                    xl, tl = xa, 0.0
                    gl = self.rows @ xa
                else:
                    xl, tl = self.steps(xa, j), j * h
                    gl = vals[j - 1]
                tr = (j + 1) * h
                if np.any(gl <= 0.0):  # only possible at the very start (G = 0 at t = 0)
                    found = False
                    tprev = tr
                    for i in range(1, 60):
                        tau = tr * 2.0**-i
                        xt = self.at(xa, tau)
                        if np.all(self.rows @ xt > 0.0):
                            xl, tl, tr, found = xt, tau, tprev, True
                            break
                        tprev = tau
                    if not found:
                        return t0, xa, int(np.argmin(self.rows @ xa))
                # sub-grid of the bracket, then the root on the first sub-interval hit
                # (the first crossing after tl lies within tl + h: the sub-grid covers it)
                width = tr - tl
                Gs = (self.Rsub @ xl).reshape(_SUB, -1)  # G at tl + (k+1) delta
                gmin = Gs.min(axis=1)
                k = int(np.argmax(gmin <= 0.0))
                if gmin[k] <= 0.0 and (k + 1) * self.delta <= width * (1 + 1e-9) + self.delta:
                    if k > 0:
                        xl, tl = self.sub_steps(xl, k), tl + k * self.delta
                    width, gr = self.delta, Gs[k]
                else:
                    gr = self.rows @ self.at(xl, width)
                best = None
                hits = np.flatnonzero(gr <= 0.0)
                if hits.size == 0:
                    # a graze: the grid's value at the bracket's end was <= 0, the same
                    # state propagated along another path is positive by a rounding
                    # error; the event is the row nearest zero, at the bracket's end
                    hits = [int(np.argmin(gr))]
                for i in hits:
                    tau, xe = self._root_in(xl, int(i), width)
                    if best is None or tau < best[0]:
                        best = (tau, xe, int(i))
                tau, xe, i = best
                return t0 + tl + tau, xe, i
            xa = self.EK @ xa
            t0 += _CHUNK * h
        return None


#: the grid powers of this many large flows are kept (the least recently used leaves
#: first): a search made again on the same loop and inputs finds them
_POWERS = Kept(3)


def _grid_powers(M, h):
    """The powers of a flow's exponentials that its event search uses (see
    :class:`Flow`): ``([Eh^(2^j)], Eh^_CHUNK, [Ed^(2^j)])``, ``Eh = expm(M h)`` and
    ``Ed = expm(M h / _SUB)``. For a large flow (over ``_PADE_FROM`` states) they are
    kept (``toolkit.analysis._propagators.Kept``, read-only), so that a search made
    again on the same loop does not repeat their O(n^3) products; the same numbers
    either way."""
    if M.shape[0] - 1 <= _PADE_FROM:
        return _grid_powers_of(M, h)
    return _POWERS.get(M, float(h), lambda: _grid_powers_of(M, h))


def _grid_powers_of(M, h):
    bp = doubling_powers(expm(M * h), K=_CHUNK)
    sp = doubling_powers(expm(M * (h / _SUB)), K=_SUB)
    return bp, bp[-1] @ bp[-1], sp


def _bracketed_root(f, width, xtol):
    """Root of ``f`` in [0, width], bracketed by the grid's values (``> 0`` at 0, ``<= 0``
    at ``width``). Where the event function only touches zero (a slip creeping to rest),
    ``f`` evaluated here may differ from the grid's by a rounding error: the event is
    then at the end that ``f`` already puts on the event's side, 0 or ``width``."""
    if f(0.0) <= 0.0:
        return 0.0
    if f(width) > 0.0:
        return width
    return brentq(f, 0.0, width, xtol=xtol * width, rtol=4 * np.finfo(float).eps)


@keywords
def carried_rows(rows, *, powers, K):
    """``R[k] = rows @ E^(k+1)`` for k < K (a power of two), from ``powers[j] =
    E^(2^j)``: by doubling, ``R[s:2s] = R[:s] @ E^s``.

    Parameters
    ----------
    rows : ndarray, shape (r, m)
        The rows carried (event functions on the augmented state).
    powers : list of ndarray
        ``E^(2^j)`` (:func:`doubling_powers` for ``K``).
    K : int
        A power of two: the steps.

    Returns
    -------
    ndarray, shape (K, r, m)

    See Also
    --------
    doubling_powers : the powers.
    """
    R = np.empty((K,) + rows.shape)
    R[0] = rows @ powers[0]
    s, j = 1, 0
    while s < K:
        R[s:2 * s] = R[:s] @ powers[j]
        s *= 2
        j += 1
    return R
