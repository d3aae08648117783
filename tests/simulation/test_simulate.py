"""Reference simulator: exact small cases, API, determinism and bad input.

The plants here are a mass m with the friction acting on it; everything is exact under
the zero-order hold (a constant force on a mass is integrated exactly), so the only
errors are those of resolving the stick-slip instants to one step, bounded in each test.
"""

import math

import numpy as np
import pytest

from tests.lazy import ct
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import (
    BatchSummary,
    DivergenceError,
    SimulationResult,
    simulate,
    simulate_batch,
)


def mass(m=2.0):
    """Point mass: states position, velocity; inputs friction and an external force."""
    return ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1 / m, 1 / m]],
                 [[1.0, 0.0], [0.0, 1.0]], 0.0, inputs=["friction", "force"],
                 outputs=["position", "velocity"], states=["x", "v"], name="mass")


def spring_mass(m=1.0, k=4 * math.pi**2):
    """Mass pulled through a spring whose far end moves at the input rate ``drive_rate``.

    States: spring end s, mass position x, mass velocity v; output spring_force = k (s - x).
    The end's position is a state driven by a constant rate, so the ZOH is exact.
    """
    A = [[0, 0, 0], [0, 0, 1], [k / m, -k / m, 0]]
    B = [[0, 1], [0, 0], [1 / m, 0]]
    C = [[0, 1, 0], [0, 0, 1], [k, -k, 0]]
    return ct.ss(A, B, C, 0, inputs=["friction", "drive_rate"],
                 outputs=["position", "velocity", "spring_force"], states=["s", "x", "v"])


# ----------------------------------------------------------------- exact small cases


def test_coasting_mass_stops_at_v0_m_over_Tc():
    """Mass m = 2 at v0 under Coulomb friction Tc = 1 and no other force.

    Exact: v(t) = v0 - Tc t / m until t_stop = v0 m / Tc; distance m v0^2 / (2 Tc).
    The ZOH integrates the constant friction exactly, so v_i = v0 - i Tc dt / m to
    rounding. The last moving step is the one whose Coulomb deceleration would cross
    zero; it sticks with a uniform deceleration v_i / dt instead of Tc / m, so the
    velocity is zero from the first sample after t_stop (stop time within one step),
    and the distance differs by v_i dt / 2 - m v_i^2 / (2 Tc) <= (Tc / m) dt^2 / 8.
    """
    m, Tc, dt = 2.0, 1.0, 1e-3
    v0 = 2.00037  # t_stop = 4.00074 s, deliberately not on a step
    law = Karnopp(Tc=Tc, Ts=1.3 * Tc, vc=1e-9)
    r = simulate(mass(m), law, 5.0, dt=dt, x0=[0.0, v0])
    t_stop = v0 * m / Tc
    moving = r.t < t_stop
    np.testing.assert_allclose(r.velocity[moving], v0 - Tc * r.t[moving] / m, rtol=0,
                               atol=1e-12)
    first_zero = np.flatnonzero(r.velocity == 0.0)[0]
    assert t_stop <= r.t[first_zero] < t_stop + dt
    assert np.all(r.velocity[first_zero:] == 0.0)
    assert np.all(r.stuck[first_zero - 1:])
    d_exact = m * v0**2 / (2 * Tc)
    assert abs(r["position"][-1] - d_exact) <= (Tc / m) * dt**2 / 8 + 1e-12
    # friction while sliding is -Tc, and holds exactly zero torque at rest
    assert np.all(r.friction[: first_zero - 1] == -Tc)
    assert np.all(r.friction[first_zero:] == 0.0)


@pytest.mark.parametrize("frac", [0.0, 0.5, 0.99, 1.0])
def test_force_below_stiction_never_moves(frac):
    """A constant force F <= Ts on a mass at rest: the law holds it (T = -F), v = 0."""
    law = Karnopp(Tc=1.0, Ts=1.5, vc=1e-6)
    r = simulate(mass(), law, 2.0, dt=1e-3, inputs={"force": frac * law.Ts})
    assert np.all(r.velocity == 0.0) and np.all(r["position"] == 0.0)
    assert np.all(r.stuck)
    np.testing.assert_array_equal(r.friction, -frac * law.Ts)
    np.testing.assert_allclose(r.applied, frac * law.Ts, rtol=1e-14)


