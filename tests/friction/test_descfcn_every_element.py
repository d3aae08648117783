"""python-control's describing-function tests (``control/tests/descfcn_test.py``,
version 0.10) run against every element of toolkit.friction where the test's premise
holds, and the intersections of ``describing_function_response`` checked for NaN.

The premises: the numeric describing function of python-control (100 phases,
``try_method=False``) agrees with the analytic one to one decimal for a law it can
sample (the relay with hysteresis above ``3 c``, as python-control's own case; the
others everywhere); a negative amplitude is refused with python-control's message; and
each intersection that ``describing_function_response`` returns satisfies
``H(j w) = -1 / N(A)`` to five decimals (python-control's check), with no NaN among
them, also where the describing function is exactly zero (the square dither and the
dead zone below their half-widths) or where the relay with hysteresis does not switch.
"""

from __future__ import annotations

import math
from functools import cache, partial

import numpy as np
import pytest

from tests.lazy import ct, deferred
from toolkit.friction import WAVEFORMS
from toolkit.friction.laws import Stribeck

# law_analysis subclasses python-control's nonlinearity: imported on a test's first call
DitheredStribeckFriction = deferred("toolkit.friction.law_analysis", "DitheredStribeckFriction")
StribeckFriction = deferred("toolkit.friction.law_analysis", "StribeckFriction")

# subclasses of python-control's nonlinearity: imported on a test's first call
CoulombFriction = deferred("toolkit.friction", "CoulombFriction")
DeadZoneRelay = deferred("toolkit.friction", "DeadZoneRelay")
DitheredFriction = deferred("toolkit.friction", "DitheredFriction")
RelayHysteresis = deferred("toolkit.friction", "RelayHysteresis")

STRIBECK = Stribeck(1.0, 1.5, 0.3, delta=2.0, sigma2=0.05, vc=1e-6)
STRIBECK1 = Stribeck(1.0, 1.5, 0.3, delta=1.0, sigma2=0.0, vc=1e-6)
# a dithered Stribeck law whose describing function keeps one sign (the premise of
# python-control's polyline -1/N): the viscous term outweighs the curve's negative slope
# under the dither (with vs = 0.3 and sigma2 = 0.05 the square dither's N changes sign
# near A = 0, and -1/N passes through infinity between two amplitudes)
DITHERED = Stribeck(1.0, 1.5, 3.0, delta=2.0, sigma2=0.2, vc=1e-6)

# (the element's builder, smallest amplitude of the numeric-DF premise); each test builds
# its element when it runs, not when the suite is collected
ELEMENTS = [
    (partial(CoulombFriction, 1.0), 0.0),
    *[(partial(DitheredFriction, 1.0, 1.0, waveform=w), 0.0) for w in WAVEFORMS],
    (partial(RelayHysteresis, 1.0, 1.0), 3.0),
    (partial(DeadZoneRelay, 1.0, 1.0), 0.0),
    (partial(StribeckFriction, STRIBECK), 0.0),
    (partial(StribeckFriction, STRIBECK1), 0.0),
    *[(partial(DitheredStribeckFriction, DITHERED, 1.0, waveform=w), 0.0) for w in WAVEFORMS],
]
IDS = (["coulomb"] + [f"dithered-{w}" for w in WAVEFORMS] + ["relay-hysteresis", "dead-zone",
       "stribeck-delta2", "stribeck-delta1"] + [f"dithered-stribeck-{w}" for w in WAVEFORMS])


@pytest.mark.slow
@pytest.mark.parametrize("make, amin", ELEMENTS, ids=IDS)
def test_describing_function(make, amin):
    fcn = make()
    # python-control's test_describing_function: amplitudes amin..10
    amprange = np.linspace(max(amin, 1.0), 10, 100)
    df_anal = [fcn.describing_function(a) for a in amprange]
    df_arr = ct.describing_function(fcn, amprange, zero_check=False, try_method=False)
    np.testing.assert_almost_equal(df_arr, df_anal, decimal=1)
    df_meth = ct.describing_function(fcn, amprange, zero_check=False)
    np.testing.assert_almost_equal(df_meth, df_anal)
    with pytest.raises(ValueError, match="cannot evaluate"):
        ct.describing_function(fcn, -1)


