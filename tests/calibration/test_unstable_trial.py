"""A calibration trial whose loop does not close stably: its margins are unmet targets."""

from __future__ import annotations

import math

import numpy as np

from toolkit.calibration.quantities import _linear_value
from toolkit.models.telescope import gbt


def test_calibration_sees_an_unstable_trial_as_unmet():
    model = gbt(position_bandwidth=3.0)
    m = model.margins()
    assert math.isnan(_linear_value(model, m, "position_gain_margin"))
    assert math.isnan(_linear_value(model, m, "rate_bandwidth"))
    p = np.linalg.eigvals(model.plant.A)
    assert _linear_value(model, m, "min_damping") == float((-p.real / abs(p)).min()) < 0
