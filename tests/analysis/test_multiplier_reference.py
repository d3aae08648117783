"""The exact method's largest Floquet multiplier against a 30-digit reference computed on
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
#: one pytest-xdist worker runs this module (tests/conftest.py): its tests share the
#  30-digit references (:func:`_reference`), 15 to 45 s each
ONE_WORKER = True


@functools.cache
def _plant(model, make, cond, which):
    """The model's plant (``which`` "model"), it under a transform (seed 0; "P"), or
    that mapped back ("back"), and its friction law."""
    m = model()
    plant = m.plant
    if which != "model":
        T = make(m.plant.nstates, cond, np.random.default_rng(0))
        plant = transformed(m.plant, T)
        if which == "back":
            plant = mapped_back(plant, T)
    return plant, m.friction


@functools.cache
def _reference(model, make, cond, which):
    """The 30-digit largest multiplier of the plant (kept for the run: 15 to 45 s
    each), from the phases and start of the toolkit's orbit."""
    plant, law = _plant(model, make, cond, which)
    lc = predict_limit_cycle(plant, law, inputs=INPUTS, realisation="modal")
    assert lc.motion == "cycle"
    ref, period, res = multipliers(plant, law, INPUTS, lc.orbit)
    # the fixed point after one Newton step from the orbit's 1e-11: the multiplier moves
    # about 12 times its residual (measured), so 1e-18 leaves it good to 1e-17
    assert res[-1] < 1e-18
    assert period == pytest.approx(lc.period, rel=1e-9)  # the same orbit
    return ref[0]


def _toolkit(model, make, cond, which, realisation):
    plant, law = _plant(model, make, cond, which)
    lc = predict_limit_cycle(plant, law, inputs=INPUTS, realisation=realisation,
                             samples=None)
    assert lc.motion == "cycle"
    return float(np.abs(lc.multipliers).max())


def _pair(model, make, cond, which, realisation="modal"):
    """(toolkit's, 30-digit) largest multiplier."""
    return (_toolkit(model, make, cond, which, realisation),
            _reference(model, make, cond, which))


# measured on the built-in model, seed 0: the true multipliers of the transformed plant
# and of the mapped-back plant 3.0e-11 apart for the scaled transform of condition 1e4
# (1.2e-10 for the dense one of condition 80): the problem's own conditioning.
@pytest.mark.slow
def test_true_multiplier_of_the_built_in_model_moves_below_1e9():
    got_p, ref_p = _pair(gbt, scaled, 1e4, "P")
    got_b, ref_b = _pair(gbt, scaled, 1e4, "back")
    assert abs(ref_b / ref_p - 1) <= 1e-9  # the problem's own conditioning
    for got, ref in ((got_p, ref_p), (got_b, ref_b)):
        assert abs(got / ref - 1) <= 1e-9  # the toolkit's own error


# The toolkit's own error, relative, measured (in brackets: before the multipliers'
# Jacobian was formed in extended precision at a polished fixed point): the model,
# realisation "given" 6.2e-14 (-1.3e-9), "modal" -1.4e-12 (-5.5e-9); the scaled
# transform of condition 1e4, modal -1.3e-12 (-3.2e-9), mapped back, given -3.0e-13
# (6.2e-9); the dense transform of condition 80, modal -7.6e-13 (-1.3e-9; -7.2e-10 with
# the modal form in long double instead of 40 digits). The requirement is 1e-9.
@pytest.mark.slow
@pytest.mark.parametrize("make, cond, which, realisation", [
    (None, 0.0, "model", "given"),
    (None, 0.0, "model", "modal"),
    (scaled, 1e4, "P", "modal"),
    (scaled, 1e4, "back", "given"),
    (dense, 80.0, "P", "modal"),
])
def test_toolkit_multiplier_of_the_built_in_model_within_1e9_of_the_true_one(
        make, cond, which, realisation):
    got, ref = _pair(gbt, make, cond, which, realisation)
    assert abs(got / ref - 1) <= 1e-9


@pytest.mark.slow
def test_compliant_drive_variant_multiplier_within_1e9_of_the_true_one():
    """The compliant-drive variant (not the built-in model's stiff chain): the toolkit's
    largest multiplier within 1e-9 of the 30-digit one, on the model in both
    realisations (measured 6.9e-15 given, 3.5e-14 modal) and under a dense transform of
    condition 80 (-1.4e-14)."""
    for which, realisation in (("model", "given"), ("model", "modal"), ("P", "modal")):
        got, ref = _pair(gbt_soft_drive, dense, 80.0, which, realisation)
        assert abs(got / ref - 1) <= 1e-9, (which, realisation)
