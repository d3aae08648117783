"""Numerics computed once and shared: the eigenvalues of a matrix asked for again, and the
Hessenberg reduction serving a describing-function refinement step."""

from __future__ import annotations

import numpy as np

from toolkit.analysis.describing import loop_response
from toolkit.linear.averaged import as_loop
from toolkit.linear.eigen import eigenvalues
from toolkit.linear.freqresp import HessenbergForm, dense_response
from toolkit.models.examples import gbt_with_modes, two_mass


def test_eigenvalues_are_numpys_and_follow_the_matrix():
    rng = np.random.default_rng(5)
    A = rng.standard_normal((40, 40))
    first = eigenvalues(A)
    np.testing.assert_array_equal(first, np.linalg.eigvals(A))
    first[:] = 0.0  # the caller's copy: the stored answer stays
    np.testing.assert_array_equal(eigenvalues(A), np.linalg.eigvals(A))
    A[3, 7] += 1.0  # the same array changed in place is another matrix
    np.testing.assert_array_equal(eigenvalues(A), np.linalg.eigvals(A))


def test_refinement_on_the_reduction_equals_the_dense_solve():
    # single frequencies near the loop's crossovers, where the describing-function method
    # refines its root: the reduction's answer and one dense LU agree to 1e-10 of the
    # response (both are backward-stable solves of the same system)
    for plant in (two_mass(), gbt_with_modes(n_states=96).plant):
        loop = as_loop(plant)
        A, b, c = loop.A, loop.B[:, loop.i_f], loop.C[loop.o_v]
        form = HessenbergForm(A)
        for w in (0.05, 0.3350007786026268, 2.0, 40.0):
            got = loop_response(A, b, c, omega=[w], form=form)[0]
            ref = dense_response(A, b, c, [w])[0, 0, 0]
            assert abs(got - ref) <= 1e-10 * abs(ref)
