"""simulate_batch: the dither check of a given step runs beside the cases and still
warns once, for the case that needs the shortest step; on an axis that is not the GBT
model."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import two_mass
from toolkit.simulation.simulator import simulate, simulate_batch
from toolkit.simulation.steps import StepWarning, resolving_step

LAW = Karnopp(Tc=20.0, Ts=25.0, vc=1e-7)
RATE = 2e-4  # rad/s, the amplitude of a dithered rate command
CASES = [{"inputs": {"rate": Dither(RATE, f, ramp=0.1)}} for f in (20.0, 60.0, 40.0)]


@functools.cache
def _axis():
    """The two-mass axis, built once, when the first test needs it."""
    return two_mass()


def test_a_step_too_long_for_a_case_warns_once_with_the_shortest_step_needed():
    needs = [resolving_step(_axis(), LAW, inputs=c["inputs"])[0] for c in CASES]
    assert np.argmin(needs) == 1  # the 60 Hz case decides
    dt = 1.0 / (8 * 60.0)  # 8 steps per period of the fastest dither: allowed, too long
    with pytest.warns(StepWarning, match=f"needs dt <= {min(needs):.4g} s") as rec:
        out = simulate_batch(_axis(), CASES, 0.3, dt=dt, friction=LAW, workers=2)
    assert len([w for w in rec if issubclass(w.category, StepWarning)]) == 1
    assert rec[0].filename == __file__  # points at the caller's line
    assert all(r.dt == dt for r in out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StepWarning)
        alone = simulate(_axis(), LAW, 0.3, dt=dt, inputs=CASES[1]["inputs"])
    np.testing.assert_array_equal(out[1].friction, alone.friction)
    with warnings.catch_warnings():  # a step that resolves every case: no warning
        warnings.simplefilter("error", StepWarning)
        simulate_batch(_axis(), CASES, 0.3, dt=min(needs), friction=LAW, workers=2,
                       summary=(0.1, None))
        auto = simulate_batch(_axis(), CASES, 0.1, dt=None, friction=LAW, workers=1)
    assert all(r.dt == min(needs) for r in auto)  # the default: the shortest step needed


def test_a_bad_case_is_refused_before_any_warning_or_run():
    bad = [*CASES, {"inputs": {"rate": np.ones(3)}}]
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepWarning)  # the error comes first
        with pytest.raises(ValueError, match=r"cases\[3\]") as err:
            simulate_batch(_axis(), bad, 0.3, dt=1.0 / (8 * 60.0), friction=LAW, workers=2)
    assert err.value.parameter == "inputs['rate']"
