"""The root finder of the predictors against scipy.optimize.brentq.

``toolkit.core.roots.brentq`` is Brent's method with scipy's arithmetic, so that the
predictors give the same roots without importing scipy.optimize: on smooth, steep and
flat functions, over random brackets and the tolerances the toolkit uses, the roots
must be the same floats, and the same inputs must be refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq

from toolkit.core.roots import brentq

FUNCTIONS = {
    "cubic": lambda x: x**3 - 2 * x - 5,
    "cos": lambda x: math.cos(x) - x,
    "exp": lambda x: math.exp(x) - 3,
    "flat": lambda x: x**9 - 0.3,
    "steep": lambda x: math.atan(1e6 * (x - 0.3)),
    "kink": lambda x: abs(x - 0.7) ** 0.5 * math.copysign(1.0, x - 0.7),
}


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_same_roots_as_scipy(name):
    f = FUNCTIONS[name]
    rng = np.random.default_rng(7)
    compared = 0
    for _ in range(200):
        a, b = rng.uniform(-3.0, 0.69), rng.uniform(2.0, 4.0)
        if np.sign(f(a)) == np.sign(f(b)):
            continue
        for xtol in (2e-12, 1e-14 * b, 1e-3):
            assert brentq(f, a, b, xtol=xtol) == scipy_brentq(f, a, b, xtol=xtol)
            compared += 1
    assert compared > 100


def test_endpoint_root_and_refusals():
    assert brentq(lambda x: x, 0.0, 1.0) == 0.0
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="xtol"):
        brentq(lambda x: x, -1.0, 1.0, xtol=0.0)
    with pytest.raises(ValueError, match="rtol"):
        brentq(lambda x: x, -1.0, 1.0, rtol=1e-17)
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: math.nan if x > 0.1 else x, -1.0, 1.0)
    with pytest.raises(RuntimeError, match="iterations"):
        brentq(lambda x: x**3 - 0.3, -1.0, 1.0, xtol=1e-300, maxiter=3)


def test_vectorised_bracketed_roots_match_scalar_roots():
    # the design's wheel-amplitude fallback: every element's root of an increasing
    # function, to the width of a couple of floats, on smooth, steep and square-root-
    # singular functions (the balance near a = b is the last), over many decades
    from scipy.optimize import brentq as scipy_brentq

    from toolkit.design.engine import bracketed_roots

    rng = np.random.default_rng(3)
    n = 400
    lo = 10 ** rng.uniform(-6, 2, n)
    hi = lo * (1 + 10 ** rng.uniform(-2, 6, n))
    kind = rng.integers(0, 3, n)
    frac = rng.uniform(0.001, 0.999, n)
    root = lo + frac * (hi - lo)

    def g(x, i):
        r, lo_i = root[i], lo[i]
        return np.select([kind[i] == 0, kind[i] == 1],
                         [x - r, np.arctan(1e4 * (x - r) / r)],
                         np.sqrt(np.maximum(x - lo_i, 0.0)) - np.sqrt(r - lo_i))

    got = bracketed_roots(g, lo, hi)
    for i in range(n):
        want = scipy_brentq(lambda x, i=i: float(g(np.array([x]), np.array([i]))[0]),
                            lo[i], hi[i], xtol=1e-300, rtol=4 * np.finfo(float).eps)
        assert got[i] == pytest.approx(want, rel=2e-15, abs=0)
