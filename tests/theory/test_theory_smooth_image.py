"""Symbolic checks of the smooth images and their linearisation (paper eq. 10-14)."""

import pytest

from tests.lazy import LazyModule

# sympy and the derivations: imported when a test first uses them, not at collection
sp = LazyModule("sympy")
lin = LazyModule("theory.linearisation")
si = LazyModule("theory.smooth_image")
sym = LazyModule("theory.symbols")


def test_sine_time_average_equals_amplitude_distribution_average():
    assert si.sine_derivations_agree()
    a, b = si.sine_by_time_average(), si.sine_by_amplitude_distribution()
    # and both are the paper's eq. 12 inside the band, -Tc sgn v outside
    paper = -2 * sym.Tc / sp.pi * sp.asin(sym.v / sym.d0)
    assert sp.simplify(a.args[0][0] - paper) == 0
    assert sp.simplify(b.args[0][0] - paper) == 0
    assert a.args[-1][0] == -sym.Tc * sp.sign(sym.v)


def test_time_average_is_independent_of_the_window_start():
    # the eq. 12 erratum: averaging over [t, t + t0] for any t gives the same image
    assert sp.simplify(si.period_average_is_phase_free()) == 0


def test_amplitude_densities():
    sine = si.amplitude_density("sine")
    assert sp.simplify(sine - 1 / (sp.pi * sp.sqrt(sym.d0**2 - sym.w**2))) == 0
    # triangle and sawtooth share the uniform distribution, hence one smooth image
    assert si.amplitude_density("triangle") == si.amplitude_density("sawtooth") == 1 / (2 * sym.d0)
    for wf, lo in [("sine", -sym.d0), ("triangle", -sym.d0), ("gaussian", -sp.oo)]:
        assert sp.simplify(sp.integrate(si.amplitude_density(wf), (sym.w, lo, -lo)) - 1) == 0


def test_exact_values_at_rational_points():
    half = {sym.v: sym.d0 / 2}
    assert sp.simplify(si.smooth_image("sine").subs(half) + sym.Tc / 3) == 0  # asin(1/2) = pi/6
    assert sp.simplify(si.smooth_image("triangle").subs(half) + sym.Tc / 2) == 0
    assert si.smooth_image("square").subs(half) == 0
    assert si.smooth_image("square").subs(sym.v, sym.d0) == -sym.Tc / 2
    for wf in ("sine", "triangle", "square"):
        assert si.smooth_image(wf).subs(sym.v, 2 * sym.d0) == -sym.Tc
        assert si.smooth_image(wf).subs(sym.v, -3 * sym.d0) == sym.Tc
    g = si.smooth_image("gaussian")
    assert sp.simplify(g - (-sym.Tc * sp.erf(sym.v / (sp.sqrt(2) * sym.d0)))) == 0
    assert sp.limit(g, sym.v, sp.oo) == -sym.Tc


def test_images_are_odd_and_continuous_at_the_band_edge():
    for wf in si.WAVEFORMS:
        expr = si.inner_branch(wf)
        assert sp.simplify(expr.subs(sym.v, -sym.v) + expr) == 0
    for wf in ("sine", "triangle"):
        assert sp.simplify(si.inner_branch(wf).subs(sym.v, sym.d0) + sym.Tc) == 0


def test_linear_gains_eq13():
    assert sp.simplify(lin.linear_gain("sine") + 2 * sym.Tc / (sp.pi * sym.d0)) == 0
    assert sp.simplify(lin.linear_gain("triangle") + sym.Tc / sym.d0) == 0
    assert lin.linear_gain("square") == 0
    assert sp.simplify(lin.linear_gain("gaussian") + sp.sqrt(2 / sp.pi) * sym.Tc / sym.d0) == 0
    k_r = sp.Symbol("k_r", positive=True)
    assert sp.simplify(lin.averaging_gain("sine") + 2 * sym.Tc * k_r / (sp.pi * sym.d0)) == 0


def test_relative_error_of_the_tangent():
    # paper: "good for v < 0.5 d0"; exactly 1 - 3/pi = 4.51 % there
    assert sp.simplify(lin.tangent_error_at_half() - (1 - 3 / sp.pi)) == 0
    err = lin.relative_error("sine")
    assert sp.simplify(err.subs(sym.xp, 1) - (1 - 2 / sp.pi)) == 0
    assert err.subs(sym.xp, sp.pi / 2) == 0
    assert lin.relative_error("triangle").subs(sym.xp, sp.Rational(1, 2)) == 0
    assert lin.relative_error("triangle").subs(sym.xp, sp.Rational(3, 2)) == sp.Rational(1, 2)
    assert lin.relative_error("square").subs(sym.xp, sp.Rational(1, 2)) == 0
    assert lin.relative_error("square").subs(sym.xp, 1) == 1


def test_linear_band_solves_its_equation():
    for wf in ("sine", "gaussian"):
        for tolerance in (sp.Rational(1, 20), sp.Rational(1, 10)):
            root = lin.linear_band(wf, tolerance)
            eq = lin.band_equation(wf).subs(lin.tol, tolerance)
            residual = (eq.lhs - eq.rhs).subs(sym.xp, root).evalf(30)
            assert abs(residual) < 1e-25
    # 5 % is reached a little beyond the paper's 0.5 d0, 10 % near 0.71 d0
    assert 0.52 < lin.linear_band("sine", 0.05) < 0.53
    assert 0.70 < lin.linear_band("sine", 0.10) < 0.71
    assert lin.linear_band("triangle", sp.Rational(1, 20)) == sp.Rational(21, 20)
    assert lin.linear_band("square", 0.3) == 1
    with pytest.raises(ValueError, match="below e"):
        lin.linear_band("sine", 0.5)
