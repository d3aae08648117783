"""The periodic orbit of a loop with backlash: the fixed point of its exact return map.

The section is where drive 0's mesh closes on its positive flank
(:class:`toolkit.analysis.backlash.GearedAxis`); the return map runs the exact contact
phases from there to the next closing, and Newton's method on the section's coordinates
finds its fixed point with the exact Jacobian: the product of each phase's transition
matrix ``e^(A t)`` and, at each switch with event row ``g``, the saltation matrix
``I + (f+ - f-) g^T / (g f-)`` (``f-``, ``f+`` the fields before and after), the last
switch projected onto the section, ``I - f- g^T / (g f-)``. The Jacobian of a stick
(which sets the rate to zero) is not treated: the orbit is for loops without dry
friction on the axis, whose stick phases would need that projection.
"""

from __future__ import annotations

from dataclasses import KW_ONLY, dataclass

import numpy as np

from toolkit.analysis.backlash import GearedAxis, simulate_backlash
from toolkit.analysis.orbit import expm
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["BacklashOrbit", "backlash_orbit"]


@keywords
@dataclass(repr=False)
class BacklashOrbit(_summary.Summary):
    """A periodic orbit of a loop with backlash (:func:`backlash_orbit`).

    Parameters
    ----------
    period : float
        The period, s.
    state : numpy.ndarray
        The state where drive 0's mesh closes on its positive flank (the section).
    phases : list of tuple
        ``(mode, duration s)`` of each phase of one period, from the section.
    multipliers : numpy.ndarray
        Eigenvalues of the return map's Jacobian on the section (stable when all have
        modulus < 1).
    residual : float
        ``|P(x) - x|`` at the fixed point, in the state's units.
    iterations : int
        Newton steps taken.
    """

    period: float
    state: np.ndarray
    _: KW_ONLY
    phases: list
    multipliers: np.ndarray
    residual: float
    iterations: int

    @property
    def stable(self) -> bool:
        """Whether every multiplier lies inside the unit circle."""
        return bool(np.all(np.abs(self.multipliers) < 1.0))

    def _summary(self):
        apart = sum(dt for (contacts, _), dt in self.phases if contacts[0] == 0)
        mult = np.abs(np.asarray(self.multipliers))
        return (f"BacklashOrbit: {'stable' if self.stable else 'unstable'} periodic orbit", [
            ("period", self.period, "s"),
            ("frequency", 1.0 / self.period if self.period > 0 else float("nan"), "Hz"),
            ("phases per period", len(self.phases), ""),
            ("drive 0's mesh apart", apart / self.period if self.period > 0
             else float("nan"), "%"),
            ("largest |multiplier|", float(mult.max()) if mult.size else None, "1"),
            ("residual |P(x) - x|, state units", self.residual, ""),
            ("Newton steps", self.iterations, "")])


def _return_map(axis, x, *, tmax, max_events):
    """From ``x`` on the section (mode: drive 0 just closed on its positive flank) to
    the next arrival there: ``(x_next, period, phases, jacobian)``."""
    N = axis.n_states
    mode = axis.mode_of(x)
    c = list(mode[0])
    c[0] = 1
    mode = (tuple(c), mode[1])
    xa = np.append(x, 1.0)
    t, phases, J = 0.0, [], np.eye(N)
    for _ in range(max_events):
        fl, kk = axis.flow(mode)
        ev = fl.first_event(xa, tmax - t)
        if ev is None:
            raise ParameterError("x0", f"no return to the section within {tmax:g} s: the "
                                       f"loop has no limit cycle through this start")
        dt, xe, i = ev
        kind = kk[i]
        if kind[0] == "limit":
            raise ParameterError("axis", "a motor reaches its torque limit on the orbit "
                                         "(the model does not saturate)")
        A, w = axis.matrices(mode)
        Phi = expm(A * dt)
        J = Phi @ J
        g = fl.rows[i][:N]
        f_minus = A @ xe[:N] + w
        gf = g @ f_minus
        t += dt
        phases.append((mode, dt))
        new = axis.next_mode(mode, kind, xe)
        closing = kind == ("mesh", 0) and mode[0][0] == 0 and new[0][0] == 1
        if closing:
            J = (np.eye(N) - np.outer(f_minus, g) / gf) @ J
            return xe[:N], t, phases, J
        A2, w2 = axis.matrices(new)
        if new[1] == 0:
            xe[axis.index("omega")] = 0.0
        f_plus = A2 @ xe[:N] + w2
        J = (np.eye(N) + np.outer(f_plus - f_minus, g) / gf) @ J
        mode, xa = new, xe
    raise ParameterError("max_events", f"more than max_events = {max_events} events in one "
                                       f"period")


