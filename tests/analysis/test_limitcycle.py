"""Limit-cycle prediction (toolkit.analysis.limitcycle): exact orbits, describing functions, errors.

The exact relay cycle is derived here independently of the toolkit's return-map code:
for a symmetric relay cycle of half-period tau starting at v = 0 with slip sign +1,
``x(tau) = -x0`` under ``x' = A x - Tc b`` gives
``x0 = Tc (I + e^{A tau})^{-1} G(tau) b``, ``G(tau) = int_0^tau e^{A s} ds``, and the
switching condition ``c x0 = 0`` fixes tau (the half-period condition).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as la
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from tests.lazy import ct
from toolkit.analysis.limitcycle import critical_rate, predict_limit_cycle
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import pid_mass, relay_plant, two_mass


# ------------------------------------------------------------------------------ plants
def exact_relay_cycles(plant, Tc):
    """Half-periods tau and start states x0 of the symmetric relay cycles (derived above).

    Uses scipy's expm (independent of the toolkit's exponentials)."""
    A, b, c = plant.A, plant.B[:, 0], plant.C[0]
    n = A.shape[0]

    def aug(w):
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = w
        return M

    def x0_of(E):  # E = expm([[A, b], [0, 0]] tau): e^{A tau} and G(tau) b
        return Tc * np.linalg.solve(np.eye(n) + E[:n, :n], E[:n, n])

    taus = np.linspace(0.0, 10.0, 401)
    step = la.expm(aug(b) * (taus[1] - taus[0]))
    E, f = np.eye(n + 1), []
    for _ in taus:
        f.append(c @ x0_of(E))
        E = step @ E
    f = np.array(f)
    found = []
    for i in np.flatnonzero(np.sign(f[1:-1]) != np.sign(f[2:])) + 1:
        tau = brentq(lambda t: c @ x0_of(la.expm(aug(b) * t)), taus[i], taus[i + 1],
                     xtol=1e-15)
        x0 = x0_of(la.expm(aug(b) * tau))
        # v > 0 inside the half period (slip +1 from x0 with T = -Tc) ...
        Es = la.expm(aug(-Tc * b) * (tau / 400))
        xa, v = np.append(x0, 1.0), []
        for _ in range(399):
            xa = Es @ xa
            v.append(c @ xa[:n])
        # ... and the relay reverses at tau: with T = +Tc after the switch, v' < 0 at -x0
        reverses = c @ (A @ -x0) + Tc * (c @ b) < 0
        if min(v) > 0 and reverses:
            found.append((tau, x0))
    return found


RELAY_X0 = [0.0, 0.0, 1.0]


# --------------------------------------------------------------------- exact method
def test_relay_exact_matches_half_period_condition():
    P = relay_plant()
    Tc = 0.7
    cycles = exact_relay_cycles(P, Tc)
    lc = predict_limit_cycle(P, Karnopp(Tc, Tc, 1e-6), x0=RELAY_X0)
    assert lc.exists and lc.stable
    # two symmetric cycles satisfy the half-period condition (the Nyquist curve crosses
    # the negative real axis twice); the attracting one is found
    assert len(cycles) == 2
    tau, x0 = min(cycles, key=lambda tx: abs(2 * tx[0] - lc.period))
    assert lc.events_per_period == 2 and lc.stuck_fraction == 0.0
    # period from event times located by Brent's method on the exact solution to ~1e-13;
    # 1e-9 leaves room for the shooting tolerance.
    assert lc.period == pytest.approx(2 * tau, rel=1e-9)
    # peak-to-peak velocity from the derived cycle, densely sampled with parabolic peaks
    n = x0.size
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = P.A
    M[:n, n] = -Tc * P.B[:, 0]
    ts = np.linspace(0, tau, 20001)
    E = la.expm(M * (ts[1] - ts[0]))
    xa, vmax = np.append(x0, 1.0), 0.0
    for _ in ts:
        vmax = max(vmax, P.C[0] @ xa[:n])
        xa = E @ xa
    # the exact method's p-p is 2 vmax by symmetry; 1e-6 covers the sampling of both.
    assert lc.peak_to_peak["velocity"] == pytest.approx(2 * vmax, rel=1e-6)
    assert np.all(np.abs(lc.multipliers) < 1)


def test_relay_df_small_unstable_intersection_is_a_genuine_crossing():
    # the describing function of the relay example reports two intersections: the stable
    # cycle and a small unstable one (A = 0.175 at 0.881 Hz). Both are real crossings of
    # the Nyquist curve with the -1/N locus (the negative real axis), not root-search
    # artefacts: a dense scan of H(jw) finds the same two, and the exact method finds an
    # unstable relay cycle near the small one.
    from toolkit.friction import CoulombFriction

    P, Tc = relay_plant(), 1.0
    lc = predict_limit_cycle(P, CoulombFriction(Tc), method="df")
    small, large = sorted(lc.intersections, key=lambda x: x["amplitude"])
    assert len(lc.intersections) == 2 and not small["stable"] and large["stable"]
    assert lc.exists and lc.amplitude == pytest.approx(large["amplitude"])
    tf = ct.ss2tf(P)
    num, den = tf.num[0][0], tf.den[0][0]
    w = np.geomspace(0.1, 100.0, 400_001)  # relative step 1.7e-5
    H = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    k = np.flatnonzero((np.sign(H.imag[:-1]) != np.sign(H.imag[1:])) & (H.real[:-1] < 0))
    assert len(k) == 2
    for x, kk in zip((large, small), k, strict=True):  # the large cycle at the lower w
        assert x["omega"] == pytest.approx(w[kk], rel=5e-5)  # ~2 scan steps
        h = np.polyval(num, 1j * x["omega"]) / np.polyval(den, 1j * x["omega"])
        # harmonic balance H = -1/N(A) = -pi A / (4 Tc), solved to the root tolerance
        assert h.real == pytest.approx(-math.pi * x["amplitude"] / (4 * Tc), rel=1e-6)
        assert abs(h.imag) < 1e-9 * abs(h.real)
    # the exact relay cycle near the small intersection is unstable too; the describing
    # function's first-harmonic frequency is 9 % above its exact one (5.06 rad/s): the
    # relative-degree-one plant filters the small cycle's harmonics poorly
    (tau, x0), = [c for c in exact_relay_cycles(P, Tc) if 2 * c[0] < 2.0]
    exact = predict_limit_cycle(P, Karnopp(Tc, Tc, 1e-6), x0=x0)
    assert not exact.exists and np.abs(exact.multipliers).max() > 1.0
    assert small["omega"] == pytest.approx(2 * math.pi / (2 * tau), rel=0.15)


def test_relay_exact_scales_with_Tc():
    # the loop is linear between switchings: the cycle scales with Tc, period unchanged
    P = relay_plant()
    a = predict_limit_cycle(P, Karnopp(1.0, 1.0, 1e-6), x0=RELAY_X0)
    b = predict_limit_cycle(P, Karnopp(3.0, 3.0, 1e-6), x0=RELAY_X0)
    assert b.period == pytest.approx(a.period, rel=1e-9)
    assert b.peak_to_peak["velocity"] == pytest.approx(3 * a.peak_to_peak["velocity"],
                                                       rel=1e-7)


def test_autonomous_relay_starts_on_the_describing_function_cycle():
    # rest is an equilibrium of a loop without exogenous input: started there the relay
    # sticks for good, which is true and says so ...
    P, law = relay_plant(), Karnopp(1.0, 1.0, 1e-6)
    rest = predict_limit_cycle(P, law, x0=np.zeros(3))
    assert not rest.exists and rest.motion == "stuck" and "sticks" in rest.reason
    # ... while the default start (the harmonic-balance cycle) finds the cycle that
    # exists, the one reached from RELAY_X0, and the result names its start
    lc = predict_limit_cycle(P, law)
    ref = predict_limit_cycle(P, law, x0=RELAY_X0)
    assert lc.exists and lc.motion == "cycle"
    assert any("describing function's cycle" in n for n in lc.notes)
    assert lc.period == pytest.approx(ref.period, rel=1e-9)
    assert lc.peak_to_peak["velocity"] == pytest.approx(ref.peak_to_peak["velocity"],
                                                        rel=1e-9)


def test_pid_hunting_is_symmetric_two_stick_cycle():
    P = pid_mass()
    lc = predict_limit_cycle(P, Karnopp(0.5, 0.8, 1e-6), inputs={"setpoint": 1.0})
    assert lc.exists and lc.stable and lc.events_per_period == 2
    o = lc.orbit
    # stuck implies zero velocity; friction never exceeds Ts
    assert np.all(o["velocity"][o.stuck] == 0.0)
    assert np.abs(o.friction).max() <= 0.8 * (1 + 1e-12)
    # hunting is symmetric about the set-point: position mean ~ 1
    pos = o["position"]
    assert 0.5 * (pos.max() + pos.min()) == pytest.approx(1.0, abs=1e-6)
    # the stick phase gives one trivial zero multiplier of the return map
    assert np.abs(lc.multipliers).min() < 1e-6


def test_tracking_axis_unidirectional_stick_slip_and_drift():
    P = two_mass()
    r = 1e-4
    lc = predict_limit_cycle(P, Karnopp(1.0, 1.3, 1e-6), rate=r)
    assert lc.exists and lc.stable and lc.events_per_period == 1
    assert 0 < lc.stuck_fraction < 1
    # the absolute angle ramps at the tracking rate (the invariant direction)
    assert lc.drift["angle"] == pytest.approx(r, rel=1e-9)
    assert "error" not in lc.drift
    assert lc.sliding_stable and lc.sliding_velocity == pytest.approx(r, rel=1e-9)


def test_verdict_without_samples_is_the_sampled_one():
    """samples=None skips the orbit's sampling only: the verdict, period, stuck fraction
    and multipliers are those of the sampled prediction (the same shooting, so to
    rounding), on a stick-slip tracking loop and on a hunting positioning loop."""
    for plant, fr, inputs in ((two_mass(), Karnopp(1.0, 1.3, 1e-6), {"rate": 1e-4}),
                              (pid_mass(), Karnopp(0.5, 0.8, 1e-6), {"setpoint": 1.0})):
        full = predict_limit_cycle(plant, fr, inputs=inputs)
        bare = predict_limit_cycle(plant, fr, inputs=inputs, samples=None)
        assert (bare.motion, bare.stable, bare.events_per_period, bare.reason) == (
            full.motion, full.stable, full.events_per_period, full.reason)
        assert bare.period == pytest.approx(full.period, rel=1e-12)
        assert bare.stuck_fraction == pytest.approx(full.stuck_fraction, rel=1e-12)
        np.testing.assert_allclose(np.abs(bare.multipliers), np.abs(full.multipliers),
                                   rtol=1e-9, atol=1e-12)
        assert bare.orbit is None and math.isnan(bare.amplitude) and not bare.peak_to_peak


def test_shared_loops_split_a_plant_once_inside_the_block(monkeypatch):
    import toolkit.analysis.limitcycle as lcm
    from toolkit.analysis import loops

    calls = []
    split = loops.split_loop
    monkeypatch.setattr(loops, "split_loop",
                        lambda *a, **k: calls.append(a) or split(*a, **k))
    plant, fr = two_mass(), Karnopp(1.0, 1.3, 1e-6)
    with lcm.shared_loops():
        first = predict_limit_cycle(plant, fr, rate=1e-4, samples=None)
        lcm.check_friction_resolved(plant, fr, rate=1e-4)
        predict_limit_cycle(plant, fr, rate=2e-4, samples=None)  # other inputs
    assert len(calls) == 2
    again = predict_limit_cycle(plant, fr, rate=1e-4, samples=None)
    assert len(calls) == 3 and again.period == first.period


# ------------------------------------------------------------------------- bad input
def test_bad_plants_and_inputs():
    fr = Karnopp(1.0, 1.3, 1e-6)
    P = two_mass()
    with pytest.raises(ValueError, match="rate"):
        predict_limit_cycle(P, fr, inputs={"rate": 0.0})
    with pytest.raises(ValueError, match="rate"):
        predict_limit_cycle(P, fr, rate=-1e-4)
    with pytest.raises(ValueError, match="unknown key"):
        predict_limit_cycle(P, fr, inputs={"speed": 1e-4})
    with pytest.raises(ValueError, match="method"):
        predict_limit_cycle(P, fr, rate=1e-4, method="magic")
    no_fr = ct.ss(P.A, P.B, P.C, P.D, inputs=["torque", "rate"],
                  outputs=["velocity", "error", "angle"])
    with pytest.raises(ValueError, match="friction"):
        predict_limit_cycle(no_fr, fr, rate=1e-4)
    unstable = two_mass(kp=5.0, kv=2.0)
    with pytest.raises(ValueError, match="unstable"):
        predict_limit_cycle(unstable, fr, rate=1e-4)
    D = np.zeros((3, 2))
    D[0, 0] = 0.1
    feed = ct.ss(P.A, P.B, P.C, D, inputs=["friction", "rate"],
                 outputs=["velocity", "error", "angle"])
    with pytest.raises(ValueError, match="feedthrough"):
        predict_limit_cycle(feed, fr, rate=1e-4)
    with pytest.raises(ValueError, match="relative degree"):
        predict_limit_cycle(ct.ss(-np.eye(2), [[1.0], [0.0]], [[0.0, 1.0]], 0,
                                  inputs=["friction"], outputs=["velocity"]), fr)
    with pytest.raises(ValueError, match="continuous"):
        predict_limit_cycle(ct.c2d(relay_plant(), 0.01), fr)
    with pytest.raises(ValueError, match="x0"):
        predict_limit_cycle(relay_plant(), fr, x0=[1.0, 2.0])
    # a free mass (velocity a pure integrator of the torque): no periodic orbit
    integ = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[0.0, 1.0]], 0,
                  inputs=["friction"], outputs=["velocity"])
    with pytest.raises(ValueError, match="integrator"):
        predict_limit_cycle(integ, fr)
    with pytest.raises(ValueError, match="bracket"):
        critical_rate(P, fr, bracket=(0.0, 1e-3))
    with pytest.raises(ValueError, match="rate_input"):
        critical_rate(P, fr, rate_input="speed", bracket=(1e-5, 1e-3))


def test_rate_by_name():
    # rate= is inputs={"rate": ...}, refused when given twice or to a plant without it
    from toolkit.errors import ParameterError

    fr = Karnopp(1.0, 1.3, 1e-6)
    P = two_mass()
    a = predict_limit_cycle(P, fr, rate=1e-4, samples=None)
    b = predict_limit_cycle(P, fr, inputs={"rate": 1e-4}, samples=None)
    assert a.period == b.period and a.events_per_period == b.events_per_period
    with pytest.raises(ParameterError, match="twice") as err:
        predict_limit_cycle(P, fr, rate=1e-4, inputs={"rate": 1e-4})
    assert err.value.parameter == "rate"
    with pytest.raises(ParameterError) as err:
        predict_limit_cycle(P, fr, rate=0.0)
    assert err.value.parameter == "rate"
    with pytest.raises(ParameterError, match="no input 'rate'") as err:
        predict_limit_cycle(pid_mass(), fr, rate=1e-4)
    assert err.value.parameter == "rate"
    with pytest.raises(ParameterError) as err:
        critical_rate(P, fr, rate=1e-4)
    assert err.value.parameter == "rate"
    with pytest.raises(ParameterError) as err:  # the options are the prediction's
        critical_rate(P, fr, bracket=(1e-5, 1e-3), sampels=None)
    assert err.value.parameter == "sampels"
    with pytest.raises(ParameterError) as err:
        predict_limit_cycle(P, fr, {"rate": 1e-4})  # inputs by name only


def test_plot_exact():
    from tests.plot_checks import assert_result_figure

    lc = predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-6), rate=1e-4)
    fig = lc.plot(("velocity", "error"))
    assert_result_figure(fig, "Exact limit cycle of two-mass rate loop", "period")
    assert [ax.get_ylabel() for ax in fig.axes] == ["velocity\n[plant units]",
                                                   "error\n[plant units]"]
    np.testing.assert_array_equal(fig.axes[1].lines[0].get_ydata(), lc.orbit["error"])
    assert lc.frequency == pytest.approx(1.0 / lc.period, rel=1e-15)
    assert lc.omega == pytest.approx(2 * math.pi / lc.period, rel=1e-15)


def test_exact_return_map_jacobian_matches_differences():
    # the saltation-matrix Jacobian against central differences of the return map; the
    # differences carry ~1e-6 relative truncation and event-location noise
    from toolkit.analysis.exact import predict_exact
    from toolkit.analysis.loops import loop_from_plant

    loop = loop_from_plant(two_mass(), inputs={"rate": 1e-4})
    a = predict_exact(loop, Tc=1.0, Ts=1.3, samples=1000, jacobian="exact")
    b = predict_exact(loop, Tc=1.0, Ts=1.3, samples=1000, jacobian="fd")
    assert a.period == pytest.approx(b.period, rel=1e-12)
    assert np.abs(a.multipliers) == pytest.approx(np.abs(b.multipliers), rel=1e-4, abs=1e-6)


def test_results_pickle_for_caches():
    import pickle

    P, fr = two_mass(), Karnopp(1.0, 1.3, 1e-6)
    for method in ("exact", "df"):
        lc = predict_limit_cycle(P, fr, rate=1e-4, method=method)
        back = pickle.loads(pickle.dumps(lc))
        assert back.period == lc.period and back.peak_to_peak == lc.peak_to_peak


def test_df_bad_omega():
    with pytest.raises(ValueError, match="omega"):
        predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-6), rate=1e-4,
                            method="df", omega=[1.0, -2.0, 3.0])


@settings(max_examples=12, deadline=None, derandomize=True)
@given(kp=st.floats(2.0, 8.0), kd=st.floats(1.5, 4.0), ki_ratio=st.floats(0.1, 0.6),
       a=st.floats(1.1, 2.0))
def test_exact_orbit_invariants_on_random_pid_loops(kp, kd, ki_ratio, a):
    """On any PID-positioned mass with stiction: a cycle found closes on itself, the
    friction never exceeds Ts, a stuck state has zero velocity, and the friction
    dissipates over the cycle (its work is negative)."""
    ki = ki_ratio * kp * kd  # Routh: ki < kp kd keeps the linear loop stable
    P = pid_mass(kp=kp, kd=kd, ki=ki)
    law = Karnopp(1.0, a, 1e-6)
    lc = predict_limit_cycle(P, law, inputs={"setpoint": 1.0})
    assume(lc.exists)
    o = lc.orbit
    assert lc.stable and np.all(np.abs(lc.multipliers) < 1)
    # closes: the state at the end of the period equals the start (to the shooting
    # tolerance, 1e-9 of the state scale, and the sampling's exact propagation)
    scale = np.abs(o.states).max()
    assert np.abs(o.states[-1] - o.states[0]).max() <= 1e-7 * scale
    assert np.abs(o.friction).max() <= a * (1 + 1e-12)
    assert np.all(o["velocity"][o.stuck] == 0.0)
    v = o["velocity"]
    work = np.sum(0.5 * (o.friction[1:] * v[1:] + o.friction[:-1] * v[:-1]) * np.diff(o.t))
    assert work < 0
    assert 0 < lc.stuck_fraction < 1


def test_verdicts_without_cycle():
    # a weakly integrating PID loop: the slip creeps into the set-point, v -> 0 without
    # crossing, where the applied torque (Tc, held by the integrator) is below Ts. The
    # velocity there is a rounding error from zero, so the event search may or may not
    # see it reach zero (it depends on the BLAS kernels' rounding): either way the axis
    # stays at rest, stuck
    lc = predict_limit_cycle(pid_mass(kp=2.0, kd=1.5, ki=0.3), Karnopp(1.0, 1.1, 1e-6),
                             inputs={"setpoint": 1.0})
    assert not lc.exists and lc.motion == "stuck"
    assert "comes to rest" in lc.reason or "sticks for good" in lc.reason
    # a fast-tracking axis: steady sliding attracts, and is locally stable
    lc = predict_limit_cycle(two_mass(), Karnopp(1.0, 1.3, 1e-6), rate=2e-3)
    assert not lc.exists and lc.motion == "sliding" and lc.sliding_stable
    assert np.isnan(lc.period) and lc.peak_to_peak == {}
    # a bracket without the boundary is a verdict, not a number
    cr = critical_rate(two_mass(), Karnopp(1.0, 1.3, 1e-6), bracket=(2e-3, 3e-3))
    assert np.isnan(cr.rate) and "undecided" in cr.reason


def test_band_option_and_model_argument():
    P, law = two_mass(), Karnopp(1.0, 1.3, 1e-6)
    a = predict_limit_cycle(P, law, rate=1e-4)
    b = predict_limit_cycle(P, law, rate=1e-4, band="law")
    # ending slips at |v| = vc instead of 0 moves this cycle by O(vc / slip velocity)
    assert b.exists and b.period == pytest.approx(a.period, rel=1e-3)
    assert b.period != a.period
    with pytest.raises(ValueError, match="band"):
        predict_limit_cycle(P, law, rate=1e-4, band=-1.0)

    class Model:  # anything with .plant and .friction, as a TelescopeModel
        plant, friction = P, law

    c = predict_limit_cycle(Model(), rate=1e-4)
    assert c.period == a.period
    with pytest.raises(TypeError, match="friction"):
        predict_limit_cycle(P, rate=1e-4)


def test_orbit_with_a_negative_multiplier_is_not_reported_twice():
    """A stable orbit whose leading multiplier is negative is approached alternately from
    either side, so the iterates repeat after two periods more closely than after one;
    the prediction must still give the orbit's own period, not twice it (whose multiplier
    would be the square, positive). GBT-like azimuth with 32 states (extra structural
    modes), 0.3 mdeg/s: three stick-slips per period, multiplier about -0.6."""
    from toolkit.core.units import MDEG
    from toolkit.models.examples import gbt_with_modes

    model = gbt_with_modes(n_states=32)
    lc = predict_limit_cycle(model.plant, model.friction, rate=0.3 * MDEG,
                             samples=None)
    assert lc.exists and lc.stable
    assert lc.events_per_period == 3
    lead = lc.multipliers[0]
    assert abs(lead.imag) < 1e-9 and -1.0 < lead.real < -0.3
    # the period of three events, not six: the interval between stick onsets is ~8.6 s
    assert 20.0 < lc.period < 30.0


def _cases_for_early_shooting(tmp_path):
    from tests.example_axes import AXIS_34M
    from toolkit.core.units import MDEG
    from toolkit.models.telescope import from_toml, gbt_soft_drive

    path = tmp_path / "a34.toml"
    path.write_text(AXIS_34M)
    a34 = from_toml(path)
    out = [("34-m, 0.02 mdeg/s", a34.plant, a34.friction, {"rate": 0.02 * MDEG})]
    # the GBT-like axis with compliant drives: its cycles converge slowly, pass by an
    # unstable cycle or never settle at these values
    soft = gbt_soft_drive()
    for a, mu, r in ((1.27, None, 0.3), (1.27, 0.002, 0.35), (1.2, 0.002, 0.35),
                     (1.2, 0.002, 0.2)):
        m = soft.with_values(a=a) if mu is None else soft.with_values(a=a, mu=mu)
        out.append((f"GBT a={a} mu={mu} {r} mdeg/s", m.plant, m.friction,
                    {"rate": r * MDEG}))
    for kp, kd, ki, a in ((0.661, 0.554, 0.034, 1.13), (5.121, 0.758, 0.686, 1.419),
                          (3.515, 0.321, 0.094, 1.089)):
        out.append((f"PID {kp} {kd} {ki}", pid_mass(kp=kp, kd=kd, ki=ki),
                    Karnopp(1.0, a, 1e-6), {"setpoint": 1.0}))
    return out


@pytest.mark.slow
def test_early_shooting_finds_the_cycle_the_iteration_reaches(tmp_path, monkeypatch):
    # the exact method shoots from a loose repeat (1e-3) and keeps the cycle only when
    # the iteration approaches it; with the early shot switched off it iterates to the
    # strict repeat (1e-6). Both must give the same verdict, period and multipliers
    # (to the shooting's tolerance) on stick-slip cycles that converge slowly (34-m
    # axis: multiplier 0.94), pass by an unstable cycle first (GBT-like axis with
    # compliant drives, a = 1.27, mu = 0.002, 0.35 mdeg/s) or never settle (the same,
    # a = 1.2, mu = 0.002, 0.2 mdeg/s)
    from toolkit.analysis import exact as exact_method
    from toolkit.analysis import hybrid as _hybrid

    # the events of the plain iteration (the shootings' own, whose chord steps trade
    # transition matrices for events of the map, are not what an early shot saves)
    events, shooting = [], []
    advance = _hybrid.HybridLoop.advance
    monkeypatch.setattr(_hybrid.HybridLoop, "advance",
                        lambda self, *a, **k: (None if shooting else events.append(1))
                        or advance(self, *a, **k))
    newton = exact_method.ExactSearch.newton

    def counted_newton(self, *a, **k):
        shooting.append(1)
        try:
            return newton(self, *a, **k)
        finally:
            shooting.pop()

    monkeypatch.setattr(exact_method.ExactSearch, "newton", counted_newton)
    cases = _cases_for_early_shooting(tmp_path)
    early = [predict_limit_cycle(P, law, inputs=u, samples=None) for _, P, law, u in cases]
    n_early = len(events)
    monkeypatch.setattr(exact_method, "_EARLY_SHOT", 0.0)
    strict = [predict_limit_cycle(P, law, inputs=u, samples=None) for _, P, law, u in cases]
    n_strict = len(events) - n_early
    assert n_early < 0.9 * n_strict  # the early shots save the iteration's events
    motions = set()
    for (name, *_), a, b in zip(cases, early, strict, strict=True):
        assert (a.motion, a.exists, a.events_per_period) == \
            (b.motion, b.exists, b.events_per_period), name
        motions.add(str(a.motion))
        if a.exists:
            assert a.period == pytest.approx(b.period, rel=1e-9), name
            np.testing.assert_allclose(np.abs(a.multipliers), np.abs(b.multipliers),
                                       rtol=1e-6, atol=1e-9, err_msg=name)
    assert motions == {"cycle", "irregular"}