@pytest.mark.parametrize("breakaway, Tb", [("coulomb", 1.0), ("stiction", 1.5)])
@pytest.mark.parametrize("vc", [1e-9, 1e-3])
def test_force_above_stiction_breaks_away_at_once(breakaway, Tb, vc):
    """F = 1.1 Ts on a mass at rest moves it at the first step: v(dt) = (F - Tb) dt / m.

    After the breakaway step the friction is Coulomb, so v(t) = v(dt) + (F - Tc)(t - dt)/m
    exactly (ZOH). With breakaway="coulomb" this holds whatever vc is (the in-band
    breakaway friction is Tc); with "stiction" only once the velocity has left the band.
    """
    m, Tc, Ts, dt = 2.0, 1.0, 1.5, 1e-3
    F = 1.1 * Ts
    r = simulate(mass(m), Karnopp(Tc, Ts, vc), 0.5, dt=dt, inputs={"force": F},
                 breakaway=breakaway)
    assert not r.stuck.any()
    assert r.velocity[1] == pytest.approx((F - Tb) * dt / m, rel=1e-12)
    if breakaway == "coulomb" or vc < r.velocity[1]:
        expect = (F - Tb) * dt / m + (F - Tc) * (r.t[1:] - dt) / m
        np.testing.assert_allclose(r.velocity[1:], expect, rtol=1e-10)
    assert np.all(r.velocity[1:] > 0)


def stick_slip_exact(m, k, V, Tc, Ts):
    """Steady stick-slip of the spring-pulled mass, in closed form.

    Slip starts at rest with spring force Ts. With e = F - Tc, e'' = -w^2 e (w^2 = k/m),
    e(0) = Ts - Tc = D, e'(0) = kV, so e = R cos(w t - phi), tan(phi) = kV / (w D), and
    the mass velocity V + (R w / k) sin(w t - phi) returns to zero at w t = pi + 2 phi,
    where e = -D: slip ends with spring force 2 Tc - Ts. The spring force then rises at
    kV back to Ts: stick time 2 D / (k V). Returns (period, force at end of slip).
    """
    w = math.sqrt(k / m)
    D = Ts - Tc
    phi = math.atan2(k * V / w, D)
    return (math.pi + 2 * phi) / w + 2 * D / (k * V), 2 * Tc - Ts


def test_spring_pulled_mass_stick_slip_period_and_end_force():
    """Period and slip-end spring force against stick_slip_exact.

    The breakaway and the stop are each resolved to one step, so each period (between
    two breakaways) is within 2 dt of the exact one, and the spring force at the first
    stuck sample is within kV dt (its rate of rise while stuck) plus the force change
    over one step of slip near its end, also about kV dt: tolerance 3 kV dt.
    """
    m, k, V, Tc, Ts, dt = 1.0, 4 * math.pi**2, 0.1, 1.0, 1.5, 1e-4
    P, F_end = stick_slip_exact(m, k, V, Tc, Ts)
    r = simulate(spring_mass(m, k), Karnopp(Tc, Ts, 1e-9), 8.0, dt=dt,
                 inputs={"drive_rate": V}, x0=[Ts / k, 0.0, 0.0])
    s = r.stuck.astype(int)
    starts = np.flatnonzero(np.diff(s) == -1) + 1  # first sliding step
    stops = np.flatnonzero(np.diff(s) == 1) + 1   # first stuck step
    assert len(starts) >= 6
    periods = np.diff(r.t[starts])
    np.testing.assert_allclose(periods, P, rtol=0, atol=2 * dt)
    F_stop = r["spring_force"][stops + 1]  # the sample where v = 0
    np.testing.assert_allclose(F_stop, F_end, rtol=0, atol=3 * k * V * dt)
    # peak spring force during slip: Tc + R, R = hypot(Ts - Tc, kV / w); the slip starts
    # with a force up to kV dt above Ts, which moves R by at most that much
    R = math.hypot(Ts - Tc, k * V / math.sqrt(k / m))
    assert r.max_abs("spring_force", r.t[starts[0]]) == pytest.approx(Tc + R, abs=2 * k * V * dt)


def test_results_do_not_depend_on_vc_once_small():
    """Stick-slip of the spring-pulled mass with vc = 1e-7, 1e-9, 1e-12 m/s.

    Default breakaway="coulomb": the band only decides that a velocity that reaches it
    is at rest; once vc is below the velocity change of one step ((Ts - Tc) dt / m =
    5e-5 here), the same steps stick and the runs agree to rounding.
    """
    m, k, V, Tc, Ts, dt = 1.0, 4 * math.pi**2, 0.1, 1.0, 1.5, 1e-4
    runs = [simulate(spring_mass(m, k), Karnopp(Tc, Ts, vc), 3.0, dt=dt,
                     inputs={"drive_rate": V}) for vc in (1e-7, 1e-9, 1e-12)]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.stuck, runs[0].stuck)
        np.testing.assert_allclose(r["position"], runs[0]["position"], rtol=0, atol=1e-12)


