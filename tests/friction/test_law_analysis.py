"""Describing functions and smooth images of the Stribeck law; LuGre pre-sliding DF."""

import math

import mpmath
import numpy as np
import pytest

from tests.lazy import LazyModule, ct, deferred
from toolkit.friction import dithered_describing_function, smooth_image
from toolkit.friction.laws import Stribeck, lugre_canudas1995

# sympy and the derivations: imported when a test first uses them, not at collection
sp = LazyModule("sympy")
th = LazyModule("theory.stribeck")
sym = LazyModule("theory.symbols")

# law_analysis subclasses python-control's nonlinearity: imported on a test's first call
_LA = "toolkit.friction.law_analysis"
DitheredStribeckFriction = deferred(_LA, "DitheredStribeckFriction")
StribeckFriction = deferred(_LA, "StribeckFriction")
excess_image = deferred(_LA, "excess_image")
lugre_describing_function = deferred(_LA, "lugre_describing_function")
lugre_presliding_describing_function = deferred(_LA, "lugre_presliding_describing_function")
lugre_sliding_amplitude = deferred(_LA, "lugre_sliding_amplitude")
stribeck_describing_function = deferred(_LA, "stribeck_describing_function")
stribeck_dithered_describing_function = deferred(_LA, "stribeck_dithered_describing_function")
stribeck_smooth_image = deferred(_LA, "stribeck_smooth_image")

LAW = lugre_canudas1995()
V = np.array([-3e-3, -1e-4, 0.0, 2e-4, 1e-3, 2e-3, 4e-3, 1e-2])


@pytest.mark.slow
def test_excess_df_closed_form_matches_its_integral():
    """sympy's Dawson form against the defining integral (mpmath quadrature)."""
    expr = th.excess_describing_function()
    raw = th.excess_describing_function_raw()
    for a, s in [(1e-3, 1e-3), (0.3, 2.0), (5.0, 0.1)]:
        closed = float(expr.subs({sym.A: a, th.vs: s}).rewrite(sp.erfi).evalf(30))
        (integral,) = raw.atoms(sp.Integral)
        f = sp.lambdify(th.theta, integral.function.subs({sym.A: a, th.vs: s}), "mpmath")
        ref = float(4 / (math.pi * a) * mpmath.quad(f, [0, mpmath.pi / 2]))
        assert closed == pytest.approx(ref, rel=1e-12)


def test_dawson_derivative_is_consistent():
    x = sp.Symbol("x", positive=True)
    d = sp.diff(th.dawsn(x), x) - sp.diff(th.dawsn(x).rewrite(sp.erfi), x)
    assert sp.simplify(d.rewrite(sp.erfi)) == 0


@pytest.mark.slow
@pytest.mark.parametrize("wf", ["triangle", "gaussian"])
def test_excess_image_closed_forms_against_their_definitions(wf):
    expr = th.excess_smooth_image(wf)
    for vv in (-2.5e-3, 0.0, 7e-4, 5e-3):
        closed = float(expr.subs({sym.v: vv, sym.d0: 2e-3, th.vs: 1e-3}))
        if wf == "triangle":
            ref = mpmath.quad(lambda w, vv=vv: mpmath.exp(-((vv + w) / 1e-3) ** 2)
                              * mpmath.sign(vv + w) / 4e-3, [-2e-3, -vv, 2e-3])
        else:
            ref = mpmath.quad(lambda w, vv=vv: mpmath.exp(-((vv + w) / 1e-3) ** 2)
                              * mpmath.sign(vv + w) * mpmath.npdf(w, 0, 2e-3),
                              [-mpmath.inf, -vv, mpmath.inf])
        assert closed == pytest.approx(float(ref), abs=1e-13)


@pytest.mark.parametrize("wf", ["sine", "triangle", "gaussian"])
@pytest.mark.parametrize("d0", [2e-3, 0.1])
def test_excess_image_quadrature_is_accurate(wf, d0):
    """The graded quadrature (used for the sine and any delta != 2) against the closed
    forms, and the sine against adaptive mpmath quadrature split at the jump."""
    got = excess_image(V, 1e-3, d0, waveform=wf, delta=2.0 + 1e-12)  # forces the quadrature
    if wf != "sine":
        np.testing.assert_allclose(got, excess_image(V, 1e-3, d0, waveform=wf), atol=1e-9)
    else:
        for vv, g in zip(V, got, strict=True):
            ts = math.asin(max(-1.0, min(1.0, -vv / d0)))
            ref = mpmath.quad(_sine_excess_integrand(vv, d0),
                              [-mpmath.pi / 2, ts, mpmath.pi / 2]) / mpmath.pi
            assert g == pytest.approx(float(ref), abs=1e-9)


