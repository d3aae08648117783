"""The delivery constraint's roll-off and the open loop's steady states, computed from
shared work (a candidate's delivery from the roll-off grid it lies on, every steady state
from one LU), against the same quantities solved directly.

Both sides evaluate the same responses of the same matrices: equal to rounding (1e-12
relative; the Hessenberg scan and the dense solve agree to 1e-13 of a response's peak,
tests/linear/test_freqresp.py, and the delivery is a ratio of responses near their peak).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.example_axes import AXIS_34M
from toolkit.core.units import MDEG
from toolkit.design.predictor import delivery
from toolkit.linear.averaged import as_loop, exogenous_vector
from toolkit.linear.freqresp import dense_response
from toolkit.models.examples import gbt_with_modes
from toolkit.models.telescope import from_toml


def _loop(case, tmp_path):
    if case == "34m":  # 16 states: the dense solves
        path = tmp_path / "axis.toml"
        path.write_text(AXIS_34M)
        return as_loop(from_toml(path).plant)
    return as_loop(gbt_with_modes(n_states=64).plant)  # the Hessenberg scans


@pytest.mark.parametrize("case", ["34m", "gbt_with_modes"])
def test_delivery_of_one_candidate_equals_its_definition(case, tmp_path):
    loop = _loop(case, tmp_path)
    f_struct = 5.0
    grid = np.geomspace(2.0, 120.0, 9)  # two at or below f_struct: delivery 1
    together = delivery(loop, frequencies=grid, f_struct=f_struct)
    b = loop.B[:, loop.inp("dither")]
    c = loop.C[loop.o_v]
    for f, d in zip(grid, together, strict=True):
        alone = delivery(loop, frequencies=[f], f_struct=f_struct)[0]
        if f <= f_struct:
            assert alone == d == 1.0
            continue
        # |H(f)| over the running maximum of |H| on the fine grid from f_struct up to f
        # (the candidate the grid's top), each response by a dense solve
        fine = np.unique(np.r_[np.geomspace(f_struct, f, 400), f])
        h = np.abs(dense_response(loop.A, b, c, 2 * math.pi * fine) + loop.D[loop.o_v,
                                                                           loop.inp("dither")])
        want = h[-1] / h.max()
        assert alone == pytest.approx(want, rel=1e-12)
        assert 0.0 < alone <= 1.0


@pytest.mark.parametrize("case", ["34m", "gbt_with_modes"])
def test_steady_states_from_one_factorisation(case, tmp_path):
    loop = _loop(case, tmp_path)
    u = exogenous_vector(loop, rate=0.3 * MDEG)
    e_f = np.zeros(len(loop.inputs))
    e_f[loop.i_f] = 1.0
    first = loop.steady_outputs(u)
    for forcing in (e_f, 2.0 * u, u):
        got = loop.steady_outputs(forcing)
        # the direct solve of the steady state, A x = -B u, y = C x + D u
        x = np.linalg.solve(loop.A, -(loop.B @ forcing))
        want = loop.C @ x + loop.D @ forcing
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())
    np.testing.assert_array_equal(loop.steady_outputs(u), first)  # the same every time
