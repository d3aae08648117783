"""Simulation with the Stribeck and LuGre laws: the LuGre paper's examples against an
independent stiff solution, convergence, stability at coarse steps, bad input.

The examples are those of Canudas de Wit et al. (IEEE TAC 40(3), 1995, section IV) with
the paper's parameters (:func:`toolkit.friction.laws.lugre_canudas1995`): a PID-positioned unit
mass hunting around its set-point, and a unit mass on a 2 N/m spring pulled at 0.1 m/s.
Neither is the GBT model.
"""

import numpy as np
import pytest

from toolkit.core.units import MDEG
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, Stribeck, lugre_canudas1995, lugre_gbt_like
from toolkit.models.examples import pid_mass, pulled_mass
from toolkit.simulation.simulate_laws import lugre_substeps, radau_reference, simulate_law
from toolkit.simulation.simulator import simulate, simulate_batch

LAW = lugre_canudas1995()


def hunting_plant():
    """u = -6 v - 3 (x - 1) - 4 int(x - 1) on a unit mass (the paper's PID example)."""
    return pid_mass(m=1.0, kp=3.0, kd=6.0, ki=4.0)


def up_crossings(t, v, level):
    i = np.nonzero((v[:-1] < level) & (v[1:] >= level))[0]
    return t[i] + (level - v[i]) * (t[i + 1] - t[i]) / (v[i + 1] - v[i])


def cycle_figures(t, y, velocity, extreme, window):
    """Period (mean of up-crossings of +-half the peak velocity, both directions),
    extremes of ``extreme`` and the peak velocity over ``window``."""
    w = (t >= window[0]) & (t < window[1])
    t, v, x = t[w], velocity[w], extreme[w]
    lev = 0.5 * v.max()
    periods = [np.diff(up_crossings(t, s * v, lev)) for s in (1.0, -1.0)]
    periods = np.concatenate([p for p in periods if p.size])
    return dict(period=periods.mean(), low=x.min(), high=x.max(), vmax=v.max())


def reference(plant, inputs, duration, name, window):
    sol, C, labels = radau_reference(plant, LAW, duration, inputs=inputs)
    t = np.arange(window[0], window[1], 1e-5)  # extremes sampled to 1e-5 s
    Y = C @ sol.sol(t)[:-1]
    return cycle_figures(t, Y, Y[labels.index("velocity")], Y[labels.index(name)],
                         (window[0], window[1]))


