"""Exact stick-slip orbits of a linear loop with Coulomb friction and stiction.

The loop is piecewise affine: in a slip phase the friction is the constant
``-Tc sgn v``; in a stick phase the velocity is held at zero and the friction balances
the applied torque. With the exogenous inputs held constant, every phase is an affine
flow ``x' = A x + w`` solved exactly by the matrix exponential of the augmented matrix
``[[A, w], [0, 0]]``; event times come from root-finding on that exact solution. There
is no time stepping anywhere. The public entry points are in :mod:`toolkit.limitcycle`.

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
import scipy.linalg as la
from scipy.optimize import brentq

_CHUNK = 256  # grid points tested per vectorised step of the event search
_SUB = 64  # sub-grid points per grid step when a crossing is bracketed
_TAYLOR = 32  # Taylor terms of the exact solution on a sub-interval
_BITS = 48  # binary digits of a fraction of the grid step (resolution h / 2**48)


def expm(M):
    """Matrix exponential by scaling and squaring of a Taylor series (numpy only).

    The argument is scaled to 1-norm <= 1/2, where 20 Taylor terms leave a truncation
    error below 1e-25; then squared back. Used instead of ``scipy.linalg.expm`` so that
    the many small exponentials of the event search run in numpy's matrix product
    without the threaded LAPACK overhead of the Pade solver (milliseconds per call on a
    loaded machine against microseconds here).
    """
    M = np.asarray(M, dtype=float)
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


@dataclass
class Loop:
    """The plant's matrices split for the friction law (see :func:`loop_from_plant`)."""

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

    def steady_ramp(self, w):
        """Steady solution of x' = A x + w: x' constant in N0. Returns (x, x')."""
        n, d0 = self.n, self.N0.shape[1]
        if d0 == 0:
            x = np.linalg.solve(self.A, -w)
            return x, np.zeros(n)
        M = np.hstack([self.A, -self.N0])
        sol = np.linalg.lstsq(M, -w, rcond=None)[0]
        x = sol[:n]
        x = x - self.N0 @ (self.N0.T @ x)
        return x, self.N0 @ sol[n:]


