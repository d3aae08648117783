"""Limit-cycle prediction on the GBT-like model (toolkit.models.telescope) against the simulator."""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.analysis.limitcycle import compare_with_simulation, critical_rate, predict_limit_cycle
from toolkit.core.units import MDEG
from toolkit.simulation.simulator import simulate

RATE = 0.3 * MDEG


@pytest.fixture(scope="module")
def exact(model):
    return predict_limit_cycle(model.plant, model.friction, rate=RATE)


def test_gbt_exact_cycle_matches_simulator(model, exact):
    lc = exact
    assert lc.exists and lc.stable and lc.motion == "cycle"
    assert np.all(np.abs(lc.multipliers) < 1)
    # the simulator from rest, long enough for the transient (multiplier ~ -0.59 per
    # period) to die out: compare the last whole period (events_per_period stick onsets)
    sim = compare_with_simulation(model, prediction=lc, rate=RATE)
    assert sim.duration >= 5 * lc.period and sim.t_end <= sim.duration
    # an orbit holds the predicted number of stick onsets, not one (the interval between
    # consecutive onsets, ~8.6 s, is not the period), nor twice it (the leading multiplier
    # is negative, so the iterates come closest after two periods)
    assert sim.events_per_period == lc.events_per_period == 3
    assert lc.multipliers[0].real < 0
    # 2 % is the design requirement; the measured differences are ~3e-4 (dt = 1 ms)
    assert sim.period == pytest.approx(lc.period, rel=0.02)
    assert abs(sim.period_error) < 0.02
    for name in ("cross_elevation_error", "elevation_error", "encoder_error"):
        assert sim.peak_to_peak[name] == pytest.approx(lc.peak_to_peak[name], rel=0.02), name
        assert abs(sim.peak_to_peak_error[name]) < 0.02
    assert sim.stuck_fraction == pytest.approx(lc.stuck_fraction, abs=0.01)
    assert sim.settling < 0.01  # the last two orbits agree: the run has settled
    # the model's coordinates are relative to the command: nothing drifts over a cycle
    assert lc.drift == {}


def test_gbt_critical_rate_within_10_percent_of_simulator_onset(model):
    cr = critical_rate(model.plant, model.friction, bracket=(0.25 * MDEG, 0.5 * MDEG),
                       rtol=0.01)
    assert cr.sliding_stable  # sliding coexists with stick-slip below the boundary
    # the simulator's onset (from rest): stick-slip at 0.9 x, smooth at 1.1 x
    for factor, sticks in ((0.9, True), (1.1, False)):
        res = simulate(model.plant, model.friction, 400.0, dt=1e-3,
                       inputs={"rate": factor * cr.rate})
        assert (res.stuck_fraction(300.0, 400.0) > 0.2) is sticks, factor


def test_gbt_df_prediction_and_its_error(model, exact):
    df = predict_limit_cycle(model.plant, model.friction, rate=RATE, method="df")
    assert df.exists and "stiction" in df.reason
    # the bias is the mean wheel rate: tracking rate x wheel ratio (integral action)
    assert df.intersections[0]["bias"] == pytest.approx(RATE * model.wheel_ratio, rel=1e-9)
    # the DF misses the stick phases: it over-predicts the pointing cycle several-fold
    # (measured 5.5 x, README.md, limit-cycle section); assert the direction and size so a
    # change in either is noticed
    ratio = df.peak_to_peak["cross_elevation_error"] / exact.peak_to_peak[
        "cross_elevation_error"]
    assert 2.0 < ratio < 10.0


def test_compare_with_simulation_rejects_what_it_cannot_measure(model, exact):
    df = predict_limit_cycle(model.plant, model.friction, rate=RATE, method="df")
    with pytest.raises(ValueError, match="prediction has no exact cycle"):
        compare_with_simulation(model, prediction=df, rate=RATE)
    with pytest.raises(TypeError, match="prediction must be a LimitCycle"):
        compare_with_simulation(model, prediction={"period": 1.0}, rate=RATE)
    with pytest.raises(ValueError, match="fewer than two whole orbits"):
        compare_with_simulation(model, prediction=exact, rate=RATE, duration=60.0)
    with pytest.raises(ValueError, match="dt must resolve the cycle"):
        compare_with_simulation(model, prediction=exact, rate=RATE, dt=5.0)
    with pytest.raises(ValueError, match="outputs must name"):
        compare_with_simulation(model, prediction=exact, rate=RATE, outputs=["nope"])


def test_simulated_cycle_plot_overlays_the_exact_orbit(model, exact):
    import matplotlib

    matplotlib.use("Agg")
    sim = compare_with_simulation(model, prediction=exact, rate=RATE,
                                  outputs=["velocity", "cross_elevation_error"])
    fig = sim.plot(("velocity", "cross_elevation_error"))
    lines = [ln for ax in fig.axes for ln in ax.lines]
    assert len(lines) == 4  # simulated and exact, in each of the two panels
    assert fig.axes[1].get_ylabel() == "cross elevation error\n[mdeg]"
    t_exact, y_exact = lines[1].get_data()
    # the exact orbit, started at its best-matching stick onset, lies on the simulated one
    # (events quantised to dt = 1 ms: a few per cent of the velocity's peak at most)
    v_sim = np.interp(t_exact, sim.t, sim.outputs["velocity"])
    assert np.median(np.abs(v_sim - y_exact)) < 0.01 * np.ptp(y_exact)
