"""Limit cycles of a linear loop with LuGre friction: shooting on its smooth dynamics.

The LuGre law (:class:`toolkit.friction.laws.LuGre`) has no stick phase: its bristle
deflection ``z`` is a state, ``z' = v - sigma0 |v| z / g(v)``, and the friction
``F = sigma0 z + sigma1 z' + sigma2 v`` is a function of the state. The loop with the
law is therefore one smooth (Lipschitz) flow of the plant's states and ``z``, and its
limit cycle a periodic orbit of that flow. :func:`predict_bristle` finds it by shooting:
the flow is integrated (``scipy.integrate.solve_ivp``, Radau: the bristles are stiff) from
the start until it settles, a Poincare section is put where the velocity rises through
the middle of its range, and Newton's method solves for the fixed point of the return
map, in orthonormal coordinates on the section modulo the invariant directions of the
plant (absolute angles that ramp), with a Jacobian by central differences of the
integrated map. Its eigenvalues are the orbit's multipliers (on the section).

Assumptions made here: the cycle crosses the section once per period (one stick-slip
per period; a cycle of several slips of different size is found as one period if its
largest velocity peak is the only one above the section); the integration's relative
tolerance (default 1e-10) bounds the period's accuracy, and the multipliers by
differences are accurate to about 1e-5 of the largest.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.analysis.results import LimitCycle, Motion, Orbit
from toolkit.core.signature import keywords
from toolkit.linear.eigen import eigenvalues


def _solve_ivp(*args, **kwargs):
    """``scipy.integrate.solve_ivp``, imported when a LuGre orbit is integrated."""
    # lazy: scipy.integrate loads scipy.optimize, which the commands that never meet
    # this law (the Karnopp design, the limit cycle) must not pay for at start-up
    from scipy.integrate import solve_ivp as solve

    return solve(*args, **kwargs)


__all__ = ["predict_bristle"]

#: relative tolerance of the integration that settles the motion before the section
SETTLE_RTOL = 1e-8


def _flow(loop, law):
    """The right-hand side of the loop with the law, in the states ``[x, zeta]`` with
    ``z = zeta Ts / sigma0`` (so that ``zeta`` is of order one), and the friction force."""
    A, b, c, g, dv = loop.A, loop.b, loop.c, loop.g, loop.dv
    n = loop.n
    s0, s1, s2 = law.sigma0, law.sigma1, law.sigma2
    Tc, Ts, vs, delta = law.Tc, law.Ts, law.vs, law.delta
    zs = Ts / s0

    def parts(y):
        x, z = y[:n], y[n] * zs
        v = float(c @ x) + dv
        gv = Tc + (Ts - Tc) * math.exp(-((abs(v) / vs) ** delta))
        zd = v - s0 * abs(v) * z / gv
        return x, v, zd, s0 * z + s1 * zd + s2 * v

    def rhs(_t, y):
        x, _, zd, F = parts(y)
        out = np.empty(n + 1)
        out[:n] = A @ x + g - F * b
        out[n] = zd / zs
        return out

    def jac(_t, y):
        # the flow's Jacobian: F and z' depend on the states through v = c x and z only
        z = y[n] * zs
        v = float(c @ y[:n]) + dv
        av = abs(v)
        e = math.exp(-((av / vs) ** delta))
        gv = Tc + (Ts - Tc) * e
        dg = -(Ts - Tc) * e * delta * (av / vs) ** (delta - 1.0) / vs if av > 0 else 0.0
        dzd_dv = 1.0 - s0 * z * math.copysign(1.0, v) * (1.0 / gv - av * dg / gv ** 2) \
            if av > 0 else 1.0
        dzd_dz = -s0 * av / gv
        dF_dv = s1 * dzd_dv + s2
        dF_dz = s0 + s1 * dzd_dz
        J = np.empty((n + 1, n + 1))
        J[:n, :n] = A - dF_dv * np.outer(b, c)
        J[:n, n] = -b * dF_dz * zs
        J[n, :n] = c * (dzd_dv / zs)
        J[n, n] = dzd_dz
        return J

    return rhs, parts, jac


class _Shooting:
    """The integration, the section and the return map of one LuGre loop."""

    def __init__(self, loop, law, rtol):
        self.loop, self.law, self.rtol = loop, law, rtol
        self.n = loop.n
        self.rhs, self.parts, self.jac = _flow(loop, law)
        mag = np.abs(eigenvalues(loop.A))
        nz = mag[mag > 1e-9 * max(1.0, mag.max(initial=0.0))]
        self.slow = float(nz.min()) if nz.size else 1.0
        self.max_step = math.pi / max(float(mag.max(initial=0.0)), self.slow)
        self.scale_x = max(float(np.abs(loop.g).max(initial=0.0)), 1e-300)
        self.vsec = 0.0
        self.t_guess = 1.0

    def integrate(self, y, t_end, events=None, dense=False, t_eval=None, rtol=None,
                  max_step=None):
        n = self.n
        rtol = self.rtol if rtol is None else rtol
        atol = np.concatenate([np.full(n, rtol * max(np.abs(y[:n]).max(initial=0.0),
                                                       self.scale_x / self.slow)),
                               [rtol]])
        return _solve_ivp(self.rhs, (0.0, t_end), y, method="Radau", rtol=rtol, atol=atol,
                         events=events, dense_output=dense, t_eval=t_eval,
                         max_step=self.max_step if max_step is None else max_step,
                         jac=self.jac)

    def velocity(self, y):
        return float(self.loop.c @ y[:self.n]) + self.loop.dv

    def event(self, direction):
        def crossing(_t, y):
            return self.velocity(y) - self.vsec

        crossing.direction, crossing.terminal = direction, True
        return crossing

    def settle(self, y0, settle_time):
        """The settled motion from ``y0``: ``(start on the section, None)``, or ``(None,
        verdict)`` when there is no cycle to shoot for."""
        # the settling only decides steady motion and places the section (the shooting
        # refines the orbit at the full tolerance): SETTLE_RTOL, 100 times below the
        # steady-motion test's 1e-6, and the step set by the error control alone (the
        # test reads the dense output; the fastest mode's period, the shooting's step
        # bound, made a 16-state axis take 20 000 steps to settle)
        sol = self.integrate(y0, settle_time, dense=True, rtol=max(self.rtol, SETTLE_RTOL),
                             max_step=math.inf)
        if sol.status != 0:
            return None, (Motion.UNDECIDED, f"undecided: the integration of the LuGre loop "
                                            f"failed ({sol.message})")
        ts = np.linspace(0.75 * settle_time, settle_time, 4001)
        vv = np.array([self.velocity(y) for y in sol.sol(ts).T])
        vmax, vmin = float(vv.max()), float(vv.min())
        if vmax - vmin <= 1e-6 * max(abs(vmax), abs(vmin), 1e-300):
            motion = Motion.SLIDING if abs(vmax) > self.law.vc else Motion.STUCK
            return None, (motion, f"no limit cycle: the LuGre loop settles to a steady "
                                  f"motion (velocity {0.5 * (vmax + vmin):.6g} rad/s)")
        self.vsec = 0.5 * (vmax + vmin)
        k = np.flatnonzero((vv[:-1] < self.vsec) & (vv[1:] >= self.vsec))
        if not k.size:
            return None, (Motion.IRREGULAR, "orbit not found: the settled LuGre motion "
                                            "does not cross its section")
        t_start = float(ts[k[-1]])
        self.t_guess = float(np.median(np.diff(ts[k]))) if k.size > 1 else settle_time / 4
        s2 = self.integrate(sol.sol(t_start), 2 * self.t_guess + 1.0, events=[self.event(1)])
        return (s2.y_events[0][0] if s2.t_events[0].size else sol.sol(t_start)), None

    def basis(self):
        """Orthonormal coordinates on the section modulo the invariant directions."""
        n, loop = self.n, self.loop
        cn = np.append(loop.c, 0.0)
        K = [cn / np.linalg.norm(cn)]
        if loop.N0.size:
            K += [np.append(d, 0.0) for d in loop.N0.T]
        K = np.array(K).T
        Q, _ = np.linalg.qr(np.column_stack([K, np.eye(n + 1)]))
        return Q[:, K.shape[1]:n + 1]

    def ret(self, y):
        """The return map: ``(state at the next upward crossing, its time)``."""
        a = self.integrate(y, 20 * self.t_guess + 1.0, events=[self.event(-1)])
        if not a.t_events[0].size:
            return None, math.nan
        b = self.integrate(a.y_events[0][0], 20 * self.t_guess + 1.0, events=[self.event(1)])
        if not b.t_events[0].size:
            return None, math.nan
        return b.y_events[0][0], float(a.t_events[0][0] + b.t_events[0][0])

    def newton(self, ys, U, iterations):
        """Newton's method on the return map in the coordinates ``U`` from ``ys``:
        ``(u, J, residual, period, scale)``, ``J`` None when it failed."""
        m = U.shape[1]

        def G(u):
            y1, T = self.ret(ys + U @ u)
            return (None, T) if y1 is None else (U.T @ (y1 - ys), T)

        u = np.zeros(m)
        scale = float(np.abs(ys).max()) + 1e-300
        J, err, T = None, math.inf, math.nan
        for _ in range(iterations):
            g0, T = G(u)
            if g0 is None:
                return u, None, err, T, scale
            F = g0 - u
            err = float(np.linalg.norm(F))
            J = self.jacobian(G, u, 1e-6 * scale)
            if J is None or err <= 1e-9 * scale:
                break
            try:
                u = u - np.linalg.solve(J - np.eye(m), F)
            except np.linalg.LinAlgError:
                return u, None, err, T, scale
        return u, J, err, T, scale

    @staticmethod
    def jacobian(G, u, h):
        m = u.size
        J = np.empty((m, m))
        for j in range(m):
            e = np.zeros(m)
            e[j] = h
            gp, _ = G(u + e)
            gm, _ = G(u - e)
            if gp is None or gm is None:
                return None
            J[:, j] = (gp - gm) / (2 * h)
        return J

    def sample(self, ystar, T, samples, scale):
        """``(orbit, peak-to-peak, drift, amplitude, stuck fraction)`` over one period."""
        loop, n = self.loop, self.n
        t = np.linspace(0.0, T, samples)
        X = _solve_ivp(self.rhs, (0.0, T), ystar, method="Radau", rtol=self.rtol,
                      atol=self.rtol * np.concatenate([np.full(n, scale), [1.0]]),
                      t_eval=t).y.T
        Fr = np.array([self.parts(y)[3] for y in X])
        Uin = np.tile(loop.u_e, (t.size, 1))
        Uin[:, loop.i_f] = -Fr
        Y = X[:, :n] @ loop.C.T + Uin @ loop.D.T
        v = Y[:, loop.i_v]
        outputs = {nm: Y[:, j] for j, nm in enumerate(loop.output_names)}
        # outputs that ramp along the invariant directions (absolute angles): their
        # peak-to-peak about the ramp, and the ramp's rate
        shift = (loop.N0 @ (loop.N0.T @ (X[-1, :n] - X[0, :n])) if loop.N0.size
                 else np.zeros(n))
        dy = loop.C @ shift
        ptp, drift = {}, {}
        for j, (nm, y) in enumerate(outputs.items()):
            if abs(dy[j]) > 1e-9 * max(np.abs(y).max(), 1e-300):
                drift[nm] = float(dy[j] / T)
                y = y - drift[nm] * t
            ptp[nm] = float(y.max() - y.min())
        st = np.abs(v) <= self.law.vc
        orbit = Orbit(t=t, states=loop.to_plant(X[:, :n]), outputs=outputs, friction=-Fr,
                      stuck=st)
        return orbit, ptp, drift, 0.5 * float(v.max() - v.min()), float(st.mean())


@keywords
def predict_bristle(loop, *, law, x0=None, samples=40000, rtol=1e-10, settle_time=None,
                    iterations=12) -> LimitCycle:
    """The limit cycle of a split loop with a LuGre law (``method="exact"``).

    Parameters
    ----------
    loop : Loop
        The split loop (:func:`toolkit.analysis.loops.loop_from_plant`), its constant
        inputs included.
    law : LuGre
        The friction law.
    x0 : ndarray, optional
        The plant's start, in the loop's coordinates; default rest (bristles relaxed).
    samples : int or None
        Samples of the orbit over one period; None: the verdict and the period's figures.
    rtol : float
        Relative tolerance of the integration.
    settle_time : float, optional
        Time integrated from the start before the section is placed, s; default 10
        periods of the slowest oscillation (or time constant) of the linear loop.
    iterations : int
        Newton steps at most.

    Returns
    -------
    LimitCycle
    """
    sh = _Shooting(loop, law, rtol)
    base = dict(method="exact", notes=(f"LuGre law: the smooth flow of the plant and the "
                                       f"bristle shot on (Radau, relative tolerance "
                                       f"{rtol:g}); multipliers by central differences",))
    if settle_time is None:
        settle_time = 10.0 * 2 * math.pi / sh.slow
    y0 = np.zeros(loop.n + 1)
    if x0 is not None:
        y0[:loop.n] = x0
    ys, verdict = sh.settle(y0, settle_time)
    if ys is None:
        return LimitCycle(False, motion=verdict[0], reason=verdict[1], **base)
    U = sh.basis()
    u, J, err, T, scale = sh.newton(ys, U, iterations)
    if J is None or not err <= 1e-7 * scale:
        return LimitCycle(False, motion=Motion.IRREGULAR, stable=None, reason=(
            f"orbit not found: shooting on the LuGre loop did not converge (residual "
            f"{err:.3g} of the state scale {scale:.3g})"), **base)
    mult = eigenvalues(J)
    mult = mult[np.argsort(-np.abs(mult))]
    rho = float(np.abs(mult).max(initial=0.0))
    stable = rho < 1.0
    omega = 2 * math.pi / T
    orbit, ptp, drift, amplitude, stuck = None, {}, {}, math.nan, math.nan
    if samples is not None:
        orbit, ptp, drift, amplitude, stuck = sh.sample(ys + U @ u, T, samples, scale)
    reason = (f"stable LuGre cycle (largest multiplier {rho:.3g})" if stable else
              f"orbit unstable: a multiplier of modulus {rho:.3g} > 1")
    return LimitCycle(bool(stable), motion=Motion.CYCLE if stable else Motion.IRREGULAR,
                      period=T, frequency=omega / (2 * math.pi), omega=omega,
                      amplitude=amplitude, peak_to_peak=ptp, stuck_fraction=stuck,
                      stable=bool(stable), reason=reason, orbit=orbit, multipliers=mult,
                      events_per_period=1, drift=drift, **base)
