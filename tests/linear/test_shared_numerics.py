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


def test_averaged_slow_rate_equals_the_closed_loop_steady_state(tmp_path):
    # the slow wheel rate from the open loop's steady states (v_exo / (1 - k h_f)) is the
    # steady state of the closed averaged loop solved directly, on the GBT-like model and
    # on a 34-m class axis
    from tests.example_axes import AXIS_34M
    from toolkit.core.units import MDEG
    from toolkit.friction.dither import Dither
    from toolkit.linear.averaged import _close, averaged_system, exogenous_vector
    from toolkit.models.telescope import from_toml, gbt

    path = tmp_path / "axis.toml"
    path.write_text(AXIS_34M)
    for model in (gbt(), from_toml(path)):
        av = averaged_system(model.plant, model.friction, Dither(0.8 * np.pi / 180, 20.0, "sine"),
                             rate=0.3 * MDEG)
        assert av.valid
        loop = as_loop(model.plant)
        u = exogenous_vector(loop, rate=0.3 * MDEG)
        direct = loop.steady_outputs(u, *_close(loop, av.k))[loop.o_v]
        assert abs(av.slow_wheel_rate - direct) <= 1e-12 * abs(direct)


def test_modal_scan_equals_the_solves_and_bounds_its_rounding():
    # the describing-function scan reads the sign of Im H from the modal sum where it is
    # beyond the sum's rounding scale; there the sum equals the Hessenberg solves to
    # 1e-9 of that scale, so the signs agree
    from toolkit.linear.freqresp import ModalForm

    loop = as_loop(gbt_with_modes(n_states=96).plant)
    A, b, c = loop.A, loop.B[:, loop.i_f], loop.C[loop.o_v]
    modal = ModalForm(A)
    assert modal.usable
    w = np.geomspace(1e-3, 1e4, 3000)
    H, scale = modal.response(w, b, c)
    ref = HessenbergForm(A).response(w, b, c)[:, 0, 0]
    assert np.all(np.abs(H - ref) <= 1e-9 * scale)
    sure = np.abs(H.imag) > 1e-13 * modal.MAX_CONDITION * scale
    assert sure.mean() > 0.9
    assert np.array_equal(np.sign(H.imag[sure]), np.sign(ref.imag[sure]))
