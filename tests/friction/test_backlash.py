"""The backlash element: its describing function is python-control's
``friction_backlash_nonlinearity``'s, its law python-control's, its zero handled as the
other elements' zeros, and the closed form the first harmonic of the law."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.lazy import ct, deferred
from toolkit.core.checks import ParameterError

# subclasses of python-control's nonlinearity: imported on a test's first call
Backlash = deferred("toolkit.friction", "Backlash")

PLAYS = [1e-4, 0.37, 2.0, 35.0]  # rad: a real gear's arc-minutes to a test case's 35


@pytest.mark.parametrize("b", PLAYS)
def test_describing_function_equals_python_controls_to_1e_12(b):
    ours = Backlash(b)
    theirs = ct.friction_backlash_nonlinearity(b)
    # amplitudes over six decades around the play, and just above b/2 (the real part
    # rises from 0 as (A - b/2)^(3/2), the imaginary part linearly)
    amps = np.concatenate([b * np.geomspace(0.5 + 1e-12, 1e3, 400),
                           b / 2 * (1 + np.array([1e-15, 1e-9, 1e-6, 1e-3]))])
    got = ours.describing_function(amps)
    ref = np.array([complex(theirs.describing_function(float(a))) for a in amps])
    live = amps > b / 2
    assert live.sum() >= 400
    # |N| <= 1: an absolute bound of 1e-12 is a relative one on the gain's scale
    assert np.max(np.abs(got[live] - ref[live])) <= 1e-12
    # the scalar path gives the same numbers
    for a in amps[::37]:
        assert abs(ours.describing_function(float(a)) - complex(theirs.describing_function(
            float(a)))) <= 1e-12


@pytest.mark.parametrize("b", PLAYS)
def test_zero_below_half_the_play_stands_as_zero_gain(b):
    from toolkit.friction import ZERO_GAIN  # with python-control: when the test runs

    ours = Backlash(b)
    theirs = ct.friction_backlash_nonlinearity(b)
    amps = b / 2 * np.array([0.0, 1e-9, 0.3, 0.999999, 1.0])
    for a in amps:
        assert theirs.describing_function(float(a)) == 0
    N = np.asarray(ours.describing_function(amps))
    # python-control's 0 as the elements' stand-in: finite -1/N along the negative real
    # axis, no NaN among describing_function_response's intersections
    np.testing.assert_array_equal(N, np.full(amps.shape, ZERO_GAIN + 0j))
    np.testing.assert_array_equal(ours.first_harmonic(amps), np.zeros(amps.shape))
    # and just above b/2 the true gain, not the stand-in
    above = ours.describing_function(b / 2 * (1 + 1e-9))
    assert above != ZERO_GAIN and abs(above) < 1e-4


@pytest.mark.parametrize("b", [0.37, 2.0])
def test_law_follows_python_controls_along_a_path(b):
    ours, theirs = Backlash(b), ct.friction_backlash_nonlinearity(b)
    rng = np.random.default_rng(3)
    path = np.cumsum(rng.normal(0.0, b / 3, 2000))
    ref = np.array([theirs(float(x)) for x in path])
    np.testing.assert_array_equal(ours(path), ref)
    # the center is carried between calls, as python-control's
    ours2 = Backlash(b)
    np.testing.assert_array_equal(np.concatenate([ours2(path[:700]), ours2(path[700:])]), ref)
    assert ours2.center == theirs.center


@pytest.mark.parametrize("b", [0.37, 2.0])
def test_closed_form_is_the_first_harmonic_of_the_law(b):
    amps = b * np.array([0.51, 0.6, 1.0, 2.5, 10.0])
    n = 20000
    num = Backlash(b).numeric_describing_function(amps, num_points=n)
    # the rectangle rule on a piecewise-smooth periodic output with kinks: O(1/n^2)
    np.testing.assert_allclose(num, Backlash(b).first_harmonic(amps), atol=1e-6)
    # python-control's own numeric projection (its try_method=False) agrees to the
    # rectangle rule's O(1/n) at n = 2000; one amplitude per call, since python-control
    # settles a stateful element's memory on the smallest amplitude only
    for a in amps:
        theirs = ct.describing_function(Backlash(b), a, num_points=2000, try_method=False)
        assert abs(theirs - Backlash(b).first_harmonic(a)) < 5e-3


def test_describing_function_refuses_negative_amplitudes_and_passes_nan():
    bl = Backlash(1.0)
    with pytest.raises(ValueError, match="cannot evaluate describing function for A < 0"):
        bl.describing_function(-1.0)
    assert math.isnan(bl.describing_function(np.nan).real)
    assert math.isnan(bl(np.nan))
    assert not bl._isstatic()


@pytest.mark.parametrize("bad", [0.0, -1.0, np.inf, np.nan, 1e300])
def test_bad_play_is_refused_naming_it(bad):
    with pytest.raises(ParameterError, match="b") as exc:
        Backlash(bad)
    assert exc.value.parameter == "b"


def test_describing_function_response_finds_the_true_crossing():
    # an integrator and a lag behind backlash: -1/N reaches -1 at large amplitude
    H = ct.tf([4.0], [1, 1, 0])
    bl = Backlash(0.2)
    amps = np.linspace(0.05, 5.0, 200)
    r = ct.describing_function_response(H, bl, amps, np.logspace(-2, 2, 400))
    assert len(r.intersections) >= 1
    for a, w in r.intersections:
        assert math.isfinite(a) and math.isfinite(w) and a > 0.1
        assert abs(1 + H(1j * w) * bl.describing_function(a)) < 1e-4
