"""The Stribeck law with its events located inside the steps (``events=True``), against
an event-driven continuous solution written here.

The PID-positioned mass of tests/simulation/test_simulate_validation.py, with a
Stribeck curve (delta = 1 and 2) and a viscous term: the reference integrates each
slip phase with the curve (scipy DOP853, tolerances 1e-11, terminal event at v = 0)
and each stick phase until the applied force reaches Ts, so it shares nothing with
the stepped law.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.lazy import ct
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import Stribeck
from toolkit.simulation.simulate_laws import simulate_law
from toolkit.simulation.simulator import simulate

M, KP, KI, KD = 1.0, 4.0, 6.0, 2.0
TC, TS, VS, SIGMA2, SETPOINT = 1.0, 1.5, 0.1, 0.2, 1.0


def pid_mass():
    """Mass m with force Kp (r - x) + Ki z - Kd v + T, z' = r - x (states z, x, v)."""
    A = [[0, -1, 0], [0, 0, 1], [KI / M, -KP / M, -KD / M]]
    B = [[0, 1], [0, 0], [1 / M, KP / M]]
    C = [[0, 1, 0], [0, 0, 1]]
    return ct.ss(A, B, C, 0, inputs=["friction", "setpoint"],
                 outputs=["position", "velocity"], states=["z", "x", "v"])


def law(delta):
    return Stribeck(Tc=TC, Ts=TS, vs=VS, delta=delta, sigma2=SIGMA2, vc=1e-9)


def stribeck_event_solver(delta, t_end, t_grid):
    """Stick: v = 0 until |F| = Ts (F = Kp (r - x) + Ki z); slip in direction s:
    m v' = F - Kd v - s g(|v|) - sigma2 v until v = 0, then stuck if |F| <= Ts, else
    slip the other way. Returns the position on ``t_grid``."""
    r = SETPOINT

    def force(y):
        return KP * (r - y[1]) + KI * y[0]

    def curve(av):
        return TC + (TS - TC) * math.exp(-((av / VS) ** delta))

    t, y, mode = 0.0, np.zeros(3), 0
    pieces = []
    while t < t_end:
        if mode == 0 and abs(force(y)) > TS:
            mode = 1 if force(y) > 0 else -1
        if mode == 0:
            def rhs(_t, y):
                return [r - y[1], 0.0, 0.0]

            def event(_t, y):
                return abs(force(y)) - TS
        else:
            def rhs(_t, y, s=mode):
                v = y[2]
                return [r - y[1], v,
                        (force(y) - KD * v - s * curve(abs(v)) - SIGMA2 * v) / M]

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
            else:
                y[2] = 0.0
                F = force(y)
                mode = 0 if abs(F) <= TS else (1 if F > 0 else -1)
    x = np.empty_like(t_grid)
    for sol in pieces:
        sel = (t_grid >= sol.t[0]) & (t_grid <= sol.t[-1])
        x[sel] = sol.sol(t_grid[sel])[1]
    return x


#: one pytest-xdist worker runs this module (tests/conftest.py): its tests share the
#  event-driven reference of ``references``
ONE_WORKER = True


@pytest.fixture(scope="module")
def references():
    t = np.arange(0.0, 12.0, 5e-5)
    return t, {d: stribeck_event_solver(d, 12.0, t) for d in (1.0, 2.0)}


@pytest.mark.parametrize("delta", [1.0, 2.0])
@pytest.mark.parametrize("events, order", [(False, (0.6, 1.5)), (True, (1.7, 2.5))])
def test_stribeck_hunting_converges_at_the_order_of_its_events(references, delta, events,
                                                               order):
    """The mean position error over 0-12 s against the event-driven reference at
    dt = 8e-4 .. 1e-4 falls as dt^q; q is the least-squares slope. At the step
    boundaries (``events=False``) q is about 1 (the curve read at the step's start and
    each event resolved to one step); located (``events=True``) about 2, with errors
    two to three decades smaller at 1e-4 s."""
    t_ref, refs = references
    dts = [8e-4, 4e-4, 2e-4, 1e-4]
    errs = []
    for dt in dts:
        r = simulate(pid_mass(), law(delta), 12.0, dt=dt, inputs={"setpoint": SETPOINT},
                     events=events)
        errs.append(np.mean(np.abs(r["position"] - np.interp(r.t, t_ref, refs[delta]))))
    q = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert order[0] < q < order[1], f"observed order {q:.2f}, errors {errs}"
    if events:
        assert errs[-1] < 1e-6, errs  # the boundary law's is ~1e-4 here
    else:
        assert errs[-1] > 1e-5, errs


def test_flat_curve_is_the_located_karnopp_law_bitwise():
    """Ts = Tc and no viscous term: every branch is the located Karnopp law's."""
    plant, inputs = pid_mass(), {"setpoint": 1.0}
    a = simulate(plant, Karnopp(Tc=1.0, Ts=1.0, vc=1e-6), 20.0, dt=1e-3, inputs=inputs)
    b = simulate(plant, Stribeck(Tc=1.0, Ts=1.0, vs=1e-3, vc=1e-6), 20.0, dt=1e-3,
                 inputs=inputs, events=True)
    assert a.stuck.any() and not a.stuck.all()
    np.testing.assert_array_equal(a.velocity, b.velocity)
    np.testing.assert_array_equal(a.friction, b.friction)
    np.testing.assert_array_equal(a.stuck, b.stuck)


