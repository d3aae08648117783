"""Closed loops as rank-one updates of one eigendecomposition, against dense eigenvalue
problems of every closed loop.

Both compute eigenvalues of the same matrices, so they agree to rounding: 1e-10 of the
spectral radius for the poles (a dense solve of these lightly damped, non-normal
matrices moves its eigenvalues by about 1e-12 of it), and 1e-9 relative for the design's
slowest decay and start-up transient, the figures the design reads.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from tests.example_axes import AXIS_34M
from toolkit.core.units import MDEG
from toolkit.design.engine import PredictionEngine
from toolkit.linear.averaged import as_loop, exogenous_vector
from toolkit.linear.rankone import RankOneLoops
from toolkit.models.examples import gbt_with_modes, two_mass
from toolkit.models.telescope import from_toml


def _chain(n_masses=12, seed=3):
    """A chain of masses and springs with light damping and a velocity feedback: not the
    GBT model, lightly damped and non-normal."""
    rng = np.random.default_rng(seed)
    m = rng.uniform(0.5, 2.0, n_masses)
    k = rng.uniform(50.0, 500.0, n_masses)
    c = 0.01 * k
    n = 2 * n_masses
    A = np.zeros((n, n))
    A[:n_masses, n_masses:] = np.eye(n_masses)
    # springs and dampers between neighbours, mass 0 also to the ground
    K = np.diag(k + np.r_[k[1:], 0.0]) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    Cd = np.diag(c + np.r_[c[1:], 0.0]) - np.diag(c[1:], 1) - np.diag(c[1:], -1)
    A[n_masses:, :n_masses] = -K / m[:, None]
    A[n_masses:, n_masses:] = -Cd / m[:, None]
    b = np.zeros(n)
    b[n_masses] = 1.0 / m[0]
    cvec = np.zeros(n)
    cvec[n_masses] = 1.0
    return A, b, cvec


def _matched(mu, lam):
    D = np.abs(mu[:, None] - lam[None, :])
    r, c = linear_sum_assignment(D)
    return D[r, c].max()


@pytest.mark.parametrize("case", ["chain", "two_mass", "gbt_with_modes"])
def test_poles_equal_dense_eigenvalues(case):
    if case == "chain":
        A, b, c = _chain()
        gains = [-1e-2, -1.0, -30.0, 5.0]
    else:
        plant = two_mass() if case == "two_mass" else gbt_with_modes(n_states=96).plant
        loop = as_loop(plant)
        A, b, c = loop.A, loop.B[:, loop.i_f], loop.C[loop.o_v]
        gains = -np.geomspace(1e-3, 1e4 if case == "two_mass" else 1e7, 9)
    fam = RankOneLoops(A, b, c)
    assert fam.usable
    for k in gains:
        mu = fam.poles(k)
        assert mu is not None
        lam = np.linalg.eigvals(A + k * np.outer(b, c))
        assert _matched(mu, lam) <= 1e-10 * np.abs(lam).max()


def test_refuses_a_defective_matrix():
    # a Jordan block: no eigenvector basis; the callers then solve dense problems
    A = np.array([[-1.0, 1.0], [0.0, -1.0]])
    assert not RankOneLoops(A, np.ones(2), np.ones(2)).usable


def _disabled(loop):
    class Off:
        usable = False

        def poles(self, k):
            return None

    loop.memo.clear()
    loop.memo["rank_one"] = Off()


def test_a_gain_that_does_not_settle_is_refused():
    # gains 1e7 apart from the loop's scale: the roots' offsets cannot be resolved to
    # 1e-14 and the callers fall back to the dense problem
    loop = as_loop(two_mass())
    fam = RankOneLoops(loop.A, loop.B[:, loop.i_f], loop.C[loop.o_v])
    assert fam.poles(-1e7) is None


@pytest.mark.slow
@pytest.mark.parametrize("case", ["34m", "gbt_with_modes"])
def test_design_decay_and_transient_equal_the_dense_path(case, tmp_path, monkeypatch):
    # the design takes the rank-one path from 32 states; the 16-state axis is made to
    # take it too, so that the method is checked on an axis that is not the GBT model
    import toolkit.design.engine as engine

    monkeypatch.setattr(engine, "_RANK_ONE_FROM", 2)
    if case == "34m":
        path = tmp_path / "axis.toml"
        path.write_text(AXIS_34M)
        plant = from_toml(path).plant
    else:
        plant = gbt_with_modes(n_states=80).plant
    loop = as_loop(plant)
    u = exogenous_vector(loop, rate=0.3 * MDEG)
    eng = PredictionEngine(loop, Tc=1.0, Ts=1.3, u=u, frequencies=np.array([20.0]),
                           waveform="sine")
    # negative gains damp the slow loop; positive ones (negative damping) make it
    # unstable, where the transient is infinite when the outputs see the unstable mode
    ks = np.r_[-np.geomspace(1e-2, 1e6, 12), np.geomspace(1e5, 1e9, 5)]
    fast_decay = eng.slowest_decay(ks)
    fast_peak = eng.start_transient(ks, t0=0.0, t1=30.0)
    assert isinstance(loop.memo["rank_one"], RankOneLoops) and loop.memo["rank_one"].usable
    _disabled(loop)
    dense_decay = eng.slowest_decay(ks)
    dense_peak = eng.start_transient(ks, t0=0.0, t1=30.0)
    assert np.all(np.isfinite(dense_peak[:12])) and np.all(dense_peak[:12] > 0)
    assert np.isinf(dense_peak[12:]).any()
    np.testing.assert_allclose(fast_decay, dense_decay, rtol=1e-9, atol=0.0)
    np.testing.assert_allclose(fast_peak, dense_peak, rtol=1e-9, atol=0.0)


def test_small_loops_keep_the_dense_problem(tmp_path):
    path = tmp_path / "axis.toml"
    path.write_text(AXIS_34M)
    loop = as_loop(from_toml(path).plant)
    eng = PredictionEngine(loop, Tc=1.0, Ts=1.3, u=np.zeros(len(loop.inputs)),
                           frequencies=np.array([20.0]), waveform="sine")
    eng.slowest_decay([-10.0])
    assert not loop.memo["rank_one"].usable



def _unpaired(fam):
    """The same family with every root iterated on its own (no conjugate pairs)."""
    import copy

    other = copy.copy(fam)
    other.partner = np.full(fam.n, -1, dtype=np.int64)
    other.follower = np.zeros(fam.n, dtype=np.bool_)
    other._sums, other._offsets = None, {}
    return other


@pytest.mark.parametrize("case", ["chain", "gbt_with_modes"])
def test_conjugate_pairs_halve_the_work_and_split_onto_the_real_axis(case):
    # the eigensolver's conjugate eigenvectors are exact, the inverse basis's rows only
    # to rounding: the family makes them exact, so every complex pole pairs up; a pair of
    # slow poles that a large gain pulls onto the real axis is split and its two real
    # roots found on their own. Roots and modal factors equal those found without
    # pairs to rounding (1e-10 of the spectral radius, 1e-9 of the largest factor)
    if case == "chain":
        A, b, c = _chain()
        gains = -np.geomspace(1e-2, 1e3, 12)
    else:
        loop = as_loop(gbt_with_modes(n_states=96).plant)
        A, b, c = loop.A, loop.B[:, loop.i_f], loop.C[loop.o_v]
        gains = -np.geomspace(1e2, 1e8, 12)
    fam = RankOneLoops(A, b, c)
    assert fam.usable
    lam = fam.lam
    assert fam.follower.sum() == np.sum(lam.imag < 0)  # every pair
    ref = _unpaired(fam)
    rng = np.random.default_rng(1)
    C, x = rng.standard_normal((2, fam.n)), rng.standard_normal(fam.n)
    split = 0
    for k in gains:
        mu, mu0 = fam.poles(k), ref.poles(k)
        assert mu is not None and mu0 is not None
        radius = np.abs(mu0).max()
        assert _matched(mu, mu0) <= 1e-10 * radius
        dense = np.linalg.eigvals(A + k * np.outer(b, c))
        assert _matched(mu, dense) <= 1e-10 * np.abs(dense).max()
        split += int(fam.pairs_at(mu)[1].sum() < fam.follower.sum())
        # the modal factors, matched root by root
        cv, wx = fam.modes(k, mu, C, x)
        cv0, wx0 = ref.modes(k, mu0, C, x)
        j = np.abs(mu[:, None] - mu0[None, :]).argmin(axis=1)
        top = np.abs(cv0 * wx0[None, :]).max()
        assert np.abs(cv * wx[None, :] - (cv0 * wx0[None, :])[:, j]).max() <= 1e-9 * top
    assert split > 0  # the gains reach the split of a pair
