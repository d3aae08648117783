"""The exact method in the loop's modal form (realisation="modal") under dense,
ill-conditioned similarity transforms.

The truth for a transformed plant (A', B', C') is the same matrices mapped back by the
transform in 40-digit arithmetic (mpmath) and rounded: a well-conditioned realisation of
exactly the transfer function the transformed matrices hold (forming A' = T^-1 A T in
double precision has already moved that transfer function by about eps cond(T)^2, which
is why the original plant is not the reference). The transforms: ``U diag(s) V^T`` with
random orthogonal U, V and singular values s spaced geometrically from 1 to the
condition, and (as the older sweep of tests/analysis/test_limitcycle_loops.py) a random
normal matrix times a diagonal spanning the condition.
"""

from __future__ import annotations

from functools import partial

import mpmath
import numpy as np
import pytest

from tests.lazy import ct
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.core.units import MDEG
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import pid_mass, two_mass
from toolkit.models.telescope import gbt, gbt_soft_drive


def dense(n, cond, rng):
    U = np.linalg.qr(rng.standard_normal((n, n)))[0]
    V = np.linalg.qr(rng.standard_normal((n, n)))[0]
    return U @ np.diag(np.geomspace(1.0, cond, n)) @ V.T


def scaled(n, cond, rng):
    return rng.standard_normal((n, n)) @ np.diag(np.geomspace(1.0, cond, n))


def _ss(A, B, C, S):
    return ct.ss(A, B, C, S.D, inputs=list(S.input_labels), outputs=list(S.output_labels))


def transformed(S, T):
    A, B, C = (np.asarray(M, dtype=float) for M in (S.A, S.B, S.C))
    return _ss(np.linalg.solve(T, A @ T), np.linalg.solve(T, B), C @ T, S)


def mapped_back(P, T):
    """The transformed plant's own transfer function in the original coordinates."""
    with mpmath.workdps(40):
        Tm = mpmath.matrix(T.tolist())
        Ti = Tm**-1
        A = Tm * mpmath.matrix(np.asarray(P.A).tolist()) * Ti
        B = Tm * mpmath.matrix(np.asarray(P.B).tolist())
        C = mpmath.matrix(np.asarray(P.C).tolist()) * Ti
        f = lambda M: np.array(M.tolist(), dtype=float)  # noqa: E731
        return _ss(f(A), f(B), f(C), P)


def _differences(S, law, inputs, make, cond, seeds):
    worst = np.zeros(3)
    for seed in range(seeds):
        T = make(S.nstates, cond, np.random.default_rng(seed))
        P = transformed(S, T)
        got = predict_limit_cycle(P, law, inputs=inputs, realisation="modal")
        ref = predict_limit_cycle(mapped_back(P, T), law, inputs=inputs, realisation="modal")
        assert got.motion == ref.motion == "cycle"
        assert got.events_per_period == ref.events_per_period
        assert not got.notes  # the modal form was used
        ptp = max(abs(got.peak_to_peak[k] / v - 1) for k, v in ref.peak_to_peak.items()
                  if v != 0.0)
        r_got, r_ref = (np.abs(x.multipliers).max() for x in (got, ref))
        worst = np.maximum(worst, [abs(got.period / ref.period - 1), ptp,
                                   abs(r_got - r_ref) / r_ref])
    return worst


# measured (period, p-p, largest multiplier), relative: PID mass, dense 1e4: 5.9e-14,
# 2.3e-10, 1.3e-13; two-mass axis, scaled 1e4: 3.2e-12, 1.9e-13, 1.2e-14; dense 1e3:
# 2.5e-12, 2.7e-13, 8.2e-15.
# 1e-9 is the stated requirement, 4 times the largest of these.
# S: the plant's builder (a partial, so that the test's id names it S0, S1, ...), called
# when the test runs, not when the suite is collected
@pytest.mark.parametrize("name, S, law, inputs, make, cond, seeds", [
    ("PID mass", partial(pid_mass), Karnopp(0.5, 0.8, 1e-6), {"setpoint": 1.0}, dense, 1e4,
     3),
    ("two-mass axis", partial(two_mass), Karnopp(1.0, 1.3, 1e-6), {"rate": 1e-4}, scaled,
     1e4, 3),
    ("two-mass axis", partial(two_mass), Karnopp(1.0, 1.3, 1e-6), {"rate": 1e-4}, dense,
     1e3, 3),
])
def test_modal_form_is_realisation_independent_to_1e9(name, S, law, inputs, make, cond,
                                                        seeds):
    assert np.all(_differences(S(), law, inputs, make, cond, seeds) <= 1e-9), name


# measured on the built-in model (stiff drive chain), worst of seeds 0-2 (period, p-p,
# largest multiplier): dense 80 1.4e-11 / 1.1e-10 / 1.2e-10, scaled 1e4 4.2e-11 /
# 1.5e-10 / 8.1e-11; on the compliant-drive variant dense 80 9.4e-12 / 3.2e-11 /
# 5.3e-13, scaled 1e4 7.1e-12 / 2.4e-11 / 7.7e-13. The modal form is computed in 40
# digits (toolkit.analysis.loops.MODAL_WIDE_DIGITS): in long double the eigenvectors of
# the scaled transform (condition about 6e7 for seed 1) left the built-in model's
# multiplier 8.0e-9 from the mapped-back plant's and its friction-to-velocity response
# at 0.01 rad/s 4.4e-7 off; in 40 digits 4.0e-11, the rounding of the modal form to
# double, the same as the mapped-back plant's own modal form has.
@pytest.mark.parametrize("make, cond", [(dense, 80.0), (scaled, 1e4)])
@pytest.mark.parametrize("model", [gbt, gbt_soft_drive])
def test_modal_form_is_realisation_independent_to_1e9_on_the_gbt_models(model, make, cond):
    m = model()
    worst = _differences(m.plant, m.friction, {"rate": 0.3 * MDEG}, make, cond, 3)
    assert np.all(worst <= 1e-9)


