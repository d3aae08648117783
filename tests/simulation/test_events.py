"""The simulator's events located inside their steps (toolkit.simulation.kernel_events).

- Relay feedback (Ts = Tc, and a relay with hysteresis) on third-order plants: the
  simulated period at 1 ms within 0.1 step of the exact switching orbit of
  ``predict_limit_cycle(method="exact")``; with the switches at the step boundaries
  (``events=False``) the same runs are off by 1.5 to 2.8 steps (measured: -1.7507 steps
  on 8/(s+1)^3, -2.8473 and +1.4954 steps on the second plant).
- The dead-zone relay: only the levels -b, 0, b, and no switch while the velocity stays
  inside the dead zone.
- The GBT model under its designed dither (slow): the window maximum of the
  cross-elevation error changes by less than 2 % between the step rule's step and half
  of it, and amplitudes 0.01 deg/s apart give errors within 20 % of each other.
"""

import warnings
from functools import partial

import numpy as np
import pytest

from tests.lazy import ct, deferred
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate
from toolkit.simulation.substep import chebyshev_values, substep_series

# subclasses of python-control's nonlinearity: imported on a test's first call
DeadZoneRelay = deferred("toolkit.friction", "DeadZoneRelay")
RelayHysteresis = deferred("toolkit.friction", "RelayHysteresis")


def cube_plant():
    """8 / (s + 1)^3 from the friction input to the velocity."""
    A = np.array([[-1.0, 0, 0], [1, -1, 0], [0, 1, -1]])
    return ct.ss(A, [[8.0], [0], [0]], [[0, 0, 1.0]], 0, inputs=["friction"],
                 outputs=["velocity"])


def mixed_plant():
    """20 / ((s + 2)(s + 1)(s + 3)), an axis of its own for the relay tests."""
    A = np.array([[-2.0, 0, 0], [1, -1, 0], [0, 1, -3]])
    return ct.ss(A, [[20.0], [0], [0]], [[0, 0, 1.0]], 0, inputs=["friction"],
                 outputs=["velocity"])


def periods(r):
    """Intervals between upward zero crossings of the velocity, each crossing placed by
    linear interpolation between its samples (error O(dt^2 v'' / v'), about 1e-4 step
    here)."""
    v, t = r.velocity, r.t
    up = np.flatnonzero((v[:-1] <= 0) & (v[1:] > 0))
    return np.diff(t[up] + r.dt * (-v[up]) / (v[up + 1] - v[up]))


#: (the plant's builder, the law's builder): built when the test runs, not at collection
CASES = [(cube_plant, partial(Karnopp, 1.0, 1.0, 1e-9)),
         (mixed_plant, partial(Karnopp, 1.0, 1.0, 1e-9)),
         (mixed_plant, partial(RelayHysteresis, 1.0, 0.1))]


@pytest.mark.slow
@pytest.mark.parametrize("make, law", CASES)
def test_relay_period_within_a_tenth_of_a_step(make, law):
    """Started off the cycle and attracted to it: the last three periods at 1 ms within
    0.1 step of the exact orbit (observed within 2e-4 step); with the switches at the
    step ends more than a step off."""
    plant, law, dt = make(), law(), 1e-3
    exact = predict_limit_cycle(plant, law, method="exact").period
    located = periods(simulate(plant, law, 40.0, dt=dt, x0=[0.1, 0.0, 0.0]))[-3:]
    np.testing.assert_allclose(located, exact, rtol=0, atol=0.1 * dt)
    boundary = periods(simulate(plant, law, 40.0, dt=dt, x0=[0.1, 0.0, 0.0],
                                events=False))[-3:]
    assert np.all(np.abs(boundary - exact) > dt)


def test_relay_hysteresis_switches_at_its_thresholds():
    """The relay's torque is -b while the velocity has last been above c and +b after it
    has fallen below -c; the located switch leaves the velocity at the threshold to
    rounding of the series (1e-9 of the peak velocity allowed)."""
    law = RelayHysteresis(0.5, 0.2)
    r = simulate(mixed_plant(), law, 20.0, dt=1e-3, x0=[0.1, 0.0, 0.0])
    T, v = r.friction, r.velocity
    assert set(np.unique(T)) == {-0.5, 0.5}
    vn = v[1:]
    assert np.all(T[:-1][vn > 0.2 + 1e-9 * np.abs(v).max()] == -0.5)
    assert np.all(T[:-1][vn < -0.2 - 1e-9 * np.abs(v).max()] == 0.5)


