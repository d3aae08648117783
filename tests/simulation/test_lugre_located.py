"""The second-order LuGre step with its velocity reversals located
(:mod:`toolkit.simulation.kernel_lugre`): its order against an independent stiff
solution, its closed-form parts against independent values, its bounds.

The plants are the LuGre paper's (Canudas de Wit et al., IEEE TAC 40(3), 1995, section
IV; :func:`toolkit.friction.laws.lugre_canudas1995`): a unit mass on a 2 N/m spring
pulled at 0.1 m/s, and a PID-positioned unit mass hunting around its set-point (its
velocity reverses twice per cycle), and a mass driven through a compliant belt (its
own law, invented here). None is the GBT model.
"""

import mpmath
import numpy as np
import pytest

from tests.lazy import ct, deferred
from toolkit.friction.laws import LuGre, lugre_canudas1995
from toolkit.models.examples import pid_mass, pulled_mass
from toolkit.simulation.simulate_laws import radau_reference, simulate_law

# compiled loops (numba): imported when a test first calls them
lugre_pass = deferred("toolkit.simulation.kernel_lugre", "lugre_pass")
phi_functions = deferred("toolkit.simulation.kernel_lugre", "phi_functions")

LAW = lugre_canudas1995()
DTS = [8e-4, 4e-4, 2e-4, 1e-4]


def order(dts, errs):
    return np.polyfit(np.log(dts), np.log(errs), 1)[0]


def first_up_crossing(t, v, level):
    i = int(np.argmax((v[:-1] < level) & (v[1:] >= level)))
    return t[i] + (level - v[i]) * (t[i + 1] - t[i]) / (v[i + 1] - v[i])


def belt_plant():
    """A 2 kg carriage driven through a belt (k = 400 N/m, c = 4 N s/m) by a motor
    whose speed follows a 0.05 m/s command (10 1/s bandwidth); friction on the
    carriage. States: motor speed w, belt stretch e, carriage velocity v."""
    A = [[-10.0, 0.0, 0.0], [1.0, 0.0, -1.0], [2.0, 200.0, -2.0]]
    B = [[0.0, 10.0], [0.0, 0.0], [0.5, 0.0]]
    C = [[0.0, 0.0, 1.0], [0.0, 400.0, 0.0]]
    return ct.ss(A, B, C, 0, inputs=["friction", "command"], outputs=["velocity", "belt_force"],
                 states=["w", "e", "v"])


BELT_LAW = LuGre(sigma0=2e4, sigma1=60.0, sigma2=0.5, Tc=2.0, Ts=3.0, vs=0.01, delta=1.0,
                 vc=1e-6)


@pytest.mark.slow
def test_spring_pulled_mass_is_second_order_against_radau():
    """The spring-pulled mass over 12 s (pre-sliding, then the first slip at 7.87 s),
    without sub-steps at dt = 0.8 .. 0.1 ms, against Radau at rtol 1e-10: the mean
    spring-force error and the error in the time of the first slip fall as dt^2
    (measured 2.02 and 2.02; the step-boundary loop of ``events=False``, checked in
    tests/simulation/test_laws_simulate.py, 1.48 and 1.66). The order is asserted above
    1.9, and the errors at 0.1 ms below 1.5 x those measured (3.8e-7 N, 2.8e-6 s)."""
    plant, T = pulled_mass(), 12.0
    sol, C, labels = radau_reference(plant, LAW, T, inputs={"pull": 0.1}, rtol=1e-10,
                                     atol=1e-13)
    tt = np.arange(7.0, 9.0, 1e-6)
    slip_ref = first_up_crossing(tt, (C @ sol.sol(tt)[:-1])[labels.index("velocity")], 0.2)
    force_err, slip_err = [], []
    for dt in DTS:
        r = simulate_law(plant, LAW, T, dt=dt, inputs={"pull": 0.1}, substeps=1)
        ref = (C @ sol.sol(r.t)[:-1])[labels.index("spring_force")]
        force_err.append(np.mean(np.abs(r.outputs["spring_force"] - ref)))
        slip_err.append(abs(first_up_crossing(r.t, r.velocity, 0.2) - slip_ref))
    for errs in (force_err, slip_err):
        assert 1.9 < order(DTS, errs) < 2.3, errs  # second order, not a reference floor
    assert force_err[-1] < 1.5 * 3.8e-7 and slip_err[-1] < 1.5 * 2.8e-6


