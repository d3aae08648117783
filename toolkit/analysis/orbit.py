"""Exact stick-slip orbits of a linear loop with Coulomb friction and stiction.

The loop is piecewise affine: in a slip phase the friction is the constant
``-Tc sgn v``; in a stick phase the velocity is held at zero and the friction balances
the applied torque. With the exogenous inputs held constant, every phase is an affine
flow ``x' = A x + w`` solved exactly by the matrix exponential of the augmented matrix
``[[A, w], [0, 0]]``; event times come from root-finding on that exact solution. There
is no time stepping anywhere. The public entry points are in :mod:`toolkit.analysis.limitcycle`.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (friction law), eq. 4 (plant), eq. 5-7 (stick torque,
   here in its continuous form).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.linalg import expm as _scipy_expm

from toolkit.core.roots import brentq
from toolkit.core.signature import keywords

__all__ = ["expm", "doubling_powers", "binary_power", "carried_rows", "Loop", "balance",
           "Flow", "PhaseEnd", "Segment", "HybridLoop", "sample_segment"]

_CHUNK = 256  # grid points tested per vectorised step of the event search
_SUB = 64  # sub-grid points per grid step when a crossing is bracketed
_TAYLOR = 32  # Taylor terms of the exact solution on a sub-interval
_BITS = 48  # binary digits of a fraction of the grid step (resolution h / 2**48)
_PADE_FROM = 64  # states from which expm uses scipy's Pade approximant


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
    :func:`toolkit.analysis.loops.loop_from_plant`)."""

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
        """Applied torque Td (the torque the friction must balance to hold v' = 0)."""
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
        """
        n, d0 = self.n, self.N0.shape[1]
        M = np.hstack([self.A, -self.N0]) if d0 else self.A
        sol = np.linalg.lstsq(M, -w, rcond=None)[0]
        resid = M @ sol + w
        if np.abs(resid).max(initial=0.0) > 1e-9 * (np.abs(M) @ np.abs(sol) + np.abs(w)).max():
            raise np.linalg.LinAlgError("no steady state: the input drives an integrator")
        x = sol[:n]
        if d0 == 0:
            return x, np.zeros(n)
        x = x - self.N0 @ (self.N0.T @ x)
        return x, self.N0 @ sol[n:]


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
    """

    def __init__(self, A, w, rows, h):
        n = A.shape[0]
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = w
        self.M = M
        self.h = float(h)
        self.rows = np.atleast_2d(np.asarray(rows, dtype=float))
        Eh = expm(M * h)
        self._fine = None  # expm(M h 2^-j), j = 1.._BITS: made when first needed
        # Eh^(2^j) for the binary digits of a whole number of grid steps below _CHUNK,
        # and Eh^_CHUNK; the event rows are carried along the grid on their own
        # (rows @ Eh^(k+1), m rows of n + 1), so no power of Eh is stored for each step
        bp = doubling_powers(Eh, K=_CHUNK)
        self.binary = np.array(bp)
        self.EK = bp[-1] @ bp[-1]
        # R[k] = rows @ Eh^(k+1), kept as one (K m, n + 1) matrix: a single matrix-vector
        # product gives every grid value (a stack of K small products costs 4 x more)
        self.R = carried_rows(self.rows, powers=bp, K=_CHUNK).reshape(-1, n + 1)
        self.delta = h / _SUB
        Ed = expm(M * self.delta)
        # Ed^(2^j) for the binary digits of a whole number of sub-steps below _SUB (a few
        # squarings instead of every power: n^3 each), and the event rows carried along
        # the sub-grid on their own, as on the grid
        sp = doubling_powers(Ed, K=_SUB)
        self.sub_binary = np.array(sp)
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
        """``Eh^k @ xa`` for 0 <= k < _CHUNK grid steps, by the binary digits of k."""
        return binary_power(self.binary, xa=xa, k=k)

    def sub_steps(self, xa, k):
        """``expm(M k delta) @ xa`` for 0 <= k < _SUB sub-steps, by the binary digits of k."""
        return binary_power(self.sub_binary, xa=xa, k=k)

    @property
    def fine(self):
        if self._fine is None:
            self._fine = np.array([expm(self.M * (self.h * 2.0**-j))
                                   for j in range(1, _BITS + 1)])
        return self._fine

    def taylor(self, xa, tau):
        """``expm(M tau) @ xa`` by its Taylor series, for ``||A|| tau <= 2`` (32 terms
        leave < 1e-25 of the state)."""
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


