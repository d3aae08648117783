"""Invariants of the friction step over random stable plants and laws (hypothesis).

Each example draws a random stable plant (A = S - (L L^T + a I), S skew: every
eigenvalue has real part <= -a), a friction column b with the velocity row c chosen so
that c b > 0 (the friction acts on the velocity it reads), a random exogenous input
(constant + sine, with feedthrough into the velocity), a random law and step. The
properties hold exactly, step by step, whatever the plant:

- |T| <= Ts;
- T v <= 0 at every step with |v| > vc that does not reach zero (sliding);
- a stuck step gives exactly zero velocity at the next sample;
- the friction impulse opposes the velocity it leaves: T_i v_{i+1} <= 0, so the
  friction's implicit work sum T_i v_{i+1} dt is <= 0;
- the trapezoidal work sum T_i (v_i + v_{i+1}) / 2 dt is <= 0 up to the only positive
  terms the law allows: a step that ends stuck (the holding torque may point along the
  velocity it has just brought to rest, |T v_i| <= Ts |v_i|) or leaves the band
  (|v_i| <= vc);
- no sliding step carries the velocity across zero (never jumps over the band).
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.lazy import ct
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate


def random_plant(seed, n, feedthrough):
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(n, n))
    S = S - S.T
    L = rng.normal(size=(n, n)) / np.sqrt(n)
    A = S - (L @ L.T + 0.2 * np.eye(n))
    b = rng.normal(size=n)
    c = b + 0.3 * rng.normal(size=n)
    if c @ b <= 0.1 * (b @ b):
        c = b
    e = rng.normal(size=n)
    C = np.vstack([c, rng.normal(size=n)])
    D = np.array([[0.0, feedthrough], [rng.normal(), rng.normal()]])
    return ct.ss(A, np.column_stack([b, e]), C, D, inputs=["friction", "drive"],
                 outputs=["velocity", "other"])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 6),
       Tc=st.floats(0.05, 2.0), ratio=st.floats(1.0, 2.0),
       log_vc=st.floats(-9.0, -2.0), dt=st.sampled_from([1e-3, 2e-3, 5e-3, 1e-2]),
       bias=st.floats(-3.0, 3.0), amp=st.floats(0.0, 3.0), freq=st.floats(0.1, 5.0),
       feedthrough=st.floats(-0.5, 0.5), breakaway=st.sampled_from(["coulomb", "stiction"]))
def test_law_invariants_on_random_stable_plants(seed, n, Tc, ratio, log_vc, dt, bias, amp,
                                                freq, feedthrough, breakaway):
    plant = random_plant(seed, n, feedthrough)
    law = Karnopp(Tc, ratio * Tc, 10.0**log_vc)
    x0 = np.random.default_rng(seed + 1).normal(size=n)

    def drive(t):
        return bias + amp * np.sin(2 * np.pi * freq * t)

    r = simulate(plant, law, 2.0, dt=dt, inputs={"drive": drive}, x0=x0, breakaway=breakaway)
    T, v, s = r.friction, r.velocity, r.stuck
    Ti, vi, vn = T[:-1], v[:-1], v[1:]

    assert np.all(np.abs(T) <= law.Ts)
    sliding = (np.abs(vi) > law.vc) & (vi * vn > 0)
    assert np.all(Ti[sliding] * vi[sliding] <= 0)
    assert np.all(Ti[sliding] == -law.Tc * np.sign(vi[sliding]))
    assert np.all(vn[s[:-1]] == 0.0)
    assert np.all(Ti * vn <= 0)
    assert np.sum(Ti * vn) * dt <= 0
    # a sign change of the velocity happens only through the band branch (breakaway),
    # whose friction opposes the new direction: never a sliding step
    crossing = vi * vn < 0
    assert np.all(Ti[crossing] * vn[crossing] < 0)
    assert not np.any(crossing & sliding)
    work = Ti * (vi + vn) / 2 * dt
    allowed = (s[:-1] | (np.abs(vi) <= law.vc)) & (work > 0)
    assert np.sum(work[~allowed]) <= 0
    assert np.all(work[allowed] <= law.Ts * np.abs(vi[allowed]) * dt / 2)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 5))
def test_same_call_twice_is_bitwise_equal(seed, n):
    plant = random_plant(seed, n, 0.1)
    law = Karnopp(0.5, 0.7, 1e-6)
    runs = [simulate(plant, law, 1.0, dt=1e-3, inputs={"drive": lambda t: 1.0 + np.sin(3 * t)},
                     x0=np.ones(n)) for _ in range(2)]
    for a, b in ((runs[0].velocity, runs[1].velocity), (runs[0].friction, runs[1].friction),
                 (runs[0]["other"], runs[1]["other"])):
        assert a.tobytes() == b.tobytes()
