"""The mechanism study of the dithered residual (toolkit.studies.mechanism): the linear leakage
path against the reference simulator, on a 70-m class axis (not the GBT) and on the
GBT-like model, and the decomposition of the Fig. 8 curve into its branches."""

from __future__ import annotations

import numpy as np
import pytest

from tests.example_axes import AXIS_70M
from toolkit.core.units import DEG, MDEG
from toolkit.models.telescope import from_toml, gbt_soft_drive
from toolkit.studies import mechanism as mech


@pytest.fixture(scope="module")
def axis70(tmp_path_factory):
    path = tmp_path_factory.mktemp("axis") / "70m.toml"
    path.write_text(AXIS_70M)
    return from_toml(path)


@pytest.fixture(scope="module")
def study70(axis70):
    return mech.mechanism_study(axis70, amplitudes=np.array([0.18, 0.8]) * DEG)


@pytest.mark.slow
def test_leakage_agrees_with_friction_free_simulation_70m(study70):
    """|H_d->xel(j w0)| d0 is the steady 30 Hz error of the friction-free loop; the
    simulator at the resolving step (about 900 steps per period) reproduces it to well
    within 1 % (0.03 % seen): a real disagreement would be a wrong path or phase."""
    x = "cross_elevation_error"
    np.testing.assert_allclose(study70.frictionless[x], study70.leakage[x], rtol=1e-2)
    np.testing.assert_allclose(study70.frictionless["elevation_error"],
                               study70.leakage["elevation_error"], rtol=1e-2)


def test_leakage_sets_the_dithered_error_above_the_quench_70m(study70):
    """With friction, once the dither frees the wheel the window's error is the leakage
    plus small terms (friction harmonics ~3e-4 udeg, a remainder of the start): within
    10 % of the linear leakage at both amplitudes, and rising with the amplitude."""
    x = "cross_elevation_error"
    np.testing.assert_allclose(study70.simulated[x], study70.leakage[x], rtol=0.10)
    assert study70.simulated[x][1] > 3.0 * study70.simulated[x][0]
    assert np.all(study70.harmonic < 0.01 * study70.leakage[x])


def test_leakage_per_wheel_motion_is_structural_70m(axis70):
    """The structure is driven only through the wheel, so the leakage per unit wheel
    motion does not depend on the servo: a rate-loop bandwidth change scales leakage and
    wheel delivery by the same factor (to rounding), while a truck stiffness change
    moves their ratio."""
    rows = mech.leakage_sensitivity(axis70, changes=[{"rate_bandwidth": 1.0},
                                                     {"truck_stiffness": 5e9}])
    assert rows[0]["leakage"] > 1.5
    assert rows[0]["leakage_per_wheel_motion"] == pytest.approx(1.0, rel=1e-6)
    assert rows[1]["leakage_per_wheel_motion"] > 2.0


def test_noise_needed_is_the_most_sensitive_frequency(axis70):
    """The noise bound divides the error by the largest gain on the grid, so it is at
    most what the gain at 30 Hz would need."""
    err = 0.08 * MDEG
    n, f = mech.noise_needed(axis70, error=err)
    g30 = mech.leakage_gain(axis70, frequency=30.0)["cross_elevation_error"]
    g_f = mech.leakage_gain(axis70, frequency=f)["cross_elevation_error"]
    assert n * g_f == pytest.approx(err, rel=1e-9)
    assert n <= err / g30


def test_bad_input_named():
    from toolkit.core.checks import ParameterError
    from toolkit.models.telescope import gbt

    with pytest.raises(ParameterError, match="frequency"):
        mech.leakage_gain(gbt(), frequency=-1.0)
    with pytest.raises(ValueError, match="amplitudes"):
        mech.mechanism_study(gbt(), amplitudes=[-1.0])


@pytest.mark.slow
def test_gbt_fig8_branches():
    """On the GBT-like model with compliant drives (gbt_soft_drive, the guide's study of
    what sets a dither's error; the built-in model's curve is checked in
    tests/models/test_gbt_dither.py): below the quench residual sticking and the slowed start
    (eq. 15) dominate (at 0.12 deg/s the error is over 50 x the leakage, the wheel held
    > 1 % of the window and the averaged system's start-up remainder alone exceeds 10 x
    the leakage); well above the optimum (0.36 deg/s) the error is the leakage within
    10 %, and at the optimum (0.18 deg/s) the leakage plus a start-up remainder of the
    order of the averaged system's (0.3 udeg on 0.75): between 1 and 1.5 x the leakage."""
    st = mech.mechanism_study(gbt_soft_drive(), amplitudes=np.array([0.12, 0.18, 0.36]) * DEG)
    x = "cross_elevation_error"
    assert st.simulated[x][0] > 50 * st.leakage[x][0]
    assert st.stuck_fraction[0] > 0.01
    assert st.averaged_transient[x][0] > 10 * st.leakage[x][0]
    assert st.simulated[x][2] == pytest.approx(st.leakage[x][2], rel=0.10)
    assert 0.98 * st.leakage[x][1] <= st.simulated[x][1] <= 1.5 * st.leakage[x][1]
    np.testing.assert_allclose(st.frictionless[x], st.leakage[x], rtol=1e-2)
