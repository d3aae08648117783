"""The stored trace gathered in blocks of records is bitwise the per-step one.

The Karnopp loops keep a block of :data:`~toolkit.simulation.kernel.RECORD_BLOCK`
samples as contiguous records (:func:`toolkit.simulation.kernel.record_sample`) and
write them to the output arrays a block at a time, past the cache
(:func:`toolkit.simulation.kernel.flush_records`). Every sample must be the one that
:func:`~toolkit.simulation.kernel.step_outputs` and
:func:`~toolkit.simulation.kernel.store_sample` write step by step (exact equality: the
same operations in the same order), across block boundaries, for a partial last block,
with the velocity a row of the outputs or an array of its own.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from tests.lazy import ct


@functools.cache
def _drive():
    """A compiled loop writing the same samples both ways (compiled on first use)."""
    from numba import njit

    from toolkit.simulation import kernel as K

    @njit
    def drive(Z, Vs, T1s, Tis, Tds, Ss, Us, n, dyf, iv, per_step, blocks, rec, sb):
        Y, V, T, TD, S, UO = per_step
        Yb, Vb, Tb, TDb, Sb, UOb = blocks
        y = np.empty(dyf.shape[0])
        x = np.zeros(n)
        X = np.empty((1, n))
        c = 0
        cs = 0
        cb = 0
        for i in range(Z.shape[0]):
            K.step_outputs(Z[i], n, dyf, iv, Vs[i], T1s[i], y)
            c = K.store_sample(c, 1, y, Vs[i], Tis[i], Tds[i], Ss[i], Us[i], x, Y, V, T, TD,
                               S, X, UO)
            cb = K.record_sample(rec, sb, cb, Z[i], Vs[i], T1s[i], Tis[i], Tds[i], Ss[i],
                                 Us[i])
            if cb == rec.shape[0]:
                K.flush_records(rec, sb, cb, cs, n, dyf, iv, Yb, Vb, Tb, TDb, Sb, UOb)
                cs += cb
                cb = 0
        K.flush_records(rec, sb, cb, cs, n, dyf, iv, Yb, Vb, Tb, TDb, Sb, UOb)
        K._store_fence()

    return drive


def _outputs(p, m, N, iv, shared):
    """Output arrays as the simulator lays them out (``V`` a row of ``Y`` when shared)."""
    F = np.full((p + 2, N), np.nan)
    V = F[iv] if shared else np.full(N, np.nan)
    return (F[:p], V, F[p], F[p + 1], np.zeros(N, dtype=np.bool_), np.full((m, N), np.nan))


@pytest.mark.slow  # compiling the driving loop: 4-8 s
@pytest.mark.parametrize("shared", [True, False])
@pytest.mark.parametrize("extra", [0, 1, 37])
def test_records_equal_the_per_step_samples(shared, extra):
    from toolkit.simulation import kernel as K

    n, p, m, iv = 5, 3, 2, 1
    R = n + 1 + p + 3  # rounded up as the stacked product's rows are
    N = 2 * K.RECORD_BLOCK + extra
    rng = np.random.default_rng(11)
    Z = rng.standard_normal((N, R)) * 10.0 ** rng.integers(-12, 3, (N, R))
    Z[::7, n + 1] = -0.0  # signed zeros stay what they are
    Vs, T1s, Tds = (rng.standard_normal(N) for _ in range(3))
    Tis = np.where(rng.random(N) < 0.1, rng.standard_normal(N), T1s)  # events: T1 != T
    Ss = rng.random(N) < 0.3
    Us = rng.standard_normal((N, m))
    dyf = np.array([0.0, 2.5, -1e-7])
    per_step = _outputs(p, m, N, iv, shared)
    blocks = _outputs(p, m, N, iv, shared)
    rec = np.empty((K.RECORD_BLOCK, K.record_width(R, m)))
    _drive()(Z, Vs, T1s, Tis, Tds, Ss, Us, n, dyf, iv, per_step, blocks, rec,
             np.empty(K.RECORD_BLOCK, dtype=np.bool_))
    for a, b in zip(per_step, blocks, strict=True):
        assert a.tobytes() == b.tobytes()  # bitwise, signed zeros included
    assert not np.isnan(blocks[0]).any()  # every sample written


def test_a_trace_is_the_start_of_a_longer_one():
    """A run's samples do not depend on where its blocks of records end: a run of many
    blocks and a partial one is bitwise the start of a longer run, with the events
    located and at the step boundaries, on a stick-slipping axis of its own (a mass
    pulled through a spring at a constant rate)."""
    from toolkit.friction.karnopp import Karnopp
    from toolkit.simulation import kernel as K
    from toolkit.simulation.simulator import simulate

    k, mass = 100.0, 1.0  # N m/rad, kg m^2: a stick-slip period of about 1 s below
    plant = ct.ss([[0.0, -1.0], [k / mass, 0.0]], [[0.0, 1.0], [1.0 / mass, 0.0]],
                  [[0.0, 1.0], [k, 0.0]], 0, inputs=["friction", "rate"],
                  outputs=["velocity", "spring_torque"])
    law = Karnopp(Tc=1.0, Ts=1.5, vc=1e-6)
    dt = 1e-3
    short_n = 40 * K.RECORD_BLOCK + 11
    for events in (True, False):
        short, long = (simulate(plant, law, steps * dt, dt=dt, inputs={"rate": 0.01},
                                events=events, states=True)
                       for steps in (short_n, 50 * K.RECORD_BLOCK + 3))
        assert short.t.size == short_n
        assert short.stuck.any() and not short.stuck.all()  # it sticks and slips
        for name, v in short.outputs.items():
            assert v.tobytes() == long.outputs[name][:short_n].tobytes()
        for name in ("velocity", "friction", "applied", "stuck", "states"):
            assert getattr(short, name).tobytes() == getattr(long, name)[:short_n].tobytes()
        assert short.inputs["rate"].tobytes() == long.inputs["rate"][:short_n].tobytes()
