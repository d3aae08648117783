"""The exact method with a Stribeck law: slips on the curve with the viscous term.

The reference here is written independently of the toolkit: an event-driven Radau
integration (scipy, relative tolerance 1e-12) of a mass on a spring whose far end is
pulled by a belt at a constant rate (toolkit.models.examples.pulled_mass with m = 0.5 kg,
k = 50 N/m, pull 0.01 m/s; Tc = 0.3 N, Ts = 1.1 N, vs = 0.02 m/s, sigma2 = 0.2 N s/m),
in its own coordinates (spring extension e, velocity v), with the stick phase in closed
form. The Coulomb-plus-stiction closed form of the same loop has the period 3.526643 s;
the curve shortens it to 3.478947 s (delta = 1) and lengthens it to 3.590415 s
(delta = 2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toolkit.analysis.exact import predict_exact
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.analysis.loops import loop_from_plant
from toolkit.errors import ParameterError
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.models.examples import pid_mass, pulled_mass

M, K, PULL = 0.5, 50.0, 0.01
TC, TS, VS, SIGMA2 = 0.3, 1.1, 0.02, 0.2


def _reference_cycle(delta, cycles=4):
    """Period and spring-force peak-to-peak of the settled stick-slip cycle, by an
    event-driven Radau integration of m v' = k e - F(v), e' = pull - v."""

    def F(v):  # sliding forwards (v > 0), continued smoothly past v = 0 for the solver
        return TC + (TS - TC) * math.exp(-((v / VS) ** delta)) + SIGMA2 * v

    def rhs(_t, y):
        e, v = y
        return [PULL - v, (K * e - F(v)) / M]

    def stop(_t, y):
        return y[1]

    def extreme(_t, y):  # e' = pull - v: the spring is longest or shortest at v = pull
        return y[1] - PULL

    stop.terminal, stop.direction = True, -1
    e = 0.0  # at rest, spring relaxed: stuck until k e = Ts
    periods, spans, ends = [], [], []
    for _ in range(cycles):
        t_stick = (TS / K - e) / PULL
        e = TS / K
        sol = solve_ivp(rhs, (0.0, 100.0), [e, 0.0], method="Radau", rtol=1e-12,
                        atol=1e-15, events=(stop, extreme))
        t_slip = float(sol.t_events[0][0])
        e = float(sol.y_events[0][0][0])
        assert abs(K * e) <= TS  # the slip ends in a stick, not a reversal
        periods.append(t_stick + t_slip)
        force = K * sol.y_events[1][:, 0]  # v rises through pull, then falls through it
        assert force.size == 2
        spans.append(float(force.max() - force.min()))
        ends.append(e)
    # the stick phase after the slip is the next period's: period = slip + next stick
    period = periods[-1] + (ends[-2] - ends[-1]) / PULL
    return period, spans[-1], periods


@pytest.mark.slow
@pytest.mark.parametrize("delta, expected", [(1.0, 3.478947), (2.0, 3.590415)])
def test_stribeck_cycle_agrees_with_an_event_driven_radau_reference(delta, expected):
    period, span, periods = _reference_cycle(delta)
    # the reference settles at once (a stick phase forgets the velocity): its periods
    # repeat to its own tolerance
    assert abs(periods[-1] - periods[-2]) <= 1e-9 * period
    assert period == pytest.approx(expected, abs=5e-7)  # the figures quoted above
    law = Stribeck(TC, TS, VS, delta=delta, sigma2=SIGMA2, vc=1e-9)
    lc = predict_limit_cycle(pulled_mass(m=M, k=K), law, inputs={"pull": PULL})
    assert lc.exists and lc.stable and lc.events_per_period == 1
    # both integrate at 1e-12: 1e-9 relative leaves a factor 1000 for the event times
    assert lc.period == pytest.approx(period, rel=1e-9)
    # the spring force's extremes are inside the slip (at v = pull), between samples
    # of the orbit: 40000 samples and the parabolic refinement leave about 1e-10
    assert lc.peak_to_peak["spring_force"] == pytest.approx(span, rel=1e-8)
    assert any("Stribeck curve" in n for n in lc.notes)
    # the closed form of the law without its curve is not what comes back
    coulomb = predict_limit_cycle(pulled_mass(m=M, k=K), Karnopp(TC, TS, 1e-9),
                                  inputs={"pull": PULL}, samples=None)
    assert coulomb.period == pytest.approx(3.526643, abs=5e-7)
    assert abs(lc.period - coulomb.period) > 1e-2 * coulomb.period


def test_stribeck_multipliers_match_finite_differences_on_a_pid_positioned_mass():
    """The return map's exact Jacobian on the curve (variational equation and saltation
    matrices) against central differences of the integrated map (PID mass, setpoint
    1 m, delta = 1 with viscous friction: a loop with three states)."""
    law = Stribeck(0.5, 0.8, 0.05, delta=1.0, sigma2=0.3, vc=1e-7)
    loop = loop_from_plant(pid_mass(), inputs={"setpoint": 1.0})
    ex = predict_exact(loop, Tc=law.Tc, Ts=law.Ts, law=law, samples=None)
    fd = predict_exact(loop, Tc=law.Tc, Ts=law.Ts, law=law, samples=None, jacobian="fd")
    assert ex.exists and fd.exists
    assert ex.period == pytest.approx(fd.period, rel=1e-12)
    # central differences of step 1e-6 of the state scale through a map integrated at
    # 1e-12: about 1e-6 of the largest multiplier
    rho = np.abs(ex.multipliers).max()
    assert np.allclose(np.sort(np.abs(ex.multipliers)), np.sort(np.abs(fd.multipliers)),
                       rtol=0, atol=1e-5 * max(rho, 1e-3))
    karnopp = predict_limit_cycle(pid_mass(), Karnopp(0.5, 0.8, 1e-7),
                                  inputs={"setpoint": 1.0}, samples=None)
    assert abs(ex.period - karnopp.period) > 1e-3 * karnopp.period


def test_stribeck_without_curve_or_viscous_term_is_the_papers_law_exactly():
    """Ts = Tc and sigma2 = 0: the curve is the constant Tc, and the result is the
    Karnopp law's, on the same path (no integration)."""
    law = Stribeck(0.5, 0.5, 0.05, vc=1e-7)
    a = predict_limit_cycle(pid_mass(), law, inputs={"setpoint": 1.0})
    b = predict_limit_cycle(pid_mass(), Karnopp(0.5, 0.5, 1e-7), inputs={"setpoint": 1.0})
    assert (a.motion, a.reason, a.notes) == (b.motion, b.reason, b.notes)