@keywords
def backlash_orbit(axis, *, x0=None, settle=200.0, tol=1e-12, max_iterations=30,
                   max_events=1000):
    """The periodic orbit through the section where drive 0's mesh closes on its
    positive flank: the fixed point of the exact return map.

    Parameters
    ----------
    axis : GearedAxis
        The loop (no dither: the return map is that of an autonomous system).
    x0 : array_like, optional
        Start of the settling run (default :meth:`GearedAxis.initial_state`).
    settle : float
        Seconds run from ``x0`` before the first arrival at the section is taken as
        Newton's start, s, > 0.
    tol : float
        Newton stops when a step changes the state by less than ``tol`` times its
        scale, > 0.
    max_iterations : int
        Newton steps allowed, >= 1.
    max_events : int
        Events per period allowed, >= 1.

    Returns
    -------
    BacklashOrbit
        The orbit; its period, phases, multipliers and the fixed point's residual.
    """
    if not isinstance(axis, GearedAxis):
        raise ParameterError("axis", f"axis must be a GearedAxis, got {axis!r}")
    if axis.has_friction:
        raise ParameterError("axis", "the orbit is for an axis without dry friction "
                                     "(coulomb = 0): a stick's Jacobian is not treated")
    if axis.has_dither:
        raise ParameterError("axis", "the return map is taken without dither (a dithered "
                                     "loop is periodic only at the dither's multiples)")
    settle = check.positive("settle", settle)
    tol = check.positive("tol", tol)
    max_iterations = check.integer("max_iterations", max_iterations, minimum=1)
    run = simulate_backlash(axis, t_end=settle, x0=x0, max_events=100 * max_events)
    closings = [k for k in range(1, len(run.modes))
                if run.kinds[k] == ("mesh", 0) and run.modes[k][0][0] == 1
                and run.modes[k - 1][0][0] == 0]
    if not closings:
        raise ParameterError("settle", f"drive 0's mesh never closed on its positive flank "
                                       f"within settle = {settle:g} s: no cycle through the "
                                       f"section")
    x = run.states[closings[-1]].copy()
    tmax = 10 * settle
    # the section's row (drive 0's delta = play/2) and coordinates on it
    g = np.zeros(axis.n_states)
    g[axis.index("theta_m", 0)], g[axis.index("theta")] = 1.0, -1.0
    Q = np.linalg.svd(g[None, :])[2][1:].T  # orthonormal basis of g's null space
    scale = max(1.0, float(np.max(np.abs(x))))
    it = 0
    while it < max_iterations:
        it += 1
        xn, T, phases, J = _return_map(axis, x, tmax=tmax, max_events=max_events)
        F = Q.T @ (xn - x)
        Jr = Q.T @ (J - np.eye(axis.n_states)) @ Q
        step = np.linalg.solve(Jr, -F)
        x = x + Q @ step
        if np.max(np.abs(step)) <= tol * scale:
            break
    xn, T, phases, J = _return_map(axis, x, tmax=tmax, max_events=max_events)
    mult = np.linalg.eigvals(Q.T @ J @ Q)
    return BacklashOrbit(period=T, state=x, phases=phases, multipliers=mult,
                         residual=float(np.max(np.abs(xn - x))), iterations=it)
