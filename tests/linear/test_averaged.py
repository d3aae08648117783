"""The averaged system of eq. 15 and the wheel's dither amplitude (toolkit.linear.averaged)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from tests.design.test_design_plants import two_mass_plant
from tests.lazy import ct
from toolkit.core.units import DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.averaged import averaged_system, wheel_amplitude_balance


def _damped_wheel(J=2.0, c=0.5, K=40.0, with_rate=False):
    """A wheel inertia J with viscous damping c; the dither enters as a torque K d.

    With ``with_rate``, the damping pulls towards the rate input: J v' = -c (v - r) + ...
    """
    inputs = ["friction", "dither"] + (["rate"] if with_rate else [])
    B = [[1.0 / J, K / J] + ([c / J] if with_rate else [])]
    return ct.ss([[-c / J]], B, [[1.0]], [[0.0] * len(inputs)], inputs=inputs,
                 outputs=["velocity"])


def test_wheel_amplitude_closed_form_without_bias():
    # J v' = -c v + T + K d, d = d0 sin(w t). Harmonic balance with N = 4 Tc/(pi a):
    # |j w J a + c a + 4 Tc/pi| = K d0, a quadratic in a:
    # (w^2 J^2 + c^2) a^2 + 2 c q a + q^2 - (K d0)^2 = 0, q = 4 Tc / pi.
    J, c, K, Tc, d0, f0 = 2.0, 0.5, 40.0, 3.0, 0.2, 5.0
    w = 2 * math.pi * f0
    q = 4 * Tc / math.pi
    aa, bb, cc = (w * J) ** 2 + c ** 2, 2 * c * q, q ** 2 - (K * d0) ** 2
    want = (-bb + math.sqrt(bb ** 2 - 4 * aa * cc)) / (2 * aa)
    av = averaged_system(_damped_wheel(J, c, K), Karnopp(Tc, 1.25 * Tc, 1e-6),
                         Dither(d0, f0))
    assert av.valid and av.in_linear_band
    # brentq to 1e-13 relative on a smooth scalar function: agreement to round-off
    assert av.wheel_amplitude == pytest.approx(want, rel=1e-10)
    assert av.k == pytest.approx(-2 * Tc / (math.pi * want), rel=1e-10)  # eq. 13
    assert av.k_o is None and av.slow_wheel_rate == 0.0
    # eq. 15: the friction closed as T = k v adds k to the damping
    assert np.linalg.eigvals(av.sys.A)[0] == pytest.approx((-c + av.k) / J, rel=1e-12)
    assert abs(av.wheel_phasor) == pytest.approx(want, rel=1e-10)


def test_wheel_amplitude_with_bias_solves_both_balances():
    J, c, K, Tc, d0, f0, r = 2.0, 0.5, 40.0, 3.0, 0.2, 5.0, 0.02
    av = averaged_system(_damped_wheel(J, c, K, with_rate=True), Karnopp(Tc, 1.25 * Tc, 1e-6),
                         Dither(d0, f0), rate=r)
    w = 2 * math.pi * f0

    def eqs(z):
        # unknowns: wheel amplitude a and slow rate v. Fundamental balance with the
        # bias-plus-sinusoid DF N_A = 4 Tc/(pi a) sqrt(1 - (v/a)^2), and the slow balance
        # with the linearised smooth image k = -2 Tc/(pi a): 0 = -c (v - r) + k v.
        a, v = z
        n_a = 4 * Tc / (math.pi * a) * math.sqrt(1 - (v / a) ** 2)
        return [abs(1j * w * J * a + c * a + n_a * a) - K * d0,
                -c * (v - r) - 2 * Tc / (math.pi * a) * v]

    a, v = fsolve(eqs, [0.1, 0.001], xtol=1e-14)
    assert av.wheel_amplitude == pytest.approx(a, rel=1e-8)
    assert av.slow_wheel_rate == pytest.approx(v, rel=1e-8)
    assert av.linear_band_ratio == pytest.approx(v / a, rel=1e-8)
    # k_o of eq. 14: k times the slow wheel rate per commanded rate
    assert av.k_o == pytest.approx(av.k * v / r, rel=1e-8)


def test_too_weak_dither_is_a_verdict_not_a_number():
    av = averaged_system(_damped_wheel(), Karnopp(3.0, 3.75, 1e-6), Dither(0.001, 5.0))
    assert not av.valid and av.sys is None
    assert "cannot carry the wheel" in av.reason
    assert av.wheel_amplitude == 0.0 and not av.in_linear_band


def test_balance_without_drive_has_no_root():
    assert wheel_amplitude_balance(1.0 + 0j, 1.0 + 0j, 0.0, 0.0, 1.0) == (0.0, [])


# a coarse step on purpose: the test checks the wheel amplitude, not the slow error
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_wheel_amplitude_matches_simulator_on_two_mass_plant():
    p = two_mass_plant()
    Tc = 3e7
    law = Karnopp(Tc, 1.25 * Tc, 0.67 * MDEG / 50)
    r = 0.3 * MDEG
    for d0 in (0.1 * DEG, 0.18 * DEG):
        d = Dither(d0, 30.0, ramp=5.0)
        av = averaged_system(p, law, d, rate=r)
        from toolkit.simulation.simulator import simulate
        res = simulate(p, law, 20.0, dt=1e-3, inputs={"rate": r, "dither": d})
        w = res.t >= 15.0
        v = res["velocity"][w]
        fund = 2 * abs(np.mean(v * np.exp(-2j * math.pi * 30.0 * res.t[w])))
        # single-harmonic balance: the friction's 3rd, 5th ... harmonics, filtered by
        # the wheel inertia (1/k), change the fundamental by a few per cent (measured
        # 1-3 %); 5 % allows for the 1 ms step (33 steps per dither period)
        assert av.wheel_amplitude == pytest.approx(fund, rel=0.05)


@pytest.mark.parametrize("kw, exc, match", [
    ({"dither": Dither(0.1, 5.0, "square")}, ValueError, "dither.waveform must be 'sine'"),
    ({"dither": object()}, TypeError, "dither must have attributes"),
    ({"friction": 3.0}, TypeError, "friction must be a friction law"),
    ({"rate": -1.0}, ValueError, "rate must be > 0"),
])
def test_bad_input(kw, exc, match):
    args = {"plant": _damped_wheel(), "friction": Karnopp(3.0, 3.75, 1e-6),
            "dither": Dither(0.2, 5.0)}
    args.update(kw)
    with pytest.raises(exc, match=match):
        averaged_system(**args)


def test_unstable_plant_is_rejected():
    p = ct.ss([[0.3]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]], inputs=["friction", "dither"],
              outputs=["velocity"])
    with pytest.raises(ValueError, match="plant: the linear loop .* not asymptotically stable"):
        averaged_system(p, Karnopp(3.0, 3.75, 1e-6), Dither(0.2, 5.0))


# a coarse step on purpose: the test checks the wheel amplitude, not the slow error
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_wheel_amplitude_matches_simulator_on_gbt_model():
    from toolkit.models.telescope import gbt
    m = gbt()
    r = 0.3 * MDEG
    f0 = 30.7
    for d0, tol in ((0.283 * DEG, 0.05), (0.5 * DEG, 0.03)):
        d = Dither(d0, f0, ramp=5.0)
        av = averaged_system(m, m.friction, d, rate=r)
        res = m.track(r, dither=d, dt=1.0 / (160.618 * f0))
        t = res.t
        sel = (t >= 35.0) & (t < 35.0 + np.floor(5.0 * f0) / f0)  # whole periods
        fund = 2 * abs(np.mean(res["velocity"][sel] * np.exp(-2j * math.pi * f0 * t[sel])))
        # measured +2.9 % and +1.0 %: the single-harmonic balance overestimates the
        # motion as the wheel approaches sticking; the tolerances leave 2 % of margin
        assert av.wheel_amplitude == pytest.approx(fund, rel=tol)
        assert av.in_linear_band