def test_dead_zone_relay_levels_and_dead_zone():
    """Levels -b, 0, b only; a dead zone wider than the motion never switches (the run is
    the linear decay from x0); a narrow one sustains switching."""
    wide = simulate(cube_plant(), DeadZoneRelay(1.0, 10.0), 10.0, dt=1e-3, x0=[0.1, 0, 0])
    assert np.all(wide.friction == 0.0)
    narrow = simulate(cube_plant(), DeadZoneRelay(1.0, 0.05), 20.0, dt=1e-3,
                      x0=[2.0, 0, 0])
    assert set(np.unique(narrow.friction)) <= {-1.0, 0.0, 1.0}
    assert np.count_nonzero(np.diff(narrow.friction)) > 10
    assert np.abs(narrow.velocity[narrow.t > 10]).max() > 0.05


@pytest.mark.parametrize("make", [cube_plant, mixed_plant])
def test_substep_series_matches_the_discretisation(make):
    """The series at the step's end equal the zero-order hold's Cv Ad and Cv Bdf (to
    1e-12 of their size)."""
    from toolkit.simulation.discrete import discretize

    plant = make()
    dp = discretize(plant, 1e-2)
    A, B, C = (np.asarray(a, dtype=float) for a in (plant.A, plant.B, plant.C))
    s = substep_series(A, B, C[0], jf=0, exo=[], dt=1e-2)
    end = chebyshev_values(s.vx, 1.0).ravel()
    np.testing.assert_allclose(end, dp.C[0] @ dp.Ad, rtol=0,
                               atol=1e-12 * np.abs(dp.C[0] @ dp.Ad).max())
    assert chebyshev_values(s.g, 1.0) == pytest.approx(dp.g, rel=1e-12)
    assert s.error < 1e-11


def _gbt_sweep(amps, dt):
    from toolkit.core.units import MDEG
    from toolkit.design import validation as val
    from toolkit.design.selection import select_dither
    from toolkit.models.telescope import gbt

    m = gbt()
    d = select_dither(m, rate=0.3 * MDEG)
    amps = d.amplitude if amps is None else amps
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        xel, _, _ = val._simulate(m.plant, d, np.atleast_1d(amps), 40.0, dt, (35.0, 40.0),
                                  ramp=0.0, workers=2, friction=m.friction,
                                  undithered=False)
    return xel, d


def _rule_step():
    from toolkit.core.units import MDEG
    from toolkit.design.selection import select_dither
    from toolkit.friction.dither import Dither
    from toolkit.models.telescope import gbt
    from toolkit.simulation.steps import resolving_step

    m = gbt()
    d = select_dither(m, rate=0.3 * MDEG)
    return resolving_step(m.plant, m.friction, inputs={
        "rate": d.rate, "dither": Dither(d.amplitude, d.frequency, d.waveform)})[0]


@pytest.mark.slow
def test_gbt_dithered_residual_converges_with_the_step():
    """The max cross-elevation error over the paper's window (35-40 s) at the designed
    dither: the step rule's step and half of it within 2 % (measured 1.6 %, 0.5015 and
    0.4937 udeg; with the events at the step ends 3.3 %)."""
    dt = _rule_step()
    xel = [_gbt_sweep(None, h)[0][0] for h in (dt, dt / 2)]
    assert abs(xel[0] - xel[1]) < 0.02 * xel[1]


@pytest.mark.slow
def test_gbt_sweep_is_smooth_on_a_fine_grid():
    """Amplitudes 0.01 deg/s apart about the design: neighbouring errors within 20 % of
    each other (measured at most 14.3 % over 0.54-1.04 deg/s at 0.1 ms; 51.4 % with the
    events at the step ends), so that a sweep's minimum does not hang on its grid."""
    from toolkit.core.units import DEG

    _, d = _gbt_sweep(None, 1e-4)
    amps = (np.round(d.amplitude / DEG, 2) + 0.01 * np.arange(-3, 4)) * DEG
    xel, _ = _gbt_sweep(amps, _rule_step())
    rel = np.abs(np.diff(xel)) / np.minimum(xel[1:], xel[:-1])
    assert rel.max() < 0.2
