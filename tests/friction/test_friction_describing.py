"""Describing functions: closed forms against quadrature, python-control numerics, limits."""

import math

import mpmath
import numpy as np
import pytest
from scipy import integrate, special
from scipy.optimize import brentq

from tests.lazy import ct
from toolkit import friction
from toolkit.friction import generated

TC, D0 = 2.0, 0.5
AMPS = np.array([1e-3, 0.11, 0.37, 0.49, 0.5, 0.51, 0.8, 1.7, 6.0, 75.0])


def _quarter_wave(F, A, breaks=()):
    """(4/(pi A)) int_0^{pi/2} F(A sin) sin by adaptive quadrature split at ``breaks``."""
    pts = sorted(b for b in breaks if 0 < b < np.pi / 2)
    edges = [0.0, *pts, np.pi / 2]
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        total += integrate.quad(lambda th: F(A * np.sin(th)) * np.sin(th), lo, hi,
                                epsabs=0, epsrel=1e-13, limit=200)[0]
    return 4 / (np.pi * A) * total


@pytest.mark.parametrize("wave", friction.WAVEFORMS)
def test_dithered_df_equals_quadrature_of_the_smooth_image(wave):
    law = friction.DitheredFriction(TC, D0, waveform=wave)
    closed = friction.dithered_describing_function(AMPS, TC, D0, waveform=wave)
    # the element gives the same, except that an exact zero (the square wave's, A <= d0)
    # stands as ZERO_GAIN Tc / d0 for python-control's -1/N
    zero = closed == 0.0
    assert np.array_equal(law.describing_function(AMPS),
                          np.where(zero, friction.ZERO_GAIN * TC / D0, closed))
    assert zero.any() == (wave == "square")
    for A, n in zip(AMPS, closed, strict=True):
        breaks = [math.asin(D0 / A)] if A > D0 else []
        quad = _quarter_wave(lambda u: float(law(u)), A, breaks)
        # quad to 1e-13 on pieces where the law is smooth; 1e-10 leaves room for the
        # square-root kink of the sine's image at |u| = d0
        assert n == pytest.approx(quad, rel=1e-10, abs=1e-13), (wave, A)


def test_coulomb_df_equals_quadrature_and_formula():
    law = friction.CoulombFriction(TC)
    A = AMPS[1:]
    np.testing.assert_allclose(law.describing_function(A), 4 * TC / (np.pi * A), rtol=1e-15)
    for a in A[:3]:
        assert law.describing_function(a) == pytest.approx(
            _quarter_wave(lambda u: float(law(u)), a), rel=1e-12)
    assert law.describing_function(0.0) == np.inf


# python-control's numeric DF (rectangle rule on N phases) converges like N^-2 for the
# relay, N^-1.5 for the sine's square-root kinks and N^-1 for the square wave's jumps;
# the bounds below are ~3x the errors measured at N = 2001 (gaussian: smooth, exact).
# N is odd so that no phase lands on theta = pi, where sin(pi) = 1.2e-16 > 0 would give
# the relay the wrong sign and a spurious imaginary part of order 1/N.
PC_TOL = {"coulomb": 6e-7, "sine": 3e-5, "triangle": 4e-7, "square": 3.5e-3, "gaussian": 1e-12}


@pytest.mark.parametrize("name", list(PC_TOL))
def test_analytic_df_matches_python_control_numeric_df(name):
    law = friction.CoulombFriction(TC) if name == "coulomb" else \
        friction.DitheredFriction(TC, D0, waveform=name)
    # the raw laws without input checks, so that 2001 scalar calls per amplitude stay cheap
    image = getattr(generated, f"smooth_image_{name}", None)
    fast = (lambda u: TC * np.sign(u)) if name == "coulomb" else \
        (lambda u: -float(image(u, TC, D0)))
    A = np.array([0.23, 0.61, 2.4])
    numeric = ct.describing_function(fast, A, num_points=2001, try_method=False)
    analytic = law.describing_function(A)
    if name == "square":  # zero below d0: the element's stand-in (ZERO_GAIN Tc / d0)
        assert analytic[0] == friction.ZERO_GAIN * TC / D0 and numeric[0] == 0.0
        A, numeric, analytic = A[1:], numeric[1:], analytic[1:]
    assert np.max(np.abs(numeric.imag)) < 1e-12  # static odd law: no phase
    np.testing.assert_allclose(numeric.real, analytic, rtol=PC_TOL[name])
    # and python-control picks up the analytic method by itself
    np.testing.assert_allclose(ct.describing_function(law, A), analytic, rtol=1e-15)


