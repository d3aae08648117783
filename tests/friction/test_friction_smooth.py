"""Smooth images and linearisation: closed forms against quadrature and brute force."""

import math

import numpy as np
import pytest
from scipy import integrate, special

from toolkit import friction

TC, D0 = 2.5, 0.8
RATES = np.array([-1.7, -0.62, -0.2, 0.05, 0.31, 0.5, 0.77, 0.95, 1.2, 3.0]) * D0

# the raw periodic dither waveforms of amplitude D0, phase theta in [0, 2 pi)
WAVES = {
    "sine": lambda th: D0 * np.sin(th),
    "triangle": lambda th: D0 * (2 / np.pi) * np.arcsin(np.sin(th)),
    "sawtooth": lambda th: D0 * (th / np.pi - 1.0),
    "square": lambda th: D0 * np.sign(np.sin(th)),
}


def _sign_breaks(f, n_scan=4096):
    """Phases in (0, 2 pi) where sgn f changes, located by bisection to 1e-15 rad."""
    th = (np.arange(n_scan) + 0.5) * (2 * np.pi / n_scan)
    s = np.sign(f(th))
    breaks = []
    for k in np.nonzero(s[1:] != s[:-1])[0]:
        lo, hi = th[k], th[k + 1]
        s_lo = s[k]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if np.sign(f(np.array([mid])))[0] == s_lo:
                lo = mid
            else:
                hi = mid
        breaks.append(0.5 * (lo + hi))
    return breaks


def _time_average(v, wave, per_piece=1000):
    """(1/2pi) int_0^{2pi} -Tc sgn(v + w(theta)) d theta of the raw law (paper eq. 11).

    Midpoint rule on the pieces between the exact sign changes: the integrand is constant
    on each piece, so the rule is exact up to the bisection (1e-15 rad) and rounding.
    """
    f = lambda th: v + wave(th)  # noqa: E731
    edges = np.concatenate([[0.0], _sign_breaks(f), [2 * np.pi]])
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        mids = lo + (np.arange(per_piece) + 0.5) * (hi - lo) / per_piece
        total += np.sum(-TC * np.sign(f(mids))) * (hi - lo) / per_piece
    return total / (2 * np.pi)


@pytest.mark.parametrize("wave", ["sine", "triangle", "sawtooth", "square"])
def test_closed_form_equals_brute_force_time_average(wave):
    image = "triangle" if wave == "sawtooth" else wave  # same amplitude distribution
    closed = friction.smooth_image(RATES, TC, D0, waveform=image)
    brute = np.array([_time_average(v, WAVES[wave]) for v in RATES])
    np.testing.assert_allclose(closed, brute, rtol=1e-9, atol=1e-12 * TC)


def test_uniform_phase_average_without_breakpoints_agrees_within_its_bound():
    # a plain average over N equally spaced phases errs by at most 2 Tc/N per jump
    n = 2**18
    th = (np.arange(n) + 0.5) * (2 * np.pi / n)
    w = WAVES["sine"](th)
    for v in RATES:
        brute = np.mean(-TC * np.sign(v + w))
        assert abs(brute - friction.smooth_image(v, TC, D0)) <= 4 * TC / n


def _quadrature_image(v, wave):
    """-Tc int sgn(v + w) p(w) dw by scipy quad over the dither's amplitude density."""
    if wave == "gaussian":
        p = lambda w: np.exp(-0.5 * (w / D0) ** 2) / (D0 * math.sqrt(2 * math.pi))  # noqa: E731
        below = integrate.quad(p, -np.inf, -v, epsabs=0, epsrel=1e-13)[0]
        above = integrate.quad(p, -v, np.inf, epsabs=0, epsrel=1e-13)[0]
        return -TC * (above - below)
    if abs(v) >= D0:
        return -TC * np.sign(v)
    if wave == "sine":
        # density 1/(pi sqrt(d0^2 - w^2)): QAWS with the (w + d0)^(-1/2) factor as weight
        f = lambda w: 1.0 / (np.pi * np.sqrt(D0 - w))  # noqa: E731
        below = integrate.quad(f, -D0, -v, weight="alg", wvar=(-0.5, 0.0), epsrel=1e-13)[0]
    else:  # triangle: uniform density
        below = integrate.quad(lambda w: 1 / (2 * D0), -D0, -v, epsrel=1e-13)[0]
    return -TC * (1 - 2 * below)