class PhaseEnd(Enum):
    """How one step of the hybrid flow (:meth:`HybridLoop.advance`) ended."""

    #: the slip returned to zero velocity: the state is on the section ``v = 0``
    SECTION = "section"
    #: the stick phase never ended: the applied torque stayed within ``Ts``
    STUCK = "stuck"
    #: the slip phase never returned to zero velocity
    SLIDING = "sliding"
    #: the switching is not transversal: the slip that should follow a zero crossing
    #: cannot leave ``v = 0`` (a grazing contact or a sliding mode of a loop whose
    #: friction does not act directly on the velocity)
    GRAZING = "grazing"


@keywords
@dataclass
class Segment:
    kind: str  # "stick" or "slip"
    sign: int  # slip direction (0 for stick)
    x0: np.ndarray  # state at the start of the phase
    duration: float


@keywords
class HybridLoop:
    """The stick-slip hybrid system of one loop and one friction law.

    Parameters
    ----------
    loop : Loop
        The split loop, its constant inputs included.
    Tc, Ts : float
        Coulomb and stiction levels, N m.
    grid_step : float, optional
        Grid step (s) on which event functions are bracketed; default pi / (8 w_max)
        with w_max the fastest oscillation of the slip and stick dynamics, and at most
        ``0.1 / |lambda|_min``.
    max_phase_time : float, optional
        Longest phase, s; default 60 / (slowest decay rate of the dynamics).
    band : float
        Velocity band at which a slip ends, rad/s (0: the continuous law).
    switching : bool
        True for a relay whose output does not act directly on the velocity: every zero
        crossing reverses the slip and nothing sticks.
    """

    def __init__(self, loop: Loop, *, Tc: float, Ts: float, grid_step=None,
                 max_phase_time=None, band=0.0, switching=False):
        self.loop = loop
        self.band = float(band)
        self.Tc, self.Ts = float(Tc), float(Ts)
        #: True for a relay whose output does not act directly on the velocity (relative
        #: degree above one, or ``C_v B_f < 0``): every zero crossing reverses the slip and
        #: nothing sticks. False: the stick-slip flow of a relative-degree-one loop.
        self.switching = bool(switching)
        A, b, c, g = loop.A, loop.b, loop.c, loop.g
        n = loop.n
        if self.switching:
            # no stick phase; the section reset is the orthogonal projection onto v = 0
            self.reset = np.eye(n) - np.outer(c, c) / (c @ c)
            self.A_stick, self.w_stick = A, g
            self.q, self.q0 = np.zeros(n), 0.0
        else:
            cb = loop.cb
            P = np.eye(n) - np.outer(b, c) / cb
            self.reset = P
            self.A_stick = P @ A
            self.w_stick = P @ g
            self.q = c @ A / cb  # Td = q x + q0
            self.q0 = float(c @ g) / cb
        cA, cg = self.q, self.q0
        lam = np.concatenate([np.linalg.eigvals(A), np.linalg.eigvals(self.A_stick)])
        mag = np.abs(lam)
        nz = lam[mag > 1e-9 * max(1.0, mag.max())]
        if grid_step is None:
            w_osc = np.abs(nz.imag).max(initial=0.0)
            slow = np.abs(nz).min(initial=1.0)
            h = 0.1 / slow
            if w_osc > 0:
                h = min(h, np.pi / (8.0 * w_osc))
            grid_step = h
        if max_phase_time is None:
            decay = np.abs(nz.real)
            decay = decay[decay > 1e-9 * max(1.0, mag.max())]
            slowest = decay.min() if decay.size else np.abs(nz).min(initial=1.0)
            max_phase_time = 60.0 / slowest
        self.h = float(grid_step)
        self.tmax = float(max_phase_time)
        # a slip ends when s v falls to the band (0 in the continuous limit)
        self.slip = {
            s: Flow(A, g - s * self.Tc * b, np.append(s * c, s * loop.dv - self.band)[None, :],
                    self.h)
            for s in (1, -1)
        }
        rows = np.array([np.append(-cA, self.Ts - cg), np.append(cA, self.Ts + cg)])
        self.stick = Flow(self.A_stick, self.w_stick, rows, self.h)

    # --- one event: from a zero-velocity state to the next zero-velocity state ---------
    def to_section(self, x):
        """Project onto the section v = 0: along the friction input direction (the stuck
        manifold of a relative-degree-one loop), orthogonally for a switching relay."""
        lp = self.loop
        if self.switching:
            return x - lp.c * ((lp.velocity(x)) / (lp.c @ lp.c))
        return x - lp.b * (lp.velocity(x) / lp.cb)

    def leaving_sign(self, x):
        """Direction of the slip that leaves the section at x (switching relay), or 0.

        The sign s for which the velocity under the flow of slip s starts with the sign
        s: the first of its time derivatives that is not rounding noise decides (the
        relative degree of the loop, at most n). 0 when neither or both signs qualify.
        """
        lp = self.loop
        ok = []
        for s in (1, -1):
            M = self.slip[s].M
            y = np.append(x, 1.0)
            sgn = 0
            for _ in range(lp.n + 1):
                y_next = M @ y
                val = lp.c @ y_next[:-1]
                noise = np.abs(lp.c) @ (np.abs(M[:-1]) @ np.abs(y))
                y = y_next
                if abs(val) > 1e-9 * noise:
                    sgn = 1 if val > 0 else -1
                    break
            if sgn == s:
                ok.append(s)
        return ok[0] if len(ok) == 1 else 0

    def advance(self, x, prev=0):
        """From x on v = 0 to the end of the next slip.

        ``prev`` is the direction of the slip that ended at x (0 if none): a switching
        relay reverses it. Returns ``(end, x_next, segments)``: ``end`` a
        :class:`PhaseEnd`; ``x_next`` the state on the section when ``end`` is
        ``PhaseEnd.SECTION``, else the last state reached.
        """
        segs = []
        xa = np.append(x, 1.0)
        if self.switching:
            s = -prev if prev else self.leaving_sign(x)
            if s == 0:
                return PhaseEnd.GRAZING, x, segs
        else:
            td = self.loop.applied(x)
            if abs(td) <= self.Ts:
                ev = self.stick.first_event(xa, self.tmax)
                if ev is None:
                    segs.append(Segment("stick", 0, x, self.tmax))
                    return PhaseEnd.STUCK, x, segs
                tau, xa_b, _ = ev
                if tau > 0:
                    segs.append(Segment("stick", 0, x, tau))
                xa = xa_b
                td = self.loop.applied(xa[:-1])
            s = 1 if td > 0 else -1
        ev = self.slip[s].first_event(xa, self.tmax)
        if ev is None:
            segs.append(Segment("slip", s, xa[:-1], self.tmax))
            return PhaseEnd.SLIDING, xa[:-1], segs
        tau, xa_e, _ = ev
        if self.switching and not tau > 0:
            return PhaseEnd.GRAZING, xa[:-1], segs
        segs.append(Segment("slip", s, xa[:-1], tau))
        return PhaseEnd.SECTION, self.to_section(xa_e[:-1]), segs

    def start(self, x0):
        """From an arbitrary state to the first zero-velocity state.

        Returns ``(end, x, segments)`` as :meth:`advance`.
        """
        v = self.loop.velocity(x0)
        if v == 0.0:
            return PhaseEnd.SECTION, x0, []
        s = 1 if v > 0 else -1
        ev = self.slip[s].first_event(np.append(x0, 1.0), self.tmax)
        if ev is None:
            return PhaseEnd.SLIDING, x0, [Segment("slip", s, x0, self.tmax)]
        tau, xa_e, _ = ev
        return PhaseEnd.SECTION, self.to_section(xa_e[:-1]), [Segment("slip", s, x0, tau)]

    def jacobian(self, segs):
        """Jacobian of the map from the first segment's start to the last one's end.

        Exact (no differencing): each phase contributes its transition matrix
        ``e^{A_i tau_i}``; each event at which the flow changes contributes the saltation
        matrix ``S = R + (f+ - R f-) grad g^T / (grad g . f-)`` (``R`` the Jacobian of the
        reset: the projection onto ``v = 0`` at the end of a slip, the identity at a
        breakaway; ``f-``, ``f+`` the vector fields before and after; ``g`` the event
        function). The last event ends the map on the section: there the variation of
        the event time projects onto it, ``S = R (I - f- grad g^T / (grad g . f-))``.
        """
        lp = self.loop
        n = lp.n
        Pr = self.reset
        J = np.eye(n)
        for i, sg in enumerate(segs):
            fl = self.flow_of(sg)
            E = expm(fl.M * sg.duration)
            A, w = fl.M[:n, :n], fl.M[:n, n]
            xm = E[:n, :n] @ sg.x0 + E[:n, n]
            fm = A @ xm + w
            if sg.kind == "slip":
                grad, R = sg.sign * lp.c, Pr
            else:
                grad, R = (-self.q if self.q @ xm + self.q0 > 0 else self.q), np.eye(n)
            den = grad @ fm
            if i + 1 < len(segs):
                nx = segs[i + 1]
                fn = self.flow_of(nx)
                fp = fn.M[:n, :n] @ nx.x0 + fn.M[:n, n]
                S = R + np.outer(fp - R @ fm, grad) / den
            else:
                S = R @ (np.eye(n) - np.outer(fm, grad) / den)
            J = S @ E[:n, :n] @ J
        return J

    def flow_of(self, seg):
        return self.stick if seg.kind == "stick" else self.slip[seg.sign]

    def friction_along(self, seg, X):
        """Friction torque T along a segment's states X (rows)."""
        if seg.kind == "slip":
            return np.full(X.shape[0], -self.Tc * seg.sign)
        return -(X @ self.q + self.q0)


