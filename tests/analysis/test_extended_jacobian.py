"""The exact orbit's multipliers from the return map's Jacobian in extended precision
(toolkit.analysis._extended): its exponential against mpmath, its multipliers against the
30-digit reference of tests/analysis/stickslip_mp.py on axes that are not the built-in
model, and the loops it leaves to the double-precision Jacobian."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest

from tests.analysis.stickslip_mp import multipliers
from tests.example_axes import AXIS_34M
from toolkit.analysis._extended import EXTENDED_AVAILABLE, EXTENDED_UPTO, expm_extended
from toolkit.analysis.hybrid import HybridLoop
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.analysis.loops import loop_from_plant
from toolkit.analysis.orbit import expm
from toolkit.core.units import MDEG
from toolkit.friction.karnopp import Karnopp
from toolkit.models.elevation import load_axis
from toolkit.models.examples import gbt_with_modes, pid_mass, two_mass
from toolkit.models.telescope import gbt

pytestmark = pytest.mark.skipif(not EXTENDED_AVAILABLE,
                                reason="numpy.longdouble is double on this platform")


def _mp_expm(M, t):
    with mpmath.workdps(30):
        E = mpmath.expm(mpmath.matrix(M.tolist()) * mpmath.mpf(t))
        return np.array([[np.longdouble(mpmath.nstr(E[i, j], 25)) for j in range(E.cols)]
                         for i in range(E.rows)])


# measured, largest error relative to the largest entry (double precision's in
# brackets): the built-in model's slip over 2.11 s, 8.8e-16 (1.8e-12), its stick over
# 7.04 s, 8.4e-18 (9.4e-14); the two-mass axis's slip over 0.7 s, 1.4e-18 (3.9e-14). The
# stiff chain's slip is as far as the exponential's own conditioning lets a 64-bit
# mantissa go (the product M t alone, rounded to 1e-19, moves it by about that much);
# the tolerances are 2 to 7 times these
@pytest.mark.parametrize("make, inputs, Tc, Ts, kind, t, tol, tol_double", [
    (lambda: gbt().plant, {"rate": 0.3 * MDEG}, 51785.6, 64732.0, "slip", 2.11, 2e-15,
     1e-12),
    (lambda: gbt().plant, {"rate": 0.3 * MDEG}, 51785.6, 64732.0, "stick", 7.04, 5e-17,
     5e-14),
    (two_mass, {"rate": 1e-4}, 1.0, 1.3, "slip", 0.7, 1e-17, 1e-14),
])
def test_extended_exponential_agrees_with_30_digits(make, inputs, Tc, Ts, kind, t, tol,
                                                    tol_double):
    hyb = HybridLoop(loop_from_plant(make(), inputs=inputs), Tc=Tc, Ts=Ts)
    M = hyb.slip[1].M if kind == "slip" else hyb.stick.M
    ref = _mp_expm(M, t)
    scale = float(np.abs(ref).max())
    assert float(np.abs(expm_extended(M, t) - ref).max()) <= tol * scale
    # the double-precision exponential is far from it: the comparison can tell
    assert float(np.abs(expm(M * t) - ref).max()) > tol_double * scale


# measured (toolkit / 30-digit - 1): the 34-m axis at 0.02 mdeg/s (compliant drives,
# one event per period, multiplier 0.941), given -1.0e-15 and modal -2.2e-16 (before
# -1.1e-14, 3.6e-15); the PID-positioned mass, given 0.0 and modal -1.3e-13 (4.9e-13,
# -1.1e-13). The requirement is 1e-9; the tolerance is 1e-12, a thousand roundings.
@pytest.mark.slow
@pytest.mark.parametrize("realisation", ["given", "modal"])
def test_multiplier_of_other_loops_agrees_with_30_digits(realisation, tmp_path):
    path = tmp_path / "axis.toml"
    path.write_text(AXIS_34M)
    m = load_axis(path)
    cases = [(m.plant, m.friction, {"rate": 0.02 * MDEG}),
             (pid_mass(), Karnopp(0.5, 0.8, 1e-6), {"setpoint": 1.0})]
    for plant, law, inputs in cases:
        lc = predict_limit_cycle(plant, law, inputs=inputs, realisation=realisation)
        assert lc.motion == "cycle"
        ref, period, res = multipliers(plant, law, inputs, lc.orbit)
        assert res[-1] < 1e-18 and period == pytest.approx(lc.period, rel=1e-9)
        assert abs(np.abs(lc.multipliers).max() / ref[0] - 1) <= 1e-12


def test_large_loops_keep_the_double_precision_jacobian():
    """Above EXTENDED_UPTO states the long-double products would cost more than the
    search (they run outside BLAS): the double-precision Jacobian serves, and the
    figures are those it gives."""
    m = gbt_with_modes(n_states=64)
    loop = loop_from_plant(m.plant, inputs={"rate": 0.3 * MDEG})
    assert loop.n > EXTENDED_UPTO
    hyb = HybridLoop(loop, Tc=m.friction.Tc, Ts=m.friction.Ts)
    end, x, segs = hyb.advance(np.zeros(loop.n))
    assert hyb.fixed_point_jacobian(segs, np.eye(loop.n)) is None