def _sine_excess_integrand(vv, d0):
    """``t -> e(vv + d0 sin t)`` (vs = 1e-3) in mpmath, for the reference above.

    The argument ``vv + d0 sin t`` is computed once per node (the same mpmath operations
    on the same numbers as writing it out twice, so the same reference value, with one
    mpmath sine per node instead of two).
    """
    def f(t):
        u = vv + d0 * mpmath.sin(t)
        return mpmath.exp(-(u / 1e-3) ** 2) * mpmath.sign(u)
    return f


@pytest.mark.parametrize("wf", ["sine", "triangle", "square", "gaussian"])
def test_stribeck_image_is_the_time_average_of_the_law(wf):
    """Brute force: the law evaluated on 200001 samples of one dither period (sine,
    triangle, square) or on Gaussian quantiles, averaged. The jump of the law at zero
    limits this to ~1e-5 of Ts (one sample of weight 1/N lands near it)."""
    law = Stribeck(Tc=1.0, Ts=1.5, vs=1e-3, sigma2=0.4)
    d0 = 3e-3
    if wf == "gaussian":
        from scipy.special import ndtri
        w = d0 * ndtri((np.arange(400000) + 0.5) / 400000)
    else:
        from toolkit.friction.dither import Dither
        t = (np.arange(200001) + 0.5) / 200001 / 30.0
        w = Dither(d0, 30.0, wf)(t)
    for vv in (-2e-3, 5e-4, 4e-3):
        brute = -law.steady(vv + w).mean()
        assert stribeck_smooth_image(vv, law, d0, waveform=wf) == pytest.approx(brute, abs=2e-4)


def test_stribeck_image_reduces_to_the_paper_image():
    flat = Stribeck(Tc=2.0, Ts=2.0, vs=1e-3)
    np.testing.assert_allclose(stribeck_smooth_image(V, flat, 5e-3), smooth_image(V, 2.0, 5e-3),
                               rtol=0, atol=1e-15)
    A = np.geomspace(1e-4, 1.0, 9)
    np.testing.assert_allclose(stribeck_dithered_describing_function(A, flat, 5e-3),
                               dithered_describing_function(A, 2.0, 5e-3), rtol=1e-14)


def test_stribeck_df_limits_and_quadrature():
    st = LAW.stribeck
    A = np.geomspace(1e-7, 10.0, 9)
    N = stribeck_describing_function(A, st)
    # tiny amplitude: the relay at Ts; large: Coulomb relay plus viscous
    assert N[0] == pytest.approx(4 * st.Ts / (math.pi * A[0]), rel=1e-6)
    assert N[-1] == pytest.approx(4 * st.Tc / (math.pi * A[-1]) + st.sigma2, rel=1e-9)
    # delta = 2 closed form against the quadrature path
    near = Stribeck(st.Tc, st.Ts, st.vs, delta=2.0 + 1e-12, sigma2=st.sigma2)
    np.testing.assert_allclose(stribeck_describing_function(A, near), N, rtol=1e-9)


def test_dithered_df_against_python_control_numerics():
    """python-control's own (100-point) DF of the image as a static law agrees to ~1 %."""
    law, d0 = LAW.stribeck, 5e-3
    nl = DitheredStribeckFriction(law, d0, waveform="sine")
    for a in (1e-3, 4e-3, 2e-2):
        ours = nl.describing_function(a)
        generic = ct.describing_function(nl, a, try_method=False)
        assert ours == pytest.approx(generic.real, rel=2e-2)
    assert StribeckFriction(law)(1.0) == pytest.approx(law.steady(1.0))


