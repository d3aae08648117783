"""The built-in GBT-like model, calibrated to the paper's dithered results too
(toolkit.models.telescope.gbt): the design method predicts its dithered errors and
validates on it and its variants, and
its Fig. 8 curve has the paper's shape for the reason the mechanism study gives."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.core.units import DEG, MDEG
from toolkit.design.selection import DesignSettings, select_dither
from toolkit.design.validation import validate
from toolkit.models.telescope import gbt
from toolkit.simulation.protocol import PAPER_RUN
from toolkit.studies import mechanism as mech

RATE = 0.3 * MDEG


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [{}, {"mu": 0.002}])
def test_design_validates_on_the_built_in_model(overrides):
    """The chosen dither's simulated error within 1.5 x of the sweep's minimum, the
    prediction within 2 x of the simulation, and 10 x below the undithered error (the
    targets of tests/design/test_validation.py), on the calibrated model and on a variant with
    the paper's highest friction coefficient."""
    m = gbt(**overrides)
    d = select_dither(m, rate=RATE)
    assert d.feasible, d.reason
    v = validate(d, m)
    assert v.ratio_to_sweep_minimum <= 1.5, v.table()
    assert 0.5 <= v.prediction_ratio <= 2.0, v.table()
    assert v.chosen_simulated_cross_elevation_error < 0.1 * v.undithered_cross_elevation_error


@pytest.mark.slow
def test_paper_dither_predicted_and_fig8_shape():
    """With the paper's 30 Hz dither the design's prediction (leakage, friction harmonics
    and the eq. 15 start-up remainder) is within 2 x of the simulation at and above the
    optimum; above it the simulated error is the linear leakage within 10 % (the rising
    branch), and below it the wheel is held at reversals (> 1 % of the window at
    0.12 deg/s) and the error exceeds the leakage by more than 2 x."""
    st = mech.mechanism_study(gbt(), amplitudes=np.array([0.12, 0.18, 0.21, 0.36]) * DEG)
    x = "cross_elevation_error"
    sim, pred, leak = st.simulated[x], st.design_total, st.leakage[x]
    ratio = pred[1:] / sim[1:]
    assert np.all((ratio >= 0.5) & (ratio <= 2.0)), ratio
    assert sim[3] == pytest.approx(leak[3], rel=0.10)
    assert st.stuck_fraction[0] > 0.01
    assert sim[0] > 2.0 * leak[0]
    # the leakage that sets the rising branch is the paper's size: 0.08 mdeg at
    # 0.18 deg/s needs 1 / (0.5 ... 2) of it
    assert 0.5 <= 0.08 * MDEG / leak[1] <= 2.0


@pytest.mark.slow
def test_design_restricted_to_30_hz_finds_the_fig8_optimum():
    """The design held to the paper's 30 Hz chooses an amplitude within 1.5 x of the
    simulated Fig. 8 optimum of the paper's protocol (measured 0.221 deg/s against
    0.195 deg/s), and predicts its max cross-elevation error within 2 x of the
    simulation there (measured 0.98 x); the sweep is that of the calibration's target,
    0.09-0.45 deg/s in steps of 0.015 deg/s (the optimum's resolution)."""
    m = gbt()
    d = select_dither(m, rate=PAPER_RUN.rate,
                      settings=DesignSettings(frequencies=(PAPER_RUN.frequency,),
                                              transient_time=PAPER_RUN.transient_time))
    assert d.feasible and d.frequency == PAPER_RUN.frequency, d.reason
    v = validate(d, m, amplitudes=np.arange(0.09, 0.4501, 0.015) * DEG,
                 duration=PAPER_RUN.duration, window=PAPER_RUN.window, ramp=PAPER_RUN.ramp)
    assert 1 / 1.5 <= d.amplitude / v.sweep_best_amplitude <= 1.5, v.table()
    assert 0.5 <= v.prediction_ratio <= 2.0, v.table()
