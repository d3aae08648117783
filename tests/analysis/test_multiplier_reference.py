"""The exact method's largest Floquet multiplier against a 40-digit reference computed on
the same float matrices (tests/analysis/stickslip_mp.py), under the dense similarity
transforms of tests/analysis/test_realisation_modal.py.

Two questions, kept apart: how far the true multiplier of the transformed, rounded
matrices moves from that of the same transfer function mapped back in 40 digits and
rounded (the problem's own conditioning: what any exact computation on doubles would
see), and how far the toolkit's multiplier is from the true one of the matrices it was
given (its own error).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from tests.analysis.stickslip_mp import multipliers
from tests.analysis.test_realisation_modal import dense, mapped_back, scaled, transformed
from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.core.units import MDEG
from toolkit.models.telescope import gbt, gbt_soft_drive

INPUTS = {"rate": 0.3 * MDEG}


@functools.cache
def _pair(model, make, cond, which):
    """(toolkit's, 40-digit) largest multiplier of the model (``which`` "model"), of it
    under a transform (seed 0; "P"), or of that mapped back ("back"); kept for the run,
    the 40-digit orbit taking a minute or more."""
    m = model()
    plant = m.plant
    if which != "model":
        T = make(m.plant.nstates, cond, np.random.default_rng(0))
        plant = transformed(m.plant, T)
        if which == "back":
            plant = mapped_back(plant, T)
    return _largest(plant, m.friction)


def _largest(plant, law):
    lc = predict_limit_cycle(plant, law, inputs=INPUTS, realisation="modal")
    assert lc.motion == "cycle"
    ref, period, res = multipliers(plant, law, INPUTS, lc.orbit)
    assert res[-1] < 1e-30  # the 40-digit fixed point converged
    assert period == pytest.approx(lc.period, rel=1e-9)  # the same orbit
    return float(np.abs(lc.multipliers).max()), ref[0]


# measured on the built-in model, seed 0: dense 80, the true multipliers of P and of the
# mapped-back plant 1.2e-10 apart, the toolkit's -1.3e-9 off on P and +2.3e-9 on the
# mapped-back plant; scaled 1e4: 3.0e-11, -3.2e-9, -5.8e-9. The movement of 3.9e-9 that
# test_realisation_modal.py bounds by 1e-8 is therefore the toolkit's own error, not the
# problem's (on the untransformed model the toolkit is already -1.3e-9 off with
# realisation="given" and -5.5e-9 with "modal").
# Each 40-digit orbit takes a minute or more: the suite checks the transform of the
# largest condition (1e4) on the built-in model; the dense one of condition 80 was
# measured as above.
@pytest.mark.slow
def test_true_multiplier_of_the_built_in_model_moves_below_1e9():
    got_p, ref_p = _pair(gbt, scaled, 1e4, "P")
    got_b, ref_b = _pair(gbt, scaled, 1e4, "back")
    assert abs(ref_b / ref_p - 1) <= 1e-9  # the problem's own conditioning
    for got, ref in ((got_p, ref_p), (got_b, ref_b)):
        assert abs(got / ref - 1) <= 1e-8  # the toolkit's own error, as measured


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the exact method's multiplier on the built-in "
                   "model errs by 1.3e-9 to 5.8e-9 against the 40-digit multiplier of the "
                   "same matrices (measured); the requirement is 1e-9")
def test_toolkit_multiplier_of_the_built_in_model_within_1e9_of_the_true_one():
    got, ref = _pair(gbt, scaled, 1e4, "P")
    assert abs(got / ref - 1) <= 1e-9


@pytest.mark.slow
def test_compliant_drive_variant_multiplier_within_1e9_of_the_true_one():
    """The compliant-drive variant (not the built-in model's stiff chain): the toolkit's
    largest multiplier within 1e-9 of the 40-digit one, on the model (measured 5.3e-11)
    and under a dense transform of condition 80 (-7.1e-11)."""
    for which in ("model", "P"):
        got, ref = _pair(gbt_soft_drive, dense, 80.0, which)
        assert abs(got / ref - 1) <= 1e-9, which
