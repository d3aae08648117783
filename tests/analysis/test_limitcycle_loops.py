"""Limit cycles of any loop: relative degree above one, either sign of C_v B_f, Pade delay
models, and independence of the state-space realisation.

The relay cycle of 8/(s+1)^3 is derived here from the half-period (Tsypkin / Hamel)
condition, independently of the toolkit's return-map code: a symmetric cycle of half
period tau starting at v = 0 with the relay at T = -Tc satisfies x(tau) = -x0, so
``x0 = Tc (I + e^{A tau})^{-1} G(tau) b`` with ``G(tau) = int_0^tau e^{A s} ds``, and the
switching condition ``c x0 = 0`` fixes tau. Its stability: the half-period map
``H(x0) = -x(tau(x0))`` has the Jacobian ``dH = -(I - f c / (c f)) e^{A tau}``
(``f = A x(tau) - Tc b``, the flow at the switching; the bracket removes the variation
of the switching time), and the multipliers of the full period are the eigenvalues of
``dH^2`` on the section ``c x = 0``.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest
import scipy.linalg as la

from tests.analysis.test_limitcycle import exact_relay_cycles
from tests.lazy import ct, deferred
from toolkit.analysis.limitcycle import Motion, predict_limit_cycle
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import pid_mass, relay_plant, two_mass

# subclasses of python-control's nonlinearity: imported on a test's first call
CoulombFriction = deferred("toolkit.friction", "CoulombFriction")


def _named(S, inputs=("friction",), outputs=("velocity",)):
    return ct.ss(S.A, S.B, S.C, S.D, inputs=list(inputs), outputs=list(outputs))


def cubic():
    """8/(s+1)^3 from friction to velocity (controllable canonical form)."""
    return _named(ct.tf2ss(ct.tf([8.0], [1.0, 3.0, 3.0, 1.0])))


def delay_loop(order):
    """Pade[order/order] of a 1 s delay times 1/(s+1): relay feedback with dead time."""
    num, den = ct.pade(1.0, order)
    return _named(ct.tf2ss(ct.tf(num, den) * ct.tf([1.0], [1.0, 1.0])))


def transformed(S, T, inputs=("friction",), outputs=("velocity",)):
    """The realisation x = T z: A' = T^-1 A T, B' = T^-1 B, C' = C T."""
    Ti = np.linalg.inv(T)
    return ct.ss(Ti @ S.A @ T, Ti @ S.B, S.C @ T, S.D, inputs=list(inputs),
                 outputs=list(outputs))


def observable(S):
    """Observable canonical form of a SISO system: the dual of the controllable one."""
    Sc = ct.tf2ss(ct.ss2tf(S))
    return _named(ct.ss(Sc.A.T, Sc.C.T, Sc.B.T, Sc.D))


def modal_T(A):
    """Real modal coordinates: eigenvectors, complex pairs as (Re, Im) columns."""
    lam, V = np.linalg.eig(A)
    cols, seen = [], set()
    for k in np.argsort(-lam.real, kind="stable"):
        if k in seen:
            continue
        seen.add(k)
        if abs(lam[k].imag) > 1e-12 * abs(lam[k]):
            j = int(np.argmin(np.abs(lam - lam[k].conj()) + (np.arange(lam.size) == k)))
            seen.add(j)
            cols += [V[:, k].real, V[:, k].imag]
        else:
            cols.append(V[:, k].real)
    return np.column_stack(cols)


def balanced_T(S):
    """Balanced realisation of a stable system (equal, diagonal Gramians)."""
    Wc = la.solve_continuous_lyapunov(S.A, -S.B @ S.B.T)
    Wo = la.solve_continuous_lyapunov(S.A.T, -S.C.T @ S.C)
    R = la.cholesky(Wc, lower=True)
    U, s, _ = np.linalg.svd(R.T @ Wo @ R)
    return R @ U @ np.diag(s ** -0.25)


def numbers(lc):
    """Every number of a result that the realisation must not change."""
    out = {"period": lc.period, "amplitude": lc.amplitude, "stuck": lc.stuck_fraction,
           "rho": float(np.abs(lc.multipliers).max(initial=0.0))}
    out.update({f"ptp[{k}]": v for k, v in lc.peak_to_peak.items()})
    return out