@pytest.mark.parametrize("wave", ["sine", "triangle", "gaussian"])
def test_closed_form_equals_quadrature_over_the_amplitude_density(wave):
    closed = friction.smooth_image(RATES, TC, D0, waveform=wave)
    quad = np.array([_quadrature_image(v, wave) for v in RATES])
    np.testing.assert_allclose(closed, quad, rtol=1e-9, atol=1e-12 * TC)


def test_gaussian_image_equals_average_over_gaussian_quantiles():
    # a deterministic Gaussian "dither": the values at N equally spaced probabilities;
    # with one jump the midpoint rule errs by at most 2/N of Tc (2.4e-7 Tc here), which
    # is < 1e-6 relative for rates where |T_hat| > 0.3 Tc
    n = 2**23
    w = D0 * special.ndtri((np.arange(n) + 0.5) / n)
    for v in np.array([-2.0, -0.5, 0.4, 1.1]) * D0:
        brute = np.mean(-TC * np.sign(v + w))
        closed = friction.smooth_image(v, TC, D0, waveform="gaussian")
        assert abs(closed) > 0.3 * TC
        assert abs(brute - closed) <= 1e-6 * abs(closed)


@pytest.mark.parametrize("wave", friction.WAVEFORMS)
def test_linear_gain_is_the_slope_at_zero(wave):
    h = 1e-6 * D0
    slope = (friction.smooth_image(h, TC, D0, waveform=wave)
             - friction.smooth_image(-h, TC, D0, waveform=wave))
    slope /= 2 * h
    # central difference: truncation O(h^2 f''') ~ 1e-12 relative; rounding ~ eps/h*D0
    assert friction.linear_gain(TC, D0, waveform=wave) == pytest.approx(slope, rel=1e-8, abs=1e-9)
    assert friction.linear_gain(TC, D0, waveform="sine") == pytest.approx(-2 * TC / (np.pi * D0),
                                                                 rel=1e-15)


def test_linear_band_values():
    # the sine: 5 % at 0.5243 d0, 10 % at 0.7080 d0 (theory.linearisation solves the same
    # equations to 30 digits; test_theory_smooth_image checks those)
    assert friction.linear_band(tol=0.05) == pytest.approx(0.524315429690768782, rel=1e-12)
    assert friction.linear_band(tol=0.10) == pytest.approx(0.708014764844290775, rel=1e-12)
    assert friction.linear_band(tol=0.05, waveform="gaussian") == pytest.approx(
        0.546469669921852125, rel=1e-12)
    assert friction.linear_band(tol=0.05, waveform="triangle") == pytest.approx(1.05, rel=1e-12)
    assert friction.linear_band(tol=0.4, waveform="square") == pytest.approx(1.0, rel=1e-12)
    # beyond e(1) = 1 - 2/pi the sine's first crossing is on the outer branch
    assert friction.linear_band(tol=0.5) == pytest.approx(np.pi * 1.5 / 2, rel=1e-12)
    for tol in (0.01, 0.05, 0.2):
        x = friction.linear_band(tol=tol)
        assert friction.linearisation_error(x) == pytest.approx(tol, rel=1e-10)
        assert 1 - x / np.arcsin(x) == pytest.approx(tol, rel=1e-10)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: friction.smooth_image(0.1, -1.0, 1.0), "Tc must be > 0"),
        (lambda: friction.smooth_image(0.1, 1.0, 0.0), "d0 must be > 0"),
        (lambda: friction.smooth_image([0.1, np.nan], 1.0, 1.0), "v must be finite"),
        (lambda: friction.smooth_image(0.1, 1.0, np.inf), "d0 must be finite"),
        (lambda: friction.smooth_image(0.1, 1.0, 1.0, waveform="sawtooth"),
         "waveform must be one of"),
        (lambda: friction.linear_gain(1.0, 1.0, waveform="noise"), "'noise'"),
        (lambda: friction.linear_band(tol=0.0), "tol must lie in"),
        (lambda: friction.linear_band(tol=1.5), "tol must lie in"),
        (lambda: friction.linearisation_error(-0.2), "x must be > 0"),
    ],
)
def test_bad_input_is_rejected_with_a_clear_message(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_scalar_in_scalar_out():
    assert isinstance(friction.smooth_image(0.1, 1.0, 1.0), float)
    assert friction.smooth_image([0.1, 0.2], 1.0, 1.0).shape == (2,)
    assert friction.Karnopp(Tc=1.0, Ts=1.2, vc=1e-3)(0.5) == -1.0
