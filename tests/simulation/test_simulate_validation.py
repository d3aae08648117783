"""Reference simulator against solutions derived independently.

- A PID-positioned mass with stiction above Coulomb hunting around its set-point,
  against an event-driven continuous solver written here (scipy solve_ivp with events
  for the stick and slip switches, tolerances 1e-11).
- A third-order plant under relay feedback (Ts = Tc: the law is a relay), against the
  exact symmetric limit cycle from the half-period condition with matrix exponentials.
- Convergence as dt halves, and the observed order.
"""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from tests.lazy import ct
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate

# ----------------------------------------------------------------- PID hunting

M, KP, KI, KD = 1.0, 4.0, 6.0, 2.0  # linear loop m s^3 + Kd s^2 + Kp s + Ki: stable (Kd Kp > m Ki)
TC, TS, SETPOINT = 1.0, 1.5, 1.0


def pid_mass():
    """Mass m with force Kp (r - x) + Ki z - Kd v + T, z' = r - x.

    States z (integral of the error), x, v; inputs friction and setpoint r. The
    derivative acts on the measured velocity, so the velocity has relative degree one
    from the friction and no feedthrough.
    """
    A = [[0, -1, 0], [0, 0, 1], [KI / M, -KP / M, -KD / M]]
    B = [[0, 1], [0, 0], [1 / M, KP / M]]
    C = [[0, 1, 0], [0, 0, 1]]
    return ct.ss(A, B, C, 0, inputs=["friction", "setpoint"], outputs=["position", "velocity"],
                 states=["z", "x", "v"])


def pid_event_solver(t_end, t_grid):
    """Continuous Coulomb + stiction, switched exactly at events (independent reference).

    Modes: stuck (v = 0, z' = r - x, until |F| = Ts with F = Kp (r - x) + Ki z) and
    sliding in direction s (m v' = F - Kd v - Tc s, until v = 0, then stuck if |F| <= Ts
    else sliding the other way). Returns the position on ``t_grid`` and the breakaway
    instants.
    """
    r = SETPOINT

    def force(y):
        return KP * (r - y[1]) + KI * y[0] - KD * y[2]

    t, y, mode = 0.0, np.zeros(3), 0
    pieces, breakaways = [], []
    while t < t_end:
        if mode == 0 and abs(force(y)) > TS:  # breaks away at once
            mode = 1 if force(y) > 0 else -1
            breakaways.append(t)
        if mode == 0:
            def rhs(_t, y):
                return [r - y[1], 0.0, 0.0]

            def event(_t, y):
                return abs(force(y)) - TS
        else:
            def rhs(_t, y, s=mode):
                return [r - y[1], y[2], (force(y) - TC * s) / M]

            def event(_t, y):
                return y[2]
            event.direction = -mode
        event.terminal = True
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", events=event, rtol=1e-11,
                        atol=1e-13, dense_output=True, max_step=0.05)
        pieces.append(sol)
        t, y = sol.t[-1], sol.y[:, -1].copy()
        if sol.status == 1:
            if mode == 0:
                mode = 1 if force(y) > 0 else -1
                breakaways.append(t)
            else:
                y[2] = 0.0
                F = force(y)
                mode = 0 if abs(F) <= TS else (1 if F > 0 else -1)
    x = np.empty_like(t_grid)
    for sol in pieces:
        sel = (t_grid >= sol.t[0]) & (t_grid <= sol.t[-1])
        x[sel] = sol.sol(t_grid[sel])[1]
    return x, np.array(breakaways)


#: one pytest-xdist worker runs this module (tests/conftest.py): its tests share the
#  event-driven reference of ``pid_reference``
ONE_WORKER = True


@pytest.fixture(scope="module")
def pid_reference():
    t = np.arange(0.0, 60.0, 1e-4)
    x, breakaways = pid_event_solver(60.0, t)
    return t, x, breakaways


def test_pid_hunting_matches_event_driven_solver(pid_reference):
    """Hunting amplitude and the breakaway instants against the event-driven solution.

    The simulator resolves each stick-slip event to one step, so the interval between
    two breakaways is within 2 dt of the exact one, and positions differ by at most
    about v_max * dt per event: the peak-to-peak tolerance is 2 v_max dt (3e-4 here,
    0.15 % of the amplitude).
    """
    t_ref, x_ref, brk_ref = pid_reference
    dt = 1e-4
    r = simulate(pid_mass(), Karnopp(TC, TS, 1e-9), 60.0, dt=dt, inputs={"setpoint": SETPOINT})
    win = t_ref >= 30.0
    p2p_ref = x_ref[win].max() - x_ref[win].min()
    assert p2p_ref > 0.1  # it does hunt
    vmax = np.abs(r.velocity).max()
    assert r.peak_to_peak("position", 30.0, 60.0) == pytest.approx(p2p_ref, abs=2 * vmax * dt)
    s = r.stuck.astype(int)
    brk = r.t[np.flatnonzero(np.diff(s) == -1) + 1]
    # the steady cycle (the start has a reversal that the step resolves as one stuck step)
    brk, brk_ref = brk[brk > 5.0], brk_ref[brk_ref > 5.0]
    assert len(brk) == len(brk_ref) >= 10
    # intervals between breakaways: each end within a step, so within 2 dt
    np.testing.assert_allclose(np.diff(brk), np.diff(brk_ref), rtol=0, atol=2 * dt)
    # instants: the cycle is autonomous, so a phase offset picked up in the transient is
    # kept, not corrected (observed 2-3 dt); 5 dt allowed
    np.testing.assert_allclose(brk, brk_ref, rtol=0, atol=5 * dt)
    assert 0.5 < r.stuck_fraction(30, 60) < 0.9


