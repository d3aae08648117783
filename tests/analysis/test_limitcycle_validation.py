"""Limit-cycle predictions against the reference simulator and describing-function theory.

Simulator tolerances: the simulator's events are quantised to its step (dt = 1 ms) and its
law sticks in the band |v| <= vc; on these plants both effects change periods and
peak-to-peak values by at most ~2e-3 (measured as dt halves, README.md, limit-cycle section).
The tests allow 1 %, five times that, and inside the 2 % the design requires.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from toolkit.analysis.limitcycle import compare_with_simulation, critical_rate, predict_limit_cycle
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate

sys.path.insert(0, str(Path(__file__).parents[1]))
from tests.analysis.test_limitcycle import RELAY_X0, pid_mass, relay_plant, two_mass  # noqa: E402

DT = 1e-3
TOL = 0.01  # see the module docstring


def simulated_cycle(lc, plant, law, inputs, duration, names, x0=None):
    """Period, peak-to-peak values and stuck fraction of the last whole orbit of a run."""
    sim = compare_with_simulation(plant, law, prediction=lc, inputs=inputs, x0=x0,
                                  duration=duration, dt=DT, outputs=names)
    return sim.period, sim.peak_to_peak, sim.stuck_fraction


#: name -> (the plant's builder, law, inputs, x0, duration, outputs); a plant is built
#: when its test runs, not when the suite is collected
CASES = {
    "relay": (relay_plant, Karnopp(0.7, 0.7, 1e-7), {}, RELAY_X0, 60.0, ["velocity"]),
    "pid": (pid_mass, Karnopp(0.5, 0.8, 1e-7), {"setpoint": 1.0}, None, 400.0,
            ["velocity", "position", "control"]),
    "two_mass": (two_mass, Karnopp(1.0, 1.3, 1e-7), {"rate": 1e-4}, None, 200.0,
                 ["velocity", "error"]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_exact_against_simulator(name):
    make, law, inputs, x0, duration, names = CASES[name]
    plant = make()
    lc = predict_limit_cycle(plant, law, inputs=inputs, x0=x0)
    assert lc.exists and lc.stable
    T, ptp, stuck = simulated_cycle(lc, plant, law, inputs, duration, names, x0)
    assert T == pytest.approx(lc.period, rel=TOL)
    for n in names:
        assert ptp[n] == pytest.approx(lc.peak_to_peak[n], rel=TOL), n
    assert stuck == pytest.approx(lc.stuck_fraction, abs=TOL)


def test_relay_df_within_harmonic_bound():
    """DF error on relay feedback against the exact cycle, bounded by DF theory.

    The DF keeps the fundamental only. The friction is a square wave, whose k-th
    harmonic 4 Tc/(k pi) reaches the velocity through H(jk w); the ratio
    eps = sum_{k odd >= 3} |H(jkw)| / (k |H(jw)|) bounds the relative size of what is
    neglected. The peak of the exact velocity differs from the DF amplitude by the
    harmonics (<= eps) plus the error of the fundamental itself (of the same order): we
    assert 2 eps on the peak-to-peak and eps on the period (the frequency error of the
    DF is second order in the harmonics).
    """
    plant, law = relay_plant(), Karnopp(0.7, 0.7, 1e-7)
    ex = predict_limit_cycle(plant, law, x0=RELAY_X0)
    df = predict_limit_cycle(plant, law, method="df")
    assert df.exists and df.stable and len(df.intersections) == 2
    assert [d["stable"] for d in df.intersections].count(True) == 1
    A, b, c = plant.A, plant.B[:, 0], plant.C[0]

    def H(w):
        return c @ np.linalg.solve(1j * w * np.eye(3) - A, b)

    w = df.omega
    eps = sum(abs(H(k * w)) / (k * abs(H(w))) for k in range(3, 400, 2))
    assert 0 < eps < 0.02
    err_ptp = abs(df.peak_to_peak["velocity"] / ex.peak_to_peak["velocity"] - 1)
    err_T = abs(df.period / ex.period - 1)
    assert err_ptp <= 2 * eps
    assert err_T <= eps
    # the unstable DF intersection is the inner cycle the half-period condition also
    # admits (tested in test_limitcycle): it repels, the Loeb criterion says so
    inner = [d for d in df.intersections if not d["stable"]][0]
    assert inner["amplitude"] < df.amplitude


def test_df_cannot_see_stiction_hunting():
    # Coulomb friction alone gives a PID-positioned mass no cycle (its Nyquist curve
    # meets the negative real axis only at w -> 0); the hunting is caused by Ts > Tc,
    # which a DF of a static law cannot represent. The verdict says so.
    plant, law, inputs = pid_mass(), Karnopp(0.5, 0.8, 1e-7), {"setpoint": 1.0}
    df = predict_limit_cycle(plant, law, inputs=inputs, method="df")
    assert not df.exists and "stiction" in df.reason
    assert predict_limit_cycle(plant, law, inputs=inputs).exists


def test_df_plot_draws_nyquist_and_locus():
    import matplotlib

    matplotlib.use("Agg")
    df = predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-7), rate=1e-4,
                             method="df")
    assert df.exists
    from tests.plot_checks import assert_result_figure

    assert_result_figure(df.plot(), "Describing function of two-mass rate loop")


def test_critical_rate_two_mass_against_simulator():
    plant, law = two_mass(), Karnopp(1.0, 1.3, 1e-7)
    cr = critical_rate(plant, law, bracket=(1e-4, 2e-3), rtol=0.01)
    assert cr.lower < cr.rate < cr.upper and cr.sliding_stable
    # the simulator from rest: stick-slip persists 5 % below, smooth sliding 5 % above
    # (the boundary is a grazing of the slip phase; 5 % is well outside dt effects)
    below = simulate(plant, law, 200.0, dt=DT, inputs={"rate": 0.95 * cr.rate})
    above = simulate(plant, law, 200.0, dt=DT, inputs={"rate": 1.05 * cr.rate})
    assert below.stuck_fraction(150, 200) > 0.2
    assert above.stuck_fraction(150, 200) == 0.0


def test_df_bias_balances_the_mean_velocity():
    """A loop whose mean velocity depends on the friction (no integral action): the DF
    bias B must satisfy the DC balance B = H(0) (u - mean F(B + a sin)), with the mean
    friction computed here by quadrature of the raw sgn law (independent of the DF)."""
    import control as ct

    base = relay_plant()
    b = base.B[:, 0]
    P = ct.ss(base.A, np.column_stack([b, b]), base.C, [[0.0, 0.0]],
              inputs=["friction", "rate"], outputs=["velocity"])
    Tc, u = 0.7, 0.2  # a constant drive of 0.2 torque units
    df = predict_limit_cycle(P, Karnopp(Tc, Tc, 1e-7), rate=u, method="df")
    H0 = float((base.C @ np.linalg.solve(-base.A, b))[0])
    assert df.intersections
    theta = (np.arange(200000) + 0.5) * (2 * np.pi / 200000)  # midpoint rule
    for d in df.intersections:
        B, a = d["bias"], d["amplitude"]
        mean_F = Tc * np.mean(np.sign(B + a * np.sin(theta)))
        # quadrature of a step function: error ~ 1/200000 of Tc
        assert B == pytest.approx(H0 * (u - mean_F), rel=1e-4)
        assert 0 < B < a
