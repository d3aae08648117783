"""The LuGre bristle cycle under a dither (toolkit.design.lugre_cycle): its limits, its
smooth image against a direct integration of the bristle equation, and the wheel
amplitude balance, on unit contacts and the family's 70-m LuGre contact (not the GBT
model)."""

import math

import numpy as np
import pytest

from tests.design.family import build
from toolkit.design.lugre_cycle import balance_wheel, cycle_tables, mean_relaxation, scaled_law
from toolkit.friction.laws import LuGre

#: a contact without a Stribeck dip (g = Ts) and without damping: phi depends on rho only
FLAT = LuGre(sigma0=1.0, sigma1=0.0, sigma2=0.0, Tc=1.0, Ts=1.0, vs=1e9)


def test_phi_goes_from_the_presliding_damper_to_the_coulomb_one():
    """A dither that does not slide the contact (rho << 1) leaves the whole bristle
    spring to the slow motion (phi = 1, the damper pi Ts / (2 V)); one that slides it far
    (rho >> 1) gives the Coulomb law's smooth image 2 Ts / (pi V), phi = 4 / pi^2. The
    tolerances: the table's linear interpolation (1 %) and, at rho = 1000, the bristle's
    reversal resolved by a few of the 1024 steps per period (2 %)."""
    rho = np.array([1e-3, 1e-2, 1e3])
    _, rate, phi = cycle_tables(FLAT, rho, omega=1.0)
    assert phi[0] == 1.0 and phi[1] == pytest.approx(1.0, abs=1e-3)
    assert phi[2] == pytest.approx(4.0 / math.pi ** 2, rel=0.02)
    assert np.allclose(rate, 2.0 * rho / math.pi, rtol=1e-4)  # <|v|> = 2 V / pi
    # monotone in between: the bristle filters more of the dither as it slides more
    _, _, phis = cycle_tables(FLAT, np.geomspace(1e-2, 1e3, 30), omega=1.0)
    assert np.all(np.diff(phis) < 1e-3)


def test_describing_function_limits():
    """Small rho: the presliding spring-damper sigma0 / (j w) + sigma1 + sigma2; large:
    a relay of the sliding level, 4 Tc / (pi V), with the damping's share vanishing."""
    law = LuGre(sigma0=2e6, sigma1=3e3, sigma2=5.0, Tc=80.0, Ts=100.0, vs=1e-3)
    w = 2.0 * math.pi * 20.0
    small = 1e-4 * w * law.Ts / law.sigma0
    N, _, _ = cycle_tables(law, np.array([small]), omega=np.array([w]))
    z = law.sigma0 / (1j * w) + law.sigma1 + law.sigma2
    assert N[0] == pytest.approx(z, rel=1e-3)
    big = 3e2 * w * law.Ts / law.sigma0  # 1000 Stribeck speeds
    N, _, _ = cycle_tables(law, np.array([big]), omega=np.array([w]))
    assert abs(N[0] - law.sigma2) == pytest.approx(4.0 * law.Tc / (math.pi * big), rel=0.03)


def _mean_friction(law, V, w, dv, periods=200, steps=2000):
    """Mean friction over a period of the bristle equation driven by V cos(w t) + dv,
    integrated directly (exponential steps) until periodic."""
    h = 2.0 * math.pi / (w * steps)
    tt = (np.arange(steps) + 0.5) * h
    v = V * np.cos(w * tt) + dv
    a = law.sigma0 * np.abs(v) / law.curve(v)
    E, F = np.exp(-a * h), -np.expm1(-a * h) / a
    z = 0.0
    for _ in range(periods):
        zs = np.empty(steps)
        for i in range(steps):
            zs[i] = z
            z = z * E[i] + v[i] * F[i]
    return law.sigma0 * zs.mean()


@pytest.mark.parametrize("rho", [0.35, 3.0])
def test_smooth_image_damper_against_the_bristle_equation(rho):
    """The smooth image's damper sigma0 phi / rate is the slope of the mean friction
    against a small slow wheel rate added to the dither, found by integrating the
    bristle equation itself (70-m LuGre contact, with its Stribeck curve, at 20 Hz; at
    rho = 0.35, its presliding quench, and at 3, a sliding dither). Tolerance 2 %: the
    table's interpolation and the direct integration's step."""
    _, law = build("70m-200Hz-lugre")
    w = 2.0 * math.pi * 20.0
    V = rho * w * law.Ts / law.sigma0
    _, rate, phi = cycle_tables(law, np.array([V]), omega=np.array([w]))
    dv = 1e-3 * V
    slope = (_mean_friction(law, V, w, dv) - _mean_friction(law, V, w, -dv)) / (2 * dv)
    assert law.sigma0 * phi[0] / rate[0] == pytest.approx(slope, rel=0.02)


