"""toolkit.friction.reversal_torque against a brute-force run of an inertial wheel.

The wheel is a one-state plant ``J v' = T + A sin(w t)`` run through the reference
simulator (raw law of paper eq. 1, 4-7, no averaging) with 10^4 steps per period.
"""

import math

import numpy as np
import pytest

from tests.lazy import ct
from toolkit.friction import (
    coulomb_describing_function,
    reversal_fundamental,
    reversal_torque,
)
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate

STEPS_PER_PERIOD = 10_000
PERIODS = 10
SETTLE = 4  # periods left out: the start from rest and the approach to the orbit

# (Tc N m, Ts N m, J kg m^2, f Hz): a unit case, and the paper's pinion friction level
# (5642 N m, Ts = 1.2 Tc, eq. 3) at the 30 Hz dither frequency on an assumed inertia
CASES = [(1.0, 1.25, 2.0, 1.0), (5642.0, 1.2 * 5642.0, 40.0, 30.0)]


def _wheel(J):
    return ct.ss([[0.0]], [[1.0 / J, 1.0 / J]], [[1.0]], [[0.0, 0.0]],
                 inputs=["friction", "torque"], outputs=["velocity"], states=["v"],
                 name="inertial_wheel")


def _run(Tc, Ts, J, f, A):
    w = 2.0 * math.pi * f
    dt = 1.0 / (f * STEPS_PER_PERIOD)
    res = simulate(_wheel(J), Karnopp(Tc, Ts, 1e-12 * Tc / J), PERIODS / f, dt=dt,
                   inputs={"torque": lambda t: A * np.sin(w * t)})
    return res, w, dt


def _stuck_runs(res, dt, f):
    """Lengths (steps) of the stuck runs after the settling periods."""
    n0 = int(round(SETTLE / (f * dt)))
    idx = np.nonzero(np.asarray(res.stuck)[n0:])[0]
    if idx.size == 0:
        return []
    return [len(r) for r in np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1)]


@pytest.mark.slow
@pytest.mark.parametrize(("Tc", "Ts", "J", "f"), CASES)
def test_slightly_above_the_bound_the_wheel_never_sticks(Tc, Ts, J, f):
    # 0.5 % above: the reversal instant is resolved to one step (w dt = 2 pi 1e-4), which
    # moves the applied torque at reversal by at most A w dt ~ 6e-4 A, 8x below the margin
    res, _w, dt = _run(Tc, Ts, J, f, 1.005 * reversal_torque(Tc, Ts))
    # a reversal may end its crossing step at exactly v = 0 (the law's stick branch for
    # that one step, where the continuous wheel turns round within it); never longer
    assert max(_stuck_runs(res, dt, f), default=0) <= 1


@pytest.mark.parametrize(("Tc", "Ts", "J", "f"), CASES)
def test_slightly_below_the_bound_the_wheel_sticks_every_half_cycle(Tc, Ts, J, f):
    # 0.5 % below: the wheel is held at every reversal until the applied torque reaches
    # Ts; the dwell (about 0.2 % of the period here) lasts many steps, not the single
    # step of the crossing above
    res, _w, dt = _run(Tc, Ts, J, f, 0.995 * reversal_torque(Tc, Ts))
    runs = _stuck_runs(res, dt, f)
    assert len(runs) == 2 * (PERIODS - SETTLE)
    assert min(runs) >= 5


@pytest.mark.parametrize(("Tc", "Ts", "J", "f"), CASES)
def test_reversal_happens_where_the_applied_torque_is_predicted(Tc, Ts, J, f):
    # the non-stop orbit reverses at cos(phi) = pi Tc / (2 A): applied torque there is
    # sqrt(A^2 - (pi Tc/2)^2). Zero crossings by linear interpolation between steps; the
    # held (zero-order hold) torque and the one-step friction switch leave an error
    # within A w dt
    A = 1.5 * reversal_torque(Tc, Ts)
    res, w, dt = _run(Tc, Ts, J, f, A)
    n0 = int(round(SETTLE / (f * dt)))
    v, t = res.velocity[n0:], res.t[n0:]
    k = np.nonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0]
    k = k[v[k] != 0.0]
    t_rev = t[k] + dt * v[k] / (v[k] - v[k + 1])
    applied = np.abs(A * np.sin(w * t_rev))
    assert len(t_rev) >= 2 * (PERIODS - SETTLE) - 1
    np.testing.assert_allclose(applied, math.sqrt(A ** 2 - (math.pi * Tc / 2) ** 2),
                               atol=A * w * dt)


def test_fundamental_bound_is_the_amplitude_bound_through_the_relay():
    # (omega J a)^2 + (4 Tc/pi)^2 = A_T^2 in the describing-function model: the two bounds
    # are one; 1e-12 relative covers the rounding of the square roots
    for Tc, Ts in [(1.0, 1.0), (1.0, 1.3), (5642.0, 7000.0)]:
        relay = float(coulomb_describing_function(1.0, Tc))
        assert math.isclose(reversal_fundamental(Tc, Ts) ** 2 + relay ** 2,
                            reversal_torque(Tc, Ts) ** 2, rel_tol=1e-12)
        assert math.isclose(reversal_torque(Tc, Ts), math.hypot(Ts, math.pi * Tc / 2),
                            rel_tol=1e-15)


@pytest.mark.parametrize(("Tc", "Ts", "match"), [(0.0, 1.0, "Tc"), (-1.0, 1.0, "Tc"),
                                                 (1.0, float("nan"), "Ts"),
                                                 (1.0, 0.9, "Ts must be >= Tc"),
                                                 ("1", 2.0, "Tc")])
def test_bad_friction_is_rejected_with_the_parameter_named(Tc, Ts, match):
    for fn in (reversal_torque, reversal_fundamental):
        with pytest.raises((ValueError, TypeError), match=match):
            fn(Tc, Ts)