def test_sine_df_limits_and_continuity():
    lin = 2 * TC / (np.pi * D0)
    # A -> 0: the slope of the smooth image, to the last digits (no cancellation)
    for a in (0.0, 1e-12, 1e-8):
        assert friction.dithered_describing_function(a, TC, D0) == pytest.approx(lin, rel=1e-14)
    # d0 -> 0: the relay
    for d in (1e-10, 1e-7):
        assert friction.dithered_describing_function(1.0, TC, d) == pytest.approx(
            4 * TC / np.pi, rel=1e-12)
    # A = d0: both branches give 8 Tc/(pi^2 d0) (E(1) = 1)
    peak = 8 * TC / (np.pi**2 * D0)
    below = friction.dithered_describing_function(D0 * (1 - 1e-13), TC, D0)
    assert below == pytest.approx(peak, rel=1e-9)
    assert friction.dithered_describing_function(D0, TC, D0) == pytest.approx(peak, rel=1e-15)


def test_other_waveform_limits():
    for wave in ("triangle", "gaussian", "square"):
        slope = -friction.linear_gain(TC, D0, waveform=wave)
        assert friction.dithered_describing_function(1e-9, TC, D0, waveform=wave) == pytest.approx(
            slope, rel=1e-12, abs=1e-300)
        relay = 4 * TC / (np.pi * 1.0)
        # gaussian: e^-z(I0 + I1)(z) = 2/sqrt(2 pi z) (1 + O(1/z)), z = 2.5e11 here
        assert friction.dithered_describing_function(1.0, TC, 1e-6, waveform=wave) == pytest.approx(
            relay, rel=1e-9)


def test_gaussian_df_against_mpmath_at_large_argument():
    # the scaled Bessel form does not overflow where exp(-z) I_n(z) would (z > 700)
    A, sigma = 100.0, 1.0
    z = mpmath.mpf(A) ** 2 / (4 * sigma**2)
    ref = mpmath.sqrt(2 / mpmath.pi) * TC / sigma * mpmath.exp(-z) * (
        mpmath.besseli(0, z) + mpmath.besseli(1, z))
    got = friction.dithered_describing_function(A, TC, sigma, waveform="gaussian")
    assert got == pytest.approx(float(ref), rel=1e-13)


def test_bias_df_against_quadrature():
    def numeric(A, B):
        th0 = [t for t in (-math.asin(B / A), math.pi + math.asin(B / A))] if abs(B) < A else []
        edges = [-np.pi / 2, *sorted(th0), 3 * np.pi / 2]
        na = nb = 0.0
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            s = np.sign(B + A * np.sin(0.5 * (lo + hi)))
            na += s * TC * integrate.quad(np.sin, lo, hi, epsabs=1e-13, epsrel=1e-13)[0]
            nb += s * TC * (hi - lo)
        return na / (np.pi * A), nb / (2 * np.pi * B)

    for A, B in [(1.0, 0.3), (1.0, -0.8), (0.4, 0.39), (0.5, 0.7), (2.0, -5.0), (1.0, 1.0)]:
        na, nb = friction.bias_describing_function(A, B, TC)
        qa, qb = numeric(A, B)
        assert na == pytest.approx(qa, rel=1e-12, abs=1e-14)
        assert nb == pytest.approx(qb, rel=1e-12)