def test_default_locates_the_events():
    """By default (``events`` None in simulate, True in simulate_law) the Stribeck
    numbers are those of the located loop; ``events=False`` gives the step-boundary
    loop's, which differ."""
    plant, inputs = pid_mass(), {"setpoint": 1.0}
    a = simulate(plant, law(2.0), 5.0, dt=1e-3, inputs=inputs)
    b = simulate(plant, law(2.0), 5.0, dt=1e-3, inputs=inputs, events=True)
    c = simulate(plant, law(2.0), 5.0, dt=1e-3, inputs=inputs, events=False)
    d = simulate_law(plant, law(2.0), 5.0, dt=1e-3, inputs=inputs)
    np.testing.assert_array_equal(a.velocity, b.velocity)
    np.testing.assert_array_equal(a.velocity, d.velocity)
    assert not np.array_equal(a.velocity, c.velocity)


def test_located_law_keeps_the_invariants():
    """|T| <= Ts + sigma2 |v|, a stuck step ends at v = 0 exactly, and the friction at a
    step's end opposes the motion it leaves (T_i v_{i+1} <= 0)."""
    r = simulate(pid_mass(), law(2.0), 30.0, dt=1e-3, inputs={"setpoint": 1.0},
                 events=True)
    v_next = r.velocity[1:]
    assert np.all(r.friction[:-1] * v_next <= 1e-15)
    vmax = np.maximum(np.abs(r.velocity[:-1]), np.abs(v_next))
    assert np.all(np.abs(r.friction[:-1]) <= TS + SIGMA2 * vmax + 1e-12)
    assert np.all(v_next[r.stuck[:-1]] == 0.0)
    assert 0.3 < r.stuck_fraction(15, 30) < 0.9




def dithered_pid_mass():
    """The PID mass with a dither force input (N) beside the set-point."""
    A = [[0, -1, 0], [0, 0, 1], [KI / M, -KP / M, -KD / M]]
    B = [[0, 1, 0], [0, 0, 0], [1 / M, KP / M, 1 / M]]
    C = [[0, 1, 0], [0, 0, 1]]
    return ct.ss(A, B, C, 0, inputs=["friction", "setpoint", "dither"],
                 outputs=["position", "velocity"], states=["z", "x", "v"])


@pytest.mark.parametrize("events, limit", [(True, 1e-3), (False, None)])
def test_dithered_residual_converges_with_the_step(events, limit):
    """A 24 N, 47 Hz dither quenches most of the hunting; the largest position error
    over 20-30 s at the step rule's step (66 us) and half of it. Located: within 1e-3
    (measured 4.4e-6 relative), well inside the 2 % asked of a dithered residual; at
    the step boundaries the same pair differs by 6.8e-3 (measured), which the bound
    separates."""
    plant = dithered_pid_mass()
    inputs = {"setpoint": SETPOINT, "dither": Dither(24.0, 47.0)}
    first = simulate(plant, law(2.0), 30.0, inputs=inputs, events=events)
    dt = first.dt
    half = simulate(plant, law(2.0), 30.0, dt=dt / 2, inputs=inputs, events=events)
    err = [np.abs(r["position"][r.t >= 20.0] - SETPOINT).max() for r in (first, half)]
    change = abs(err[0] - err[1]) / err[1]
    if limit is None:
        assert change > 2e-3  # the boundary law's step error, which the bound above separates
    else:
        assert change < limit


def test_events_flag_is_checked():
    with pytest.raises(TypeError, match="events"):
        simulate_law(pid_mass(), law(2.0), 1.0, dt=1e-3, inputs={"setpoint": 1.0},
                     events="yes")


def test_batch_summary_with_located_events_matches_single_runs():
    """simulate_batch(..., summary=...) runs the located loop for the Stribeck law (by
    default and with events=True): its window statistics are those of the single
    located runs, and differ from the step-boundary loop's (events=False)."""
    from toolkit.simulation.simulator import simulate_batch

    plant = pid_mass()
    cases = [{"inputs": {"setpoint": sp}} for sp in (0.5, 1.0)]
    summ = simulate_batch(plant, cases, 10.0, dt=1e-3, friction=law(2.0), summary=(5, 10),
                          events=True)
    default = simulate_batch(plant, cases, 10.0, dt=1e-3, friction=law(2.0),
                             summary=(5, 10))
    plain = simulate_batch(plant, cases, 10.0, dt=1e-3, friction=law(2.0), summary=(5, 10),
                           events=False)
    np.testing.assert_array_equal(summ.maximum["position"], default.maximum["position"])
    for c, case in enumerate(cases):
        r = simulate(plant, law(2.0), 10.0, dt=1e-3, inputs=case["inputs"], events=True)
        x = r["position"][r.t >= 5.0 - 1e-9]
        assert summ.maximum["position"][c] == pytest.approx(x.max(), rel=1e-12)
        assert summ.minimum["position"][c] == pytest.approx(x.min(), rel=1e-12)
        assert summ.maximum["position"][c] != plain.maximum["position"][c]