@pytest.mark.slow
@pytest.mark.parametrize("case", ["hunting", "spring"])
def test_lugre_examples_match_stiff_reference(case):
    """Within 0.5 % in period, extremes and peak velocity at dt = 1 ms (the documented
    step; the default sub-stepping halves it for these plants). Measured errors at 1 ms
    with the default second-order step were 0.0025 % (period), 0.0003 % (extremes) and
    0.0038 % (peak velocity) for the hunting, 0.0018 %, 0.0011 % and 0.0022 % for the
    spring; with the first-order step (``events=False``) -0.114 %, 0.010 % and 0.064 %,
    0.052 %, 0.023 % and 0.027 % (docs/guide/friction-laws.md)."""
    if case == "hunting":
        # the cycle settles within ~60 s (period 24.4 s); two periods in the window
        plant, inputs, T, name, win = hunting_plant(), {"setpoint": 1.0}, 110.0, "position", \
            (60.0, 110.0)
    else:
        plant, inputs, T, name, win = pulled_mass(), {"pull": 0.1}, 30.0, "spring_force", \
            (10.0, 30.0)
    ref = reference(plant, inputs, T, name, win)
    r = simulate(plant, LAW, T, dt=1e-3, inputs=inputs)
    assert r.substeps == 2
    got = cycle_figures(r.t, None, r.velocity, r.outputs[name], win)
    for key in ("period", "low", "high", "vmax"):
        assert got[key] == pytest.approx(ref[key], rel=5e-3), key
    if case == "hunting":  # the published behaviour: hunting around x = 1
        assert ref["low"] < 1.0 < ref["high"]
        assert ref["period"] == pytest.approx(24.44, abs=0.05)
    else:  # stick-slip: the spring force swings between about 0.74 N and the 1.5 N level
        assert ref["low"] == pytest.approx(0.741, abs=0.002)
        assert ref["high"] == pytest.approx(LAW.Ts, rel=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("events", [False, True])
def test_lugre_converges_as_dt_halves(events):
    """Each halving of dt cuts the error (against dt = 1/16 of the coarsest), in
    spring-force peak and in the time of the first slip: by about 2 for the first-order
    step-boundary loop (``events=False``), by about 4 for the default second-order loop
    (tests/simulation/test_lugre_located.py measures its order)."""
    plant, T = pulled_mass(), 12.0
    runs = {dt: simulate_law(plant, LAW, T, dt=dt, inputs={"pull": 0.1}, substeps=1,
                             events=events)
            for dt in (4e-4, 2e-4, 1e-4, 2.5e-5)}
    fine = runs[2.5e-5]

    def figures(r):
        return np.array([r.outputs["spring_force"].max(),
                         up_crossings(r.t, r.velocity, 0.2)[0]])

    errs = [np.abs(figures(runs[dt]) - figures(fine)) for dt in (4e-4, 2e-4, 1e-4)]
    # first order would be 2 (Richardson: 2.67 against a reference only 4x finer than
    # the finest run), second order 4 (4.2)
    cut = 3.0 if events else 1.5
    for a, b in zip(errs[:-1], errs[1:], strict=True):
        assert np.all(b < a / cut), (a, b)


@pytest.mark.slow
def test_lugre_error_falls_at_least_as_the_step_against_a_stiff_reference():
    """The step-boundary LuGre step's (``events=False``) error against the independent
    Radau solution (rtol 1e-10) of the spring-pulled mass over 12 s (pre-sliding, then
    the first slip at 7.87 s), at dt = 0.8 .. 0.1 ms without sub-steps: the mean
    spring-force error and the error in the time of the first slip fall at least as dt
    (the documented first order; measured slopes 1.48 and 1.66: the velocity reversals,
    where the bristle's relaxation rate has its kink in |v|, are not located, and the
    step reads the bristle at the step's end velocity; the default loop's second order
    is tests/simulation/test_lugre_located.py's)."""
    plant, T = pulled_mass(), 12.0
    sol, C, labels = radau_reference(plant, LAW, T, inputs={"pull": 0.1}, rtol=1e-10,
                                     atol=1e-13)
    tt = np.arange(0.0, T, 1e-6)
    v_ref = (C @ sol.sol(tt)[:-1])[labels.index("velocity")]
    slip_ref = tt[np.argmax(v_ref > 0.2)]
    dts = [8e-4, 4e-4, 2e-4, 1e-4]
    force_err, slip_err = [], []
    for dt in dts:
        r = simulate_law(plant, LAW, T, dt=dt, inputs={"pull": 0.1}, substeps=1,
                         events=False)
        ref = (C @ sol.sol(r.t)[:-1])[labels.index("spring_force")]
        force_err.append(np.mean(np.abs(r.outputs["spring_force"] - ref)))
        slip_err.append(abs(up_crossings(r.t, r.velocity, 0.2)[0] - slip_ref))
    for errs in (force_err, slip_err):
        q = np.polyfit(np.log(dts), np.log(errs), 1)[0]
        assert 0.9 < q < 2.5, (q, errs)  # at least first order, and not a reference floor
    assert slip_err[-1] < 2e-4  # 0.1 ms: within two steps of the reference's slip (s)


def test_lugre_coarse_step_is_stable_and_keeps_the_bristle_bound():
    """At dt = 10 ms the pre-sliding mode (316 rad/s) has omega dt = 3.2; forced to one
    sub-step the implicit contact still neither blows up nor breaks |z| <= Ts / sigma0."""
    r = simulate_law(pulled_mass(), LAW, 30.0, dt=1e-2, inputs={"pull": 0.1}, substeps=1)
    assert np.all(np.isfinite(r.velocity)) and np.abs(r.velocity).max() < 1.0
    assert np.abs(r.bristle).max() <= LAW.breakaway_deflection * (1 + 1e-9)
    # and with automatic sub-stepping it agrees with the fine run
    auto = simulate_law(pulled_mass(), LAW, 30.0, dt=1e-2, inputs={"pull": 0.1})
    assert auto.substeps == lugre_substeps(LAW, 1e-2, 1e-2) == 11
    fine = simulate_law(pulled_mass(), LAW, 30.0, dt=1e-4, inputs={"pull": 0.1})
    assert auto.outputs["spring_force"].max() == pytest.approx(
        fine.outputs["spring_force"].max(), rel=5e-3)


def test_stribeck_reduces_to_the_paper_law_bitwise():
    """Ts = Tc (flat curve) and no viscous friction: the Karnopp kernel's numbers with its
    events at the step boundaries, as the Stribeck loop's with ``events=False``."""
    plant, inputs = hunting_plant(), {"setpoint": 1.0}
    k = Karnopp(Tc=1.0, Ts=1.0, vc=1e-6)
    s = Stribeck(Tc=1.0, Ts=1.0, vs=1e-3, vc=1e-6)
    a = simulate(plant, k, 20.0, dt=1e-3, inputs=inputs, events=False)
    b = simulate(plant, s, 20.0, dt=1e-3, inputs=inputs, events=False)
    np.testing.assert_array_equal(a.velocity, b.velocity)
    np.testing.assert_array_equal(a.friction, b.friction)
    np.testing.assert_array_equal(a.stuck, b.stuck)


def test_stribeck_hunting_and_bounds():
    """The Stribeck law of the LuGre preset hunts like LuGre does (the same drop from
    1.5 N to 1 N), with |T| <= Ts + sigma2 |v| and T v_{i+1} <= 0 at every step."""
    law = LAW.stribeck
    r = simulate(hunting_plant(), law, 110.0, dt=1e-3, inputs={"setpoint": 1.0})
    x = r.outputs["position"][r.t >= 60.0]
    assert x.min() < 1.0 < x.max()
    v_next = np.append(r.velocity[1:], np.nan)[:-1]
    assert np.all(r.friction[:-1] * v_next <= 1e-15)
    assert np.all(np.abs(r.friction) <= law.Ts + law.sigma2 * np.abs(r.velocity) + 1e-12)
    ref = cycle_figures(r.t, None, r.velocity, r.outputs["position"], (60.0, 110.0))
    # without pre-sliding the cycle is close to the LuGre one (24.4 s, 0.936-1.064)
    assert ref["period"] == pytest.approx(24.4, rel=0.1)


def test_stribeck_viscous_term_is_implicit():
    """A viscous coefficient with g sigma2 = 50 per step (explicit Euler would diverge):
    a free mass coasting to rest."""
    plant = pulled_mass(m=1.0, k=1e-9)
    law = Stribeck(Tc=0.1, Ts=0.15, vs=1e-2, sigma2=5e4, vc=1e-6)
    r = simulate(plant, law, 1.0, dt=1e-3, x0=[0.0, 1.0])
    assert np.all(np.diff(np.abs(r.velocity)) <= 0) and r.velocity[-1] == 0.0


def test_batch_summary_matches_single_runs():
    cases = [{"inputs": {"pull": p}} for p in (0.05, 0.1)] + [
        {"inputs": {"pull": 0.1}, "friction": LAW.stribeck}]
    summ = simulate_batch(pulled_mass(), cases, 20.0, dt=1e-3, friction=LAW, summary=(10, 20))
    for c, case in enumerate(cases):
        r = simulate(pulled_mass(), case.get("friction", LAW), 20.0, dt=1e-3,
                     inputs=case["inputs"])
        f = r.outputs["spring_force"][r.t >= 10.0 - 1e-9]
        assert summ.maximum["spring_force"][c] == pytest.approx(f.max(), rel=1e-12)
        assert summ.minimum["spring_force"][c] == pytest.approx(f.min(), rel=1e-12)


def test_gbt_lugre_tracking_runs_without_substeps(model):
    law = lugre_gbt_like(model)
    r = simulate(model.plant, law, 3.0, dt=1e-3, inputs={"rate": 0.3 * MDEG})
    assert r.substeps == 1  # the wheels' 28 Hz pre-sliding mode is resolved at 1 ms
    assert np.abs(r.bristle).max() <= law.breakaway_deflection * (1 + 1e-9)
    assert np.all(np.isfinite(r.outputs["cross_elevation_error"]))


def test_bad_input_is_refused_at_the_boundary():
    with pytest.raises(ValueError, match="z0"):
        simulate_law(pulled_mass(), LAW, 1.0, dt=1e-3, z0=1.0)
    with pytest.raises(ValueError, match="z0"):
        simulate_law(pulled_mass(), LAW.stribeck, 1.0, dt=1e-3, z0=1e-6)
    with pytest.raises(ValueError, match="substeps"):
        simulate_law(pulled_mass(), LAW, 1.0, dt=1e-3, substeps=0)
    with pytest.raises(TypeError, match="Stribeck or LuGre"):
        simulate_law(pulled_mass(), Karnopp(1.0, 1.5, 1e-3), 1.0, dt=1e-3)
    with pytest.raises(ValueError, match="breakaway"):
        simulate(pulled_mass(), LAW, 1.0, dt=1e-3, breakaway="never")
    # a step far too coarse for a very stiff contact: refused, naming dt
    stiff = LuGre(sigma0=1e14, sigma1=0.0, sigma2=0.0, Tc=1.0, Ts=1.5, vs=1e-3)
    with pytest.raises(ValueError, match=r"dt=0\.01 is too coarse"):
        simulate_law(pulled_mass(), stiff, 1.0, dt=1e-2)
    with pytest.raises(ValueError, match="duration"):
        simulate_law(pulled_mass(), LAW, -1.0, dt=1e-3)