def test_lugre_is_refused_by_name_by_the_describing_function():
    law = LuGre(sigma0=1e5, sigma1=300.0, sigma2=0.4, Tc=TC, Ts=TS, vs=VS)
    with pytest.raises(ParameterError, match=r"method='df'.*LuGre") as exc:
        predict_limit_cycle(pulled_mass(m=M, k=K), law, inputs={"pull": PULL}, method="df")
    assert exc.value.parameter == "friction"


def test_stribeck_exponent_below_one_is_refused_by_the_exact_method():
    law = Stribeck(TC, TS, VS, delta=0.5, sigma2=SIGMA2, vc=1e-9)
    with pytest.raises(ParameterError, match=r"delta >= 1") as exc:
        predict_limit_cycle(pulled_mass(m=M, k=K), law, inputs={"pull": PULL})
    assert exc.value.parameter == "friction.delta"


def test_describing_function_method_says_it_used_the_stribeck_curve():
    law = Stribeck(TC, TS, VS, delta=2.0, sigma2=SIGMA2, vc=1e-9)
    df = predict_limit_cycle(pulled_mass(m=M, k=K), law, inputs={"pull": PULL}, method="df")
    assert len(df.notes) == 1 and "Stribeck curve" in df.notes[0]
    kdf = predict_limit_cycle(pulled_mass(m=M, k=K), Karnopp(TC, TS, 1e-9),
                              inputs={"pull": PULL}, method="df")
    assert "Coulomb level Tc used" in kdf.notes[0]


def _lugre_reference(law, k, pull, t_end=40.0):
    """Period of the settled LuGre stick-slip cycle of a unit mass on a spring k pulled at
    ``pull``: Radau (relative tolerance 1e-11) from rest, the period as the time between
    the last two upward crossings of v = pull."""
    s0, s1, s2 = law.sigma0, law.sigma1, law.sigma2

    def rhs(_t, y):
        e, v, z = y
        g = law.Tc + (law.Ts - law.Tc) * math.exp(-((v / law.vs) ** 2))
        zd = v - s0 * abs(v) * z / g
        return [pull - v, k * e - (s0 * z + s1 * zd + s2 * v), zd]

    def cross(_t, y):
        return y[1] - pull

    cross.direction = 1
    sol = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0, 0.0], method="Radau", rtol=1e-11,
                    atol=[1e-14, 1e-14, 1e-17], events=cross)
    t = sol.t_events[0]
    return float(t[-1] - t[-2]), float(t[-2] - t[-3])


@pytest.mark.slow
def test_lugre_cycle_agrees_with_an_independent_radau_reference():
    """The LuGre paper's stick-slip example (section IV: unit mass, k = 2 N/m, pulled at
    0.1 m/s, its published parameters), by shooting on the smooth flow, against a long
    Radau run written here (its last two periods agree to its own accuracy)."""
    from toolkit.friction.laws import lugre_canudas1995

    law = lugre_canudas1995()
    p1, p0 = _lugre_reference(law, 2.0, 0.1)
    assert abs(p1 - p0) <= 1e-8 * p1
    lc = predict_limit_cycle(pulled_mass(), law, inputs={"pull": 0.1}, samples=2000)
    assert lc.exists and lc.stable and lc.motion == "cycle"
    # integration at 1e-10 and 1e-11: 1e-6 is the requirement, measured 1e-9 or better
    assert lc.period == pytest.approx(p1, rel=1e-6)
    assert "LuGre" in lc.notes[0]
