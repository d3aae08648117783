"""Limit-cycle prediction on the GBT-like model (toolkit.telescope) against the simulator."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.limitcycle import critical_rate, predict_limit_cycle
from toolkit.simulate import simulate
from toolkit.telescope import gbt
from toolkit.units import MDEG

RATE = 0.3 * MDEG


@pytest.fixture(scope="module")
def model():
    return gbt()


@pytest.fixture(scope="module")
def exact(model):
    return predict_limit_cycle(model.plant, model.friction, {"rate": RATE})


@pytest.mark.slow
def test_gbt_exact_cycle_matches_simulator(model, exact):
    lc = exact
    assert lc.exists and lc.stable and lc.motion == "cycle"
    assert np.all(np.abs(lc.multipliers) < 1)
    # the simulator from rest, long enough for the transient (multiplier ~0.35 per
    # period) to die out: compare the last whole period (events_per_period stick onsets)
    res = simulate(model.plant, model.friction, 8 * lc.period + 40.0, 1e-3,
                   inputs={"rate": RATE})
    onsets = np.flatnonzero(np.diff(res.stuck.astype(int)) == 1) + 1
    i0, i1 = onsets[-1 - lc.events_per_period], onsets[-1]
    period = res.t[i1] - res.t[i0]
    # 2 % is the design requirement; the measured differences are ~1e-4 (dt = 1 ms)
    assert period == pytest.approx(lc.period, rel=0.02)
    for name in ("cross_elevation_error", "elevation_error", "encoder_error"):
        sim_ptp = np.ptp(res[name][i0:i1])
        assert sim_ptp == pytest.approx(lc.peak_to_peak[name], rel=0.02), name
    # the model's coordinates are relative to the command: nothing drifts over a cycle
    assert lc.drift == {}


@pytest.mark.slow
def test_gbt_critical_rate_within_10_percent_of_simulator_onset(model):
    cr = critical_rate(model.plant, model.friction, bracket=(0.25 * MDEG, 0.5 * MDEG),
                       rtol=0.01)
    assert cr.sliding_stable  # sliding coexists with stick-slip below the boundary
    # the simulator's onset (from rest): stick-slip at 0.9 x, smooth at 1.1 x
    for factor, sticks in ((0.9, True), (1.1, False)):
        res = simulate(model.plant, model.friction, 400.0, 1e-3,
                       inputs={"rate": factor * cr.rate})
        assert (res.stuck_fraction(300.0, 400.0) > 0.2) is sticks, factor


@pytest.mark.slow
def test_gbt_df_prediction_and_its_error(model, exact):
    df = predict_limit_cycle(model.plant, model.friction, {"rate": RATE}, method="df")
    assert df.exists and "stiction" in df.reason
    # the bias is the mean wheel rate: tracking rate x wheel ratio (integral action)
    assert df.intersections[0]["bias"] == pytest.approx(RATE * model.wheel_ratio, rel=1e-9)
    # the DF misses the stick phases: it over-predicts the pointing cycle several-fold
    # (measured 5.5 x, docs/sections/limitcycle.md); assert the direction and size so a
    # change in either is noticed
    ratio = df.peak_to_peak["cross_elevation_error"] / exact.peak_to_peak[
        "cross_elevation_error"]
    assert 2.0 < ratio < 10.0
