"""The reversal bound of an inertial wheel (theory.breakaway): symbolic proofs."""

import pytest

from tests.lazy import LazyModule

# sympy and the derivations: imported when a test first uses them, not at collection
sp = LazyModule("sympy")
bk = LazyModule("theory.breakaway")
sym = LazyModule("theory.symbols")


@pytest.mark.parametrize("name", ["ode", "half_period", "torque", "bound", "bound_closed_form",
                                  "relay", "fundamental", "symmetry"])
def test_identity_simplifies_to_zero(name):
    assert sp.simplify(bk.proofs()[name]) == 0


def test_reversal_phase_is_forward_and_in_first_quadrant():
    # at the reversal the applied torque pushes the wheel the way it is about to move
    phase = bk.reversal_phase()
    for at, tc in [(2, 1), (5, 1), (1.6, 1)]:
        val = float(phase.subs({bk.A_T: at, sym.Tc: tc}))
        assert 0.0 < val < float(sp.pi / 2)


def test_forward_half_period_has_positive_rate():
    # the orbit moves forward between the reversals at 0 and pi (Notes of the module);
    # sampled at a bound-exceeding amplitude, the rate is positive strictly inside
    v = bk.wheel_rate().subs(bk.phi, bk.reversal_phase())
    vals = {bk.A_T: 2.1, sym.Tc: 1, bk.J: 1, bk.omega: 1}
    f = sp.lambdify(bk.theta, v.subs(vals))
    assert all(f(k * 3.14159265 / 200) > 0 for k in range(1, 200))


def test_bound_exceeds_the_papers_words_and_reduces_to_them_without_coulomb():
    # "exceeds the friction torque" (section III) is A_T > Ts only when Tc -> 0
    bound = bk.reversal_torque()
    assert sp.simplify(bound.subs(sym.Tc, 0) - sym.Ts) == 0
    assert sp.simplify(bound ** 2 - sym.Ts ** 2 - (sp.pi * sym.Tc / 2) ** 2) == 0


def test_reversal_fundamental_is_real_for_every_positive_friction():
    # Ts >= Tc > 0: the radicand Ts^2 + Tc^2 (pi^2/4 - 16/pi^2) is positive
    radicand = sp.expand(bk.reversal_fundamental() ** 2)
    Tc, Ts = sym.Tc, sym.Ts
    assert sp.simplify(radicand - Ts ** 2 - Tc ** 2 * (sp.pi ** 2 / 4 - 16 / sp.pi ** 2)) == 0
    assert sp.pi ** 2 / 4 - 16 / sp.pi ** 2 > 0


def test_registry_names_and_arguments():
    names = {name: args for name, args, _e, _d in bk.registry()}
    assert names == {"reversal_torque": (sym.Tc, sym.Ts), "reversal_fundamental": (sym.Tc, sym.Ts)}


@pytest.mark.parametrize(("factor", "ratio"), [(1.0, 1.208), (1.5, 1.055)])
def test_describing_function_overestimates_the_exact_orbits_fundamental(factor, ratio):
    # the figures quoted in the module's Assumptions: a_DF / a_exact for Ts = 1.25 Tc,
    # the exact fundamental by quadrature of the half-period solution (half-wave
    # symmetry: c1 = (2/pi) int_0^pi v e^{-j theta}); 2e5 points make the trapezoid
    # error ~1e-10, so the 5e-4 tolerance is the rounding of the quoted figure
    import math

    import numpy as np

    vals = {sym.Tc: 1.0, sym.Ts: 1.25, bk.J: 2.0, bk.omega: 2 * math.pi}
    A = factor * float(bk.reversal_torque().subs(vals))
    vals[bk.A_T] = A
    v = sp.lambdify(bk.theta, bk.wheel_rate().subs(bk.phi, bk.reversal_phase()).subs(vals))
    th = np.linspace(0.0, math.pi, 200_001)
    a_exact = abs(2 / math.pi * np.trapezoid(v(th) * np.exp(-1j * th), th))
    a_df = float(bk.inertial_fundamental().subs(vals)) / (vals[bk.omega] * vals[bk.J])
    assert a_df / a_exact == pytest.approx(ratio, abs=5e-4)
