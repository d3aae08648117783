"""The exact method: the periodic orbit of the piecewise-linear stick-slip system.

In slip with sign s the flow is ``x' = A x + B_e u_e - Tc s B_f``; a slip ends at the
first ``t > 0`` with ``v = 0``, where the applied torque decides between a stick and an
immediate reversal (:class:`toolkit.analysis.hybrid.HybridLoop`). The return map from one
zero-velocity event to the next, ``k`` times (``k`` <= 12, found by iterating from the
start until the zero-velocity states repeat; a loose repeat shoots early, and its cycle
is kept only if it is stable and the iteration approaches it), is solved for its fixed
point by Newton's method in orthonormal coordinates on the section ``v = 0`` modulo the
invariant directions, with the exact Jacobian of transition and saltation matrices.
:class:`ExactSearch` holds the state of one such search; :func:`predict_exact` runs it.
A loop whose friction cannot hold the velocity at zero (``C_v B_f <= 0``) is covered as
a switching relay when ``Ts = Tc``.

References
----------
.. [1] H. Olsson and K. J. Astrom, "Friction generated limit cycles", IEEE TCST 9(4),
   2001: stick-slip orbits of friction loops computed from the hybrid flow.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.analysis.curve import RTOL as CURVE_RTOL
from toolkit.analysis.curve import CurveLoop, curve_sliding
from toolkit.analysis.harmonic import df_start
from toolkit.analysis.hybrid import HybridLoop, PhaseEnd, phase_map
from toolkit.analysis.loops import friction_gain_class, relative_degree, sliding
from toolkit.analysis.results import LimitCycle, Motion, Orbit
from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.linear.eigen import eigenvalues

__all__ = ["ORBIT_SAMPLES", "ExactSearch", "predict_exact"]

_KMAX = 12  # longest cycle searched, in zero-velocity events per period
#: a repeat of the zero-velocity states within this fraction of their scale starts an
#: early shooting (the detection proper wants 1e-6): its cycle is kept when it is stable
#: and the next period of the plain iteration approaches it by at least half the way its
#: largest multiplier says; on the GBT-like axis with compliant drives at 0.3 mdeg/s (multiplier
#: -0.586) this saves about 13 periods of plain iteration
_EARLY_SHOT = 1e-3
_EARLY_ITERATIONS = 6  #: Newton steps an early shooting may take (quadratic near a cycle)
_EARLY_TRIES = 2  #: early shootings per analysis, at most
#: Newton's method keeps its Jacobian for the next step while each step shrinks the
#: residual at least this many times (the map's own convergence near a cycle is far
#: faster: 1e-3 -> 4e-5 -> 2e-8 -> 1e-12 of the state scale on the GBT-like axis)
_CHORD_RATE = 0.25
#: chord steps (the map without its Jacobian) at most after one evaluation of it
_CHORD_STEPS = 12
#: default number of samples of an exact orbit (predict_limit_cycle's ``samples``)
ORBIT_SAMPLES = 40000


@keywords
class ExactSearch:
    """The search for the exact limit cycle of one loop and one friction law.

    Its attributes are the state that the steps of the search share: the hybrid flow,
    the coordinates on the section ``v = 0``, the zero-velocity states met so far, and
    the period, side and scale of the shooting under way. :meth:`run` performs the
    search once.

    Parameters
    ----------
    loop : Loop
        The split loop (:func:`toolkit.analysis.loops.loop_from_plant`), in balanced
        coordinates, its constant inputs included.
    Tc, Ts : float
        Coulomb and stiction levels, N m.
    max_events : int
        Zero-velocity events iterated before shooting.
    grid_step, max_phase_time : float or None
        Event-search grid step and longest phase, s (None: the hybrid flow's defaults).
    samples : int or None
        Samples of the orbit over one period; None samples nothing.
    band : float
        Velocity band at which a slip ends, rad/s (0: the continuous law).
    jacobian : {"exact", "fd"}
        The return map's Jacobian: transition and saltation matrices, or central
        differences (a check of the exact one).
    law : Stribeck, optional
        A Stribeck law whose slips follow its curve and viscous term
        (:class:`toolkit.analysis.curve.CurveLoop`); None for the affine slips of
        Coulomb friction at ``Tc``.
    hysteresis : float
        Half-width of a relay's hysteresis, rad/s (0: none; then ``Ts = Tc``): the relay
        loop's switching orbit, reversals at ``v = -c`` and ``v = +c``.

    Attributes
    ----------
    hybrid : HybridLoop
        The stick-slip flow (set by :meth:`run`).
    U, xc : ndarray
        Orthonormal coordinates on the section and its offset: ``x = xc + U z``.
    zs, sides : list
        The reduced zero-velocity states met, and the sign of the slip that reached each.
    k, side, scale
        The shooting under way: its period in events, the side of the section it starts
        from and the state scale of its tolerances.
    shot : dict
        The start ``z`` and segments of the last shooting evaluation (one period).
    notes : list of str
        What the search assumed or chose.
    start : str
        Where the search started, for the reasons.
    """

    def __init__(self, loop, *, Tc, Ts, max_events, grid_step=None, max_phase_time=None,
                 samples=ORBIT_SAMPLES, band=0.0, jacobian="exact", law=None,
                 hysteresis=0.0):
        self.loop, self.Tc, self.Ts = loop, Tc, Ts
        self.hysteresis = float(hysteresis)
        self.max_events, self.grid_step, self.max_phase_time = (max_events, grid_step,
                                                                max_phase_time)
        self.samples, self.band, self.jacobian = samples, band, jacobian
        self.law = law
        self.gain = friction_gain_class(loop)
        if law is None:
            self.sliding_velocity, sl_stable = sliding(loop, Tc=Tc)
        else:
            self.sliding_velocity, sl_stable = curve_sliding(loop, law=law)
        self.base = dict(method="exact", sliding_velocity=self.sliding_velocity,
                         sliding_stable=sl_stable)
        self.switching = self.gain <= 0 or self.hysteresis > 0.0
        self.notes = []
        self.start = "the start x0"
        self.hybrid = self.U = self.xc = None
        self.m = 0
        self.zs, self.sides, self.kmax = [], [], _KMAX
        self.shot = {}
        self.k = self.side = self.scale = None
        self.found = None  # the period (events) whose repeat met the detection's tolerance
        # a shot from a loose repeat awaiting its check; the (period, start) of every shot:
        # a period is shot for again only from a state far from where it was tried
        self.early, self.tried = None, []
        self.accepted = None  # an early shot that passed its check
        self.residuals = {}  # (event, k): the repeat's residual over k events, relative

    # ------------------------------------------------------------------ the search
    def run(self, x0=None) -> LimitCycle:
        """Search from ``x0`` (balanced coordinates; None: rest, or the describing
        function's cycle for an autonomous loop) and return the verdict.

        Parameters
        ----------
        x0 : ndarray, optional
            The initial state, in balanced coordinates (default rest, or the
            describing function's cycle for an autonomous loop).
        """
        refused = self._switching_verdict()
        if refused is not None:
            return refused
        loop = self.loop
        if self.law is None:
            self.hybrid = HybridLoop(loop, Tc=self.Tc, Ts=self.Ts, grid_step=self.grid_step,
                                     max_phase_time=self.max_phase_time, band=self.band,
                                     switching=self.switching, hysteresis=self.hysteresis)
        else:
            self.hybrid = CurveLoop(loop, law=self.law, grid_step=self.grid_step,
                                    max_phase_time=self.max_phase_time, band=self.band,
                                    switching=self.switching)
            self.notes.append(
                f"slip phases on the Stribeck curve (vs = {self.law.vs:.6g} rad/s, delta = "
                f"{self.law.delta:.6g}) with viscous friction sigma2 = {self.law.sigma2:.6g} "
                f"N m s/rad, integrated (DOP853, relative tolerance {CURVE_RTOL:g})")
        self.U, self.xc = _reduced_basis(loop)
        x = self._start_state(x0)
        end, x, segs = self.hybrid.start(x)
        if end is not PhaseEnd.SECTION:
            return self._left(end, segs)
        prev = segs[-1].sign if segs else 0
        self.zs, self.sides = [self.U.T @ x], [prev]
        self.m = self.U.shape[1]
        left = self._iterate(x, prev)
        if left is not None:
            return left
        converged = self._converge()
        if isinstance(converged, LimitCycle):
            return converged
        return self._result(*converged)

    def _switching_verdict(self):
        """For a loop whose friction cannot hold ``v = 0``: the verdict when stiction
        leaves it outside the method (None otherwise, with a note of the relay)."""
        if not self.switching:
            return None
        loop, Tc, Ts = self.loop, self.Tc, self.Ts
        r = relative_degree(loop.A, loop.b, loop.c)
        what = (f"relative degree {r} from friction to velocity" if self.gain == 0 else
                "C_v B_f < 0 (the friction's first effect on the velocity it reads is to "
                "speed it up)")
        if self.hysteresis > 0.0:
            self.notes.append(f"relay with hysteresis: a slip reverses when the velocity "
                              f"crosses -+{self.hysteresis:.6g} rad/s, nothing sticks")
            return None
        if Ts != Tc:
            return LimitCycle(False, motion=Motion.UNDECIDED, reason=(
                f"outside the exact method: with {what} the friction cannot hold the "
                f"velocity at zero, so stiction (Ts = {Ts:.6g} > Tc = {Tc:.6g}) has no "
                f"stick phase to act in; the exact method covers Coulomb-only relay "
                f"loops (Ts = Tc) of any relative degree and stick-slip loops of relative "
                f"degree one with C_v B_f > 0. Use method='df' (Coulomb level)"),
                **self.base)
        if self.band != 0.0:
            raise check.ParameterError(
                "band", f"band must be 0 for a loop with {what}: a slip cannot end in a "
                        f"band it crosses without sticking, got {self.band!r}")
        self.notes.append(f"switching relay ({what}): every zero crossing reverses the "
                          f"friction, nothing sticks")
        return None

    def _start_state(self, x0):
        """The state the search starts from (and ``start``, its description)."""
        if x0 is not None:
            return x0
        loop = self.loop
        x = np.zeros(loop.n)
        self.start = "rest (x = 0)"
        if loop.autonomous:
            found = df_start(loop, Tc=self.Tc, Ts=self.Ts)
            if found is not None:
                x, a_df, w_df = found
                self.start = (f"the describing function's cycle (amplitude {a_df:.6g}, "
                              f"frequency {w_df:.6g} rad/s) at its upward zero crossing, "
                              f"since rest is an equilibrium of a loop without exogenous "
                              f"input")
            else:
                self.notes.append("rest is an equilibrium of this loop without exogenous "
                                  "input and harmonic balance has no solution to start from")
            self.notes.append(f"started from {self.start}")
        return x

    def _left(self, end, segs) -> LimitCycle:
        """The verdict of a run that left the stick-slip regime."""
        motion, why = _why(end, self.sliding_velocity, self.hybrid, self.start, segs)
        return LimitCycle(False, reason=why, motion=motion, notes=tuple(self.notes),
                          **self.base)

    # ------------------------------------------------------------ the return map
    def events(self, z, k):
        """``k`` zero-velocity events from the reduced state ``z`` (on the side
        ``side``): ``(state on the section or None if a phase did not end there,
        segments, side of the last slip)``.

        Parameters
        ----------
        z : ndarray
            A state on the section, in the reduced coordinates of the search.
        k : int
            The number of zero-velocity events.
        """
        xx = self.xc + self.U @ z
        if self.hysteresis:  # the section of the side: v = -side c
            lp = self.loop
            xx = xx + lp.c * (self.hybrid.section_level(self.side) / (lp.c @ lp.c))
        segs, pv = [], self.side
        for _ in range(k):
            end, xx, sg = self.hybrid.advance(xx, pv)
            segs += sg
            if end is not PhaseEnd.SECTION:
                return None, segs, pv
            pv = sg[-1].sign
        return xx, segs, pv

    def gmap(self, z, with_jacobian=False, k=None, same_side=False, rough=False):
        """The return map over ``k`` events (default the shooting's period), with its
        Jacobian when asked; None when a phase left the section, or (``same_side``) the
        orbit came back on the other side.

        Parameters
        ----------
        z : ndarray
            A state on the section, in the reduced coordinates of the search.
        with_jacobian : bool
            Return the map's Jacobian too.
        k : int, optional
            The number of events (default the shooting's period).
        same_side : bool
            Refuse an orbit that comes back on the other side of the section.
        rough : bool
            The Jacobian of a Newton step, not of the fixed point: its phases'
            transitions by the propagators' looser forms
            (:meth:`toolkit.analysis.orbit.Flow.propagator`).
        """
        xx, segs, pv = self.events(z, self.k if k is None else k)
        if xx is None:
            return (None, None) if with_jacobian else None
        if same_side and pv != self.side:  # not back on the section's side it left
            return None
        U = self.U
        if not with_jacobian:
            return U.T @ xx
        self.shot["z"], self.shot["segs"] = z, segs
        if self.jacobian == "fd":
            return U.T @ xx, self.jacobian_fd(z)
        # at a fixed point (not a Newton step's Jacobian): in extended precision, for the
        # multipliers (HybridLoop.fixed_point_jacobian), where it applies
        J = None if rough else self.hybrid.fixed_point_jacobian(segs, U)
        if J is None:
            J = self.hybrid.jacobian(segs, modal="rough" if rough else True)
        return U.T @ xx, U.T @ J @ U

    def jacobian_fd(self, z):
        """Return-map Jacobian by central differences (a check of the exact one).

        Parameters
        ----------
        z : ndarray
            A state on the section, in the reduced coordinates of the search.
        """
        m = self.m
        J = np.empty((m, m))
        dz = 1e-6 * self.scale
        for i in range(m):
            e = np.zeros(m)
            e[i] = dz
            gp, gm = self.gmap(z + e), self.gmap(z - e)
            if gp is None or gm is None:
                return None
            J[:, i] = (gp - gm) / (2 * dz)
        return J

    def newton(self, z, iterations=20, stable_only=False):
        """Newton on G^k(z) - z = 0 with the exact Jacobian of the return map;
        ``stable_only``: give up at once when the Jacobian at the start has a multiplier
        of modulus >= 1 (a cycle that could not attract). Returns ``(z, J, residual)``,
        ``J`` None and the residual infinite when it failed.

        After each Newton step the same Jacobian serves further steps (chord steps: the
        map alone, its events and no transition matrix, which cost O(n^3) per phase)
        while each shrinks the residual at least ``1 / _CHORD_RATE`` times; where one
        does not, the Jacobian is evaluated afresh there. Once the residual is within
        the tolerance the chord steps go on while they still halve it (to its rounding
        floor, where Newton's quadratic steps also end), and the Jacobian is evaluated
        at the best state: ``J`` is the Jacobian at the ``z`` returned, as in Newton's
        method.

        Parameters
        ----------
        z : ndarray
            The starting state on the section, in the reduced coordinates of the
            search.
        iterations : int
            The most Newton steps (evaluations of the Jacobian), besides the one at
            the fixed point found.
        stable_only : bool
            Give up at once when the start's Jacobian has a multiplier of
            modulus >= 1.
        """
        tol = 1e-11 * self.scale
        J, err = None, math.inf
        evaluations, converged = 0, False
        while evaluations < iterations or converged:
            # a Newton step's Jacobian only steers (the map decides the fixed point): by
            # the looser propagators; the one at the fixed point (its multipliers) not
            gz, J = self.gmap(z, with_jacobian=True, rough=not converged)
            if gz is None or J is None or not np.all(np.isfinite(J)):
                return z, None, math.inf
            if stable_only and evaluations == 0 and np.abs(eigenvalues(J)).max() >= 1.0:
                return z, None, math.inf
            evaluations += 1
            F = gz - z
            err = float(np.linalg.norm(F))
            if err <= tol and not converged and self.jacobian != "fd":
                segs = self.shot["segs"]
                Jx = self.hybrid.fixed_point_jacobian(segs, self.U)
                J = self.U.T @ (self.hybrid.jacobian(segs) if Jx is None else Jx) @ self.U
            if err <= tol or converged:
                break
            K = J - np.eye(self.m)
            try:
                z, converged, ok = self._chord(z - np.linalg.solve(K, F), K, err, tol)
            except np.linalg.LinAlgError:
                return z, None, math.inf
            if not ok:
                return z, None, math.inf
        return z, J, err

    def _chord(self, z, K, err, tol):
        """Chord steps from ``z`` with ``K = J - I`` of an earlier state whose
        residual was ``err``: ``(z, converged, ok)``, the state at which to evaluate the
        Jacobian next (the best one once converged), ``ok`` False when the map left the
        section at the Newton step's own state."""
        best, prev = None, None
        for _ in range(_CHORD_STEPS):
            gz = self.gmap(z)
            if gz is None:
                if best is not None:
                    return best[0], True, True
                return (prev, False, True) if prev is not None else (z, False, False)
            F = gz - z
            e = float(np.linalg.norm(F))
            if best is not None and e >= 0.5 * best[1]:
                break  # at the rounding floor
            if e <= tol:
                best = (z, e)
            elif e > _CHORD_RATE * err:
                return z, False, True  # too slow: a Newton step from here
            prev, err = z, e
            z = z - np.linalg.solve(K, F)
        if best is not None:
            return best[0], True, True
        return prev if prev is not None else z, False, True

    def window_scale(self):
        """The state scale of the last ``2 kmax + 2`` zero-velocity states."""
        return np.abs(np.array(self.zs[-(2 * self.kmax + 2):])).max() + 1e-300

    # ------------------------------------------------------------- the iteration
    def _iterate(self, x, prev):
        """Iterate the hybrid flow from ``x`` until the zero-velocity states repeat (or
        an early shot is accepted, or ``max_events`` pass); the verdict when a phase
        leaves the stick-slip regime, else None."""
        zs, sides, U = self.zs, self.sides, self.U
        for _j in range(self.max_events):
            end, x, segs = self.hybrid.advance(x, prev)
            if end is not PhaseEnd.SECTION:
                return self._left(end, segs)
            prev = segs[-1].sign
            zs.append(U.T @ x)
            sides.append(prev)
            # a repeat is looked for from the second event on (not only once a window of
            # 2 kmax + 2 events has filled): from a start on an unstable cycle the
            # rounding errors grow by its multiplier every period and leave it within a
            # few dozen events, before such a window would fill
            if len(zs) <= 2:
                continue
            recent = np.array(zs[-(2 * self.kmax + 2):])
            tol = np.abs(recent).max() + np.ptp(recent, axis=0).max() + 1e-300
            loose = self._detect_repeat(tol)
            if self.found:
                break
            if self._early_shot_holds():
                break
            if loose is not None:
                self._shoot_early(loose, tol)
        return None

    def _detect_repeat(self, tol):
        """Look for a repeat of the last zero-velocity state ``k`` events back: sets
        ``found`` for one within the detection's tolerance, and returns the period of a
        loose repeat that has shrunk over its last period (None if there is none)."""
        zs, sides = self.zs, self.sides
        loose, j = None, len(zs) - 1
        for k in range(1, min(self.kmax, len(zs) - 1) + 1):
            if sides[-1] != sides[-1 - k]:
                continue
            r = np.linalg.norm(zs[-1] - zs[-1 - k]) / tol
            self.residuals[j, k] = r
            if r <= 1e-6:
                self.found = k
                break
            # a loose repeat that has shrunk over the last period: the iterates
            # converge to a k-event cycle (a chance near-repeat of irregular motion
            # seldom shrinks)
            if (loose is None and r <= _EARLY_SHOT
                    and r < 0.9 * self.residuals.get((j - k, k), 0.0)):
                loose = k
        return loose

    def _early_shot_holds(self) -> bool:
        """The check of an early shot one period after it: True (and ``accepted`` set)
        when the plain iteration has come closer to the cycle found, as its multipliers
        say; a shot that fails is dropped."""
        early, zs = self.early, self.zs
        if early is None or len(zs) - 1 != early["at"] + early["k"]:
            return False
        d1 = np.linalg.norm(zs[-1] - early["z"])
        if self.sides[-1] == early["prev0"] and d1 <= early["shrink"] * early["d0"]:
            self.accepted = early
            return True
        self.early = None
        return False

    def _shoot_early(self, loose, tol):
        """From a loose repeat of period ``loose``: shoot for the cycle now, to be kept if
        the next period of the plain iteration approaches it (else the iteration goes
        on to the detection)."""
        zs, sides = self.zs, self.sides
        if (self.early is not None or len(self.tried) >= _EARLY_TRIES
                or not all(np.linalg.norm(zs[-1] - zt) > 1e-2 * tol
                           for kt, zt in self.tried if kt == loose)):
            return
        self.tried.append((loose, zs[-1]))
        self.k, self.side, self.scale = loose, sides[-1], self.window_scale()
        scale = self.scale
        zz, JJ, ee = self.newton(zs[-1], iterations=_EARLY_ITERATIONS, stable_only=True)
        if JJ is not None and ee <= 1e-8 * scale:
            rho = float(np.abs(eigenvalues(JJ)).max(initial=0.0))
            d0 = float(np.linalg.norm(zs[-1] - zz))
            if rho < 1.0 and d0 <= 1e-2 * scale:
                self.early = {"k": loose, "prev0": sides[-1], "scale": scale, "z": zz,
                              "J": JJ, "err": ee, "at": len(zs) - 1, "d0": d0,
                              "shrink": 0.5 * (1.0 + rho)}

    # ------------------------------------------------------------ the shooting
    def _converge(self):
        """Shoot for the cycle the iteration found (or the best period guess): its
        ``(z, J, residual)``, or the verdict when the states did not settle."""
        accepted, zs, sides = self.accepted, self.zs, self.sides
        if accepted is not None:
            self.k, self.side, self.scale = accepted["k"], accepted["prev0"], accepted["scale"]
            z, J, err = accepted["z"], accepted["J"], accepted["err"]
        else:
            self.k = self.found
        if self.k is None:
            # no convergence by plain iteration: try shooting with the best period guess
            self.scale = self.window_scale()
            ks = [k for k in range(1, self.kmax + 1) if sides[-1] == sides[-1 - k]]
            res = [np.linalg.norm(zs[-1] - zs[-1 - k]) for k in ks]
            self.k = ks[int(np.argmin(res))]
            if min(res) > 1e-2 * self.scale:
                return LimitCycle(False, reason=(
                    f"orbit not found: the zero-velocity states did not settle to a cycle "
                    f"of at most {self.kmax} events in {self.max_events} events from "
                    f"{self.start}"), stable=None, motion=Motion.IRREGULAR,
                    notes=tuple(self.notes), **self.base)
        if accepted is None:
            self.side, z, self.scale = sides[-1], zs[-1], self.window_scale()
            z, J, err = self.newton(z)
        scale = self.scale
        if np.isfinite(err) and err <= 1e-8 * scale:
            # The orbit of k events may be a shorter one of d events (d divides k)
            # traversed k/d times: with a negative multiplier the iterates alternate about
            # the orbit, so the repeat after 2d events meets the detection's tolerance
            # before the one after d. Take the shortest d that closes at the converged
            # point.
            for d in range(1, self.k):
                if self.k % d:
                    continue
                gd = self.gmap(z, k=d, same_side=True)
                if gd is not None and np.linalg.norm(gd - z) <= 1e-8 * scale:
                    self.k = d
                    z, J, err = self.newton(z)
                    break
        return z, J, err

    def _result(self, z, J, err) -> LimitCycle:
        """The verdict at the shooting's fixed point ``z`` (Jacobian ``J``)."""
        if not np.isfinite(err) or err > 1e-8 * self.scale:
            return LimitCycle(False, reason=(
                f"orbit not found: shooting did not converge (residual {err:.3g} relative "
                f"to state scale {self.scale:.3g})"), stable=None, motion=Motion.IRREGULAR,
                notes=tuple(self.notes), **self.base)
        mult = eigenvalues(J)
        mult = mult[np.argsort(-np.abs(mult))]
        stable = bool(np.abs(mult).max(initial=0.0) < 1.0)
        # one period: that of the last shooting evaluation when it started at the orbit
        # found (the converged Newton iterate), else propagated again from there
        segs = self.shot["segs"] if self.shot.get("z") is z else self.events(z, self.k)[1]
        if self.samples is None:  # the verdict and the period's figures, no orbit
            orbit, ptp, drift, amplitude = None, {}, {}, math.nan
            period = sum(s.duration for s in segs)
            stuck_t = sum(s.duration for s in segs if s.kind == "stick")
        else:
            orbit, ptp, drift, period, stuck_t = _sample_orbit(self.hybrid, segs,
                                                               self.samples)
            v = orbit.outputs["velocity"]
            amplitude = 0.5 * float(v.max() - v.min())
        rho = float(np.abs(mult).max(initial=0.0))
        if stable:
            reason = ("stable stick-slip cycle" if stuck_t > 0.0 else
                      "stable cycle without sticking (relay-like reversals)")
            reason += f" (largest multiplier {rho:.3g})"
        else:
            reason = (f"orbit unstable (it does not attract): the {self.k}-event cycle has "
                      f"a multiplier of modulus {rho:.3g} > 1, and the motion from "
                      f"{self.start} keeps sticking and slipping without settling to it")
        omega = 2 * math.pi / period
        return LimitCycle(
            exists=bool(stable), motion=Motion.CYCLE if stable else Motion.IRREGULAR,
            period=period, frequency=omega / (2 * math.pi), omega=omega,
            amplitude=amplitude, peak_to_peak=ptp,
            stuck_fraction=stuck_t / period, stable=stable, reason=reason, orbit=orbit,
            multipliers=mult, events_per_period=self.k, drift=drift, notes=tuple(self.notes),
            **self.base)


@keywords
def predict_exact(loop, *, Tc, Ts, x0=None, max_events=400, grid_step=None,
                  max_phase_time=None, samples=ORBIT_SAMPLES, band=0.0,
                  jacobian="exact", law=None, hysteresis=0.0) -> LimitCycle:
    """The exact limit cycle of a split loop (``method="exact"``).

    Parameters
    ----------
    loop : Loop
        The split loop (:func:`toolkit.analysis.loops.loop_from_plant`), its constant
        inputs included.
    Tc, Ts : float
        Coulomb and stiction levels, N m.
    x0 : ndarray, optional
        Start, in the loop's balanced coordinates; default rest (the describing
        function's cycle for an autonomous loop).
    max_events : int
        Zero-velocity events iterated before shooting.
    grid_step, max_phase_time : float, optional
        Event-search grid step and longest phase, s.
    samples : int or None
        Samples of the orbit over one period; None: the verdict and the period's
        figures only.
    band : float
        Velocity band at which a slip ends, rad/s.
    jacobian : {"exact", "fd"}
        The return map's Jacobian: exact, or by central differences.
    law : Stribeck, optional
        A Stribeck law, whose slips follow its curve and viscous term; None: Coulomb
        friction ``Tc`` in every slip.
    hysteresis : float
        Half-width of a relay's hysteresis, rad/s (0: none).

    Returns
    -------
    LimitCycle

    See Also
    --------
    ExactSearch : the search, step by step.
    toolkit.analysis.limitcycle.predict_limit_cycle : the public entry point, which
        checks its arguments.
    """
    return ExactSearch(loop, Tc=Tc, Ts=Ts, max_events=max_events, grid_step=grid_step,
                       max_phase_time=max_phase_time, samples=samples, band=band,
                       jacobian=jacobian, law=law, hysteresis=hysteresis).run(x0)


def _why(end, v_sl, hyb, start, segs):
    """(motion, reason) for a run that left the stick-slip regime (a :class:`PhaseEnd`)."""
    if end is PhaseEnd.GRAZING:
        return Motion.UNDECIDED, (
            f"undecided: from {start} the flow reaches zero velocity where no slip can "
            f"leave it (a non-transversal switching: grazing, or a sliding mode of a loop "
            f"whose friction does not act directly on the velocity)")
    if end is PhaseEnd.SLIDING:
        loop, s = hyb.loop, segs[-1].sign
        try:
            x_eq, dx = loop.steady_ramp(loop.g - s * hyb.Tc * loop.b)
        except np.linalg.LinAlgError:
            return Motion.SLIDING, (
                f"no limit cycle: from {start} a slip phase did not return to zero "
                f"velocity within {hyb.tmax:.4g} s, and the loop has no steady sliding "
                f"state (the velocity ramps)")
        v_eq = loop.velocity(x_eq)
        v_scale = max(abs(loop.velocity(sg.x0)) for sg in segs) + abs(v_sl if v_sl == v_sl
                                                                        else 0.0)
        v_scale = max(v_scale, np.linalg.norm(loop.c) * np.linalg.norm(x_eq) + abs(loop.dv),
                      1e-300)
        if abs(v_eq) <= 1e-9 * v_scale and not np.any(dx):
            td = loop.applied(x_eq) if not hyb.switching else math.inf
            sticks = abs(td) <= hyb.Ts
            return (Motion.STUCK if sticks else Motion.SLIDING), (
                f"no limit cycle: from {start} the slip approaches zero velocity without "
                f"reaching it (its equilibrium has v = 0"
                + (f" and applied torque {td:.6g} N m <= Ts: the axis comes to rest there)"
                   if sticks else ")"))
        return Motion.SLIDING, (
            f"no limit cycle: steady sliding attracts from {start} (a slip phase did not "
            f"return to zero velocity within {hyb.tmax:.4g} s; steady sliding velocity "
            f"{v_sl:.6g} rad/s at the friction law's input)")
    return Motion.STUCK, (f"no limit cycle: the axis sticks for good from {start} (the "
                          f"applied torque stays below Ts for {hyb.tmax:.4g} s)")


def _sample_orbit(hyb, segs, samples):
    loop = hyb.loop
    total = sum(s.duration for s in segs)
    sizes = [max(32, int(math.ceil(samples * sg.duration / total)) + 1) for sg in segs]
    # each phase's samples go straight into the orbit's arrays (plant coordinates,
    # outputs, friction), one phase at a time: no array of every state in the loop's
    # coordinates is kept beside the plant's
    N = sum(sizes)
    t = np.empty(N)
    T = np.empty(N)
    stuck = np.empty(N, dtype=bool)
    Y = np.empty((N, loop.C.shape[0]))
    states = None
    a, t0 = 0, 0.0
    # the phases are sampled two at a time for a large loop of the affine flows
    affine = type(hyb).sample is HybridLoop.sample
    sampled = phase_map(lambda job: hyb.sample(*job), zip(segs, sizes, strict=True),
                        n=loop.n if affine else 0)
    for sg, (ts, X) in zip(segs, sampled, strict=True):
        b = a + ts.size
        t[a:b] = t0 + ts
        T[a:b] = hyb.friction_along(sg, X)
        stuck[a:b] = sg.kind == "stick"
        U_in = np.tile(loop.u_e, (ts.size, 1))
        U_in[:, loop.i_f] = T[a:b]
        Y[a:b] = X @ loop.C.T + U_in @ loop.D.T
        if states is None:
            states = np.empty((N, X.shape[1]))
        if loop.basis is None and loop.scale is not None:
            np.multiply(X, loop.scale[None, :], out=states[a:b])
        else:
            states[a:b] = loop.to_plant(X)
        a, t0 = b, t0 + sg.duration
    t, T, stuck, Y, states = t[:a], T[:a], stuck[:a], Y[:a], states[:a]
    Y[stuck, loop.i_v] = 0.0  # held at zero (removes rounding of the constrained flow)
    # total shift along the invariant directions over the period (ramping outputs); the
    # end of the period is the last phase's last sample (its end: the samples include
    # both ends)
    x_end = X[-1]
    if loop.N0.size:
        shift = loop.N0 @ (loop.N0.T @ (x_end - segs[0].x0))
    else:
        shift = np.zeros(loop.n)
    outputs, ptp, drift = {}, {}, {}
    dy = loop.C @ shift
    for j, nm in enumerate(loop.output_names):
        y = Y[:, j]
        scale = max(np.abs(y).max(), 1e-300)
        if abs(dy[j]) > 1e-9 * scale:
            rate = dy[j] / total
            drift[nm] = float(rate)
            y = y - rate * t
        outputs[nm] = Y[:, j]
        ptp[nm] = _refined_ptp(t, y)
    orbit = Orbit(t=t, states=states, outputs=outputs, friction=T, stuck=stuck)
    stuck_time = sum(s.duration for s in segs if s.kind == "stick")
    return orbit, ptp, drift, total, stuck_time


def _refined_ptp(t, y):
    """Peak-to-peak with a parabolic refinement of interior extrema."""

    def ext(i):
        if 0 < i < y.size - 1 and t[i + 1] > t[i] > t[i - 1]:
            y0, y1, y2 = y[i - 1], y[i], y[i + 1]
            den = y0 - 2 * y1 + y2
            if den != 0.0:
                return y1 - 0.125 * (y2 - y0) ** 2 / den
        return y[i]

    return float(ext(int(np.argmax(y))) - ext(int(np.argmin(y))))


def _reduced_basis(loop):
    """Orthonormal coordinates on the section v = 0, modulo the invariant directions."""
    n = loop.n
    c = loop.c / np.linalg.norm(loop.c)
    K = np.column_stack([c[:, None], loop.N0]) if loop.N0.size else c[:, None]
    Q, _ = np.linalg.qr(np.column_stack([K, np.eye(n)]))
    U = Q[:, K.shape[1]:n]
    xc = -loop.dv * loop.c / (loop.c @ loop.c)
    return U, xc

