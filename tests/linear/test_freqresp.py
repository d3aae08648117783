"""Frequency responses by one Hessenberg reduction against the dense solve.

The Hessenberg path is exact in exact arithmetic; in floating point both paths carry
rounding of the order of eps times |A| |(jwI - A)^{-1}|^2 |B| |C|. The tolerance is
therefore stated against the peak of each response (1e-10: about 1e6 eps, room for
the condition of lightly damped modes), and relatively (1e-4) wherever the response
is within 1e-6 of its peak: there the dense solve itself moves by 2e-6 when the same
system is given in a realisation scaled by 1e6 (measured on the two-mass axis).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.lazy import ct
from toolkit.linear.freqresp import HessenbergForm, dense_response, frequency_response
from toolkit.models.examples import gbt_with_modes, two_mass


def _agree(H, ref):
    peak = np.abs(ref).max(axis=0, keepdims=True)
    assert np.max(np.abs(H - ref) / peak) < 1e-10
    big = np.abs(ref) > 1e-6 * peak
    assert np.max(np.abs(H - ref)[big] / np.abs(ref)[big]) < 1e-4


def _modal_chain(n_modes, seed=0):
    """Lightly damped modes (0.5-5 %) from 0.1 to 100 rad/s, random couplings: a stable
    structural model unlike the telescope's, with 2 n_modes states."""
    rng = np.random.default_rng(seed)
    w = np.geomspace(0.1, 100.0, n_modes)
    z = rng.uniform(0.005, 0.05, n_modes)
    blocks = [np.array([[0.0, wi], [-wi, -2 * zi * wi]]) for wi, zi in zip(w, z, strict=True)]
    A = np.zeros((2 * n_modes, 2 * n_modes))
    for i, b in enumerate(blocks):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = b
    Q = np.linalg.qr(rng.standard_normal(A.shape))[0]
    A = Q @ A @ Q.T                      # a dense realisation of the same modes
    B = rng.standard_normal((2 * n_modes, 2))
    C = rng.standard_normal((3, 2 * n_modes))
    return A, B, C


@pytest.mark.parametrize("n_states", [16, 64])
def test_telescope_with_modes_matches_dense(n_states):
    loop = gbt_with_modes(n_states=n_states).linear_loop()
    w = np.geomspace(1e-3, 1e4, 800)
    _agree(frequency_response(loop.A, loop.B, loop.C, w, form=HessenbergForm(loop.A)),
           dense_response(loop.A, loop.B, loop.C, w))


def test_dense_modal_model_matches_dense_solve():
    A, B, C = _modal_chain(40)
    w = np.geomspace(1e-2, 1e3, 1500)
    _agree(HessenbergForm(A).response(w, B, C), dense_response(A, B, C, w))


def test_badly_scaled_realisation_gives_the_same_response():
    """A diagonal similarity of 1e6 changes nothing: the balancing undoes it."""
    plant = two_mass()
    A, B, C = plant.A, plant.B, plant.C
    T = np.diag(np.geomspace(1e-3, 1e3, A.shape[0]))
    Ti = np.linalg.inv(T)
    w = np.geomspace(1e-2, 1e4, 600)
    ref = dense_response(A, B, C, w)
    _agree(HessenbergForm(Ti @ A @ T).response(w, Ti @ B, C @ T), ref)


def test_matches_python_control():
    plant = two_mass()
    w = np.geomspace(1e-2, 1e3, 300)
    H = HessenbergForm(plant.A).response(w, plant.B, plant.C)
    ref = np.moveaxis(ct.ss(plant.A, plant.B, plant.C, 0 * plant.D)(1j * w), -1, 0)
    _agree(H, ref)


@pytest.mark.slow
def test_dense_chunks_agree_with_one_batched_solve():
    A, B, C = _modal_chain(30, seed=3)
    w = np.geomspace(1e-2, 1e3, 5000)    # more than one chunk at 60 states
    M = 1j * w[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (w.size,) + B.shape))
    np.testing.assert_array_equal(dense_response(A, B, C, w),
                                  np.einsum("on,wni->woi", C, X))


def test_vector_arguments_give_siso_shape():
    A, B, C = _modal_chain(5)
    H = frequency_response(A, B[:, 0], C[0], np.linspace(0.1, 10.0, 7))
    assert H.shape == (7, 1, 1)


@pytest.mark.parametrize("n", [1, 2, 3, 9, 40, 120])
def test_kernel_solves_any_hessenberg_system(n):
    # random upper Hessenberg matrices (not a loop), their spectrum shifted left so that
    # every j w I - H is well conditioned (condition below 1e6), and subdiagonals either
    # 5 times the diagonal or 0.05 of it, so that the elimination takes the next row
    # as pivot at about half the rows and the carried row at the others; against
    # numpy's dense complex solve, with two inputs and three outputs: rounding of a few
    # eps times the condition (measured at most 8e-15 of the largest response)
    from toolkit.linear.freqresp_kernel import hessenberg_response

    rng = np.random.default_rng(n)
    H = np.triu(rng.standard_normal((n, n))) - 2.0 * np.sqrt(n) * np.eye(n)
    i = np.arange(n - 1)
    H[i + 1, i] = rng.choice([-1, 1], n - 1) * rng.choice([0.1, 10.0 * np.sqrt(n)], n - 1)
    B = rng.standard_normal((n, 2))
    C = rng.standard_normal((3, n))
    w = np.r_[0.0, np.geomspace(1e-2, 1e2, 25)]
    got = hessenberg_response(np.ascontiguousarray(H), B, C, w)
    ref = np.array([C @ np.linalg.solve(1j * wk * np.eye(n) - H, B) for wk in w])
    assert max(np.linalg.cond(1j * wk * np.eye(n) - H) for wk in w) < 1e6
    assert np.abs(got - ref).max() <= 1e-13 * np.abs(ref).max()
