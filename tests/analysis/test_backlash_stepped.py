"""A geared axis with backlash through the reference simulator, contact phase by
contact phase (:func:`toolkit.analysis.backlash_stepped.simulate_backlash_stepped`):

- the limit cycle of a mass through a gear with backlash under PI position control
  (the two loops of tests/analysis/test_backlash_orbit.py) against the independent
  event-driven integration written there (scipy's DOP853, rtol 1e-12, the contact
  switches as terminal events): the same period to 1e-6 (measured 1.7e-8 and 1.1e-10,
  the first the effect of the 1e-9 N m of friction the reference simulator's law needs;
  at 1 ms and 0.1 ms alike);
- the counter-torqued two-drive azimuth of tests/design/test_backlash_pair.py: the
  design's chosen dither keeps both contacts closed at every corner of the friction
  range, start-up included, and a dither above the design's backlash limit opens drive
  0's mesh, as often as the exact run does (6 times in 3 s at 1.1 times the limit, 180
  at 1.5 times), drive 1's never.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.analysis.test_backlash_orbit import CASES, _reference_period
from tests.design.test_backlash_pair import CORNERS, RATE, SETTLE, TC, TS, _axis
from toolkit.analysis.backlash import Drive, GearedAxis, Servo, simulate_backlash
from toolkit.analysis.backlash_stepped import simulate_backlash_stepped
from toolkit.design.backlash import drive_margins
from toolkit.design.choice import select_dither
from toolkit.errors import ParameterError
from toolkit.friction.karnopp import Karnopp

DT = 5e-5  # s: 670 steps per period of the design's 29.8 Hz dither


def _closings(run):
    return np.array([run.times[i] for i in range(1, len(run.modes))
                     if run.modes[i - 1][0][0] == 0 and run.modes[i][0][0] == 1])


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_limit_cycle_period_matches_the_event_driven_solver(name):
    Jm, J, k, c, b, kp, ki, kv = CASES[name]
    axis = GearedAxis(drives=[Drive(inertia=Jm, stiffness=k, play=b, damping=c)], inertia=J,
                      servo=Servo(kp=kp, ki=ki, kv=kv))
    x0 = axis.initial_state(theta=5 * b, deltas=[-5 * b])
    ref = _reference_period(Jm, J, k, c, b, kp, ki, kv, t_end=60.0, x0=x0)
    run = simulate_backlash_stepped(axis, t_end=60.0, dt=1e-3, x0=x0)
    per = np.diff(_closings(run))
    assert len(per) > 20 and np.ptp(per[-5:]) < 1e-9 * per[-1]  # settled
    assert abs(per[-1] - ref[-1]) <= 1e-6 * ref[-1], (per[-1], ref[-1])


@pytest.fixture(scope="module")
def design():
    d = select_dither(_axis().linear_plant(), Karnopp(TC, TS, 1e-9), rate=RATE,
                      check_need=True)
    assert d.feasible and d.needed
    return d


@pytest.mark.slow
def test_designed_dither_keeps_the_contacts_closed_and_above_the_limit_opens(design):
    for corner in CORNERS:
        ax = _axis(dither=(design.amplitude, design.frequency), coulomb=corner[0],
                   stiction=corner[1])
        run = simulate_backlash_stepped(ax, t_end=SETTLE + 3.0, dt=DT)
        assert run.times[-1] == pytest.approx(SETTLE + 3.0, abs=DT)
        assert run.openings(0) == 0 and run.openings(1) == 0, corner
    corner = CORNERS[0]
    margins = drive_margins(_axis(), amplitude=design.amplitude, frequency=design.frequency,
                            coulomb=corner[0], stiction=corner[1])
    limit = min(m.amplitude_limit for m in margins)
    assert design.amplitude < limit
    for scale in (1.1, 1.5):
        ax = _axis(dither=(scale * limit, design.frequency), coulomb=corner[0],
                   stiction=corner[1])
        run = simulate_backlash_stepped(ax, t_end=SETTLE + 3.0, dt=DT)
        exact = simulate_backlash(ax, t_end=SETTLE + 3.0)
        assert run.openings(0, after=SETTLE) == exact.openings(0, after=SETTLE) > 0
        assert run.openings(1, after=SETTLE) == exact.openings(1, after=SETTLE) == 0


def test_the_stepped_run_refuses_bad_input_by_name():
    ax = _axis(dither=(0.01, 30.0))
    with pytest.raises(ParameterError, match="dt"):
        simulate_backlash_stepped(ax, t_end=0.1, dt=-1.0)
    with pytest.raises(ParameterError, match="x0"):
        simulate_backlash_stepped(ax, t_end=0.1, dt=1e-4, x0=np.zeros(3))
    with pytest.raises(ParameterError, match="axis"):
        simulate_backlash_stepped(None, t_end=0.1, dt=1e-4)
