"""The averaged loop's slowest seen pole against the direct computation with
eigenvectors of every closed loop.

When the watched outputs see every open-loop mode clearly, the design takes the
eigenvalues alone (closing T = k v is an output injection, which creates no unobservable
mode); otherwise it classifies each closed loop's eigenvectors as the reference below
does. Both give eigenvalues of the same matrices, so they agree to rounding (1e-9 of
the spectral radius).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.lazy import ct
from toolkit.design.engine import PredictionEngine
from toolkit.linear.averaged import as_loop
from toolkit.models.examples import gbt_with_modes, two_mass


def _direct(loop, k):
    Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
    Cw = loop.C[loop.watched_outputs()]
    norms = np.linalg.norm(Cw, axis=1)
    out = []
    for ki in k:
        lam, V = np.linalg.eig(loop.A + ki * np.outer(Bf, Cv))
        V = V / np.linalg.norm(V, axis=0)
        seen = (np.abs(Cw @ V) / norms[:, None]).max(axis=0) > 1e-9
        out.append(lam.real[seen].max())
    return np.array(out)


def _two_mass_with_pointing():
    """The two-mass axis (one mode, the common angle, unseen by rate and error), its
    error output named as a pointing output so that it is watched, and a dither input
    added to the rate command."""
    p = two_mass()
    B = np.hstack([p.B, p.B[:, 1:2]])
    D = np.hstack([p.D, p.D[:, 1:2]])
    return ct.ss(p.A, B, p.C, D, inputs=["friction", "rate", "dither"],
                 outputs=["velocity", "cross_elevation_error", "angle"])


@pytest.mark.slow
# the plants are built when the test runs, not when the suite is collected
@pytest.mark.parametrize("make", [_two_mass_with_pointing,
                                  lambda: gbt_with_modes(n_states=48).plant],
                         ids=["two-mass", "gbt-48"])
def test_seen_block_matches_direct_eigenvectors(make):
    plant = make()
    loop = as_loop(plant)
    u = np.zeros(len(loop.inputs))
    pred = PredictionEngine(loop, Tc=1.0, Ts=1.2, u=u, frequencies=np.array([30.0]),
                            waveform="sine")
    k = -np.geomspace(1e-3, 1e6, 12) * abs(1.0 / float(loop.C[loop.o_v] @ loop.B[:, loop.i_f]))
    got = pred.slowest_decay(k)
    ref = _direct(loop, k)
    radius = np.abs(np.linalg.eigvals(loop.A)).max()
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * radius)


def test_each_path_is_exercised():
    """The two-mass axis has an unobservable mode (its common angle): classified path;
    the telescope sees every mode: eigenvalues alone."""
    for plant, all_seen in ((_two_mass_with_pointing(), False),
                            (gbt_with_modes(n_states=48).plant, True)):
        loop = as_loop(plant)
        pred = PredictionEngine(loop, Tc=1.0, Ts=1.2, u=np.zeros(len(loop.inputs)),
                                frequencies=np.array([30.0]), waveform="sine")
        assert pred._all_seen() is all_seen