def test_lugre_df_limits_presliding_spring_and_sliding():
    """Measured: at 1/100 of the sliding amplitude the DF is the spring to 2.4 %, at 100x
    its real part is the Stribeck DF to 5 % (the bristle lag leaves a phase)."""
    w = 2 * math.pi * 30.0
    a_s = lugre_sliding_amplitude(LAW, 30.0)
    assert a_s == pytest.approx(w * LAW.Ts / LAW.sigma0)
    N = lugre_describing_function(a_s * np.array([0.01, 1.0, 100.0]), w, LAW)
    spring = lugre_presliding_describing_function(w, LAW)
    assert spring == pytest.approx(LAW.sigma1 + LAW.sigma2 + LAW.sigma0 / (1j * w))
    assert abs(N[0] - spring) / abs(spring) < 0.04
    st = stribeck_describing_function(100 * a_s, LAW)
    assert N[2].real == pytest.approx(st, rel=0.1)
    assert abs(N[2].imag) < 0.5 * N[2].real and abs(N[0].imag) > N[0].real  # spring-like


def test_bad_input():
    with pytest.raises(TypeError, match="Stribeck or LuGre"):
        stribeck_describing_function(1.0, object())
    with pytest.raises(ValueError, match="A must be > 0"):
        stribeck_describing_function(0.0, LAW)
    with pytest.raises(ValueError, match="waveform"):
        stribeck_smooth_image(0.0, LAW, 1e-3, waveform="saw")
    with pytest.raises(ValueError, match="d0"):
        stribeck_smooth_image(0.0, LAW, -1e-3)
    with pytest.raises(TypeError, match="LuGre"):
        lugre_sliding_amplitude(LAW.stribeck, 30.0)
    with pytest.raises(ValueError, match="frequency"):
        lugre_sliding_amplitude(LAW, 0.0)
    with pytest.raises(ValueError, match="omega"):
        lugre_presliding_describing_function(-1.0, LAW)
    with pytest.raises(ValueError, match="periods"):
        lugre_describing_function(1e-3, 10.0, LAW, periods=1)


def test_stribeck_bias_df_reduces_to_coulomb_and_matches_quadrature():
    from toolkit.friction import bias_describing_function
    from toolkit.friction.law_analysis import stribeck_bias_describing_function

    A, B = np.array([1e-3, 1e-2, 1.0, 0.2]), np.array([0.0, 5e-3, 0.5, 0.3])
    flat = Stribeck(1.0, 1.0, 1e-3)
    for got, ref in zip(stribeck_bias_describing_function(A, B, flat),
                        bias_describing_function(A, B, 1.0), strict=True):
        np.testing.assert_allclose(got, ref, rtol=1e-6)  # B = 0 is taken at 1e-9 A
    law = LAW.stribeck
    NA, NB = stribeck_bias_describing_function(2e-3, 1e-3, law)
    f = lambda t: law.steady(1e-3 + 2e-3 * math.sin(t))  # noqa: E731
    ts = [0, math.pi + math.asin(0.5), 2 * math.pi - math.asin(0.5), 2 * math.pi]
    ra = mpmath.quad(lambda t: f(float(t)) * math.sin(float(t)), ts) / (math.pi * 2e-3)
    rb = mpmath.quad(lambda t: f(float(t)), ts) / (2 * math.pi * 1e-3)
    assert NA == pytest.approx(float(ra), rel=1e-7) and NB == pytest.approx(float(rb),
                                                                              rel=1e-7)


@pytest.mark.slow
@pytest.mark.parametrize("vs, simulated", [(3.0, 15.42), (10.0, 16.93), (30.0, 20.92)])
def test_df_limit_cycle_with_the_stribeck_curve(vs, simulated):
    """Relay feedback of toolkit.models.examples.relay_plant with a Stribeck law (Tc = 1,
    Ts = 1.5): predict_limit_cycle(method="df") with the Stribeck DF against the
    simulated cycle amplitude (200 s at 1 ms from v = 15; the velocity extremes after
    100 s, listed here and re-simulated below, the events located). Measured errors
    0.9-1.3 %, where the Coulomb DF, blind to vs, gives 15.48 for all three (up to 26 %
    off)."""
    from toolkit.analysis.limitcycle import predict_limit_cycle
    from toolkit.models.examples import relay_plant
    from toolkit.simulation.simulator import simulate

    p = relay_plant()
    law = Stribeck(1.0, 1.5, vs, vc=1e-6)
    lc = predict_limit_cycle(p, law, method="df")
    C = np.asarray(p.C)[0]
    r = simulate(p, law, 200.0, dt=1e-3, x0=15.0 * C / (C @ C))
    amp = np.abs(r.velocity[r.t > 100.0]).max()
    assert amp == pytest.approx(simulated, rel=2e-3)
    assert lc.exists and lc.amplitude == pytest.approx(amp, rel=0.03)
