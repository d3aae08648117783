"""Dither signals: waveforms, envelope, reproducibility, bad input."""

import math

import numpy as np
import pytest

from toolkit.friction.dither import Dither


def test_sine_is_paper_eq8():
    d = Dither(0.5, 30.0)
    t = np.linspace(0, 0.2, 1001)
    np.testing.assert_allclose(d(t), 0.5 * np.sin(2 * math.pi * t / (1 / 30.0)), atol=1e-14)
    assert d.period == pytest.approx(1 / 30.0)


def test_triangle_and_square_share_the_sine_zeros_peaks_and_sign():
    f, A = 10.0, 2.0
    tri, sq = Dither(A, f, "triangle"), Dither(A, f, "square")
    t = np.array([0.0, 0.025, 0.05, 0.075, 0.0125])  # s = 0, 1/4, 1/2, 3/4, 1/8
    np.testing.assert_allclose(tri(t), [0.0, A, 0.0, -A, A / 2], atol=1e-12)
    np.testing.assert_array_equal(sq(t), [A, A, -A, -A, A])
    tt = np.linspace(0.001, 1, 997)
    s = np.sin(2 * math.pi * f * tt)
    ok = np.abs(s) > 1e-9
    assert np.all(np.sign(tri(tt))[ok] == np.sign(s[ok]))
    assert np.all(np.sign(sq(tt))[ok] == np.sign(s[ok]))
    # the triangle is uniformly distributed on [-A, A]: mean |d| = A / 2
    assert np.mean(np.abs(tri(np.linspace(0, 1, 100001)))) == pytest.approx(A / 2, rel=1e-4)


def test_phase_shifts_every_waveform():
    for w in ("sine", "triangle", "square"):
        a = Dither(1.0, 5.0, w, phase=math.pi / 2)
        b = Dither(1.0, 5.0, w)
        t = np.linspace(0, 1, 501)
        np.testing.assert_allclose(a(t), b(t + 0.05), atol=1e-12)


def test_gaussian_is_held_white_with_sigma_and_reproducible():
    d = Dither(0.3, 100.0, "gaussian", seed=11)
    t = np.arange(0, 200.0, 1e-3)
    x = d(t)
    # held for 1/f = 10 steps: 20,000 independent samples; their std has relative
    # standard error 1/sqrt(2 * 20000) = 0.5 %, so 2 % is four standard errors
    assert np.std(x) == pytest.approx(0.3, rel=0.02)
    assert np.all(x[:10] == x[0]) and x[10] != x[0]
    # the value at a time does not depend on the other times asked for
    np.testing.assert_array_equal(d(t[12345:12400]), x[12345:12400])
    np.testing.assert_array_equal(Dither(0.3, 100.0, "gaussian", seed=11)(t), x)
    assert not np.array_equal(Dither(0.3, 100.0, "gaussian", seed=12)(t[:100]), x[:100])
    e = Dither(0.3, 100.0, "gaussian")  # fresh seed, kept
    np.testing.assert_array_equal(e(t[:500]), e(t[:500]))
    assert isinstance(e.seed, int) and "seed=" in repr(e)


def test_raised_cosine_ramp_and_zero_before_start():
    d = Dither(1.0, 10.0, "square", ramp=2.0)
    np.testing.assert_allclose(d.envelope([-1.0, 0.0, 1.0, 2.0, 5.0]), [0, 0, 0.5, 1, 1])
    assert d(-0.01) == 0.0
    assert d(1.0) == pytest.approx(0.5)
    assert Dither(1.0, 10.0, "square")(0.0) == 1.0


@pytest.mark.parametrize("kw, msg", [
    (dict(amplitude=-1.0, frequency=30.0), "amplitude must be >= 0"),
    (dict(amplitude=1.0, frequency=0.0), "frequency must be > 0"),
    (dict(amplitude=1.0, frequency=math.inf), "frequency must be finite"),
    (dict(amplitude=1.0, frequency=30.0, waveform="saw"), "waveform must be one of"),
    (dict(amplitude=1.0, frequency=30.0, ramp=-1.0), "ramp must be >= 0"),
    (dict(amplitude=1.0, frequency=30.0, seed=-3), "seed must be a non-negative integer"),
    (dict(amplitude=1.0, frequency=30.0, phase=math.nan), "phase must be finite"),
])
def test_bad_dither_rejected(kw, msg):
    with pytest.raises(ValueError, match=msg):
        Dither(**kw)


def test_bad_times_rejected():
    with pytest.raises(ValueError, match="t must be finite"):
        Dither(1.0, 30.0)(np.array([0.0, np.nan]))