def test_literal_stiction_breakaway_depends_on_vc_like_its_square_root():
    """Why breakaway="coulomb" is the default (module docstring of toolkit.simulation.simulator).

    Read literally, eq. 1a holds the friction at Ts while the velocity is inside the
    band after breakaway. The spring force rises at kV, so the velocity grows like
    (kV / m) t^2 / 2 and leaves the band after sqrt(2 m vc / (kV)): the slip starts
    late by a time, and the period is long by an amount, proportional to sqrt(vc)
    (ratio sqrt(10) per decade). With Tc at breakaway the period error is the same
    O(dt) for every vc up to 1e-3.
    """
    m, k, V, Tc, Ts, dt = 1.0, 4 * math.pi**2, 0.1, 1.0, 1.5, 1e-4
    P, _ = stick_slip_exact(m, k, V, Tc, Ts)

    def period_error(vc, breakaway):
        r = simulate(spring_mass(m, k), Karnopp(Tc, Ts, vc), 6.0, dt=dt,
                     inputs={"drive_rate": V}, x0=[Ts / k, 0.0, 0.0], breakaway=breakaway)
        starts = np.flatnonzero(np.diff(r.stuck.astype(int)) == -1) + 1
        return np.mean(np.diff(r.t[starts])) - P

    literal = np.array([period_error(vc, "stiction") for vc in (1e-3, 1e-4, 1e-5)])
    assert np.all(literal > 0)
    np.testing.assert_allclose(literal[:-1] / literal[1:], math.sqrt(10), rtol=0.1)
    default = [period_error(vc, "coulomb") for vc in (1e-3, 1e-5)]
    assert default[0] == default[1] and abs(default[0]) < dt


# ----------------------------------------------------------------- API and results


def test_result_api_windows_plot_and_timeresponse():
    law = Karnopp(1.0, 1.5, 1e-9)
    r = simulate(spring_mass(), law, 2.0, dt=1e-3, inputs={"drive_rate": 0.1}, states=True)
    assert isinstance(r, SimulationResult)
    assert r.t.shape == (2000,) and r.states.shape == (2000, 3)
    assert r.t[-1] == pytest.approx(1.999)
    assert set(r.outputs) == {"position", "velocity", "spring_force"}
    assert r["velocity"] is r.velocity
    np.testing.assert_allclose(r["spring_force"], 4 * math.pi**2 * (r.states[:, 0]
                                                                    - r.states[:, 1]))
    win = (r.t >= 0.5) & (r.t < 1.5)
    x = r["position"][win]
    assert r.peak_to_peak("position", 0.5, 1.5) == x.max() - x.min()
    assert r.max_abs("friction", 0.5, 1.5) == np.abs(r.friction[win]).max()
    assert r.stuck_fraction(0.5, 1.5) == r.stuck[win].mean()
    assert 0.0 < r.stuck_fraction() < 1.0
    np.testing.assert_array_equal(r.inputs["drive_rate"], 0.1)
    fig = r.plot()
    assert len(fig.axes) == 4
    fig = r.plot(["velocity"], scale={"velocity": (1e3, "mm/s")})
    assert fig.axes[0].get_ylabel() == "velocity\n[mm/s]"
    tr = r.to_timeresponse()
    assert isinstance(tr, ct.TimeResponseData)
    np.testing.assert_array_equal(tr.outputs[1], r.velocity)
    np.testing.assert_array_equal(tr.inputs[0], r.friction)
    assert tr.input_labels == ["friction", "drive_rate"]
    with pytest.raises(ValueError, match="no samples"):
        r.peak_to_peak("position", 5.0, 6.0)
    with pytest.raises(ValueError, match="no signal named 'nope'"):
        r.max_abs("nope")
    with pytest.raises(ValueError, match="no signal named 'nope'"):
        r.plot(["velocity", "nope"])


