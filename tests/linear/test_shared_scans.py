"""Work a design asks for again, done once: a loop's Hessenberg scans per frequency, the
checks' steady states per forcing, the inverse of an eigenvector basis per matrix.

Each kept answer must be the one a fresh computation gives, bit for bit (the same
operations on the same numbers), so the assertions here are exact equalities; the
counts check that the repeated work is really skipped.
"""

from __future__ import annotations

import numpy as np

from tests.lazy import ct
from tests.linear.test_freqresp import _modal_chain
from toolkit.analysis.orbit import Loop
from toolkit.linear import freqresp
from toolkit.linear.averaged import LinearLoop
from toolkit.linear.eigen import eigenbasis, eigenvectors

OUTS = ["velocity", "cross_elevation_error", "elevation_error"]


def _structural_plant(n_modes=20, seed=3):
    """A dense realisation of lightly damped modes (not the telescope's): 2 n_modes
    states, the friction and dither inputs, three outputs."""
    A, B, C = _modal_chain(n_modes, seed=seed)
    return ct.ss(A, B, C, np.zeros((3, 2)), inputs=["friction", "dither"], outputs=OUTS)


def _counting(monkeypatch):
    solved = []
    orig = freqresp.HessenbergForm.response

    def response(self, w, B, C):
        solved.append(np.atleast_1d(w).size)
        return orig(self, w, B, C)

    monkeypatch.setattr(freqresp.HessenbergForm, "response", response)
    return solved


def test_projection_of_a_subset_is_that_of_the_whole():
    """Each input and output is projected on its own: a scan of one pair gives the
    numbers of the same pair in a scan of all (what lets the loop keep them)."""
    A, B, C = _modal_chain(24, seed=5)
    form = freqresp.HessenbergForm(A)
    w = np.geomspace(1e-2, 1e3, 64)
    whole = form.response(w, B, C)
    for i in range(B.shape[1]):
        for o in range(C.shape[0]):
            part = form.response(w, B[:, [i]], C[[o]])
            assert np.array_equal(part[:, 0, 0], whole[:, o, i])


def test_loop_scans_each_frequency_once(monkeypatch):
    plant = _structural_plant()
    solved = _counting(monkeypatch)
    loop = LinearLoop(plant)
    w1 = np.geomspace(0.05, 50.0, 40)
    w2 = np.concatenate([w1[::2], np.geomspace(60.0, 300.0, 20)])  # 20 kept, 20 new
    H1 = loop.freqresp(w1, ["dither", "friction"], OUTS)
    H2 = loop.freqresp(w2, ["dither"], ["velocity"])
    assert solved == [40, 20]
    fresh = LinearLoop(plant).freqresp(w2, ["dither"], ["velocity"])  # a new loop: all
    assert solved == [40, 20, 40]
    assert np.array_equal(H2, fresh)
    assert np.array_equal(H2[:20], H1[::2, :1, :1])
    # all asked before: nothing solved, the same numbers
    again = loop.freqresp(w1[::-1], ["friction"], ["elevation_error"])
    assert solved == [40, 20, 40]
    assert np.array_equal(again[::-1, 0, 0], H1[:, 2, 1])


def test_scans_of_other_matrices_are_not_kept(monkeypatch):
    """Responses of another loop's matrices (``A=`` given) are solved each time."""
    plant = _structural_plant(seed=4)
    loop = LinearLoop(plant)
    solved = _counting(monkeypatch)
    w = np.geomspace(0.1, 10.0, 16)
    B2 = loop.B * 2.0
    a = loop.freqresp(w, ["dither"], ["velocity"], A=loop.A, B=B2)
    b = loop.freqresp(w, ["dither"], ["velocity"], A=loop.A, B=B2)
    assert solved == [16, 16]
    assert np.array_equal(a, b)
    np.testing.assert_allclose(a, 2.0 * loop.freqresp(w, ["dither"], ["velocity"]),
                               rtol=1e-12)


def test_steady_ramp_is_solved_once_per_forcing(monkeypatch):
    A, B, C = _modal_chain(20, seed=6)
    n = A.shape[0]
    calls = []
    orig = np.linalg.lstsq

    def lstsq(*args, **kw):
        calls.append(1)
        return orig(*args, **kw)

    lp = Loop(A, B, C, np.zeros((3, 2)), ["friction", "dither"], OUTS, 0, 0, np.zeros(2),
              np.zeros((n, 0)))
    w = B[:, 1] * 1e-3
    monkeypatch.setattr(np.linalg, "lstsq", lstsq)
    x1, _ = lp.steady_ramp(w)
    want = x1.copy()
    x1[:] = 0.0  # the caller's copy: the kept answer stays
    x2, d2 = lp.steady_ramp(w.copy())
    assert len(calls) == 1
    assert np.array_equal(x2, want) and not np.any(d2)
    # the steady state itself: A x + w = 0 to rounding (a stable, invertible A)
    assert np.abs(A @ x2 + w).max() <= 1e-9 * np.abs(w).max()
    lp.steady_ramp(w * 2.0)
    assert len(calls) == 2


def test_eigenbasis_is_the_inverse_of_the_eigenvectors():
    A, _, _ = _modal_chain(12, seed=7)
    lam, V, W = eigenbasis(A)
    lam0, V0 = eigenvectors(A)
    assert np.array_equal(lam, lam0) and np.array_equal(V, V0)
    assert np.array_equal(W, np.linalg.inv(V0))
    W[:] = 0.0  # a copy: the kept inverse stays
    assert np.array_equal(eigenbasis(A)[2], np.linalg.inv(V0))