@keywords
def sample_segment(flow, *, x0, duration, npts):
    """States at npts evenly spaced times over [0, duration] (exact propagation).

    Parameters
    ----------
    flow : Flow
        The phase's affine flow.
    x0 : ndarray, shape (n,)
        State at the start of the phase.
    duration : float
        Length of the phase, s.
    npts : int
        Samples, both ends included.

    Returns
    -------
    tuple
        ``(t, X)``: the times from the start, s, and the states, one row each.
    """
    n1 = x0.size + 1
    t = np.linspace(0.0, duration, npts)
    if npts < 2 or duration <= 0:
        return t[:1], np.append(x0, 1.0)[None, :-1]
    dt = t[1] - t[0]
    E = expm(flow.M * dt)
    # blk powers of E cost blk (n+1)^3, the block starts npts / blk (n+1)^2: balanced
    # near blk = sqrt(npts / (n+1)); the samples are one product of (n+1)^2 npts
    blk = int(min(64, max(1, round(math.sqrt(npts / n1)))))
    pw = np.empty((blk, n1, n1))
    cur = np.eye(n1)
    for k in range(blk):
        pw[k] = cur
        cur = E @ cur
    Eblk = cur
    # the state at the start of every block first (one matrix-vector product each),
    # then all the samples at once as one matrix-matrix product: E^k x_b for k < blk
    nb = -(-npts // blk)
    starts = np.empty((n1, nb))
    xa = np.append(x0, 1.0)
    for b in range(nb):
        starts[:, b] = xa
        xa = Eblk @ xa
    out = (pw.reshape(blk * n1, n1) @ starts).reshape(blk, n1, nb)
    out = out.transpose(2, 0, 1).reshape(nb * blk, n1)[:npts]
    return t, out[:, :-1]
