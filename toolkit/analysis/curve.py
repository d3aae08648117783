"""Stick-slip orbits of a linear loop with a Stribeck law: slip phases on the curve.

The Stribeck law (:class:`toolkit.friction.laws.Stribeck`) slides with the friction
``F(v) = g(v) sgn v + sigma2 v``, ``g(v) = Tc + (Ts - Tc) exp(-(|v|/vs)^delta)``, and
sticks as the paper's law does, up to ``g(0) = Ts``. Its stick phases are the affine
flows of :class:`toolkit.analysis.hybrid.HybridLoop`, solved exactly; its slip phases
are not affine, and :class:`CurveLoop` integrates them as ordinary differential equations
with an eighth-order Runge-Kutta method (``scipy.integrate.solve_ivp``, DOP853) at a
relative tolerance of 1e-12, the end of a slip (``v = 0``) located on the dense output
of the integrator. Their transition matrices (for the exact Jacobian of the return map
and the Floquet multipliers) come from the variational equation, integrated with them.
Nothing of the law is dropped: the curve and the viscous term act in every slip.

The exact method (:func:`toolkit.analysis.limitcycle.predict_limit_cycle`,
``method="exact"``) shoots with it as with the affine hybrid flow.

Assumptions made here: the exponent ``delta >= 1`` (the curve's slope at zero speed is
finite; for ``delta < 1`` it is infinite and the slip's flow is not Lipschitz there, so
the method refuses such a law), and the integrator's step is at most the event grid step
of the affine flows, so that a slip that returns to zero velocity between two steps is
not missed.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.analysis.hybrid import HybridLoop
from toolkit.analysis.loops import ZERO_TOL
from toolkit.core import checks as check
from toolkit.core.roots import brentq
from toolkit.core.signature import keywords
from toolkit.friction.laws import Stribeck
from toolkit.linear.eigen import eigenvalues


def _solve_ivp(*args, **kwargs):
    """``scipy.integrate.solve_ivp``, imported when a Stribeck slip is integrated."""
    # lazy: scipy.integrate loads scipy.optimize, which the commands that never meet
    # this law (the Karnopp design, the limit cycle) must not pay for at start-up
    from scipy.integrate import solve_ivp as solve

    return solve(*args, **kwargs)


__all__ = ["RTOL", "CurveLoop", "check_curve_law", "curve_sliding"]

#: relative tolerance of the slip phases' integration
RTOL = 1e-12


@keywords
def check_curve_law(law, *, method="exact") -> Stribeck:
    """The Stribeck law, checked for the exact method (``delta >= 1``).

    Parameters
    ----------
    law : Stribeck
        The law.
    method : str
        The method named in the refusal.

    Returns
    -------
    Stribeck
        The law itself.

    Raises
    ------
    ParameterError
        For ``delta < 1``: the curve's slope at zero speed is infinite.
    """
    if law.delta < 1.0:
        raise check.ParameterError(
            "friction.delta",
            f"friction.delta = {law.delta!r}: method={method!r} integrates the slip phases "
            f"of a Stribeck law with delta >= 1 only (for delta < 1 the curve's slope at "
            f"zero speed is infinite and the slip flow is not Lipschitz there); use the "
            f"reference simulator (toolkit.simulation.simulator.simulate)")
    return law


def _excess(law, u):
    """``exp(-(u/vs)^delta)`` for the speed ``u`` in the slip's direction (its smooth
    continuation slightly past zero for a whole exponent) and its derivative in u."""
    d, vs = law.delta, law.vs
    if d == round(d):
        q = (u / vs) ** int(d)
        dq = int(d) * (u / vs) ** (int(d) - 1) / vs
    else:
        au = abs(u)
        q = (au / vs) ** d
        dq = d * (au / vs) ** (d - 1) / vs * (1.0 if u >= 0 else -1.0)
    if q < -30.0:  # far past the end of the slip (a rejected trial step): no overflow
        return math.exp(30.0), 0.0
    e = math.exp(-q)
    return e, -dq * e


def _force(law, v, s):
    """``F = s g(v) + sigma2 v`` in a slip of sign ``s`` (N m), and ``dF/dv``."""
    e, de = _excess(law, s * v)
    F = s * (law.Tc + (law.Ts - law.Tc) * e) + law.sigma2 * v
    return F, (law.Ts - law.Tc) * de + law.sigma2


@keywords
class CurveLoop(HybridLoop):
    """The stick-slip hybrid system of a loop and a Stribeck law (slips on the curve).

    Parameters
    ----------
    loop : Loop
        The split loop, its constant inputs included.
    law : Stribeck
        The friction law (``delta >= 1``, :func:`check_curve_law`).
    grid_step, max_phase_time : float, optional
        As for :class:`~toolkit.analysis.hybrid.HybridLoop`; the grid step also bounds
        the integrator's step.
    band : float
        Velocity band at which a slip ends, rad/s (0: the continuous law).
    switching : bool
        A relay loop whose friction does not act directly on the velocity (then
        ``Ts = Tc``).
    """

    def __init__(self, loop, *, law, grid_step=None, max_phase_time=None, band=0.0,
                 switching=False):
        super().__init__(loop, Tc=law.Tc, Ts=law.Ts, grid_step=grid_step,
                         max_phase_time=max_phase_time, band=band, switching=switching)
        self.law = law

    # --- the slip's vector field ----------------------------------------------------
    def friction_force(self, v, s):
        """``F = s g(v) + sigma2 v`` in a slip of sign ``s`` (N m), and ``dF/dv``.

        Parameters
        ----------
        v : float
            The velocity, rad/s.
        s : int
            The slip's direction.
        """
        return _force(self.law, v, s)

    def _rhs(self, s):
        lp = self.loop
        A, b, c, g, dv = lp.A, lp.b, lp.c, lp.g, lp.dv

        def f(_t, x):
            F, _ = self.friction_force(c @ x + dv, s)
            return A @ x + g - F * b

        return f

    def _rhs_variational(self, s):
        lp = self.loop
        n = lp.n
        A, b, c, g, dv = lp.A, lp.b, lp.c, lp.g, lp.dv

        def f(_t, y):
            x = y[:n]
            F, dF = self.friction_force(c @ x + dv, s)
            Phi = y[n:].reshape(n, n)
            Jx = A - dF * np.outer(b, c)
            return np.concatenate([A @ x + g - F * b, (Jx @ Phi).ravel()])

        return f

    def _options(self, x0):
        scale = float(np.abs(x0).max(initial=0.0))
        # the state's scale over a slip: the start, or the sliding drive over a grid step
        drive = float(np.abs(self.loop.g).max(initial=0.0) + self.law.Ts
                      * np.abs(self.loop.b).max(initial=0.0)) * self.h
        return dict(method="DOP853", rtol=RTOL, atol=RTOL * max(scale, drive, 1e-300),
                    max_step=self.h)

    def slip_event(self, xa, s):
        """The end of a slip of sign ``s`` (``s v`` falls to the band) from ``xa``.

        Parameters
        ----------
        xa : ndarray
            The augmented state ``[x, 1]`` at the start of the slip.
        s : int
            The slip's direction, +1 or -1.
        """
        lp = self.loop
        c, dv, band = lp.c, lp.dv, self.band
        x0 = np.asarray(xa[:-1], dtype=float)

        def ev(_t, x):
            return s * (c @ x + dv) - band

        ev.terminal, ev.direction = True, -1
        sol = _solve_ivp(self._rhs(s), (0.0, self.tmax), x0, events=ev, **self._options(x0))
        if not sol.t_events[0].size:
            return None
        return float(sol.t_events[0][0]), np.append(sol.y_events[0][0], 1.0)

    def _slip_transition(self, seg):
        n = self.loop.n
        y0 = np.concatenate([seg.x0, np.eye(n).ravel()])
        opts = self._options(seg.x0)
        opts["atol"] = np.concatenate([np.full(n, opts["atol"]), np.full(n * n, RTOL)])
        sol = _solve_ivp(self._rhs_variational(seg.sign), (0.0, seg.duration), y0, **opts)
        y = sol.y[:, -1]
        return y[:n], y[n:].reshape(n, n)

    def transition(self, seg, *, modal=False):
        """``(Phi, x_end, f_end)`` of a phase (the slip's from the variational equation).

        Parameters
        ----------
        seg : Segment
            The phase.
        modal : bool
            For a stick phase: as :meth:`toolkit.analysis.hybrid.HybridLoop.transition`.
        """
        if seg.kind != "slip":
            return super().transition(seg, modal=modal)
        xm, Phi = self._slip_transition(seg)
        return Phi, xm, self._rhs(seg.sign)(0.0, xm)

    def field_at_start(self, seg):
        """The vector field at the start of a phase.

        Parameters
        ----------
        seg : Segment
            The phase.
        """
        if seg.kind != "slip":
            return super().field_at_start(seg)
        return self._rhs(seg.sign)(0.0, seg.x0)

    def sample(self, seg, npts):
        """``(t, X)``: the states of a phase at ``npts`` evenly spaced times.

        Parameters
        ----------
        seg : Segment
            The phase.
        npts : int
            Samples, both ends included.
        """
        if seg.kind != "slip":
            return super().sample(seg, npts)
        t = np.linspace(0.0, seg.duration, npts)
        if npts < 2 or seg.duration <= 0:
            return t[:1], seg.x0[None, :]
        sol = _solve_ivp(self._rhs(seg.sign), (0.0, seg.duration), seg.x0, t_eval=t,
                        **self._options(seg.x0))
        return t, sol.y.T

    def friction_along(self, seg, X):
        """Friction torque T along a segment's states X (rows).

        Parameters
        ----------
        seg : Segment
            The phase.
        X : ndarray
            The states along it, one per row.
        """
        if seg.kind != "slip":
            return super().friction_along(seg, X)
        lp = self.loop
        v = X @ lp.c + lp.dv
        return -np.array([self.friction_force(vk, seg.sign)[0] for vk in v])


@keywords
def curve_sliding(loop, *, law):
    """Steady sliding velocity under a Stribeck law, and its local stability.

    The steady state is affine in the friction: ``v = v_0 - k F(v)`` with ``v_0`` the
    velocity the constant inputs alone give and ``k`` that of a unit friction force;
    solved for ``v`` of the sign of the slip by Brent's method, stable when the loop
    linearised on the curve, ``A - (dF/dv) b c``, is.

    Parameters
    ----------
    loop : Loop
        The split loop, its constant inputs included.
    law : Stribeck
        The friction law.

    Returns
    -------
    tuple
        ``(v, stable)``: NaN and False when no consistent sliding state exists.
    """
    try:
        xg, _ = loop.steady_ramp(loop.g)
        xb, _ = loop.steady_ramp(-loop.b)
    except np.linalg.LinAlgError:
        return math.nan, False
    v0 = loop.velocity(xg)
    k = -float(loop.c @ xb)  # v = v0 - k F
    lam0 = eigenvalues(loop.A)
    rho = float(np.abs(lam0).max(initial=0.0)) or 1.0
    for s in (1, -1):
        def resid(u, s=s):
            return s * (v0 - k * _force(law, s * u, s)[0]) - u

        hi = abs(v0) + abs(k) * (law.Ts + law.sigma2 * abs(v0)) + 1e-300
        if not resid(0.0) > 0.0:
            continue
        top = hi
        for _ in range(200):
            if resid(top) < 0.0:
                break
            top *= 2.0
        else:
            continue
        u = brentq(resid, 0.0, top, xtol=1e-15 * top, rtol=4 * np.finfo(float).eps)
        v = s * u
        dF = _force(law, v, s)[1]
        lam = eigenvalues(loop.A - dF * np.outer(loop.b, loop.c))
        nz = lam[np.abs(lam) > ZERO_TOL * rho]
        stable = bool(nz.size == 0 or nz.real.max() < 0)
        return v, stable and int(np.sum(np.abs(lam) <= ZERO_TOL * rho)) == loop.N0.shape[1]
    return math.nan, False
