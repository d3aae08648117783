"""Symbolic checks of the backlash describing function."""

import pytest

from tests.lazy import LazyModule

# sympy and the derivations: imported when a test first uses them, not at collection
sp = LazyModule("sympy")
bl = LazyModule("theory.backlash")
sym = LazyModule("theory.symbols")


@pytest.mark.slow
def test_every_derivation_step_has_zero_residual():
    checks = bl.derivation_checks()
    assert len(checks) == 8
    for name, residual in checks.items():
        assert sp.simplify(residual) == 0, name


def test_exact_values():
    re, im = bl.backlash_describing_function()
    # A = b: u = 0, f(0) = 0: Re N = 1/2, Im N = -1/pi
    assert sp.simplify(re.subs(sym.A, bl.b) - sp.Rational(1, 2)) == 0
    assert sp.simplify(im.subs(sym.A, bl.b) + 1 / sp.pi) == 0
    # no play taken up at A = b/2 and below
    assert re.subs(sym.A, bl.b / 2) == 0 and im.subs(sym.A, bl.b / 3) == 0
    # no play at all: the identity
    assert sp.limit(bl.textbook_form()[0], bl.b, 0, "+") == 1
    assert sp.limit(bl.textbook_form()[1], bl.b, 0, "+") == 0


def test_piecewise_integration_at_a_number_equals_quadrature():
    # the pieces integrated by quadrature (mpmath) at A = 1, b = 0.7
    vals = {sym.A: 1, bl.b: sp.Rational(7, 10)}
    beta = sp.asin(1 - sp.Rational(7, 10))
    a1 = sum(sp.Integral(y.subs(vals) * sp.sin(bl.theta), (bl.theta, p.subs(bl.beta, beta),
                                                           q.subs(bl.beta, beta)))
             .evalf(30) for y, p, q in bl._pieces()) / sp.pi
    re, _ = bl.backlash_describing_function()
    assert abs(a1 - re.subs(vals).evalf(30)) < 1e-25