def invariant_directions(A, c, tol):
    """Directions d with A d = 0 and c d = 0, and the count of zero eigenvalues of A."""
    n = A.shape[0]
    scale = max(1.0, np.linalg.norm(A, 2))
    lam = np.linalg.eigvals(A)
    n_zero = int(np.sum(np.abs(lam) <= tol * scale))
    nullA = la.null_space(A, rcond=tol)
    nullAc = la.null_space(np.vstack([A, c[None, :]]), rcond=tol)
    return nullA.reshape(n, -1), nullAc.reshape(n, -1), n_zero, lam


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
        self.fine = np.array([expm(M * (h * 2.0**-j)) for j in range(1, _BITS + 1)])
        pw = np.empty((_CHUNK, n + 1, n + 1))
        cur = np.eye(n + 1)
        for k in range(_CHUNK):
            cur = Eh @ cur
            pw[k] = cur
        self.powers = pw  # powers[k] = Eh^(k+1)
        self.R = np.einsum("mi,kij->kmj", self.rows, pw)  # rows @ Eh^(k+1)
        self.EK = pw[-1]
        self.delta = h / _SUB
        Ed = expm(M * self.delta)
        sub = np.empty((_SUB, n + 1, n + 1))
        cur = np.eye(n + 1)
        for k in range(_SUB):
            cur = Ed @ cur
            sub[k] = cur
        self.sub = sub  # sub[k] = expm(M (k+1) delta)
        # Taylor series on a sub-interval: with ||A|| delta <= 2, 32 terms leave < 1e-25
        # (the drive column w only enters linearly: the A block decides)
        self.taylor_ok = np.abs(A).sum(axis=0).max() * self.delta <= 2.0

    def _root_in(self, xl, row, width):
        """First root of row @ x(tau) in (0, width] from state xl, row @ xl > 0."""
        if self.taylor_ok and width <= self.delta * (1 + 1e-12):
            vk = np.empty((_TAYLOR, xl.size))
            vk[0] = xl
            for k in range(1, _TAYLOR):
                vk[k] = self.M @ vk[k - 1] / k
            coef = vk @ row
            powers = np.arange(_TAYLOR)

            def f(tau):
                return (tau**powers) @ coef

            tau = brentq(f, 0.0, width, xtol=1e-14 * width, rtol=4 * np.finfo(float).eps)
            return tau, (tau ** np.arange(_TAYLOR)) @ vk

        def g(tau):
            return row @ self.at(xl, tau)

        tau = brentq(g, 0.0, width, xtol=1e-13 * width, rtol=4 * np.finfo(float).eps)
        return tau, self.at(xl, tau)

    def at(self, xa, t):
        """Exact state [x, 1] after time t >= 0 from xa.

        Composed from the precomputed exponentials: whole chunks, whole grid steps, then
        the binary digits of the remaining fraction of a step (resolution h 2**-48).
        """
        q = t / self.h
        nfull = int(math.floor(q))
        frac = q - nfull
        xa = np.asarray(xa, dtype=float)
        for _ in range(nfull // _CHUNK):
            xa = self.EK @ xa
        if nfull % _CHUNK:
            xa = self.powers[nfull % _CHUNK - 1] @ xa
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

        Returns ``(t, xa_event, i)`` or ``None`` when no event occurs up to ``tmax``.
        """
        h, t0, first = self.h, 0.0, True
        xa = np.array(xa, dtype=float)
        while t0 <= tmax:
            vals = self.R @ xa  # (K, m): G at t0 + (k+1) h
            hit = np.flatnonzero((vals <= 0.0).any(axis=1))
            if hit.size:
                j = int(hit[0])
                if j == 0:
                    xl, tl = xa, 0.0
                    gl = self.rows @ xa
                else:
                    xl, tl = self.powers[j - 1] @ xa, j * h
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
                X = self.sub @ xl  # states at tl + (k+1) delta
                Gs = X @ self.rows.T
                khit = np.flatnonzero((Gs <= 0.0).any(axis=1))
                if khit.size and (khit[0] + 1) * self.delta <= width * (1 + 1e-9) + self.delta:
                    k = int(khit[0])
                    if k > 0:
                        xl, tl = X[k - 1], tl + k * self.delta
                    width, gr = self.delta, Gs[k]
                else:
                    gr = self.rows @ self.at(xl, width)
                best = None
                for i in np.flatnonzero(gr <= 0.0):
                    tau, xe = self._root_in(xl, self.rows[i], width)
                    if best is None or tau < best[0]:
                        best = (tau, xe, int(i))
                tau, xe, i = best
                return t0 + tl + tau, xe, i
            xa = self.EK @ xa
            t0 += _CHUNK * h
            first = False
        del first
        return None


@dataclass
class Segment:
    kind: str  # "stick" or "slip"
    sign: int  # slip direction (0 for stick)
    x0: np.ndarray  # state at the start of the phase
    duration: float


class HybridLoop:
    """The stick-slip hybrid system of one loop and one friction law."""

    def __init__(self, loop: Loop, Tc: float, Ts: float, grid_step=None, max_phase_time=None,
                 band=0.0):
        self.loop = loop
        self.band = float(band)
        self.Tc, self.Ts = float(Tc), float(Ts)
        A, b, c, cb, g = loop.A, loop.b, loop.c, loop.cb, loop.g
        n = loop.n
        P = np.eye(n) - np.outer(b, c) / cb
        self.A_stick = P @ A
        self.w_stick = P @ g
        cA = c @ A / cb
        cg = float(c @ g) / cb
        self.q = cA  # Td = q x + q0
        self.q0 = cg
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
        """Project onto the stuck manifold v = 0 along the friction input direction."""
        lp = self.loop
        return x - lp.b * (lp.velocity(x) / lp.cb)

    def advance(self, x):
        """From x on v = 0 to the end of the next slip.

        Returns ``(x_next, segments)`` or ``(status, segments)`` with status
        ``"stuck"`` (the applied torque never reaches Ts) or ``"sliding"`` (the slip never
        returns to zero velocity).
        """
        segs = []
        td = self.loop.applied(x)
        xa = np.append(x, 1.0)
        if abs(td) <= self.Ts:
            ev = self.stick.first_event(xa, self.tmax)
            if ev is None:
                segs.append(Segment("stick", 0, x, self.tmax))
                return "stuck", segs
            tau, xa_b, _ = ev
            if tau > 0:
                segs.append(Segment("stick", 0, x, tau))
            xa = xa_b
            td = self.loop.applied(xa[:-1])
        s = 1 if td > 0 else -1
        ev = self.slip[s].first_event(xa, self.tmax)
        if ev is None:
            segs.append(Segment("slip", s, xa[:-1], self.tmax))
            return "sliding", segs
        tau, xa_e, _ = ev
        segs.append(Segment("slip", s, xa[:-1], tau))
        return self.to_section(xa_e[:-1]), segs

    def start(self, x0):
        """From an arbitrary state to the first zero-velocity state."""
        v = self.loop.velocity(x0)
        if v == 0.0:
            return x0, []
        s = 1 if v > 0 else -1
        ev = self.slip[s].first_event(np.append(x0, 1.0), self.tmax)
        if ev is None:
            return "sliding", [Segment("slip", s, x0, self.tmax)]
        tau, xa_e, _ = ev
        return self.to_section(xa_e[:-1]), [Segment("slip", s, x0, tau)]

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
        Pr = np.eye(n) - np.outer(lp.b, lp.c) / lp.cb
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


def sample_segment(flow, x0, duration, npts):
    """States at npts evenly spaced times over [0, duration] (exact propagation)."""
    n1 = x0.size + 1
    t = np.linspace(0.0, duration, npts)
    if npts < 2 or duration <= 0:
        return t[:1], np.append(x0, 1.0)[None, :-1]
    dt = t[1] - t[0]
    E = expm(flow.M * dt)
    blk = 64
    pw = np.empty((blk, n1, n1))
    cur = np.eye(n1)
    for k in range(blk):
        pw[k] = cur
        cur = E @ cur
    Eblk = cur
    out = np.empty((npts, n1))
    xa = np.append(x0, 1.0)
    for i0 in range(0, npts, blk):
        m = min(blk, npts - i0)
        out[i0:i0 + m] = pw[:m] @ xa
        xa = Eblk @ xa
    return t, out[:, :-1]