@pytest.mark.parametrize("events, order", [(False, (0.6, 1.6)), (True, (1.7, 2.4))])
def test_pid_hunting_converges(pid_reference, events, order):
    """Convergence as dt halves: the hunting amplitude changes by < 1 %, at the order of
    the event handling.

    The mean position error against the event-driven reference over 0-12 s at
    dt = 8e-4 .. 1e-4 falls as dt^q; the least-squares q is the observed order. With the
    events at the step boundaries (``events=False``) it is about 1.0 (the law is exact
    between events and resolves each event to one step; the errors are irregular, the
    event phase within the step being arbitrary, hence the band 0.6 < q < 1.6). With the
    events located inside their steps (the default) it was measured at 2.00: what is
    left is the stuck phase's friction held constant over each step, second order.
    """
    t_ref, x_ref, _ = pid_reference
    law = Karnopp(TC, TS, 1e-9)
    dts = [8e-4, 4e-4, 2e-4, 1e-4]
    amps, errs = [], []
    for dt in dts:
        r = simulate(pid_mass(), law, 60.0, dt=dt, inputs={"setpoint": SETPOINT},
                     events=events)
        amps.append(r.peak_to_peak("position", 30.0, 60.0))
        early = r.t < 12.0
        errs.append(np.mean(np.abs(r["position"][early] - np.interp(r.t[early], t_ref, x_ref))))
    amps = np.array(amps)
    assert np.all(np.abs(np.diff(amps)) / amps[1:] < 0.01)
    q = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert order[0] < q < order[1], f"observed order {q:.2f}"


# ----------------------------------------------------------------- relay limit cycle

K_RELAY = 8.0
A3 = np.array([[-1.0, 0, 0], [1, -1, 0], [0, 1, -1]])
B3 = np.array([K_RELAY, 0, 0])
C3 = np.array([0, 0, 1.0])


def relay_cycle(Tc):
    """Exact symmetric relay cycle of G(s) = K / (s + 1)^3 under T = -Tc sgn(v).

    Over a half period h with v > 0 the input is -Tc, so
    x(h) = e^{Ah} x0 - Tc A^{-1} (e^{Ah} - I) B. Symmetry x(h) = -x0 gives
    x0(h) = Tc (I + e^{Ah})^{-1} A^{-1} (e^{Ah} - I) B, and switching at v = 0 requires
    C x0(h) = 0: solved for h by Brent's method. Returns (period 2h, peak velocity, x0).
    """
    I3 = np.eye(3)

    def x0_of(h):
        E = scipy.linalg.expm(A3 * h)
        return Tc * np.linalg.solve(I3 + E, np.linalg.solve(A3, (E - I3) @ B3))

    h = brentq(lambda h: C3 @ x0_of(h), 1.0, 3.0, xtol=1e-14)
    x0 = x0_of(h)

    def v_at(s):
        E = scipy.linalg.expm(A3 * s)
        return C3 @ (E @ x0 - Tc * np.linalg.solve(A3, (E - I3) @ B3))

    coarse = np.array([v_at(s) for s in np.linspace(0.0, h, 201)])
    assert np.all(coarse[1:-1] > 0)  # a genuine half cycle: no other zero of v inside
    k = int(np.argmax(coarse))
    peak = minimize_scalar(lambda s: -v_at(s), bounds=(h * (k - 1) / 200, h * (k + 1) / 200),
                           method="bounded", options={"xatol": 1e-10})
    vmax = -peak.fun
    return 2 * h, vmax, x0


def relay_plant():
    return ct.ss(A3, B3[:, None], C3[None, :], 0, inputs=["friction"], outputs=["velocity"])


@pytest.mark.parametrize("Tc", [1.0, 0.25])
def test_relay_feedback_reproduces_exact_limit_cycle(Tc):
    """Ts = Tc: the period and amplitude of the exact relay cycle to 1 %.

    The switch is taken at the start of the step in which the velocity would cross zero,
    so each half period is short by less than one step: |period error| <= 2 dt
    (0.05 % at dt = 1 ms); the amplitude error is of the same relative order (0.1 %
    observed). Started off the cycle, the run must be attracted to it.
    """
    P, vpk, _ = relay_cycle(Tc)
    dt = 1e-3
    r = simulate(relay_plant(), Karnopp(Tc, Tc, 1e-9), 40.0, dt=dt, x0=[0.1 * Tc, 0.0, 0.0])
    v = r.velocity
    up = np.flatnonzero((v[:-1] <= 0) & (v[1:] > 0))
    periods = np.diff(r.t[up])[-4:]
    np.testing.assert_allclose(periods, P, rtol=0, atol=2 * dt)
    assert r.peak_to_peak("velocity", 25.0, 40.0) / 2 == pytest.approx(vpk, rel=0.01)
    assert r.max_abs("velocity", 25.0, 40.0) == pytest.approx(vpk, rel=2e-3)


def test_relay_cycle_error_is_first_order_with_events_at_step_ends():
    """From the exact cycle's state, with the switches at the step boundaries
    (``events=False``), the period error shrinks ~10 x per decade of dt (the located
    switches: tests/simulation/test_events.py)."""
    P, vpk, x0 = relay_cycle(1.0)
    errs = []
    for dt in (1e-2, 1e-3):
        r = simulate(relay_plant(), Karnopp(1.0, 1.0, 1e-9), 12.0, dt=dt, x0=x0,
                     events=False)
        v = r.velocity
        up = np.flatnonzero((v[:-1] <= 0) & (v[1:] > 0))
        errs.append(abs(np.diff(r.t[up])[-1] - P))
    assert errs[1] < errs[0] / 5
    assert math.isfinite(vpk)