def assert_same(a, b, label, rel=1e-8):
    """Same verdict and numbers; ``abs`` only for exact zeros (a relay's stuck fraction)."""
    assert a.motion == b.motion and a.exists == b.exists, label
    assert a.events_per_period == b.events_per_period, label
    na, nb = numbers(a), numbers(b)
    assert na.keys() == nb.keys(), label
    for k in na:
        # multipliers are judged against 1, so their error is absolute (a multiplier of
        # 1e-6 carries the Jacobian's ~1e-13 absolute rounding, 1e-7 of itself)
        tol = dict(rel=0.0, abs=rel) if k == "rho" else dict(rel=rel, abs=1e-300)
        assert nb[k] == pytest.approx(na[k], **tol), (label, k)


# ------------------------------------------------------------- relay of 8/(s+1)^3
def test_relay_of_cubic_lag_matches_the_half_period_condition_and_its_stability():
    P, Tc = cubic(), 0.5
    lc = predict_limit_cycle(P, CoulombFriction(Tc))
    assert lc.exists and lc.motion == Motion.CYCLE and lc.events_per_period == 2
    assert lc.stuck_fraction == 0.0
    assert any("relative degree 3" in n for n in lc.notes)
    cycles = exact_relay_cycles(P, Tc)
    assert len(cycles) == 1  # the Nyquist curve crosses the negative real axis once
    tau, x0 = cycles[0]
    # event times located by Brent's method on the exact solution (~1e-13); 1e-9 leaves
    # room for the shooting tolerance
    assert lc.period == pytest.approx(2 * tau, rel=1e-9)
    # stability from the derived half-period map
    A, b, c = P.A, P.B[:, 0], P.C[0]
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, -Tc * b
    E = la.expm(M * tau)
    x_end = E[:n, :n] @ x0 + E[:n, n]
    f = A @ x_end - Tc * b
    dH = -(np.eye(n) - np.outer(f, c) / (c @ f)) @ E[:n, :n]
    mu = np.sort(np.abs(np.linalg.eigvals(dH @ dH)))[::-1][: n - 1]
    assert np.sort(np.abs(lc.multipliers))[::-1] == pytest.approx(mu, rel=1e-6, abs=1e-9)
    assert mu[0] < 1
    # the velocity amplitude, by dense sampling of the derived half cycle
    ts = np.linspace(0.0, tau, 20001)
    Es = la.expm(M * (ts[1] - ts[0]))
    xa, vmax = np.append(x0, 1.0), 0.0
    for _ in ts:
        vmax = max(vmax, c @ xa[:n])
        xa = Es @ xa
    assert lc.amplitude == pytest.approx(vmax, rel=1e-6)
    # harmonic balance is well defined here too: crossover sqrt(3) rad/s where |H| = 1,
    # so a = 4 Tc |H| / pi (the relay's describing function)
    df = predict_limit_cycle(P, CoulombFriction(Tc), method="df")
    assert df.exists and df.omega == pytest.approx(math.sqrt(3.0), rel=1e-9)
    assert df.frequency == pytest.approx(math.sqrt(3.0) / (2 * math.pi), rel=1e-9)
    assert df.amplitude == pytest.approx(4 * Tc / math.pi, rel=1e-9)


def test_relay_of_cubic_lag_with_stiction_is_outside_the_exact_method():
    lc = predict_limit_cycle(cubic(), Karnopp(1.0, 1.3, 1e-6))
    assert not lc.exists and lc.motion == Motion.UNDECIDED
    assert "outside the exact method" in lc.reason and "method='df'" in lc.reason
    df = predict_limit_cycle(cubic(), Karnopp(1.0, 1.3, 1e-6), method="df")
    assert df.exists and "stiction" in df.reason
    with pytest.raises(ValueError, match="band must be 0"):
        predict_limit_cycle(cubic(), Karnopp(1.0, 1.0, 1e-3), band="law")