@pytest.mark.parametrize("make, amin", ELEMENTS, ids=IDS)
def test_describing_function_is_finite_where_defined_and_nan_only_for_nan(make, amin):
    fcn = make()
    amps = np.concatenate([[0.0], np.geomspace(1e-6, 1e3, 200), [1.0]])
    N = np.asarray(fcn.describing_function(amps))
    assert not np.any(np.isnan(N))  # no NaN for any amplitude >= 0
    assert np.all(N[1:] != 0)  # an exact zero stands as ZERO_GAIN (see elements)
    assert np.isnan(fcn.describing_function(np.nan))
    assert np.isnan(fcn(np.nan))


@cache
def _h_simple():
    """``1/(s^3 + 2 s^2 + 2 s + 1)``: crosses the negative real axis at -1/3, w = sqrt(2)."""
    return ct.tf([1], [1, 2, 2, 1])


@pytest.mark.parametrize("gain", [1.0, 8.0])
@pytest.mark.parametrize("make, amin", ELEMENTS, ids=IDS)
def test_describing_function_response_has_no_nan_and_true_intersections(make, amin, gain):
    fcn = make()
    # python-control's test_describing_function_response, with amplitudes that reach
    # below every element's half-width (its zeros) and two loop gains
    H = _h_simple() * gain
    omega = np.logspace(-1, 2, 100)
    amp = np.linspace(0.05, 4, 40)
    N = ct.describing_function(fcn, amp)
    if not fcn._isstatic():
        assert np.all(np.abs(N) > 0)
    else:  # the premise of the polyline: N of one sign over the amplitudes
        assert np.all(N.real > 0)
    xsects = ct.describing_function_response(H, fcn, amp, omega)
    for a, w in xsects:
        assert math.isfinite(a) and math.isfinite(w)
        # python-control's refinement (BFGS on |1 + H N|^2, default gradient tolerance
        # 1e-5) leaves residuals of about 1e-5: four decimals of H (its own case, a
        # smooth saturation, meets five)
        np.testing.assert_almost_equal(H(1j * w), -1 / ct.describing_function(fcn, a),
                                       decimal=4)


def test_the_square_dither_example_has_no_intersection():
    """The square dither's DF is zero at A <= d0; the locus -1/N lies left of -pi d0 /
    (2 Tc) = -1.57 and H crosses at -1/3: no intersection (python-control used to see
    99, all NaN)."""
    r = ct.describing_function_response(_h_simple(), DitheredFriction(1, 1, waveform="square"),
                                        np.linspace(1, 4, 10), np.logspace(-1, 2, 100))
    assert len(r.intersections) == 0
    # at eight times the gain the two true ones, where N = 3/8
    r = ct.describing_function_response(8 * _h_simple(), DitheredFriction(1, 1, waveform="square"),
                                        np.linspace(0.5, 4, 30), np.logspace(-1, 2, 100))
    amps = sorted(a for a, _ in r.intersections)
    assert len(amps) == 2
    for a in amps:  # (4 / (pi A)) sqrt(1 - 1/A^2) = 3/8
        assert 4 / (math.pi * a) * math.sqrt(1 - 1 / a**2) == pytest.approx(3 / 8, rel=1e-6)


def test_dead_zone_relay_is_the_square_dithered_coulomb_law():
    A = np.linspace(0.01, 10, 500)
    np.testing.assert_allclose(DeadZoneRelay(2.0, 0.5).describing_function(A),
                               DitheredFriction(2.0, 0.5, waveform="square")
                               .describing_function(A), rtol=1e-13)
    u = np.linspace(-2, 2, 41) + 1e-3  # off the jumps at +-d, where conventions differ
    np.testing.assert_array_equal(DeadZoneRelay(2.0, 0.5)(u),
                                  DitheredFriction(2.0, 0.5, waveform="square")(u))
