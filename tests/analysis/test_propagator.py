"""The reusable propagator of a large affine flow (one eigendecomposition for every
duration) against the matrix exponential of each duration, and the exact orbit's
return-map Jacobian built from it against the one built from matrix exponentials. The
looser forms of the Newton steps (``rough``: the held block of a stick flow, defective
at zero) agree with the exponential to 1e-10 of the largest entry; an orbit found with
them, to 1e-9 in its period, amplitude and peak-to-peak outputs.

Both are e^{M t} in double precision: they agree to about 1e-16 times the eigenvector
basis's condition (1e4 here) times the growth of the squarings, within 1e-10 of the
largest entry for one phase and 1e-9 for a product of a few phases. The orbit found
(period, amplitude, peak-to-peak outputs) agrees to 1e-9 relative, the multipliers to
1e-9 of the spectral radius (the small ones are the least well-conditioned figures of
the search: they move by about 1e-12 of it under any change at rounding level).
"""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.analysis.orbit import Flow, expm


def _chain(n_masses, seed=7):
    # masses and springs, lightly damped, velocity feedback at the first mass: not GBT
    rng = np.random.default_rng(seed)
    m = rng.uniform(0.5, 2.0, n_masses)
    k = rng.uniform(50.0, 500.0, n_masses)
    c = 0.01 * k
    K = np.diag(k + np.r_[k[1:], 0.0]) - np.diag(k[1:], 1) - np.diag(k[1:], -1)
    Cd = np.diag(c + np.r_[c[1:], 0.0]) - np.diag(c[1:], 1) - np.diag(c[1:], -1)
    n = 2 * n_masses
    A = np.zeros((n, n))
    A[:n_masses, n_masses:] = np.eye(n_masses)
    A[n_masses:, :n_masses] = -K / m[:, None]
    A[n_masses:, n_masses:] = -Cd / m[:, None]
    A[n_masses, n_masses] -= 5.0
    return A, rng.standard_normal(n)


@pytest.mark.parametrize("n_masses", [40, 60])
def test_propagator_equals_the_matrix_exponential(n_masses):
    A, w = _chain(n_masses)
    flow = Flow(A, w, np.ones((1, A.shape[0] + 1)), 0.01)
    assert flow._modal() is not None  # the large flow propagates by its modes
    assert flow._modal()[4] is not None  # in the real modal basis
    for t in (1e-3, 0.37, 5.0, 40.0):
        E = flow.propagator(t)
        ref = expm(flow.M * t)
        assert np.abs(E - ref).max() <= 1e-10 * np.abs(ref).max()


def test_a_defective_flow_keeps_the_matrix_exponential():
    # a held velocity: A with a Jordan block at 0 (the stick phase's structure)
    n = 70
    A = np.diag(np.full(n, -1.0))
    A[0, 0] = A[1, 1] = 0.0
    A[0, 1] = 1.0
    flow = Flow(A, np.ones(n), np.ones((1, n + 1)), 0.01)
    assert flow._modal() is None
    np.testing.assert_array_equal(flow.propagator(2.0), expm(flow.M * 2.0))


def test_exact_jacobian_by_modes_equals_the_one_by_exponentials():
    from toolkit.analysis.hybrid import HybridLoop
    from toolkit.analysis.loops import loop_from_plant
    from toolkit.core.units import MDEG
    from toolkit.models.examples import gbt_with_modes

    model = gbt_with_modes(n_states=80)
    loop = loop_from_plant(model.plant, inputs={"rate": 0.3 * MDEG})
    Tc, Ts = model.friction.Tc, model.friction.Ts
    hyb = HybridLoop(loop, Tc=Tc, Ts=Ts)
    x = np.zeros(loop.n)
    segs = []
    side = 1
    for _ in range(4):
        end, x, sg = hyb.advance(x, side)
        segs += sg
        side = sg[-1].sign
    assert any(s.kind == "slip" for s in segs)
    J_modal = hyb.jacobian(segs)
    J_expm = hyb.jacobian(segs, modal=False)
    assert np.abs(J_modal - J_expm).max() <= 1e-9 * np.abs(J_expm).max()


