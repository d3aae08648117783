"""The hybrid flow of a loop with Coulomb friction and stiction: stick and slip phases
joined by their switching rules, stepped from one event to the next.

:class:`HybridLoop` advances the exact phase flows of :mod:`toolkit.analysis.orbit`
(:class:`~toolkit.analysis.orbit.Flow`) across the events of the friction law: a slip
ends when the velocity returns to zero, a stick ends when the applied torque reaches the
breakaway level ``Ts``. :func:`sample_segment` samples one phase for plotting. The exact
limit-cycle method (:mod:`toolkit.analysis.exact`) shoots with it.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (friction law), eq. 5-7 (stick torque, here in its
   continuous form).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from enum import Enum

import numpy as np

from toolkit.analysis._extended import EXTENDED_AVAILABLE, EXTENDED_UPTO, extended_jacobian
from toolkit.analysis._propagators import modal_samples
from toolkit.analysis.orbit import Flow, Loop, expm
from toolkit.core.signature import keywords
from toolkit.linear.eigen import eigenvalues

__all__ = ["PhaseEnd", "Segment", "HybridLoop", "sample_segment", "phase_map"]

#: states from which the phases' transition matrices (:meth:`HybridLoop.jacobian`) and
#: samples (the exact orbit's) are computed on two threads: each is a few O(n^3) matrix
#: products, which numpy and LAPACK run without the interpreter's lock
_THREADED_FROM = 64


@keywords
def phase_map(fn, items, *, n):
    """``fn(item)`` for each item, in order (an iterator): on two threads for a loop of
    ``n >= _THREADED_FROM`` states and a machine of two cores or more, else in turn.
    Each call is the same computation either way: the results do not depend on it.

    Parameters
    ----------
    fn : callable
        The work of one item (a phase).
    items : iterable
        The items.
    n : int
        The loop's states.
    """
    items = list(items)
    if n < _THREADED_FROM or len(items) < 2 or (os.cpu_count() or 1) < 2:
        yield from map(fn, items)
        return
    with ThreadPoolExecutor(2) as pool:
        yield from pool.map(fn, items)


# the signature numpydoc reads for an enum is Enum's functional API (value, names,
# module, ...), not parameters of this class: its members are looked up by value
class PhaseEnd(Enum):  # numpydoc ignore=PR01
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
    """One phase of an orbit: a stick, or a slip in one direction.

    Parameters
    ----------
    kind : {"stick", "slip"}
        The phase.
    sign : int
        The slip's direction, +1 or -1 (0 for a stick).
    x0 : ndarray
        The state at the start of the phase, in the loop's balanced coordinates.
    duration : float
        The phase's length, s.
    """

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
    hysteresis : float
        Half-width ``c`` of a relay's hysteresis, rad/s (0: none). With it the relay
        (``switching``) reverses a slip of sign ``s`` when ``s v`` falls to ``-c``, not
        at zero velocity.
    """

    def __init__(self, loop: Loop, *, Tc: float, Ts: float, grid_step=None,
                 max_phase_time=None, band=0.0, switching=False, hysteresis=0.0):
        self.loop = loop
        self.band = float(band)
        self.hysteresis = float(hysteresis)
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
            #: ``(u, v)`` with ``reset = I - outer(u, v)`` (a rank-one projection)
            self.reset_factors = (c / (c @ c), c)
            self.A_stick, self.w_stick = A, g
            self.q, self.q0 = np.zeros(n), 0.0
        else:
            cb = loop.cb
            P = np.eye(n) - np.outer(b, c) / cb
            self.reset = P
            self.reset_factors = (b / cb, c)
            self.A_stick = P @ A
            self.w_stick = P @ g
            self.q = c @ A / cb  # Td = q x + q0
            self.q0 = float(c @ g) / cb
        cA, cg = self.q, self.q0
        lam = np.concatenate([eigenvalues(A), eigenvalues(self.A_stick)])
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
        # (one A: the grid powers of both directions from one augmented exponential)
        self.slip = dict(zip((1, -1), Flow.pair(
            A, [g - s * self.Tc * b for s in (1, -1)],
            [np.append(s * c, s * loop.dv - self.band + self.hysteresis)[None, :]
             for s in (1, -1)], self.h), strict=True))
        rows = np.array([np.append(-cA, self.Ts - cg), np.append(cA, self.Ts + cg)])
        self.stick = Flow(self.A_stick, self.w_stick, rows, self.h)

    # --- one event: from a zero-velocity state to the next zero-velocity state ---------
    def section_level(self, s):
        """The velocity at which a slip of sign ``s`` ends: 0, or ``-s c`` for a relay
        with hysteresis ``c``.

        Parameters
        ----------
        s : int
            The slip's direction.
        """
        return -s * self.hysteresis

    def to_section(self, x, s=0):
        """Project onto the section v = 0 (``v = -s c`` for a relay with hysteresis,
        after a slip of sign ``s``): along the friction input direction (the stuck
        manifold of a relative-degree-one loop), orthogonally for a switching relay.

        Parameters
        ----------
        x : ndarray
            A state of the loop, in its balanced coordinates.
        s : int
            The direction of the slip that ended at ``x`` (for the hysteresis).
        """
        lp = self.loop
        if self.switching:
            if self.hysteresis:
                return x - lp.c * ((lp.velocity(x) - self.section_level(s)) / (lp.c @ lp.c))
            return x - lp.c * ((lp.velocity(x)) / (lp.c @ lp.c))
        return x - lp.b * (lp.velocity(x) / lp.cb)

    def leaving_sign(self, x):
        """Direction of the slip that leaves the section at x (switching relay), or 0.

        The sign s for which the velocity under the flow of slip s starts with the sign
        s: the first of its time derivatives that is not rounding noise decides (the
        relative degree of the loop, at most n). 0 when neither or both signs qualify.

        Parameters
        ----------
        x : ndarray
            A state on the section, in the loop's balanced coordinates.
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

        Parameters
        ----------
        x : ndarray
            A state on the section, in the loop's balanced coordinates.
        prev : int
            The direction of the slip that ended at ``x`` (0: none).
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
        ev = self.slip_event(xa, s)
        if ev is None:
            segs.append(Segment("slip", s, xa[:-1], self.tmax))
            return PhaseEnd.SLIDING, xa[:-1], segs
        tau, xa_e = ev
        if self.switching and not tau > 0:
            return PhaseEnd.GRAZING, xa[:-1], segs
        segs.append(Segment("slip", s, xa[:-1], tau))
        return PhaseEnd.SECTION, self.to_section(xa_e[:-1], s), segs

    def start(self, x0):
        """From an arbitrary state to the first zero-velocity state.

        Returns ``(end, x, segments)`` as :meth:`advance`.

        Parameters
        ----------
        x0 : ndarray
            A state of the loop, in its balanced coordinates.
        """
        v = self.loop.velocity(x0)
        if v == 0.0:
            return PhaseEnd.SECTION, x0, []
        s = 1 if v > 0 else -1
        ev = self.slip_event(np.append(x0, 1.0), s)
        if ev is None:
            return PhaseEnd.SLIDING, x0, [Segment("slip", s, x0, self.tmax)]
        tau, xa_e = ev
        return PhaseEnd.SECTION, self.to_section(xa_e[:-1], s), [Segment("slip", s, x0, tau)]

    def jacobian(self, segs, *, modal=True):
        """Jacobian of the map from the first segment's start to the last one's end.

        Exact (no differencing): each phase contributes its transition matrix
        ``e^{A_i tau_i}``; each event at which the flow changes contributes the saltation
        matrix ``S = R + (f+ - R f-) grad g^T / (grad g . f-)`` (``R`` the Jacobian of the
        reset: the projection onto ``v = 0`` at the end of a slip, the identity at a
        breakaway; ``f-``, ``f+`` the vector fields before and after; ``g`` the event
        function). The last event ends the map on the section: there the variation of
        the event time projects onto it, ``S = R (I - f- grad g^T / (grad g . f-))``.

        Parameters
        ----------
        segs : list of Segment
            The phases, in order, each starting where the one before ended.
        modal : bool or {"rough"}
            Whether large flows propagate by their eigendecomposition
            (:meth:`toolkit.analysis.orbit.Flow.propagator`: one per flow for every
            phase) or every transition by :func:`toolkit.analysis.orbit.expm`;
            ``"rough"``: by the propagator's looser forms too (a Newton step's
            Jacobian).
        """
        lp = self.loop
        n = lp.n
        u_r, v_r = self.reset_factors
        J = None
        # the phases' transitions are independent of each other: two at a time for a
        # large loop of the affine flows (a subclass's may hold state: in turn)
        affine = type(self).transition is HybridLoop.transition
        trans = phase_map(lambda sg: self.transition(sg, modal=modal), segs,
                          n=n if affine else 0)
        for i, (sg, (Phi, xm, fm)) in enumerate(zip(segs, trans, strict=True)):
            if sg.kind == "slip":
                grad, reset = sg.sign * lp.c, True
            else:
                grad, reset = (-self.q if self.q @ xm + self.q0 > 0 else self.q), False
            den = grad @ fm
            # S @ (Phi @ J) without forming S: the reset R = I - u_r v_r^T (a slip's end)
            # or I, and S a rank-one update of it: O(n^2) on the product, one matrix
            # product per phase
            X = Phi if J is None else Phi @ J
            gX = grad @ X
            if i + 1 < len(segs):
                fp = self.field_at_start(segs[i + 1])
                Rfm = fm - u_r * (v_r @ fm) if reset else fm
                out = X - np.outer(u_r, v_r @ X) if reset else X.copy()
                out += np.outer((fp - Rfm) / den, gX)
            else:
                out = X - np.outer(fm / den, gX)
                if reset:
                    out -= np.outer(u_r, v_r @ out)
            J = out
        return np.eye(n) if J is None else J

    def fixed_point_jacobian(self, segs, U):
        """The Jacobian of the map over ``segs`` at its fixed point, for the
        multipliers: the phases propagated again in extended precision, the fixed
        point polished there by a Newton step on the section's coordinates ``U``
        (:func:`toolkit.analysis._extended.extended_jacobian`). None for a loop of more
        than ``EXTENDED_UPTO`` states, for phases that are not affine (a subclass's),
        where ``numpy.longdouble`` is no more precise than double, or when an event
        time would not polish: then :meth:`jacobian` serves.

        Parameters
        ----------
        segs : list of Segment
            The phases of one period, from a state on the section to the next.
        U : ndarray, shape (n, m)
            Orthonormal coordinates on the section (modulo the invariant directions).
        """
        if (type(self).transition is not HybridLoop.transition or not segs
                or self.loop.n > EXTENDED_UPTO or not EXTENDED_AVAILABLE):
            return None
        return extended_jacobian(self, segs, U)

    # --- the phase flows: affine here; a subclass may give the slip another law ------
    def slip_event(self, xa, s):
        """The end of a slip of sign ``s`` from the augmented state ``xa``: ``(tau,
        xa_end)``, or None when it does not end within ``tmax``.

        Parameters
        ----------
        xa : ndarray
            The augmented state ``[x, 1]`` at the start of the slip.
        s : int
            The slip's direction, +1 or -1.
        """
        ev = self.slip[s].first_event(xa, self.tmax)
        return None if ev is None else ev[:2]

    def transition(self, seg, *, modal=False):
        """``(Phi, x_end, f_end)`` of a phase: its transition matrix, its end state and
        the vector field there.

        Parameters
        ----------
        seg : Segment
            The phase.
        modal : bool or {"rough"}
            Propagate a large flow by its eigendecomposition (one per flow, serving
            every phase) instead of a matrix exponential per phase; ``"rough"``: by the
            propagator's looser forms too.
        """
        n = self.loop.n
        fl = self.flow_of(seg)
        E = (fl.propagator(seg.duration, rough=modal == "rough") if modal
             else expm(fl.M * seg.duration))
        A, w = fl.M[:n, :n], fl.M[:n, n]
        xm = E[:n, :n] @ seg.x0 + E[:n, n]
        return E[:n, :n], xm, A @ xm + w

    def field_at_start(self, seg):
        """The vector field at the start of a phase.

        Parameters
        ----------
        seg : Segment
            The phase.
        """
        n = self.loop.n
        fn = self.flow_of(seg)
        return fn.M[:n, :n] @ seg.x0 + fn.M[:n, n]

    def sample(self, seg, npts):
        """``(t, X)``: the states of a phase at ``npts`` evenly spaced times.

        Parameters
        ----------
        seg : Segment
            The phase.
        npts : int
            Samples, both ends included.
        """
        return sample_segment(self.flow_of(seg), x0=seg.x0, duration=seg.duration, npts=npts)

    def flow_of(self, seg):
        return self.stick if seg.kind == "stick" else self.slip[seg.sign]

    def friction_along(self, seg, X):
        """Friction torque T along a segment's states X (rows).

        Parameters
        ----------
        seg : Segment
            The phase.
        X : ndarray
            The states along it, one per row.
        """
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
    form = flow.sample_form() if isinstance(flow, Flow) else None
    if form is not None:  # a large flow: its modes, each on its own (about 1e-12)
        return t, modal_samples(form, x0, t)
    dt = t[1] - t[0]
    E = expm(flow.M * dt)
    # blk powers of E cost blk (n+1)^3, the block starts npts / blk (n+1)^2: balanced
    # near blk = sqrt(npts / (n+1)), three times that for the starts' matrix-vector
    # products, which run about three times slower per operation than a matrix product
    # (memory-bound); the samples are one product of (n+1)^2 npts
    blk = int(min(64, max(1, round(math.sqrt(3.0 * npts / n1)))))
    # the transposed powers side by side, (E^k)^T as columns k n1 .. (k+1) n1: the
    # samples of a block start x_b are the row x_b^T [E^0^T, E^1^T, ...], so that one
    # product of the starts (rows) with them lays the samples out in time order, row
    # by row, with no copy
    pwT = np.empty((n1, blk, n1))
    cur = np.eye(n1)
    for k in range(blk):
        pwT[:, k, :] = cur.T
        cur = E @ cur
    Eblk = cur
    # the state at the start of every block first (one matrix-vector product each),
    # then all the samples at once as one matrix-matrix product: x_b^T (E^k)^T
    nb = -(-npts // blk)
    starts = np.empty((nb, n1))
    xa = np.append(x0, 1.0)
    for b in range(nb):
        starts[b] = xa
        xa = Eblk @ xa
    out = (starts @ pwT.reshape(n1, blk * n1)).reshape(nb * blk, n1)
    return t, out[:npts, :-1]