@pytest.mark.slow
@pytest.mark.parametrize("case", ["hunting", "belt"])
def test_reversing_motions_are_second_order_against_radau(case):
    """Motions whose velocity reverses (the PID hunting, 30 s: 12 reversals; the
    belt-driven carriage launched backwards at 0.05 m/s, reversing and then dragged
    forward, 6 s: three) at dt = 0.8 .. 0.1 ms against Radau at rtol 1e-11: the mean
    output error falls as dt^2 (measured 1.99 and 2.00; the step-boundary loop,
    ``events=False``, 1.20 and 0.88)."""
    if case == "hunting":
        plant, law, T, inputs, out = pid_mass(m=1.0, kp=3.0, kd=6.0, ki=4.0), LAW, 30.0, \
            {"setpoint": 1.0}, "position"
        x0 = None
    else:
        plant, law, T, inputs, out = belt_plant(), BELT_LAW, 6.0, {"command": 0.05}, \
            "belt_force"
        x0 = [0.0, 0.0, -0.05]
    sol, C, labels = radau_reference(plant, law, T, inputs=inputs, rtol=1e-11, atol=1e-14,
                                     x0=x0)
    errs, reversals = [], 0
    for dt in DTS:
        r = simulate_law(plant, law, T, dt=dt, inputs=inputs, substeps=1, x0=x0)
        ref = (C @ sol.sol(r.t)[:-1])[labels.index(out)]
        errs.append(np.mean(np.abs(r.outputs[out] - ref)))
        reversals = int(np.sum(r.velocity[:-1] * r.velocity[1:] < 0.0))
    assert reversals >= 1  # the case has the kink the step locates
    assert 1.9 < order(DTS, errs) < 2.3, errs


def test_phi_functions_match_high_precision_values():
    """P1 .. P3 (the step's integrals) within 4e-16 relative of 40-digit values on both
    sides of the series' switch at y = 0.5, P4 (a derivative only) within 2e-15 (the
    references in closed form at 80 digits: at y = 1e-9 it cancels 36 of them)."""
    mpmath.mp.dps = 80
    for y in (1e-9, 1e-3, 0.1, 0.4999999, 0.5, 0.7, 3.0, 50.0, 800.0):
        Y = mpmath.mpf(y)
        e = mpmath.exp(-Y)
        ref = [e, (1 - e) / Y]
        for k in (1, 2, 6):
            ref.append((mpmath.mpf(1) / k - ref[-1]) / Y)
        got = phi_functions(y)
        for j, (a, b) in enumerate(zip(got, ref, strict=True)):
            if float(b) == 0.0:  # below the doubles (e^-800)
                assert a == 0.0
                continue
            rel = abs((mpmath.mpf(a) - b) / b)
            assert rel < (4e-16 if j < 4 else 2e-15), (y, j, float(rel))


def test_pass_derivative_matches_finite_differences():
    """The closed-form derivative of a pass's end velocity in the velocity at which ``a``
    is read (the Newton step's slope) against a central difference, on both sides of
    the Stribeck speed (relative step 1e-7: agreement to 1e-6)."""
    args = (1e-5, 0.05, 0.2, 1e-3, 1e-3, LAW.sigma0, LAW.sigma1, LAW.sigma2, LAW.Tc,
            LAW.Ts, LAW.vs, LAW.delta)
    z, v, rest = args[0], args[1], args[2:]
    for x in (0.0012, 0.003, 0.06, 0.2):
        rho = lugre_pass(z, v, x, *rest)[3]
        h = 1e-7 * x
        fd = (lugre_pass(z, v, x + h, *rest)[1] - lugre_pass(z, v, x - h, *rest)[1]) / (2 * h)
        assert rho == pytest.approx(fd, rel=1e-6)
    # a step whose velocity changes sign is split: no closed-form slope
    assert np.isnan(lugre_pass(z, v, -0.01, *rest)[3])


def test_located_step_keeps_the_bristle_bound_and_differs_from_boundary_loop():
    """On the belt-driven carriage at 1 ms: |z| <= Ts / sigma0 at every step, the run
    finite, and the second-order loop is not the first-order one (events=False)."""
    a = simulate_law(belt_plant(), BELT_LAW, 4.0, dt=1e-3, inputs={"command": 0.05})
    b = simulate_law(belt_plant(), BELT_LAW, 4.0, dt=1e-3, inputs={"command": 0.05},
                     events=False)
    assert np.all(np.isfinite(a.velocity))
    assert np.abs(a.bristle).max() <= BELT_LAW.breakaway_deflection * (1 + 1e-12)
    assert not np.array_equal(a.velocity, b.velocity)