def test_input_forms_agree():
    """Constant, array of n or n + 1 samples and callable give the same run."""
    P, law, dt = mass(), Karnopp(1.0, 1.5, 1e-9), 1e-3
    n = 500
    t = np.arange(n + 1) * dt
    f = 1.2 + np.sin(7 * t)
    a = simulate(P, law, n * dt, dt=dt, inputs={"force": lambda tt: 1.2 + np.sin(7 * tt)})
    b = simulate(P, law, n * dt, dt=dt, inputs={"force": f})
    c = simulate(P, law, n * dt, dt=dt, inputs={"force": f[:n]})
    np.testing.assert_array_equal(a.velocity, b.velocity)
    np.testing.assert_array_equal(a.velocity[:-1], c.velocity[:-1])
    d = simulate(P, law, n * dt, dt=dt, inputs={"force": 1.2})
    e = simulate(P, law, n * dt, dt=dt, inputs={"force": lambda tt: 1.2})
    np.testing.assert_array_equal(d.velocity, e.velocity)


# a coarse step on purpose: the test checks determinism, which holds at any step
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_deterministic_with_seeded_gaussian_dither():
    """The same call twice gives bitwise equal arrays (the dither is seeded)."""
    P, law = mass(), Karnopp(1.0, 1.5, 1e-9)
    d = Dither(2.0, 50.0, "gaussian", seed=7, ramp=0.1)
    runs = [simulate(P, law, 1.0, dt=1e-3, inputs={"force": d}) for _ in range(2)]
    runs.append(simulate(P, law, 1.0, dt=1e-3, inputs={"force": Dither(2.0, 50.0, "gaussian",
                                                                     seed=7, ramp=0.1)}))
    for r in runs[1:]:
        for a, b in ((r.velocity, runs[0].velocity), (r.friction, runs[0].friction),
                     (r.stuck, runs[0].stuck), (r["position"], runs[0]["position"])):
            assert a.tobytes() == b.tobytes()


def test_batch_matches_single_runs_bitwise_and_summary():
    P = spring_mass()
    laws = [Karnopp(1.0, Ts, 1e-9) for Ts in (1.0, 1.2, 1.5)]
    cases = [{"friction": law, "inputs": {"drive_rate": V}}
             for law in laws for V in (0.05, 0.1)]
    cases.append({"inputs": {"drive_rate": 0.2}, "x0": [0.01, 0.0, 0.0]})
    default = Karnopp(1.0, 1.3, 1e-9)
    res = simulate_batch(P, cases, 2.0, dt=1e-3, workers=2, friction=default)
    assert len(res) == len(cases)
    for case, r in zip(cases, res, strict=True):
        s = simulate(P, case.get("friction", default), 2.0, dt=1e-3, inputs=case["inputs"],
                     x0=case.get("x0"))
        assert r.velocity.tobytes() == s.velocity.tobytes()
        assert r.outputs["spring_force"].tobytes() == s.outputs["spring_force"].tobytes()
    summ = simulate_batch(P, cases, 2.0, dt=1e-3, friction=default, summary=(1.0, 2.0))
    assert isinstance(summ, BatchSummary)
    for c, r in enumerate(res):
        assert summ.peak_to_peak("spring_force")[c] == r.peak_to_peak("spring_force", 1.0, 2.0)
        assert summ.max_abs("velocity")[c] == r.max_abs("velocity", 1.0, 2.0)
        assert summ.max_abs("friction")[c] == r.max_abs("friction", 1.0, 2.0)
        assert summ.stuck_fraction[c] == r.stuck_fraction(1.0, 2.0)
        w = r.stuck[(r.t >= 1.0) & (r.t < 2.0)].astype(int)
        edges = np.diff(np.concatenate(([0], w, [0])))
        longest = (np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).max(initial=0)
        assert summ.longest_stuck[c] == pytest.approx(longest * 1e-3, rel=1e-12)
    assert summ.longest_stuck.max() > 0.1 and summ.t_start == 1.0 and summ.t_end == 2.0


def test_batch_states_and_one_worker_agree_with_two():
    P = spring_mass()
    law = Karnopp(1.0, 1.5, 1e-9)
    cases = [{"inputs": {"drive_rate": V}} for V in (0.05, 0.1, 0.2)]
    one = simulate_batch(P, cases, 1.0, dt=1e-3, workers=1, friction=law, states=True)
    two = simulate_batch(P, cases, 1.0, dt=1e-3, workers=2, friction=law, states=True)
    for a, b, case in zip(one, two, cases, strict=True):
        assert a.states.tobytes() == b.states.tobytes()
        s = simulate(P, law, 1.0, dt=1e-3, inputs=case["inputs"], states=True)
        assert s.states.tobytes() == a.states.tobytes()
        assert a.states.shape == (1000, 3)