def test_exact_orbit_equals_the_one_by_exponentials(monkeypatch):
    import toolkit.analysis.orbit as orbit
    from toolkit.analysis.limitcycle import predict_limit_cycle
    from toolkit.core.units import MDEG
    from toolkit.models.examples import gbt_with_modes

    model = gbt_with_modes(n_states=80)

    def run():
        return predict_limit_cycle(model.plant, model.friction, inputs={"rate": 0.3 * MDEG},
                                   method="exact")

    fast = run()
    monkeypatch.setattr(orbit, "_MODAL_COND", 0.0)  # no flow propagates by its modes
    ref = run()
    assert fast.exists and ref.exists
    for name in ("period", "amplitude", "stuck_fraction"):
        assert abs(getattr(fast, name) - getattr(ref, name)) <= 1e-9 * abs(getattr(ref, name))
    for k, v in ref.peak_to_peak.items():
        assert abs(fast.peak_to_peak[k] - v) <= 1e-9 * abs(v)
    mf, mr = np.asarray(fast.multipliers), np.asarray(ref.multipliers)
    assert mf.shape == mr.shape
    assert np.abs(np.sort(np.abs(mf)) - np.sort(np.abs(mr))).max() <= 1e-9 * np.abs(mr).max()


@pytest.mark.parametrize("n_masses", [70, 90])
def test_a_held_velocity_propagates_by_its_modes_and_a_small_block(n_masses):
    # the stick phase's flow of a chain that is not GBT: the velocity of the first mass
    # held (A_stick = P A, P the projection along the friction input onto v = 0) and a
    # position integrator on the held mass, so that A_stick is defective at zero
    from toolkit.analysis import _propagators as propagators

    A0, w = _chain(n_masses)
    n = A0.shape[0] + 1
    A = np.zeros((n, n))
    A[:-1, :-1] = A0
    A[-1, 0] = 1.0  # the integral of the first mass's position
    b = np.zeros(n)
    b[n_masses] = 1.0  # the friction acts on the first mass
    c = b.copy()  # the velocity it reads
    P = np.eye(n) - np.outer(b, c) / (c @ b)
    flow = Flow(P @ A, P @ np.append(w, 0.5), np.ones((1, n + 1)), 0.01)
    assert flow._modal() is None  # defective: no eigenvector basis
    held = flow._held()
    assert held is not None and 0 < held[6].shape[0] <= propagators.HELD_MAX
    np.testing.assert_array_equal(flow.propagator(2.0), expm(flow.M * 2.0))  # strict
    for t in (1e-3, 0.37, 5.0, 40.0):
        E = flow.propagator(t, rough=True)  # by the held form
        ref = expm(flow.M * t)
        assert not np.array_equal(E, ref)
        assert np.abs(E - ref).max() <= 1e-10 * np.abs(ref).max()


def test_a_flow_whose_near_zero_eigenvalues_are_not_apart_keeps_the_exponential():
    # eigenvalues spread evenly down to zero: no gap between a held block and the rest
    n = 140
    A = np.diag(-np.geomspace(1e-7, 1.0, n))
    A[0, 0] = A[1, 1] = 0.0
    A[0, 1] = 1.0
    flow = Flow(A, np.ones(n), np.ones((1, n + 1)), 0.01)
    assert flow._modal() is None and flow._held() is None
    np.testing.assert_array_equal(flow.propagator(2.0, rough=True), expm(flow.M * 2.0))


@pytest.mark.parametrize("held", [False, True])
def test_the_samples_of_a_large_phase_by_its_modes_equal_the_stepped_exponential(held):
    # a chain that is not GBT (141 states, above the size from which the samples are
    # drawn mode by mode), free or with the first mass's velocity held (the stick form)
    from toolkit.analysis.hybrid import sample_segment

    n_masses = 70
    A0, w = _chain(n_masses)
    n = A0.shape[0] + 1
    A = np.zeros((n, n))
    A[:-1, :-1] = A0
    A[-1, 0] = 1.0
    w = np.append(w, 0.5)
    b = np.zeros(n)
    b[n_masses] = 1.0
    if held:
        P = np.eye(n) - np.outer(b, b)
        A, w = P @ A, P @ w
    else:
        A[-1, -1] = -0.3  # a leaky integral: no eigenvalue at zero
    flow = Flow(A, w, np.ones((1, n + 1)), 0.01)
    assert flow.sample_form() is not None
    x0 = np.random.default_rng(3).standard_normal(n)
    if held:
        x0[n_masses] = 0.0  # on the section
    t, X = sample_segment(flow, x0=x0, duration=4.0, npts=2500)  # three blocks of rows
    E = expm(flow.M * (t[1] - t[0]))
    ref = np.empty_like(X)
    xa = np.append(x0, 1.0)
    for j in range(t.size):
        ref[j] = xa[:-1]
        xa = E @ xa
    assert np.abs(X - ref).max() <= 1e-10 * np.abs(ref).max()
