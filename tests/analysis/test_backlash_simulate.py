"""The exact run of a geared axis with bearing friction (slip, stick, breakaway) and a
dither, against an independent event-driven integration.

The reference is written here from the equations of motion (module text of
toolkit.analysis.backlash), with the dither an explicit ``d0 sin(2 pi f t)`` rather than
the exact run's oscillator states, and integrated by scipy's DOP853 at rtol 1e-12 with
every contact, reversal and breakaway as a terminal event. The two must meet the same
events, in the same order, at the same times.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toolkit.analysis.backlash import Drive, GearedAxis, Servo, simulate_backlash
from toolkit.errors import ParameterError

# a small two-drive axis (all values assumed, unit-sized): a counter-torque pair whose
# bias is small enough that the dither opens drive 1's mesh now and then
DRIVES = (Drive(inertia=0.1, stiffness=400.0, play=2e-3, damping=0.5, bias=0.6),
          Drive(inertia=0.15, stiffness=300.0, play=3e-3, damping=0.2, bias=-0.25))
J, TC, TS = 1.0, 0.3, 0.45
SERVO = dict(kp=8.0, ki=20.0, feedback="rate", rate=0.01, kpp=2.0, kip=1.0)
DITHER = (0.1, 3.0)
T_END = 6.0
#: the reference's longest step, s: solve_ivp sees an event only as a sign change between
#: two steps, and a mesh that opens from a flank (its event function starting at zero)
#: and closes within one step would go unseen; the shortest phase here is 2.5 ms
MAX_STEP = 5e-4


def _reference(drives, *, d0, f, t_end):
    n = len(drives)
    kp, ki, rate, kpp, kip = (SERVO[k] for k in ("kp", "ki", "rate", "kpp", "kip"))

    def parts(t, x, contacts):
        th, om, z, e, zp = x[2 * n:2 * n + 5]
        wm = [x[2 * i + 1] for i in range(n)]
        rho = rate + d0 * math.sin(2 * math.pi * f * t) + kpp * e + kip * zp
        u = kp * (rho - sum(wm) / n) + ki * z
        taus = []
        for i, d in enumerate(drives):
            dl = x[2 * i] - th
            s = contacts[i]
            taus.append(0.0 if s == 0 else d.stiffness * (dl - s * d.play / 2)
                        + d.damping * (wm[i] - om))
        return u, taus, rho

    def rhs(t, x, contacts, slip):
        u, taus, rho = parts(t, x, contacts)
        dx = np.zeros_like(x)
        for i, d in enumerate(drives):
            dx[2 * i] = x[2 * i + 1]
            dx[2 * i + 1] = (u / n + d.bias - taus[i]) / d.inertia
        om = x[2 * n + 1]
        dx[2 * n] = om
        dx[2 * n + 1] = 0.0 if slip == 0 else (sum(taus) - slip * TC) / J
        dx[2 * n + 2] = rho - sum(x[2 * i + 1] for i in range(n)) / n
        dx[2 * n + 3] = SERVO["rate"] - om
        dx[2 * n + 4] = x[2 * n + 3]
        return dx

    def events_for(contacts, slip):
        evs, kinds = [], []
        for i, d in enumerate(drives):
            for level, direction, to in ((d.play / 2, 1, 1), (-d.play / 2, -1, -1)):
                if contacts[i] == 0 or contacts[i] == to:
                    def e(t, x, c, s, i=i, level=level):  # the mesh's delta at a flank
                        return x[2 * i] - x[2 * n] - level
                    e.terminal = True
                    e.direction = direction if contacts[i] == 0 else -direction
                    evs.append(e)
                    kinds.append(("mesh", i))
        if slip != 0:
            def rev(t, x, c, s):
                return x[2 * n + 1]
            rev.terminal, rev.direction = True, -slip
            evs.append(rev)
            kinds.append(("slip",))
        else:
            for sgn in (1, -1):
                def brk(t, x, c, s, sgn=sgn):
                    return sgn * sum(parts(t, x, c)[1]) - TS
                brk.terminal, brk.direction = True, 1
                evs.append(brk)
                kinds.append(("stick", sgn))
        return evs, kinds

    x = np.zeros(2 * n + 5)
    for i, d in enumerate(drives):
        x[2 * i] = (-1 if d.bias < 0 else 1) * d.play / 2 + d.bias / d.stiffness
    contacts = [(-1 if d.bias < 0 else 1) for d in drives]
    slip = 0 if abs(sum(parts(0.0, x, contacts)[1])) <= TS else 1
    t, out = 0.0, []
    while t < t_end:
        evs, kinds = events_for(contacts, slip)
        sol = solve_ivp(rhs, (t, t_end), x, args=(tuple(contacts), slip), events=evs,
                        method="DOP853", rtol=1e-12, atol=1e-14, max_step=MAX_STEP)
        t, x = sol.t[-1], sol.y[:, -1].copy()
        if sol.status != 1:
            break
        k = next(j for j, te in enumerate(sol.t_events) if len(te))
        kind = kinds[k]
        if kind[0] == "mesh":
            i = kind[1]
            contacts[i] = 0 if contacts[i] != 0 else (1 if x[2 * i] - x[2 * n] > 0 else -1)
        elif kind[0] == "slip":
            T = sum(parts(t, x, contacts)[1])
            slip = 0 if abs(T) <= TS else (1 if T > 0 else -1)
            if slip == 0:
                x[2 * n + 1] = 0.0
        else:
            slip = kind[1]
        out.append((t, kind))
    return out


@pytest.mark.slow
def test_exact_run_meets_the_reference_events_at_the_same_times():
    axis = GearedAxis(drives=DRIVES, inertia=J, servo=Servo(**SERVO, dither=DITHER),
                      coulomb=TC, stiction=TS)
    run = simulate_backlash(axis, t_end=T_END)
    ours = [(t, k) for t, k in zip(run.times[1:], run.kinds[1:], strict=True)
            if k != ("end",)]
    ref = _reference(DRIVES, d0=DITHER[0], f=DITHER[1], t_end=T_END)
    kinds = {k[0] for _, k in ours}
    # the run exercises every kind of event: contacts, reversals, sticks and breakaways
    assert {"mesh", "slip", "stick"} <= kinds
    assert run.openings(1) >= 3
    assert len(ours) == len(ref) >= 30
    assert [k for _, k in ours] == [k for _, k in ref]
    # event times: measured 1.3e-12 s apart at most; the reference's rtol 1e-12 over
    # 74 phases of contact dynamics allows some 1e-11 s, and 1e-9 s is still six orders
    # below the shortest phase
    dt = np.array([a - b for (a, _), (b, _) in zip(ours, ref, strict=True)])
    assert np.max(np.abs(dt)) < 1e-9
    shortest = np.min(np.diff([t for t, _ in ours]))
    assert shortest > 4 * MAX_STEP


def test_bad_runs_are_refused_by_name():
    axis = GearedAxis(drives=DRIVES, inertia=J, servo=Servo(**SERVO), coulomb=TC,
                      stiction=TS)
    with pytest.raises(ParameterError, match="t_end"):
        simulate_backlash(axis, t_end=0.0)
    with pytest.raises(ParameterError, match="x0"):
        simulate_backlash(axis, t_end=1.0, x0=np.zeros(3))
    with pytest.raises(ParameterError, match="max_events"):
        simulate_backlash(GearedAxis(drives=DRIVES, inertia=J,
                                     servo=Servo(**SERVO, dither=DITHER), coulomb=TC,
                                     stiction=TS), t_end=T_END, max_events=5)