def test_discretisation_cache_keeps_plants_apart():
    """Same matrices under another name or another dt are not confused."""
    a, b = mass(), mass()
    b.name = "other"
    ra = simulate(a, Karnopp(1.0, 1.5, 1e-9), 0.1, dt=1e-3, inputs={"force": 2.0})
    rb = simulate(b, Karnopp(1.0, 1.5, 1e-9), 0.1, dt=2e-3, inputs={"force": 2.0})
    assert ra.name == "mass" and rb.name == "other"
    assert rb.t.size == 50 and rb.velocity[1] == pytest.approx(2 * ra.velocity[1], rel=1e-12)


def test_divergence_reports_time_and_state():
    """An unstable plant is refused unless asked for; run anyway, it stops with
    DivergenceError naming the state and the time."""
    P = ct.ss([[1.0, 0.0], [0.0, 0.0]], [[0.0, 1.0], [1.0, 0.0]], [[0.0, 1.0]], 0.0,
              inputs=["friction", "push"], outputs=["velocity"], states=["runaway", "v"])
    with pytest.raises(ValueError, match="unstable: eigenvalue 1\\+0j") as info:
        simulate(P, Karnopp(1.0, 1.0, 1e-9), 100.0, dt=0.01, inputs={"push": 1.0})
    assert info.value.parameter == "plant"
    with pytest.raises(DivergenceError, match=r"state 0 \('runaway'\).*t = 6\d\.\d+ s"):
        simulate(P, Karnopp(1.0, 1.0, 1e-9), 100.0, dt=0.01, inputs={"push": 1.0},
                 allow_unstable=True)
    with pytest.raises(DivergenceError, match="cases\\[1\\]"):
        simulate_batch(P, [{"inputs": {"push": 0.0}}, {"inputs": {"push": 1.0}}], 100.0,
                       dt=0.01, friction=Karnopp(1.0, 1.0, 1e-9), allow_unstable=True)


# ----------------------------------------------------------------- bad input


def _bad_plants():
    law = Karnopp(1.0, 1.5, 1e-6)
    ok = mass()
    return law, ok, [
        (ct.ss(ok.A, ok.B, ok.C, ok.D, inputs=["torque", "force"],
               outputs=["position", "velocity"]), "friction"),
        (ct.ss(ok.A, ok.B, ok.C, ok.D, inputs=["friction", "force"],
               outputs=["position", "rate"]), "velocity"),
        (ct.ss(ok.A, ok.B, ok.C, [[0, 0], [0.1, 0]], inputs=["friction", "force"],
               outputs=["position", "velocity"]), r"D\['velocity', 'friction'\]"),
        (ct.ss([[0, 1], [0, np.nan]], ok.B, ok.C, ok.D, inputs=["friction", "force"],
               outputs=["position", "velocity"]), "plant.A must be finite"),
        (ct.ss(ok.A, ok.B, ok.C, ok.D, 0.01, inputs=["friction", "force"],
               outputs=["position", "velocity"]), "continuous"),
        (ct.tf([1], [1, 1]), "StateSpace"),
        (ct.ss(ok.A, -ok.B, ok.C, ok.D, inputs=["friction", "force"],
               outputs=["position", "velocity"]), "Cv Bdf"),
    ]


@pytest.mark.parametrize("k", range(7))
def test_bad_plants_rejected(k):
    law, _, bad = _bad_plants()
    plant, msg = bad[k]
    with pytest.raises(ValueError, match=msg):
        simulate(plant, law, 1.0, dt=1e-3)


@pytest.mark.parametrize("kwargs, msg", [
    (dict(dt=0.0), "dt must be > 0"),
    (dict(dt=-1e-3), "dt must be > 0"),
    (dict(duration=1e-4), "duration must be >= dt"),
    (dict(inputs={"force": Dither(1.0, 200.0)}), r"inputs\['force'\].*8"),
    (dict(inputs={"force": np.ones(7)}), r"inputs\['force'\].*length"),
    (dict(inputs={"thrust": 1.0}), "unknown input name 'thrust'"),
    (dict(inputs={"friction": 1.0}), "unknown input name 'friction'"),
    (dict(inputs={"force": np.full(1000, np.nan)}), "finite"),
    (dict(inputs={"force": lambda t: np.ones(3)}), "vectorised"),
    (dict(x0=[0.0, 1.0, 2.0]), r"x0 must have shape \(2,\)"),
    (dict(x0=[0.0, np.inf]), "x0 must be finite"),
    (dict(breakaway="static"), "breakaway must be one of"),
    (dict(bound=0.0), "bound must be > 0"),
])
# a coarse step on purpose: the test checks bad input, whatever the step
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_bad_arguments_rejected(kwargs, msg):
    args = dict(plant=mass(), friction=Karnopp(1.0, 1.5, 1e-6), duration=1.0, dt=1e-3)
    args.update(kwargs)
    with pytest.raises(ValueError, match=msg):
        simulate(**args)


