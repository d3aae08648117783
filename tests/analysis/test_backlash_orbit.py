"""The exact limit cycle of a mass driven through a gear with backlash under PI position
control, against an independent event-driven integration (scipy's DOP853 at rtol 1e-12
with the contact switches as terminal events).

The reference is written here from the equations of motion, not from the module's
matrices: motor ``Jm wm' = u - tau``, load ``J w' = tau``, mesh torque ``tau = k (delta
-+ b/2) + c delta'`` in contact and 0 within the play, servo ``u = kp (r - theta) + ki z -
kv wm``, ``z' = r - theta``. Its period is read from the times at which the mesh closes
on its positive flank, after the transient has died out.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toolkit.analysis.backlash import Drive, GearedAxis, Servo, simulate_backlash
from toolkit.analysis.backlash_orbit import backlash_orbit
from toolkit.errors import ParameterError

# (motor inertia, load inertia, stiffness, damping, play, kp, ki, kv): a unit loop, and a
# lighter motor on a stiffer, undamped mesh with a larger play and other gains
CASES = {
    "unit": (1.0, 1.0, 100.0, 1.0, 0.01, 24.0, 16.0, 12.0),
    "stiff-undamped": (0.2, 3.0, 900.0, 0.0, 0.05, 60.0, 90.0, 9.0),
}


def _reference_period(Jm, J, k, c, b, kp, ki, kv, *, t_end, x0):
    def rhs(t, x, s):
        thm, wm, th, w, z = x
        d = thm - th
        tau = 0.0 if s == 0 else k * (d - s * b / 2) + c * (wm - w)
        u = kp * (0.0 - th) + ki * z - kv * wm
        return [wm, (u - tau) / Jm, w, tau / J, -th]

    def ev(level, direction):
        def e(t, x, s):
            return x[0] - x[2] - level
        e.terminal, e.direction = True, direction
        return e

    x, t = np.array(x0, dtype=float), 0.0
    d0 = x[0] - x[2]
    s = 0 if abs(d0) <= b / 2 else int(math.copysign(1, d0))
    closings = []
    while t < t_end:
        events = [ev(b / 2, 1), ev(-b / 2, -1)] if s == 0 else [ev(s * b / 2, -s)]
        sol = solve_ivp(rhs, (t, t_end), x, args=(s,), events=events, method="DOP853",
                        rtol=1e-12, atol=1e-15)
        t, x = sol.t[-1], sol.y[:, -1]
        if sol.status != 1:
            break
        if s == 0:
            s = 1 if len(sol.t_events[0]) else -1
            if s == 1:
                closings.append(t)
        else:
            s = 0
    return np.diff(closings)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_exact_orbit_period_matches_event_driven_solver(name):
    Jm, J, k, c, b, kp, ki, kv = CASES[name]
    axis = GearedAxis(drives=[Drive(inertia=Jm, stiffness=k, play=b, damping=c)], inertia=J,
                      servo=Servo(kp=kp, ki=ki, kv=kv))
    x0 = axis.initial_state(theta=5 * b, deltas=[-5 * b])
    orbit = backlash_orbit(axis, x0=x0, settle=10.0)
    assert orbit.stable and orbit.residual < 1e-14
    periods = _reference_period(Jm, J, k, c, b, kp, ki, kv, t_end=150.0, x0=x0)
    assert len(periods) > 20
    # the transient is gone: the last periods agree among themselves far below 1e-6
    assert np.ptp(periods[-5:]) < 1e-9 * periods[-1]
    assert abs(orbit.period - periods[-1]) <= 1e-6 * orbit.period
    # the orbit's phases: the mesh closes (section), opens, crosses the play to the
    # other flank and back, and the phases add up to the period
    assert math.isclose(sum(d for _, d in orbit.phases), orbit.period, rel_tol=1e-14)
    contacts = [m[0][0] for m, _ in orbit.phases]
    assert contacts[0] == 1 and -1 in contacts and 0 in contacts
    delta = orbit.state[0] - orbit.state[axis.index("theta")]
    assert delta == pytest.approx(b / 2, rel=1e-12)


def test_orbit_is_found_from_an_unsettled_start_and_is_one_cycle():
    Jm, J, k, c, b, kp, ki, kv = CASES["unit"]
    axis = GearedAxis(drives=[Drive(inertia=Jm, stiffness=k, play=b, damping=c)], inertia=J,
                      servo=Servo(kp=kp, ki=ki, kv=kv))
    x0 = axis.initial_state(theta=5 * b, deltas=[-5 * b])
    early = backlash_orbit(axis, x0=x0, settle=3.0)  # Newton from a transient's state
    late = backlash_orbit(axis, x0=x0, settle=40.0)
    assert early.iterations >= 2
    assert early.period == pytest.approx(late.period, rel=1e-12)
    np.testing.assert_allclose(early.state, late.state, atol=1e-12)
    # the exact run from the fixed point returns to it after one period
    run = simulate_backlash(axis, t_end=late.period * (1 + 1e-9), x0=late.state)
    assert run.kinds[-1] == ("end",)
    np.testing.assert_allclose(run.states[-1], late.state, atol=1e-9)


def test_a_loop_without_a_cycle_and_bad_input_are_refused_by_name():
    # a drive whose mesh stays on one flank (a bias larger than the servo ever asks)
    axis = GearedAxis(drives=[Drive(inertia=1.0, stiffness=100.0, play=0.01, bias=5.0)],
                      inertia=1.0, servo=Servo(kp=24.0, ki=0.0, kv=12.0), damping=5.0)
    with pytest.raises(ParameterError) as exc:
        backlash_orbit(axis, settle=5.0)
    assert exc.value.parameter in ("settle", "x0")
    with pytest.raises(ParameterError, match="play"):
        Drive(inertia=1.0, stiffness=100.0, play=0.0)
    with pytest.raises(ParameterError, match="torque_limit"):
        Drive(inertia=1.0, stiffness=100.0, play=0.1, torque_limit=-1.0)
    with pytest.raises(ParameterError, match="dither"):
        Servo(kp=1.0, ki=1.0, dither=(1e-3, 30.0))
    with pytest.raises(ParameterError, match="stiction"):
        GearedAxis(drives=[Drive(inertia=1.0, stiffness=1.0, play=0.1)], inertia=1.0,
                   servo=Servo(kp=1.0, ki=0.0), coulomb=2.0, stiction=1.0)


def test_exact_jacobian_of_the_return_map_equals_central_differences():
    from toolkit.analysis.backlash_orbit import _return_map

    Jm, J, k, c, b, kp, ki, kv = CASES["unit"]
    axis = GearedAxis(drives=[Drive(inertia=Jm, stiffness=k, play=b, damping=c)], inertia=J,
                      servo=Servo(kp=kp, ki=ki, kv=kv))
    orbit = backlash_orbit(axis, x0=axis.initial_state(theta=5 * b, deltas=[-5 * b]),
                           settle=10.0)
    x = orbit.state
    _, _, _, jac = _return_map(axis, x, tmax=100.0, max_events=100)
    g = np.zeros(axis.n_states)
    g[axis.index("theta_m", 0)], g[axis.index("theta")] = 1.0, -1.0
    Q = np.linalg.svd(g[None, :])[2][1:].T  # directions within the section
    h = 1e-7  # central differences: error O(h^2) of the smooth map, rounding 1e-16/h
    fd = np.column_stack([
        (_return_map(axis, x + h * q, tmax=100.0, max_events=100)[0]
         - _return_map(axis, x - h * q, tmax=100.0, max_events=100)[0]) / (2 * h)
        for q in Q.T])
    assert np.max(np.abs(jac @ Q - fd)) < 1e-8 * max(1.0, np.max(np.abs(fd)))
    # the multipliers are those of that Jacobian on the section
    np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(Q.T @ jac @ Q))),
                               np.sort(np.abs(orbit.multipliers)), rtol=1e-12)