# -------------------------------------------------------------- Pade delay loops
@pytest.mark.parametrize("order", range(1, 11))
def test_pade_delay_relay_loop_in_two_realisations(order):
    P = delay_loop(order)
    law = CoulombFriction(1.0)
    # odd orders start with C_v B_f = -1 (the Pade step response first jumps the wrong
    # way), even ones with +1: both are relay loops the exact method covers
    assert float(P.C[0] @ P.B[:, 0]) == pytest.approx((-1.0) ** order)
    a = predict_limit_cycle(P, law)
    assert a.exists and a.motion == Motion.CYCLE and a.events_per_period == 2
    if order % 2:
        # C_v B_f < 0: a switching relay, nothing sticks; the cycle is the derived one
        assert a.stuck_fraction == 0.0
        (tau, _), = [cy for cy in exact_relay_cycles(P, 1.0) if abs(2 * cy[0] - a.period)
                     < 1e-6 * a.period]
        assert a.period == pytest.approx(2 * tau, rel=1e-9)
    else:
        # C_v B_f > 0: at a zero crossing the applied torque is within Tc for a while, so
        # the velocity is held at zero (the relay's sliding mode, friction's stick)
        assert 0.0 < a.stuck_fraction < 0.2
    b = predict_limit_cycle(observable(P), law)
    assert_same(a, b, order)
    if order == 10:
        # the true dead-time loop: half period 1 + ln(2 - 1/e) (Astrom and Hagglund);
        # Pade[10/10] is within 0.2 % of it (measured 1.25e-3)
        assert a.period == pytest.approx(2 * (1 + math.log(2 - math.exp(-1.0))), rel=2e-3)


# ----------------------------------------------------------- realisation sweep
SIMILARITIES = ("controllable", "observable", "modal", "balanced", "diagonal 1e6")


def _siso_forms(P):
    forms = {"controllable": _named(ct.tf2ss(ct.ss2tf(P))), "observable": observable(P)}
    forms["modal"] = transformed(P, modal_T(P.A))
    forms["balanced"] = transformed(P, balanced_T(P))
    forms["diagonal 1e6"] = transformed(P, np.diag(10.0 ** np.linspace(0.0, 6.0, P.nstates)))
    return forms


#: the cases' plants and laws as builders: each test builds them when it runs, not when
#: the suite is collected
@pytest.mark.parametrize("name, plant, law", [
    ("relay 3rd order", partial(relay_plant), partial(Karnopp, 0.7, 0.7, 1e-6)),
    ("Pade[6/6] lag", partial(delay_loop, 6), partial(CoulombFriction, 1.0)),
    ("Pade[7/7] lag", partial(delay_loop, 7), partial(CoulombFriction, 1.0)),
])
def test_realisation_sweep_siso_relay(name, plant, law):
    plant, law = plant(), law()
    ref = predict_limit_cycle(plant, law)
    assert ref.exists, name
    ref_df = predict_limit_cycle(plant, law, method="df")
    for form, P in _siso_forms(plant).items():
        assert_same(ref, predict_limit_cycle(P, law), (name, form))
        df = predict_limit_cycle(P, law, method="df")
        assert df.exists == ref_df.exists, (name, form)
        assert df.period == pytest.approx(ref_df.period, rel=1e-8), (name, form)
        assert df.amplitude == pytest.approx(ref_df.amplitude, rel=1e-8), (name, form)


@pytest.mark.parametrize("name, plant, law, inputs", [
    ("PID mass", partial(pid_mass), Karnopp(0.5, 0.8, 1e-6), {"setpoint": 1.0}),
    ("two-mass axis", partial(two_mass), Karnopp(1.0, 1.3, 1e-6), {"rate": 1e-4}),
])
def test_realisation_sweep_stick_slip(name, plant, law, inputs):
    plant = plant()  # built when the test runs
    ins, outs = plant.input_labels, plant.output_labels
    ref = predict_limit_cycle(plant, law, inputs=inputs)
    ref_df = predict_limit_cycle(plant, law, inputs=inputs, method="df")
    assert ref.exists
    n = plant.nstates
    rng = np.random.default_rng(3)
    Ts = {"modal": modal_T(plant.A),
          "orthogonal": np.linalg.qr(rng.standard_normal((n, n)))[0],
          "diagonal 1e6": np.diag(10.0 ** np.linspace(0.0, 6.0, n)),
          "dense, cond ~1e3": rng.standard_normal((n, n)) @ np.diag(
              10.0 ** np.linspace(0.0, 3.0, n))}
    for form, T in Ts.items():
        P = transformed(plant, T, ins, outs)
        got = predict_limit_cycle(P, law, inputs=inputs)
        assert_same(ref, got, (name, form))
        # drifting outputs drift alike
        assert got.drift.keys() == ref.drift.keys(), form
        for k in ref.drift:
            assert got.drift[k] == pytest.approx(ref.drift[k], rel=1e-8), form
        df = predict_limit_cycle(P, law, inputs=inputs, method="df")
        assert df.exists == ref_df.exists and len(df.intersections) == len(
            ref_df.intersections), form
        for d, r in zip(df.intersections, ref_df.intersections, strict=True):
            assert d["amplitude"] == pytest.approx(r["amplitude"], rel=1e-8), form
            assert d["frequency"] == pytest.approx(r["frequency"], rel=1e-8), form