def test_bias_df_limits_and_shapes():
    na, nb = friction.bias_describing_function(np.array([0.5, 1.0, 2.0]), 0.0, TC)
    np.testing.assert_allclose(na, 4 * TC / (np.pi * np.array([0.5, 1.0, 2.0])), rtol=1e-15)
    np.testing.assert_allclose(nb, 2 * TC / (np.pi * np.array([0.5, 1.0, 2.0])), rtol=1e-15)
    # continuity of N_B at B -> 0
    assert friction.bias_describing_function(1.0, 1e-9, TC)[1] == pytest.approx(
        2 * TC / np.pi, rel=1e-12)
    # |B| >= A: no switching
    na, nb = friction.bias_describing_function(1.0, np.array([-3.0, 1.5]), TC)
    np.testing.assert_array_equal(na, [0.0, 0.0])
    np.testing.assert_allclose(nb, TC / np.array([3.0, 1.5]), rtol=1e-15)
    # A = 0: the bias alone
    assert friction.bias_describing_function(0.0, 0.2, TC) == pytest.approx((0.0, TC / 0.2))
    assert friction.bias_describing_function(np.zeros((2, 1)), np.ones(3), TC)[0].shape == (2, 3)


def _plant():
    # rate response to the friction input: negative feedback through F, |H(j sqrt2)| = 1
    return ct.tf([6.0], [1.0, 3.0, 2.0, 0.0])


def test_describing_function_response_with_coulomb_friction():
    amps = np.linspace(0.5, 6.0, 200)
    resp = ct.describing_function_response(_plant(), friction.CoulombFriction(TC), amps,
                                           omega=np.logspace(-1, 1, 400))
    assert len(resp.intersections) == 1
    a, w = resp.intersections[0]
    # relay: 4 Tc/(pi A) |H(j w180)| = 1 with w180 = sqrt(2), |H| = 1
    assert a == pytest.approx(4 * TC / np.pi, rel=1e-4)
    assert w == pytest.approx(np.sqrt(2), rel=1e-4)


def test_describing_function_response_with_dither_and_quenching():
    amps = np.logspace(-3, 1, 400)
    omega = np.logspace(-1, 1, 400)
    law = friction.DitheredFriction(TC, D0)
    resp = ct.describing_function_response(_plant(), law, amps, omega=omega)
    # N(A) = 1 on the falling branch (N > 1 below: 2 Tc/(pi d0) = 2.55 at A = 0)
    expected = brentq(lambda a: law.describing_function(a) - 1.0, 1.0, 10.0, xtol=1e-14)
    assert len(resp.intersections) == 1
    assert resp.intersections[0][0] == pytest.approx(expected, rel=1e-4)
    # a dither whose peak DF is below 1/|H(j w180)| = 1 leaves no intersection (quenched)
    big = friction.DitheredFriction(TC, 10.0)
    assert big.describing_function(amps).max() < 1.0
    # python-control tests each segment of the -1/N polyline (the 400 amplitudes) against
    # each of the Nyquist curve's: 100 frequencies instead of 400 (a quarter of the
    # pairs) discriminate as well: the sampled curve still crosses the negative real
    # axis once, next to -1 (at -0.9997, 50 points a decade), and the locus here lies
    # left of -1 / max N = -6.2, so no grid of H finds a crossing unless N is wrong
    assert len(ct.describing_function_response(_plant(), big, amps,
                                               omega=np.logspace(-1, 1, 100))
               .intersections) == 0


