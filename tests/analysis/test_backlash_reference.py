"""The counter-torqued two-drive azimuth of tests/design/test_backlash_pair.py through
the reference simulator: the design's chosen dither keeps every contact closed at every
corner of the friction range, a dither above the design's backlash limit opens one, and
the reference simulator agrees with the exact event-driven run
(:func:`toolkit.analysis.backlash.simulate_backlash`) on the pointing error while the
contacts are closed and on the instant the first one opens.

The reference simulator holds the dither over each step (zero-order hold): a delay of
half a step, which is the difference its first opening shows against the exact run,
to within 1 % of a step (measured 0.34 % at 0.1 ms, 0.07 % at 25 us: second order).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.design.test_backlash_pair import CORNERS, RATE, SETTLE, TC, TS, _axis
from toolkit.analysis.backlash import simulate_backlash
from toolkit.analysis.backlash_reference import reference_contacts
from toolkit.design.backlash import drive_margins
from toolkit.design.choice import select_dither
from toolkit.errors import ParameterError
from toolkit.friction.karnopp import Karnopp

DT = 2.5e-5  # s: 1340 steps per period of the design's 29.8 Hz dither


@pytest.fixture(scope="module")
def design():
    d = select_dither(_axis().linear_plant(), Karnopp(TC, TS, 1e-9), rate=RATE,
                      check_need=True)
    assert d.feasible and d.needed
    return d


def _first_exact_opening(run):
    for k in range(1, len(run.modes)):
        for i in range(len(run.modes[k][0])):
            if run.modes[k - 1][0][i] != 0 and run.modes[k][0][i] == 0:
                return float(run.times[k]), i
    return None


@pytest.mark.slow
def test_designed_dither_keeps_the_contacts_closed_in_the_reference_simulator(design):
    for corner in CORNERS:
        ax = _axis(dither=(design.amplitude, design.frequency), coulomb=corner[0],
                   stiction=corner[1])
        ref = reference_contacts(ax, t_end=SETTLE + 3.0, dt=DT)
        assert ref.closed, (corner, ref.first_opening)
        # the pinions stay pressed: at least a fifth of their biases (5e4 N m)
        assert min(ref.least_flank_torque) > 1e4, corner
        # the exact run agrees: no opening; the wheel reverses or stops with the dither
        # as often (the run is not trivially quiet: 233-234 times in 4 s at three
        # corners, 17 at the highest Coulomb torque with 1.8 x stiction, beyond the
        # design's nominal quench, where the wheel is held most of the time), the same
        # pointing error
        run = simulate_backlash(ax, t_end=SETTLE + 3.0)
        assert run.openings(0) == 0 and run.openings(1) == 0
        v = ref.result.velocity
        moving = v != 0.0
        arrivals = (np.count_nonzero(moving[:-1] & ~moving[1:])
                    + np.count_nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0))
        slips = sum(1 for k in run.kinds if k == ("slip",))
        assert slips > (2 if corner == CORNERS[-1] else 50) * (SETTLE + 3.0), (corner, slips)
        assert abs(arrivals - slips) <= 1, (corner, arrivals, slips)
        e_ref = ref.result.outputs["cross_elevation_error"]
        e_ex = run.states[:, ax.index("e")]
        diff = np.max(np.abs(np.interp(run.times, ref.result.t, e_ref) - e_ex))
        # the held dither's first-order delay: 1e-4 of the error at 25 us (measured
        # 0.98e-4 to 1.31e-4 over the corners; 4e-4 to 5.7e-4 at 0.1 ms, 0.4e-4 to 0.5e-4
        # at 10 us)
        assert diff <= 2e-4 * np.max(np.abs(e_ex)), (corner, diff)


@pytest.mark.slow
@pytest.mark.parametrize("scale", [1.2, 1.5])
def test_dither_above_the_backlash_limit_opens_a_contact_where_the_exact_run_does(
        design, scale):
    corner = CORNERS[0]
    margins = drive_margins(_axis(), amplitude=design.amplitude, frequency=design.frequency,
                            coulomb=corner[0], stiction=corner[1])
    limit = min(m.amplitude_limit for m in margins)
    assert design.amplitude < limit
    ax = _axis(dither=(scale * limit, design.frequency), coulomb=corner[0],
               stiction=corner[1])
    ref = reference_contacts(ax, t_end=0.2, dt=DT)
    exact = _first_exact_opening(simulate_backlash(ax, t_end=0.2))
    assert ref.first_opening is not None and exact is not None
    t_ref, drive = ref.first_opening
    assert drive == exact[1]
    # located inside its step: the exact instant plus the held dither's half step
    assert abs(t_ref - exact[0] - DT / 2) < 0.01 * DT, (t_ref, exact)
    assert ref.least_flank_torque[drive] > 0.0


def test_the_reference_contacts_refuse_bad_input_by_name():
    ax = _axis(dither=(0.01, 30.0))
    with pytest.raises(ParameterError, match="dt"):
        reference_contacts(ax, t_end=0.1, dt=0.0)
    with pytest.raises(ParameterError, match="axis"):
        reference_contacts(_axis(coulomb=0.0, stiction=0.0), t_end=0.1, dt=1e-4)
    with pytest.raises(ParameterError, match="axis"):
        reference_contacts("axis", t_end=0.1, dt=1e-4)