# ------------------------------------------------- plants refused by scale until now
def test_bounded_two_mass_axis_of_large_inertia_is_analysed_and_matches_the_simulator():
    """Inertias of 1e8-1e9 kg m^2 and no integrator: a scale-bound integrator test called
    it a "pure integrator"; its exact cycle agrees with the reference simulator."""
    from tests.design.test_design_plants import two_mass_plant
    from toolkit.analysis.limitcycle import compare_with_simulation
    from toolkit.core.units import MDEG

    P, Tc, rate = two_mass_plant(), 1e8, 0.3 * MDEG
    law = Karnopp(Tc, 1.25 * Tc, 0.67 * MDEG / 50)
    lc = predict_limit_cycle(P, law, rate=rate)
    assert lc.exists and lc.motion == Motion.CYCLE and lc.events_per_period == 2
    sim = compare_with_simulation(P, law, prediction=lc, rate=rate)
    # dt = 1 ms on an 18.8 s cycle: measured period error 1e-4, p-p errors <= 4e-4
    assert abs(sim.period_error) < 1e-3
    assert abs(sim.peak_to_peak_error["cross_elevation_error"]) < 2e-3
    assert sim.stuck_fraction == pytest.approx(lc.stuck_fraction, abs=2e-3)


def test_very_stiff_gbt_variant_gets_a_verdict_not_a_false_integrator_message():
    from toolkit.core.units import MDEG
    from toolkit.models.telescope import gbt

    m = gbt(gear_stiffness=1e13 / 16)  # 16 drives: 1e13 N m/rad in total
    lam = np.linalg.eigvals(m.plant.A)
    assert np.abs(lam).min() > 0.4  # no zero eigenvalue at all
    lc = predict_limit_cycle(m, rate=0.3 * MDEG)
    assert lc.motion in (Motion.CYCLE, Motion.IRREGULAR) and "eigenvalue" not in lc.reason


def test_typed_verdicts():
    lc = predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-6), rate=2e-3)
    assert lc.motion is Motion.SLIDING and lc.motion == "sliding"
    df = predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-6), rate=1e-4, method="df")
    assert df.motion is Motion.NONE
    # a plain stick-slip cycle from rest has nothing to note; the DF notes its Coulomb level
    ex = predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-6), rate=1e-4)
    assert ex.notes == () and len(df.notes) == 1 and "Coulomb level" in df.notes[0]


def test_simulator_relay_period_is_within_four_steps_of_the_exact_one():
    """With its events at the step boundaries (``events=False``) the simulator switches a
    relay at a step boundary: its discrete cycles have whole-step periods, and two of
    them coexist on 8/(s+1)^3 (measured at dt = 1 ms: -1.75 dt and -3.75 dt from twelve
    random starts; docs/guide/limit-cycles.md). Four steps bound both; O(dt), not
    O(dt^2). The default, the switches located inside their steps, is held within 0.1
    step by tests/simulation/test_events.py."""
    from toolkit.simulation.simulator import simulate

    P, law = cubic(), Karnopp(1.0, 1.0, 1e-9)
    exact = predict_limit_cycle(P, law).period
    rng = np.random.default_rng(0)
    dt, errors = 1e-3, set()
    for _ in range(6):
        r = simulate(P, law, 40.0, dt=dt, x0=0.5 * rng.standard_normal(3), events=False)
        v = r.velocity
        up = np.flatnonzero((v[:-1] <= 0) & (v[1:] > 0))
        errors.update(np.round((np.diff(r.t[up])[-4:] - exact) / dt, 6))
    assert errors and all(-4.0 < e < 0.0 for e in errors), errors