@pytest.mark.parametrize("wave", friction.WAVEFORMS)
def test_describing_function_peak_is_the_maximum(wave):
    law = friction.DitheredFriction(TC, D0, waveform=wave)
    a_peak, n_peak = law.peak()
    grid = np.linspace(0.0, 20 * D0, 400_001)  # step 2.5e-5 d0
    values = law.describing_function(grid)
    # nothing on the grid exceeds the peak (up to rounding) and the grid's best is within
    # the quadratic error of a grid step around a smooth maximum
    assert values.max() <= n_peak * (1 + 1e-14)
    assert values.max() == pytest.approx(n_peak, rel=1e-8)
    assert law.describing_function(a_peak) == pytest.approx(n_peak, rel=1e-14)
    if wave == "sine":
        # K(m) = 2 E(m) at m = (d0/A_peak)^2; the peak is 1.343 x the eq. 13 slope
        m = (D0 / a_peak) ** 2
        assert special.ellipk(m) == pytest.approx(2 * special.ellipe(m), rel=1e-13)
        assert n_peak / law.linear_gain() == pytest.approx(1.3430270547532, rel=1e-12)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: friction.DitheredFriction(0.0, 1.0), "Tc must be > 0"),
        (lambda: friction.DitheredFriction(1.0, -1.0), "d0 must be > 0"),
        (lambda: friction.DitheredFriction(1.0, 1.0, waveform="pink"), "waveform must be one of"),
        (lambda: friction.DitheredFriction(1.0, 1.0).describing_function(-0.1),
         "A must be >= 0"),
        # the classes follow python-control (NaN in, NaN out:
        # tests/friction/test_friction_descfcn.py);
        # the module functions reject NaN
        (lambda: friction.dithered_describing_function([1.0, np.nan], 1.0, 1.0),
         "A must be finite"),
        (lambda: friction.CoulombFriction(np.inf), "Tc must be finite"),
        (lambda: friction.CoulombFriction(1.0)("fast"), "u must be a real number"),
        (lambda: friction.bias_describing_function(1.0, np.inf, 1.0), "B must be finite"),
        (lambda: friction.bias_describing_function(-1.0, 0.0, 1.0), "A must be >= 0"),
        (lambda: friction.dithered_describing_function(1.0, 1.0, 0.0), "d0 must be > 0"),
        (lambda: friction.describing_function_peak(1.0, 1.0, waveform="sin"), "waveform must be"),
    ],
)
def test_bad_input_is_rejected(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_static_law_and_repr():
    law = friction.DitheredFriction(TC, D0)
    assert law(0.25) == pytest.approx(2 * TC / np.pi * math.asin(0.5), rel=1e-15)
    assert law._isstatic() and friction.CoulombFriction(TC)._isstatic()
    assert law.linear_gain() == pytest.approx(2 * TC / (np.pi * D0), rel=1e-15)
    assert "DitheredFriction" in repr(law)
    assert friction.CoulombFriction(TC)(-3.0) == -TC


def _phase_average(u, wave, d0):
    """(1/2pi) int Tc sgn(u + w(phi)) d phi of the raw relay over one dither period.

    The sign changes are located by bisection (1e-15 rad) on a 2048-cell scan whose
    nodes include the waveform's extrema (multiples of pi/2), so that two changes close
    to an extremum fall in different cells; between them the integrand is constant, so
    the average is exact up to the bisection and rounding.
    """
    f = lambda ph: u + wave(ph, d0)  # noqa: E731
    ph = np.arange(2049) * (2 * np.pi / 2048)
    s = np.sign(f(ph))
    edges = [0.0]
    for k in np.nonzero((s[1:] != s[:-1]) & (s[1:] != 0) & (s[:-1] != 0))[0]:
        lo, hi = ph[k], ph[k + 1]
        for _ in range(55):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.sign(f(mid)) == s[k] else (lo, mid)
        edges.append(0.5 * (lo + hi))
    edges.extend(ph[1:-1][s[1:-1] == 0])  # a change exactly at a scan node
    edges.append(2 * np.pi)
    edges = np.sort(np.array(edges))
    mids = 0.5 * (edges[1:] + edges[:-1])
    return TC * np.sum(np.sign(f(mids)) * np.diff(edges)) / (2 * np.pi)


RAW_WAVES = {
    "sine": lambda ph, d0: d0 * np.sin(ph),
    "triangle": lambda ph, d0: d0 * (2 / np.pi) * np.arcsin(np.sin(ph)),
    "square": lambda ph, d0: d0 * np.sign(np.sin(ph)),
}


@pytest.mark.parametrize("wave", list(RAW_WAVES))
def test_dithered_df_equals_two_phase_average_of_the_raw_relay(wave):
    # N(A) = (4/(pi A)) int_0^{pi/2} <Tc sgn(A sin(theta) + w(phi))>_phi sin(theta) d theta:
    # the raw relay averaged over dither phases phi (exactly, between bisected sign
    # changes), then over the slow phase theta by Gauss-Legendre on the pieces split at
    # the band edge, with the map theta = lo + (hi - lo)(1 - cos(pi s))/2 that smooths the
    # square-root kinks; with 80 nodes per piece the two agree to ~4e-15 (as with 160),
    # so 1e-12 leaves room for rounding only
    nodes, weights = np.polynomial.legendre.leggauss(80)
    s, ws = 0.5 * (nodes + 1), 0.5 * weights
    for A in (0.3, 0.8, 2.0):
        edges = [0.0, math.asin(D0 / A), np.pi / 2] if A > D0 else [0.0, np.pi / 2]
        total = 0.0
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            th = lo + (hi - lo) * (1 - np.cos(np.pi * s)) / 2
            dth = (hi - lo) * np.pi / 2 * np.sin(np.pi * s)
            avg = np.array([_phase_average(A * np.sin(t), RAW_WAVES[wave], D0) for t in th])
            total += np.sum(ws * dth * avg * np.sin(th))
        brute = 4 / (np.pi * A) * total
        closed = friction.dithered_describing_function(A, TC, D0, waveform=wave)
        assert closed == pytest.approx(brute, rel=1e-12, abs=1e-14), (wave, A)


def _quad_bias(A, B, wave):
    """N_A, N_B of the dithered law under B + A sin by adaptive quadrature (scipy quad)."""
    law = friction.DitheredFriction(TC, D0, waveform=wave)
    pts = [np.pi / 2]
    for level in ((-6, -3, 0, 3, 6) if wave == "gaussian" else (-1, 1)):
        s = (level * D0 - B) / A
        if abs(s) < 1:
            pts += [math.asin(s), math.pi - math.asin(s)]
    edges = [-np.pi / 2, *sorted(pts), 1.5 * np.pi]
    na = nb = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        kw = dict(epsabs=1e-13, epsrel=1e-13, limit=200)
        na += integrate.quad(lambda t: float(law(B + A * np.sin(t))) * np.sin(t), lo, hi,
                             **kw)[0]
        nb += integrate.quad(lambda t: float(law(B + A * np.sin(t))), lo, hi, **kw)[0]
    return na / (np.pi * A), nb / (2 * np.pi * B)


@pytest.mark.parametrize("wave", friction.WAVEFORMS)
def test_dithered_bias_df_equals_adaptive_quadrature(wave):
    cases = [(0.3, 0.1), (0.8, -0.35), (2.0, 1.0), (0.2, 0.9), (1.0, 0.5), (50.0, 0.3)]
    A = np.array([c[0] for c in cases])
    B = np.array([c[1] for c in cases])
    n_a, n_b = friction.dithered_bias_describing_function(A, B, TC, D0, waveform=wave)
    for k, (a, b) in enumerate(cases):
        qa, qb = _quad_bias(a, b, wave)
        # two independent quadratures of the same integral (measured agreement ~1e-14)
        assert n_a[k] == pytest.approx(qa, rel=1e-11, abs=1e-12 * TC), (wave, a, b)
        assert n_b[k] == pytest.approx(qb, rel=1e-11), (wave, a, b)


@pytest.mark.parametrize("wave", friction.WAVEFORMS)
def test_dithered_bias_df_limits(wave):
    A = np.array([0.2, 0.37, 0.9, 3.0])
    n_a, n_b = friction.dithered_bias_describing_function(A, 0.0, TC, D0, waveform=wave)
    # B = 0: N_A is the closed-form dithered DF, N_B the closed-form zero-bias gain
    np.testing.assert_allclose(n_a, friction.dithered_describing_function(A, TC, D0, waveform=wave),
                               rtol=1e-12, atol=1e-14)
    # ... which is the B -> 0 limit of the quadrature (N_B is even in B: O(B^2) error,
    # plus cancellation ~ eps Tc/B; both < 1e-8 at B = 1e-5 d0, A away from d0)
    _, n_b_small = friction.dithered_bias_describing_function(A, 1e-5 * D0, TC, D0, waveform=wave)
    np.testing.assert_allclose(n_b_small, n_b, rtol=1e-7, atol=1e-12)
    # d0 -> 0: the relay's bias-plus-sinusoid DF
    c_a, c_b = friction.bias_describing_function(A, 0.3, TC)
    t_a, t_b = friction.dithered_bias_describing_function(A, 0.3, TC, 1e-9, waveform=wave)
    np.testing.assert_allclose(t_a, c_a, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(t_b, c_b, rtol=1e-8)
    if wave != "gaussian":
        # the law saturated over the whole cycle (|B| > A + d0): N_A = 0, N_B = Tc/|B|
        s_a, s_b = friction.dithered_bias_describing_function(0.2, -0.9, TC, D0, waveform=wave)
        assert abs(s_a) < 1e-14 * TC and s_b == pytest.approx(TC / 0.9, rel=1e-14)


def test_zero_bias_gain_closed_forms():
    gen = generated
    A = np.array([1e-9, 0.2, 0.9])
    # A -> 0: the eq. 13 slope; d0 -> 0: the relay's 2 Tc/(pi A)
    for wave in friction.WAVEFORMS:
        fn = getattr(gen, f"zero_bias_gain_{wave}")
        assert fn(1e-9, TC, D0) == pytest.approx(-friction.linear_gain(TC, D0, waveform=wave),
                                                 rel=1e-12, abs=1e-300)
        np.testing.assert_allclose(fn(A[1:], TC, 1e-9), 2 * TC / (np.pi * A[1:]), rtol=1e-8)
    # the sine's and the square's mean slope diverge at A = d0
    assert gen.zero_bias_gain_sine(D0, TC, D0) == np.inf
    assert gen.zero_bias_gain_square(D0, TC, D0) == np.inf


def test_dithered_bias_df_rejects_bad_input():
    with pytest.raises(ValueError, match="A must be > 0"):
        friction.dithered_bias_describing_function(0.0, 0.1, TC, D0)
    with pytest.raises(ValueError, match="B must be finite"):
        friction.dithered_bias_describing_function(1.0, np.nan, TC, D0)
    with pytest.raises(ValueError, match="waveform"):
        friction.dithered_bias_describing_function(1.0, 0.1, TC, D0, waveform="saw")
    assert friction.dithered_bias_describing_function(np.ones((2, 1)), np.zeros(3), TC,
                                                      D0)[0].shape == (2, 3)
    law = friction.DitheredFriction(TC, D0, waveform="triangle")
    assert law.bias_describing_function(0.7, 0.2) == friction.dithered_bias_describing_function(
        0.7, 0.2, TC, D0, waveform="triangle")


def test_closed_forms_stay_finite_far_from_unit_scale():
    # the generated code squares ratios (B/A)^2, (d0/A)^2, never A^2 alone, so amplitudes
    # of 1e-200 rad/s (whose squares underflow) still give the scale-free answers
    tiny, big = 1e-200, 1e150
    n_a, n_b = friction.bias_describing_function(tiny, 0.5 * tiny, TC)
    assert n_a * tiny == pytest.approx(4 * TC / np.pi * np.sqrt(0.75), rel=1e-14)
    assert n_b * tiny == pytest.approx(4 * TC / np.pi * np.arcsin(0.5), rel=1e-14)
    for wave in friction.WAVEFORMS:
        for scale in (tiny, big):
            got = friction.dithered_describing_function(2 * scale, TC, scale, waveform=wave) * scale
            ref = friction.dithered_describing_function(2.0, TC, 1.0, waveform=wave)
            assert got == pytest.approx(ref, rel=1e-13), (wave, scale)


def test_gaussian_dithered_df_equals_average_of_the_raw_relay_over_gaussian_samples():
    # a deterministic Gaussian dither: 2^22 values at equally spaced probabilities. For
    # each slow phase, the mean of Tc sgn(u + w) over them is a count (exact), which errs
    # from the Gaussian average by at most 2 Tc/n; over theta (Gauss-Legendre, the
    # integrand being smooth) that bounds |N_brute - N| by (4/(pi A)) 2 Tc/n. Measured:
    # 6e-8 relative at A = 0.6 d0, less above; the computation is deterministic.
    n = 2**22
    w = D0 * special.ndtri((np.arange(n) + 0.5) / n)  # already sorted
    nodes, weights = np.polynomial.legendre.leggauss(200)
    th = np.pi / 4 * (nodes + 1)
    for A in (0.3, 0.8, 2.0):
        u = A * np.sin(th)
        below = np.searchsorted(w, -u, side="left")
        above = n - np.searchsorted(w, -u, side="right")
        avg = TC * (above - below) / n
        brute = 4 / (np.pi * A) * np.sum(np.pi / 4 * weights * avg * np.sin(th))
        closed = friction.dithered_describing_function(A, TC, D0, waveform="gaussian")
        assert abs(brute - closed) <= 4 / (np.pi * A) * 2 * TC / n
        assert brute == pytest.approx(closed, rel=1e-6)
