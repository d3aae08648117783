"""python-control's describing-function tests, rerun with the toolkit's friction classes.

The cases of python-control's ``control/tests/descfcn_test.py`` (version 0.10) that
apply to a static odd nonlinearity, written again here with ``CoulombFriction`` and
``DitheredFriction`` in place of python-control's saturation, backlash and relay
classes: the numeric describing function against the analytic one, the refusal of a
negative amplitude with python-control's message, NaN handling, the intersections of
``describing_function_response`` and its plot, and the shapes of ``__call__``.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest

from tests.lazy import ct, deferred
from toolkit.friction import WAVEFORMS

# subclasses of python-control's nonlinearity: imported on a test's first call
CoulombFriction = deferred("toolkit.friction", "CoulombFriction")
DitheredFriction = deferred("toolkit.friction", "DitheredFriction")

#: the laws' builders; each test builds its laws when it runs, not when the suite is collected
LAWS = [partial(CoulombFriction, 2.0)] + [partial(DitheredFriction, 1.0, 0.5, waveform=w)
                                          for w in WAVEFORMS]
IDS = ["coulomb"] + [f"dithered-{w}" for w in WAVEFORMS]


def test_static_nonlinear_call():
    F = CoulombFriction(1.0)
    assert F._isstatic()
    for x, y in zip([-2, -1, -0.5, 0, 0.5, 1, 2], [-1, -1, -1, 0, 1, 1, 1], strict=True):
        np.testing.assert_allclose(F(x), y)
    # squeeze properties: a scalar gives a float, an array keeps its shape
    assert F(0.0) == 0.0 and isinstance(F(0.0), float)
    np.testing.assert_allclose(F([0.0]), [0.0])
    assert F(np.zeros((2, 3))).shape == (2, 3)
    G = DitheredFriction(1.0, 0.5)
    u = np.linspace(-1.0, 1.0, 21).reshape(3, 7)
    np.testing.assert_allclose(G(u), np.vectorize(G)(u), rtol=0, atol=0)


@pytest.mark.parametrize("make", LAWS, ids=IDS)
def test_describing_function(make):
    fcn = make()
    # python-control's amplitudes for its friction/relay classes: 1..10, 100 of them
    amprange = np.linspace(1, 10, 100)
    df_anal = [fcn.describing_function(a) for a in amprange]
    # the numeric describing function of python-control (100 phases) ...
    df_arr = ct.describing_function(fcn, amprange, zero_check=False, try_method=False)
    np.testing.assert_almost_equal(df_arr, df_anal, decimal=1)
    # ... is what the vectorised method computes (same rule, same phases)
    np.testing.assert_allclose(fcn.numeric_describing_function(amprange, 100), df_arr,
                               rtol=1e-12, atol=1e-12)
    # the analytic method is used when present
    df_meth = ct.describing_function(fcn, amprange, zero_check=False)
    np.testing.assert_almost_equal(df_meth, df_anal)
    # evaluation at a negative amplitude raises python-control's error
    with pytest.raises(ValueError, match="cannot evaluate"):
        ct.describing_function(fcn, -1)
    with pytest.raises(ValueError, match="cannot evaluate"):
        fcn.describing_function([1.0, -1.0])
    # the function is zero at zero
    assert ct.describing_function(fcn, 0.0, try_method=False) == 1.0


@pytest.mark.parametrize("make", LAWS, ids=IDS)
def test_numeric_describing_function_converges_to_the_analytic_one(make):
    fcn = make()
    # N = 10^4 phases. A jump of the law (the relay at 0, the square dither's image at
    # +-d0) misplaces at most one sample of weight dtheta / (pi A) = 2 / (N A) per
    # crossing, an error <= (jump <= 2 Tc) x 2 / (N A) each, four crossings a period at
    # most: 16 Tc / (N A) bounds real and imaginary errors (the relay's imaginary part
    # is its sample at theta = pi, 2 Tc / (N A), as in python-control); the smooth
    # images converge faster
    N, Tc = 10_000, fcn.Tc
    amps = np.array([0.2, 0.7, 3.0])
    num = fcn.numeric_describing_function(amps, N)
    bound = 16 * Tc / (N * amps)
    assert np.all(np.abs(num.real - fcn.describing_function(amps)) <= bound)
    assert np.all(np.abs(num.imag) <= bound)
    with pytest.raises(ValueError, match="num_points"):
        fcn.numeric_describing_function(1.0, 2)


def test_nan_amplitude_gives_nan_as_python_controls_classes():
    # python-control's refinement may probe a NaN amplitude; its own classes answer NaN
    ref = ct.saturation_nonlinearity(1)
    assert np.isnan(ref.describing_function(np.nan)) and np.isnan(ref(np.nan))
    for F in (make() for make in LAWS):
        assert np.isnan(F.describing_function(np.nan)), F
        assert np.isnan(F(np.nan)), F
        got = F.describing_function([1.0, np.nan])
        assert np.isfinite(got[0]) and np.isnan(got[1])
        assert np.isnan(ct.describing_function(F, np.nan))


def test_describing_function_response():
    # simple linear system with one crossing of the negative real axis: w = sqrt(2),
    # H = -1/3, so for the relay pi A / (4 Tc) = 1/3
    H_simple = ct.tf([1], [1, 2, 2, 1])
    omega = np.logspace(-1, 2, 100)
    F = CoulombFriction(1.0)
    amp = np.linspace(0.1, 4, 40)
    xsects = ct.describing_function_response(H_simple, F, amp, omega)
    assert len(xsects) == 1
    for a, w in xsects:
        np.testing.assert_almost_equal(H_simple(1j * w), -1 / ct.describing_function(F, a),
                                       decimal=5)
        assert a == pytest.approx(4 / (3 * math.pi), rel=1e-4)
        assert w == pytest.approx(math.sqrt(2), rel=1e-4)
    # no intersection: the dithered sine's DF peaks at 0.855 Tc/d0, below 1/|H(j w180)|
    small = DitheredFriction(1.0, 0.5)
    assert small.peak()[1] * (1 / 3) < 1
    assert len(ct.describing_function_response(H_simple, small, amp, omega)) == 0
    # multiple intersections: a Pade delay makes the Nyquist curve cross repeatedly
    H_multiple = H_simple * ct.tf(*ct.pade(5, 4)) * 4
    omega = np.logspace(-1, 3, 50)
    amp = np.linspace(0.6, 5, 50)
    for G in (F, DitheredFriction(1.0, 0.2)):
        xsects = ct.describing_function_response(H_multiple, G, amp, omega)
        assert len(xsects) >= 1
        for a, w in xsects:
            np.testing.assert_almost_equal(-1 / ct.describing_function(G, a),
                                           H_multiple(1j * w), decimal=5)


def test_describing_function_plot():
    import matplotlib.pyplot as plt

    H_larger = ct.tf([1], [1, 2, 2, 1]) * 8
    omega = np.logspace(-1, 2, 100)
    F = CoulombFriction(1.0)
    amp = np.linspace(1, 4, 10)
    plt.clf()
    response = ct.describing_function_response(H_larger, F, amp, omega)
    assert len(response.intersections) == 1
    assert len(plt.gcf().get_axes()) == 0  # no plot until asked
    cplt = response.plot()
    assert len(plt.gcf().get_axes()) == 1
    assert len(cplt.lines[0]) == 5 and len(cplt.lines[1]) == 1
    cplt = ct.describing_function_plot(H_larger, F, amp, omega)
    assert len(cplt.lines[0]) == 5 and len(cplt.lines[1]) == 1
    plt.close("all")


def test_describing_function_exceptions():
    F = CoulombFriction(1.0)
    with pytest.raises(ValueError, match="cannot evaluate"):
        ct.describing_function(F, -1)
    with pytest.raises(TypeError, match="u must be a real number"):
        F("fast")
    with pytest.raises(TypeError, match="A must be a real amplitude"):
        F.describing_function("large")
