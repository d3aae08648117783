"""Dither designs against the reference simulator (toolkit.design.validation)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tests.plot_checks import assert_result_figure
from toolkit.core.units import ARCSEC, DEG, MDEG
from toolkit.design.selection import select_dither
from toolkit.design.validation import Validation, validate
from toolkit.models.telescope import gbt

RATE = 0.3 * MDEG


# a coarse step on purpose: what the test checks does not need the dither resolved
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_short_validation_run_and_plot(model, design):
    # a short run only to exercise the bookkeeping (not the accuracy: see the slow tests)
    v = validate(design, model, amplitudes=[0.5 * design.amplitude, 2 * design.amplitude],
                 duration=8.0, window=(6.0, 8.0), ramp=1.0, dt=1e-3)
    assert isinstance(v, Validation)
    assert v.amplitudes.size == 3 and design.amplitude in v.amplitudes
    assert np.all(np.diff(v.amplitudes) > 0)
    assert v.sweep_minimum == v.simulated_cross_elevation_error.min()
    assert v.ratio_to_sweep_minimum >= 1.0
    assert v.prediction_ratio == pytest.approx(
        v.chosen_predicted_cross_elevation_error / v.chosen_simulated_cross_elevation_error)
    assert v.dt == 1e-3 and v.window == (6.0, 8.0)
    assert "predicted" in v.table()
    fig = v.plot(error_unit="arcsec")
    assert_result_figure(fig, "Validation", "Hz")
    (ax,) = fig.axes
    assert ax.get_ylabel() == "max |cross-elevation error| [arcsec]"
    # the simulated points, drawn in arcsec
    np.testing.assert_allclose(ax.lines[0].get_ydata(),
                               v.simulated_cross_elevation_error / ARCSEC)


def test_default_step_resolves_the_dither(model, design):
    v = validate(design, model, amplitudes=[design.amplitude], duration=2.0,
                 window=(1.5, 2.0), ramp=1.0)
    assert v.dt == pytest.approx(1.0 / (320.618034 * design.frequency))


@pytest.mark.parametrize("kw, exc, match", [
    ({"design": "x"}, TypeError, "design must be a DitherDesign"),
    ({"model": 3.0}, TypeError, "model must be a TelescopeModel"),
    ({"window": (36.0, 50.0)}, ValueError, "window\\[1\\] must lie in"),
    ({"window": (2.0, 10.0), "ramp": 5.0}, ValueError, "window\\[0\\] must lie in"),
    ({"window": (35.0,)}, ValueError, "window must be a"),
    ({"dt": 0.0}, ValueError, "dt must be > 0"),
    ({"amplitudes": [-1.0]}, ValueError, "amplitudes must be > 0"),
])
def test_bad_input(model, design, kw, exc, match):
    args = {"design": design, "model": model}
    args.update(kw)
    with pytest.raises(exc, match=match):
        validate(**args)


def test_infeasible_design_is_refused(model):
    d = select_dither(model, rate=RATE, budget=1e-12)
    with pytest.raises(ValueError, match="not feasible"):
        validate(d, model)


def _check_targets(v: Validation):
    # issue 5: the chosen amplitude's simulated maximum cross-elevation error within
    # 1.5 x of the sweep's minimum, and the prediction within 2 x of the simulation
    assert v.ratio_to_sweep_minimum <= 1.5, v.table()
    assert 0.5 <= v.prediction_ratio <= 2.0, v.table()
    # and the dither does its job: at least 10 x below the undithered error
    assert v.chosen_simulated_cross_elevation_error < 0.1 * v.undithered_cross_elevation_error


@pytest.mark.slow
def test_gbt_design_against_simulator(model, design):
    v = validate(design, model)
    _check_targets(v)
    # the sweep is the paper's Fig. 8: too small a dither leaves stick-slip errors
    small = v.amplitudes < 0.5 * design.amplitude
    assert np.all(v.simulated_cross_elevation_error[small] > 10 * v.sweep_minimum)
    # and the prediction follows the simulated right branch within 2 x
    big = (v.amplitudes >= design.amplitude) & v.predicted_feasible
    ratio = v.predicted_cross_elevation_error[big] / v.simulated_cross_elevation_error[big]
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [
    {"a": 1.3},  # stiction 30 % above Coulomb instead of 25 %
    {"mu": 0.002},  # the paper's highest friction coefficient instead of 0.0015
    {"position_bandwidth": 0.2},  # another position-loop gain
])
def test_other_plants_against_simulator(overrides):
    m = gbt(**overrides)
    d = select_dither(m, rate=RATE)
    assert d.feasible, d.reason
    _check_targets(validate(d, m))


# a coarse step on purpose: what the test checks does not need the dither resolved
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_amplitude_units_in_table(model, design):
    v = validate(design, model, amplitudes=[design.amplitude], duration=2.0,
                 window=(1.5, 2.0), ramp=1.0, dt=1e-3)
    assert f"{design.amplitude / DEG:.4g} deg/s" in v.table()


# a coarse step on purpose: what the test checks does not need the dither resolved
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_gaussian_verdict_against_simulator(model):
    from toolkit.friction.dither import Dither
    d = select_dither(model, rate=RATE, choose_waveform=True)
    g = d.waveforms[3]
    assert g.waveform == "gaussian" and g.feasible
    hold = g.frequency
    for seed in (1, 2, 3):
        res = model.track(RATE, dither=Dither(g.amplitude, hold, "gaussian", ramp=5.0,
                                              seed=seed), dt=1e-4)
        sim = res.max_abs("cross_elevation_error", 35.0, 40.0)
        # the expected maximum of a Gaussian error (Rice) against one realisation of it;
        # measured 0.70, 1.38 and 1.37 for seeds 1-3
        assert 0.5 <= g.predicted_cross_elevation_error / sim <= 2.0


def test_bare_plant_validation():
    from tests.design.test_design_plants import two_mass_plant
    from toolkit.friction.karnopp import Karnopp
    p = two_mass_plant()
    law = Karnopp(1e8, 1.25e8, 0.67 * MDEG / 50)
    d = select_dither(p, law, rate=RATE, sample_rate=1000.0)
    v = validate(d, p, friction=law, amplitudes=[d.amplitude], duration=4.0,
                 window=(3.0, 4.0), ramp=1.0)
    assert v.amplitudes.size == 1 and v.frequency == d.frequency
    with pytest.raises(ValueError, match="friction must be given"):
        validate(d, p)


# a coarse step on purpose: what the test checks does not need the dither resolved
@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_sweep_minimum_is_refined_about_the_sweeps_minimum(model, design):
    grid = design.amplitude * np.array([0.5, 1.5, 3.0])
    kw = dict(duration=8.0, window=(6.0, 8.0), ramp=1.0, dt=1e-3)
    plain = validate(design, model, amplitudes=grid, **kw)
    # no refinement unless asked, and nothing reported for it
    assert plain.refined_amplitudes.size == 0 and np.isnan(plain.minimum_spread)
    assert plain.sweep_minimum == plain.simulated_cross_elevation_error.min()
    v = validate(design, model, amplitudes=grid, refine=3, **kw)
    # the sweep itself is the same runs
    np.testing.assert_array_equal(v.simulated_cross_elevation_error,
                                  plain.simulated_cross_elevation_error)
    j = int(np.argmin(v.simulated_cross_elevation_error))
    lo, hi = v.amplitudes[max(j - 1, 0)], v.amplitudes[min(j + 1, v.amplitudes.size - 1)]
    r = v.refined_amplitudes
    assert r.size == 3 and np.all((r > lo) & (r < hi))
    assert v.coarse_minimum == plain.sweep_minimum
    both = np.concatenate([v.simulated_cross_elevation_error, v.refined_cross_elevation_error])
    assert v.sweep_minimum == both.min() <= v.coarse_minimum
    assert v.sweep_best_amplitude in np.concatenate([v.amplitudes, r])
    assert v.ratio_to_sweep_minimum == pytest.approx(
        v.chosen_simulated_cross_elevation_error / v.sweep_minimum)
    inside = (v.amplitudes >= lo) & (v.amplitudes <= hi)
    around = np.concatenate([v.refined_cross_elevation_error,
                             v.simulated_cross_elevation_error[inside]])
    assert v.minimum_spread == pytest.approx((around.max() - around.min()) / around.min())
    assert "refined with 3 amplitudes" in v.table()
    with pytest.raises(ValueError, match="refine"):
        validate(design, model, amplitudes=grid, refine=-1, **kw)


@pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")
def test_sweep_refinement_on_a_bare_two_mass_plant():
    """The refinement on an axis that is not the GBT model (a coarse step and a short
    run: only the bookkeeping is checked)."""
    from tests.design.test_design_plants import two_mass_plant
    from toolkit.friction.karnopp import Karnopp

    p = two_mass_plant()
    law = Karnopp(1e8, 1.25e8, 0.67 * MDEG / 50)
    d = select_dither(p, law, rate=RATE, sample_rate=1000.0)
    v = validate(d, p, friction=law, amplitudes=[0.5 * d.amplitude, 2 * d.amplitude],
                 duration=2.0, window=(1.5, 2.0), ramp=1.0, dt=1e-3, refine=2)
    assert v.refined_amplitudes.size == 2
    assert v.sweep_minimum <= v.coarse_minimum == v.simulated_cross_elevation_error.min()
    assert v.minimum_spread >= 0.0 and np.isfinite(v.minimum_spread)


@pytest.mark.slow
def test_refined_sweep_minimum_does_not_depend_on_the_grid():
    """Two sweeps on different grids (9 amplitudes over 0.25-4 x the design, 8 over
    0.3-3.6 x), each refined by 6 amplitudes about its minimum, at the step rule's step
    on the bare two-mass plant: their minima agree within the spread each reports
    (measured 3.2187e-6 and 3.2496e-6 rad, 0.96 % apart, spreads 0.268 and
    0.233)."""
    from tests.design.test_design_plants import two_mass_plant
    from toolkit.friction.karnopp import Karnopp

    p = two_mass_plant()
    law = Karnopp(1e8, 1.25e8, 0.67 * MDEG / 50)
    d = select_dither(p, law, rate=RATE, sample_rate=1000.0)
    runs = []
    for grid in (np.geomspace(0.25, 4.0, 9), np.geomspace(0.3, 3.6, 8)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            runs.append(validate(d, p, friction=law, amplitudes=d.amplitude * grid,
                                 duration=4.0, window=(2.0, 4.0), ramp=1.0, refine=6))
    a, b = runs
    assert np.isfinite(a.minimum_spread) and np.isfinite(b.minimum_spread)
    gap = abs(a.sweep_minimum - b.sweep_minimum) / min(a.sweep_minimum, b.sweep_minimum)
    assert gap <= min(a.minimum_spread, b.minimum_spread), (gap, a.minimum_spread,
                                                            b.minimum_spread)