def test_given_realisation_is_the_default_and_modal_agrees_with_it():
    S, law, inputs = pid_mass(), Karnopp(0.5, 0.8, 1e-6), {"setpoint": 1.0}
    given = predict_limit_cycle(S, law, inputs=inputs)
    modal = predict_limit_cycle(S, law, inputs=inputs, realisation="modal")
    assert given.period == pytest.approx(modal.period, rel=1e-12)
    for k, v in given.peak_to_peak.items():
        assert modal.peak_to_peak[k] == pytest.approx(v, rel=1e-9)
    # orbit states come back in the plant's own coordinates (the orbit may start at
    # another of its events: compare the ranges of the states)
    for f in (np.max, np.min):
        np.testing.assert_allclose(f(modal.orbit.states, axis=0), f(given.orbit.states, axis=0),
                                   rtol=0, atol=1e-8 * np.abs(given.orbit.states).max())


def test_repeated_modes_keep_the_given_realisation_with_a_note():
    # two identical lags in parallel behind an integral-free loop: a repeated eigenvalue
    A = np.diag([-1.0, -1.0, -3.0])
    B = np.array([[1.0], [1.0], [1.0]])
    C = np.array([[1.0, 0.5, 2.0]])
    S = ct.ss(A, B, C, [[0.0]], inputs=["friction"], outputs=["velocity"])
    lc = predict_limit_cycle(S, Karnopp(1.0, 1.0, 1e-6), realisation="modal", samples=None)
    assert any("kept the given realisation" in n for n in lc.notes)


def _friction_to_velocity(loop, w):
    n = loop.A.shape[0]
    return np.array([loop.C[loop.i_v] @ np.linalg.solve(1j * x * np.eye(n) - loop.A,
                                                        loop.B[:, loop.i_f]) for x in w])


def _true_friction_to_velocity(loop, w):
    """The same response of the loop's own float matrices, in 40 digits."""
    with mpmath.workdps(40):
        n = loop.A.shape[0]
        A = mpmath.matrix(loop.A.tolist())
        b = mpmath.matrix(loop.B[:, loop.i_f].tolist())
        c = mpmath.matrix([loop.C[loop.i_v].tolist()])
        return np.array([complex((c * mpmath.lu_solve(mpmath.mpc(0, x) * mpmath.eye(n) - A,
                                                      b))[0]) for x in w])


def test_the_wide_modal_form_keeps_the_low_frequency_response_long_double_loses(monkeypatch):
    """The built-in model under the scaled transform of condition 1e4, seed 1 (its
    eigenvectors' condition about 6e7): the friction-to-velocity response of the modal
    form at 0.01-1 rad/s against the transformed loop's own in 40 digits. Measured: the
    40-digit modal form 4.0e-11 off at 0.01 rad/s (its rounding to double, which the
    loop's integral action amplifies there), the long-double one (the form above
    MODAL_WIDE_STATES states) 4.4e-7; asserted 1e-9 and 1e-8."""
    from toolkit.analysis import loops

    m = gbt()
    T = scaled(m.plant.nstates, 1e4, np.random.default_rng(1))
    loop = loops.split_loop(transformed(m.plant, T), inputs={"rate": 0.3 * MDEG})
    w = np.array([0.01, 0.1, 1.0])
    truth = _true_friction_to_velocity(loop, w)
    wide, note = loops.modal_loop(loop)
    assert note is None
    assert np.abs(_friction_to_velocity(wide, w) / truth - 1).max() <= 1e-9
    monkeypatch.setattr(loops, "MODAL_WIDE_STATES", 0)  # as a loop of more states
    narrow, note = loops.modal_loop(loop)
    assert note is None
    assert np.abs(_friction_to_velocity(narrow, w) / truth - 1).max() > 1e-8


def test_the_long_double_modal_form_of_a_well_conditioned_loop_is_its_transfer_function(
        monkeypatch):
    """The form loops above MODAL_WIDE_STATES states get (long double): on the built-in
    model as given, at 0.01-300 rad/s, its friction-to-velocity response agrees with the
    loop's own in 40 digits as the 40-digit modal form's does. Measured: long double
    4.5e-11, 40 digits 1.3e-10 (both the rounding of a modal form to double, largest at
    0.01 rad/s where the integral action cancels the modes' shares; the given form
    1.0e-12); asserted 1e-9."""
    from toolkit.analysis import loops

    loop = loops.split_loop(gbt().plant, inputs={"rate": 0.3 * MDEG})
    w = np.geomspace(0.01, 300.0, 12)
    wide, _ = loops.modal_loop(loop)
    monkeypatch.setattr(loops, "MODAL_WIDE_STATES", 0)
    narrow, note = loops.modal_loop(loop)
    assert note is None
    truth = _true_friction_to_velocity(loop, w)
    for form in (wide, narrow):
        assert np.abs(_friction_to_velocity(form, w) / truth - 1).max() <= 1e-9