def test_mean_relaxation_and_scaling():
    """<|v| / g> over a sine: 2 V / (pi Ts) well below the Stribeck speed, 2 V / (pi Tc)
    well above (to 1e-4: the mean over 256 midpoints of the period); a law scaled to
    another Ts keeps its Tc / Ts."""
    law = LuGre(sigma0=1.0, sigma1=0.0, sigma2=0.0, Tc=0.8, Ts=1.0, vs=1.0)
    r = mean_relaxation(law, np.array([1e-4, 1e3]))
    assert r[0] == pytest.approx(2e-4 / math.pi, rel=1e-4)
    assert r[1] == pytest.approx(2e3 / (math.pi * 0.8), rel=1e-3)
    s = scaled_law(law, 2.0)
    assert (s.Ts, s.Tc) == (2.0, pytest.approx(1.6)) and scaled_law(law, 1.0) is law


def test_balance_wheel_solves_the_amplitude_balance():
    """The balance's wheel amplitude V satisfies V = |g d0 / (1 + h N(V))| on the table."""
    _, law = build("70m-200Hz-lugre")
    w = 2.0 * math.pi * np.array([10.0, 20.0])
    grid = np.geomspace(1e-7, 1.0, 400)
    N = cycle_tables(law, grid[None, :], omega=w[:, None])[0]
    gain = np.array([[0.05 + 0.01j, 2e-9 - 1e-8j], [0.03 - 0.02j, 1e-9 - 5e-9j]])
    d0 = np.array([1e-4, 1e-3, 1e-2])
    V = balance_wheel(gain, N, grid=grid, d0=d0)
    for i in range(2):
        Ni = cycle_tables(law, V[i], omega=np.full(d0.size, w[i]))[0]
        lhs = np.abs(gain[i, 0] * d0 / (1.0 + gain[i, 1] * Ni))
        assert np.allclose(lhs, V[i], rtol=0.02)


@pytest.mark.slow
def test_a_sliding_dithers_wheel_amplitude_is_the_simulated_one():
    """On the 64-m axis with a 5 um LuGre contact (not the GBT model), at 25 Hz and
    0.0534 deg/s (the dither slides the contact, rho about 1.4), the wheel amplitude of
    the balance with the bristle cycle's describing function is the simulated wheel
    rate's fundamental (over 8-12 s of a run from rest) within 6 % (the start-up still
    moves it by a few %, the table's interpolation 1 %); the Karnopp balance, which the
    prediction used before, is more than 30 % off (measured 1.72 x)."""
    import warnings

    from tests.design.family import member
    from toolkit.core.units import DEG
    from toolkit.design.predictor import DitherPredictor
    from toolkit.design.presliding import presliding_terms
    from toolkit.design.settings import with_options
    from toolkit.friction.dither import Dither
    from toolkit.simulation import steps
    from toolkit.simulation.simulator import simulate

    key, f, amp = "64m-250Hz-lugre", 25.0, 0.0534 * DEG
    model, law = build(key)
    rate = member(key).rate
    p = DitherPredictor(model, rate=rate, settings=with_options(None, law=law)
                        ).at_frequencies([f])
    terms = presliding_terms(p.engine, p.settings, Ts=p.Ts)
    balance = float(terms.sliding_wheel([amp])[0, 0])
    karnopp = float(p.evaluate([amp], [f], exact_decay=True).wheel_amplitude[0, 0])
    inputs = {"rate": rate, "dither": Dither(amp, f, "sine")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dt = steps.step_for(model.plant, law, dt=None, inputs=inputs)
        r = simulate(model.plant, law, 12.0, dt=dt, inputs=inputs)
    t, v = np.asarray(r.t), np.asarray(r.velocity)
    w = t >= 8.0
    sim = abs(2.0 * np.mean((v[w] - v[w].mean()) * np.exp(-2j * math.pi * f * t[w])))
    assert balance == pytest.approx(sim, rel=0.06)
    assert abs(karnopp / sim - 1.0) > 0.3
