"""Symbolic checks of the describing functions (relay, bias, dithered)."""

from tests.lazy import LazyModule

# sympy and the derivations: imported when a test first uses them, not at collection
sp = LazyModule("sympy")
df = LazyModule("theory.describing")
special = LazyModule("theory.special")
sym = LazyModule("theory.symbols")


def test_every_derivation_step_has_zero_residual():
    checks = df.derivation_checks()
    assert len(checks) >= 10
    for name, residual in checks.items():
        assert sp.simplify(residual) == 0, name


def test_limits_a_to_zero_and_d0_to_zero():
    lims = df.limits()
    assert len(lims) == 8
    for name, (got, expected) in lims.items():
        assert sp.simplify(got - expected) == 0, name


def test_relay_and_bias_forms():
    assert sp.simplify(df.coulomb_describing_function() - 4 * sym.Tc / (sp.pi * sym.A)) == 0
    N_A, N_B = df.bias_describing_function()
    half = {sym.B: sym.A / 2}
    assert sp.simplify(N_A.subs(half) - 4 * sym.Tc / (sp.pi * sym.A) * sp.sqrt(3) / 2) == 0
    assert sp.simplify(N_B.subs(half) - 2 * sym.Tc / (3 * sym.A)) == 0  # asin(1/2) = pi/6
    assert N_A.subs(sym.B, 2 * sym.A) == 0
    assert sp.simplify(N_B.subs(sym.B, -2 * sym.A) - sym.Tc / (2 * sym.A)) == 0
    assert sp.simplify(N_B.subs(sym.B, 0) - 2 * sym.Tc / (sp.pi * sym.A)) == 0
    assert sp.simplify(N_A.subs(sym.B, 0) - df.coulomb_describing_function()) == 0
    # the bias-zero branch is the limit of the inner one
    assert sp.simplify(sp.limit(N_B.args[1][0], sym.B, 0) - N_B.args[0][0]) == 0


def test_exact_values_of_dithered_dfs():
    at = {sym.A: 2 * sym.d0}
    tri = df.dithered_describing_function("triangle").subs(at)
    assert sp.simplify(tri - 2 * sym.Tc / (sp.pi * sym.d0) * (sp.pi / 6 + sp.sqrt(3) / 4)) == 0
    sq = df.dithered_describing_function("square").subs(at)
    assert sp.simplify(sq - sp.sqrt(3) * sym.Tc / (sp.pi * sym.d0)) == 0
    sine = df.dithered_describing_function("sine")
    assert sp.simplify(sine.subs(sym.A, sym.d0) - 8 * sym.Tc / (sp.pi**2 * sym.d0)) == 0  # E(1) = 1
    assert df.dithered_describing_function("triangle").subs(sym.A, sym.d0 / 3) == sym.Tc / sym.d0
    assert df.dithered_describing_function("square").subs(sym.A, sym.d0) == 0


def test_named_integrands_are_the_special_functions():
    # K, D, E as sympy evaluates them equal the integrals the derivation recognises
    m = sp.Rational(1, 3)
    for integrand, fn in [(df._k(m), sp.elliptic_k(m)), (df._d(m), special.elliptic_d(m)),
                          (df._e(m), sp.elliptic_e(m))]:
        quad = sp.Integral(integrand, (sym.theta, 0, sp.pi / 2)).evalf(30)
        assert abs(quad - fn.evalf(30)) < 1e-25
    assert sp.simplify(special.elliptic_d(m).rewrite(sp.elliptic_k)
                       - (sp.elliptic_k(m) - sp.elliptic_e(m)) / m) == 0
    z = sp.Rational(7, 5)
    theta = sym.theta
    quad = sp.Integral(sp.exp(z * sp.cos(theta)) * sp.cos(theta), (theta, 0, sp.pi)) / sp.pi
    assert abs(quad.evalf(30) - sp.besseli(1, z).evalf(30)) < 1e-25  # DLMF 10.32.3
    assert abs(special.besseli_scaled(0, z).evalf(30) - (sp.exp(-z) * sp.besseli(0, z)).evalf(30)) \
        < 1e-25


def test_textbook_and_stable_forms_agree_numerically():
    point = {sym.A: sp.Rational(3, 10), sym.d0: sp.Rational(1, 2), sym.Tc: 2}
    stable = df.dithered_describing_function("sine").args[0][0].subs(point).evalf(40)
    textbook = df.sine_textbook_form().subs(point).evalf(40)
    assert abs(stable - textbook) < 1e-35


def test_peaks_of_the_dithered_dfs():
    a_peak, n_peak = df.describing_function_peak("sine")
    m = (sym.d0 / a_peak) ** 2
    # the stationarity condition K(m) = 2 E(m), to 25 digits
    assert abs((sp.elliptic_k(m) - 2 * sp.elliptic_e(m)).evalf(30)) < 1e-25
    assert sp.simplify(df.describing_function_peak("square")[0] - sp.sqrt(2) * sym.d0) == 0
    peak = df.describing_function_peak("square")
    assert sp.simplify(peak[1] - 2 * sym.Tc / (sp.pi * sym.d0)) == 0
    assert df.describing_function_peak("triangle") == (0, sym.Tc / sym.d0)
    assert df.gaussian_df_decreases() == 0


def test_zero_bias_gains():
    relay_bias = 2 * sym.Tc / (sp.pi * sym.A)
    from theory.linearisation import linear_gain

    for wf in df.WAVEFORMS:
        n = df.zero_bias_gain(wf)
        small = n.args[0][0] if isinstance(n, sp.Piecewise) else n
        assert sp.simplify(sp.limit(small, sym.A, 0, "+") + linear_gain(wf)) == 0, wf
        if wf != "gaussian":
            assert sp.simplify(sp.limit(n.args[-1][0], sym.d0, 0, "+") - relay_bias) == 0, wf
    assert sp.simplify(df.zero_bias_gain("square").args[-1][0].subs(sym.A, 2 * sym.d0)
                       - 2 * sym.Tc / (sp.sqrt(3) * sp.pi * sym.d0)) == 0
    tri = df.zero_bias_gain("triangle").args[-1][0].subs(sym.A, 2 * sym.d0)
    assert sp.simplify(tri - sym.Tc / (3 * sym.d0)) == 0  # (2/pi) asin(1/2) = 1/3