@pytest.mark.parametrize("kw, msg", [(dict(Tc=1.0, Ts=0.9, vc=1e-6), "Ts must be >= Tc"),
                                     (dict(Tc=1.0, Ts=1.5, vc=0.0), "vc must be > 0"),
                                     (dict(Tc=1.0, Ts=1.5, vc=-1.0), "vc must be > 0")])
def test_bad_law_rejected(kw, msg):
    with pytest.raises(ValueError, match=msg):
        Karnopp(**kw)


def test_bad_batch_arguments():
    P, law = mass(), Karnopp(1.0, 1.5, 1e-6)
    with pytest.raises(ValueError, match="cases must be a non-empty sequence"):
        simulate_batch(P, [], 1.0, dt=1e-3, friction=law)
    with pytest.raises(ValueError, match=r"cases\[0\] has unknown keys \['rate'\]"):
        simulate_batch(P, [{"rate": 1.0}], 1.0, dt=1e-3, friction=law)
    with pytest.raises(ValueError, match=r"cases\[0\] has no 'friction'"):
        simulate_batch(P, [{}], 1.0, dt=1e-3)
    with pytest.raises(ValueError, match=r"cases\[1\]: inputs\['force'\]"):
        simulate_batch(P, [{}, {"inputs": {"force": np.ones(3)}}], 1.0, dt=1e-3, friction=law)
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        simulate_batch(P, [{}], 1.0, dt=1e-3, friction=law, workers=0)
    with pytest.raises(TypeError, match="friction must be a toolkit.friction.karnopp.Karnopp"):
        simulate(P, (1.0, 1.5, 1e-6), 1.0, dt=1e-3)


def test_rate_by_name_is_the_rate_input_bitwise():
    """``rate=`` is ``inputs={"rate": ...}`` in simulate, simulate_batch and simulate_law;
    both at once, an unknown keyword or a positional option are refused by name."""
    from toolkit.errors import ParameterError, ParameterTypeError
    from toolkit.friction.laws import Stribeck
    from toolkit.simulation.simulate_laws import simulate_law

    P, law = spring_mass(), Karnopp(1.0, 1.5, 1e-6)
    P = ct.ss(P.A, P.B, P.C, P.D, inputs=["friction", "rate"],
              outputs=["position", "velocity", "spring_force"])
    by_inputs = simulate(P, law, 2.0, dt=1e-3, inputs={"rate": 0.1})
    by_name = simulate(P, law, 2.0, dt=1e-3, rate=0.1)
    np.testing.assert_array_equal(by_inputs.velocity, by_name.velocity)
    runs = simulate_batch(P, [{}, {"friction": Karnopp(0.5, 0.6, 1e-6)}], 2.0, dt=1e-3,
                          friction=law, rate=0.1)
    np.testing.assert_array_equal(runs[0].velocity, by_name.velocity)
    s = Stribeck(1.0, 1.5, 1e-2)
    np.testing.assert_array_equal(simulate_law(P, s, 1.0, dt=1e-3, rate=0.1).velocity,
                                  simulate_law(P, s, 1.0, dt=1e-3, inputs={"rate": 0.1}).velocity)
    with pytest.raises(ParameterError) as e:
        simulate(P, law, 2.0, dt=1e-3, inputs={"rate": 0.1}, rate=0.1)
    assert e.value.parameter == "rate"
    with pytest.raises(ParameterError, match=r"cases\[0\]: the rate is given twice"):
        simulate_batch(P, [{"inputs": {"rate": 0.2}}], 2.0, dt=1e-3, friction=law, rate=0.1)
    with pytest.raises(ParameterError) as e:
        simulate(P, law, 2.0, dt=1e-3, rte=0.1)
    assert e.value.parameter == "rte"
    with pytest.raises(ParameterTypeError, match="pass the others by name"):
        simulate(P, law, 2.0, 1e-3)
