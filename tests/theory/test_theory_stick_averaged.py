"""Symbolic checks of the stick torque (eq. 5-7) and the averaged system (eq. 15)."""

import pytest

from tests.lazy import LazyModule

# sympy and the derivations: imported when a test first uses them, not at collection
sp = LazyModule("sympy")
averaged = LazyModule("theory.averaged")
stick = LazyModule("theory.stick")


def test_stick_torque_solves_eq5_with_scalar_divisor():
    s = stick.stick_torque(3)
    p = stick.discrete_plant(3)
    # sympy's solution of v(i+1) = 0 is eq. 6 with the scalar divisor Cd Bdf
    assert sp.simplify(s["T"] - s["paper"]) == 0
    assert s["divisor"] == sum(p["Cd"][j] * p["Bdf"][j] for j in range(3))
    assert sp.simplify(s["Td"] + s["T"]) == 0  # eq. 7: applied torque opposes friction
    # substituting back makes the next rate vanish
    assert sp.simplify(stick.next_rate(3).subs(p["T"], s["T"])) == 0
    assert stick.general_dimension_check(4) == 0


def test_stick_torque_at_a_numeric_point():
    p = stick.discrete_plant(2)
    s = stick.stick_torque(2)
    vals = {p["Ad"][0, 0]: 1, p["Ad"][0, 1]: sp.Rational(1, 100), p["Ad"][1, 0]: 0,
            p["Ad"][1, 1]: sp.Rational(99, 100), p["Bdr"][0]: 0, p["Bdr"][1]: 2,
            p["Bdf"][0]: 0, p["Bdf"][1]: sp.Rational(1, 1000), p["Cd"][0]: 0,
            p["Cd"][1]: 1, p["x"][0]: 5, p["x"][1]: sp.Rational(1, 10), p["r"]: 3}
    # v(i+1) = 0.99 * 0.1 + 2 * 3 + 0.001 T = 0  ->  T = -6099
    assert s["T"].subs(vals) == -6099


def test_eq15_and_the_feedback_form():
    assert averaged.eq15_holds(3)
    A_fb, B = averaged.feedback_form(2)
    p = averaged.continuous_plant(2)
    assert A_fb == p["A"] + p["g"] * p["B_f"] * p["C"] and B == p["B_r"]
    assert averaged.steady_states_agree(2) == 0


@pytest.mark.parametrize("bad", [0, -1, 2.5])
def test_dimension_is_checked(bad):
    with pytest.raises(ValueError, match="n must be a positive integer"):
        stick.discrete_plant(bad)
    with pytest.raises(ValueError, match="n must be a positive integer"):
        averaged.continuous_plant(bad)
