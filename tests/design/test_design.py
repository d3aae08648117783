"""Dither selection and the design chart from linear analysis (toolkit.design.selection)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.design.test_design_plants import two_mass_plant
from tests.lazy import ct
from toolkit.core.units import DEG, MDEG
from toolkit.design.selection import (
    MARGIN,
    DesignChart,
    DitherDesign,
    DitherPredictor,
    design_chart,
    select_dither,
    structural_mode_frequency,
)
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp

RATE = 0.3 * MDEG


def test_gbt_design_meets_every_constraint(model, design):
    assert isinstance(design, DitherDesign) and design.feasible
    names = {c.name for c in design.constraints}
    assert {"breakaway", "linear_band", "structure", "settling", "delivery",
            "sampling"} <= names
    assert all(c.satisfied for c in design.constraints)
    # the structure constraint reads the model's modes: 3 x its highest listed mode
    f_mode = max(model.params["mode_frequency"].value)
    assert design.frequency >= 3.0 * f_mode
    assert model.sample_rate / design.frequency >= 10.0
    # the breakaway record is consistent with its own definition: w J a, scaled to the
    # applied-torque amplitude of an inertial wheel, against the design margin times its
    # value at the predicted quench amplitude (the dwell rule, the default), or times
    # sqrt(Ts^2 + (pi Tc / 2)^2) with the breakaway rule
    br = next(c for c in design.constraints if c.name == "breakaway")
    Tc, Ts = model.friction.Tc, model.friction.Ts
    margin = design.settings.margin
    assert margin == MARGIN and design.settings.quench_rule == "dwell"
    at_q = DitherPredictor(model, rate=RATE).evaluate([design.quench_amplitude],
                                                      [design.frequency])
    assert br.bound == pytest.approx(margin * float(at_q.breakaway[0, 0]), rel=1e-9)
    old = select_dither(model, rate=RATE, check_need=False, quench_rule="breakaway")
    br_old = next(c for c in old.constraints if c.name == "breakaway")
    assert br_old.bound == pytest.approx(margin * math.hypot(Ts, math.pi * Tc / 2), rel=1e-12)
    J = 1.0 / float(model.plant.C[0] @ model.plant.B[:, 0])  # velocity row, friction column
    w = 2 * math.pi * design.frequency
    bare = math.hypot(Ts, math.pi * Tc / 2)
    scale = bare / math.sqrt(bare ** 2 - (4 * Tc / math.pi) ** 2)
    assert br.value == pytest.approx(w * J * design.wheel_amplitude * scale, rel=1e-9)
    # predicted errors are positive, finite and far below the stick-slip error
    assert 0 < design.predicted_cross_elevation_error < 0.1 * MDEG
    assert 0 < design.predicted_elevation_error < 0.1 * MDEG
    assert design.averaged is not None and design.averaged.in_linear_band
    # the wheel amplitude of the design and of averaged_system are the same calculation
    assert design.averaged.wheel_amplitude == pytest.approx(design.wheel_amplitude, rel=1e-6)
    assert "breakaway" in design.table()
    # the prediction is the maximum over a period of the synthesised error plus the
    # decayed start-up error: bounded by the sum of its parts (triangle inequality) and
    # by the fundamental's amplitude below (the harmonics are orthogonal to it)
    parts = (design.dither_leakage + design.harmonic_leakage + design.residual
             + design.transient)
    assert design.predicted_cross_elevation_error <= parts * (1 + 1e-12)
    assert design.predicted_cross_elevation_error >= design.transient + 0.99 * (
        design.dither_leakage - design.harmonic_leakage - design.residual)


def test_design_is_the_minimum_of_its_own_prediction(model, design):
    # halving or doubling the amplitude at the chosen frequency predicts more error (or
    # breaks a constraint): the choice is the bottom of the predicted Fig. 8 curve
    for factor in (0.5, 2.0):
        other = select_dither(model, rate=RATE, frequencies=[design.frequency],
                              amplitudes=[factor * design.amplitude])
        if other.feasible:
            assert other.predicted_cross_elevation_error > design.predicted_cross_elevation_error


def test_start_error_override(model, design):
    # the default start-up error is the first breakaway from rest; a larger one given
    # by the user decays the same way, so the remaining transient scales with it
    # (the stuck-start model, transient_model="breakaway", is the one that reads it)
    big = select_dither(model, rate=RATE, frequencies=[design.frequency],
                        amplitudes=[design.amplitude], start_error=1e-3,
                        transient_model="breakaway")
    base = select_dither(model, rate=RATE, frequencies=[design.frequency],
                         amplitudes=[design.amplitude], transient_model="breakaway")
    assert base.transient > 0
    first = base.transient / math.exp(
        next(c.value for c in base.constraints if c.name == "settling")
        * base.settings.transient_time)
    assert big.transient == pytest.approx(base.transient * 1e-3 / first, rel=1e-9)
    assert big.predicted_cross_elevation_error > base.predicted_cross_elevation_error


def test_design_to_dict_is_json(design):
    import json
    d = json.loads(json.dumps(design.to_dict()))
    assert d["amplitude"] == design.amplitude and d["feasible"] is True
    assert [c["name"] for c in d["constraints"]] == [c.name for c in design.constraints]


def test_design_dither_object(design):
    d = design.dither(ramp=2.0)
    assert isinstance(d, Dither)
    assert (d.amplitude, d.frequency, d.waveform, d.ramp) == (
        design.amplitude, design.frequency, "sine", 2.0)


def test_budget_too_tight_is_infeasible_verdict(model):
    d = select_dither(model, rate=RATE, budget=1e-12)
    assert not d.feasible
    assert "budget" in d.reason
    assert d.amplitude is None and d.predicted_cross_elevation_error is None
    with pytest.raises(ValueError, match="not feasible"):
        d.dither()


def test_amplitudes_too_small_is_infeasible_verdict(model):
    d = select_dither(model, rate=RATE, frequencies=[30.0], amplitudes=[1e-4 * DEG])
    assert not d.feasible and d.amplitude is None
    assert "breakaway" in d.reason


def test_choose_waveform_compares_all_four(model):
    d = select_dither(model, rate=RATE, choose_waveform=True)
    assert d.feasible
    assert [v.waveform for v in d.waveforms] == ["sine", "triangle", "square", "gaussian"]
    gauss = d.waveforms[3]
    assert gauss.feasible and "reaches 0 Hz" in gauss.explanation
    # the held Gaussian sequence leaks its low-frequency content: far worse than a sine
    assert gauss.predicted_cross_elevation_error > 100 * d.predicted_cross_elevation_error
    assert d.waveform == "sine" and "Waveform:" in d.reason
    # the fundamental per unit peak is read from the Dither signals: sine 1, square 4/pi,
    # triangle 8/pi^2 (FFT of 4096 samples: exact to 1e-6)
    ratios = {v.waveform: v.fundamental_ratio for v in d.waveforms[:3]}
    assert ratios["sine"] == pytest.approx(1.0, abs=1e-6)
    assert ratios["square"] == pytest.approx(4 / math.pi, abs=1e-3)
    assert ratios["triangle"] == pytest.approx(8 / math.pi ** 2, abs=1e-6)


def test_design_chart(model, design):
    chart = design_chart(model, rate=RATE)
    assert isinstance(chart, DesignChart)
    nf, na = chart.frequencies.size, chart.amplitudes.size
    assert chart.cross_elevation_error.shape == (nf, na) == chart.feasible.shape
    assert np.all(np.isfinite(chart.cross_elevation_error[chart.predicted]))
    assert np.any(chart.feasible) and not np.all(chart.feasible)
    assert not np.any(chart.feasible & ~chart.predicted)
    assert chart.design.amplitude == pytest.approx(design.amplitude)
    from tests.plot_checks import assert_result_figure

    fig = chart.plot(error_unit="arcsec")
    assert_result_figure(fig, "Design chart", "sine dither")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "commanded dither amplitude [deg/s]"
    (star,) = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert star.get_xdata()[0] == pytest.approx(chart.design.amplitude / DEG)
    assert "[arcsec]" in fig.axes[1].get_ylabel()  # the colour bar


def test_structural_modes_of_a_bare_plant():
    # the two-mass plant has a 2 Hz dish mode (2 % damping) and a 12 Hz wheel-against-
    # structure mode that the rate loop damps heavily (closed-loop damping ratio 0.75):
    # only the dish mode is lightly damped; its closed-loop pole is -0.251 + 12.564j
    f, source = structural_mode_frequency(two_mass_plant())
    assert f == pytest.approx(abs(complex(-0.2513, 12.5639)) / (2 * math.pi), rel=1e-3)
    assert "poles" in source


def test_bare_plant_design():
    p = two_mass_plant()
    Tc = 1e8
    law = Karnopp(Tc, 1.25 * Tc, 0.67 * MDEG / 50)
    d = select_dither(p, law, rate=RATE, sample_rate=1000.0)
    assert d.feasible, d.reason
    assert all(c.satisfied for c in d.constraints)
    # the exact stick-slip analysis decides the need (this plant has no integrator; its
    # cycle agrees with the simulator, tests/analysis/test_limitcycle_loops.py)
    assert d.needed is True and "stick-slip" in d.undithered


@pytest.mark.parametrize("kw, match", [
    ({"rate": 0.0}, "rate must be > 0"),
    ({"rate": -RATE}, "rate must be > 0"),
    ({"frequencies": [600.0]}, "frequency 600 Hz is at or above the controller's Nyquist"),
    ({"frequencies": [30.0, 500.0]}, "frequency 500 Hz"),
    ({"waveform": "gaussian"}, "waveform must be one of"),
    ({"min_mode_ratio": 0.5}, "min_mode_ratio must be >= 1"),
    ({"samples_per_period": 1}, "samples_per_period must be >= 2"),
    ({"budget": -1.0}, "budget must be > 0"),
    ({"amplitudes": [np.nan]}, "amplitudes must be finite"),
    ({"frequencies": [-3.0]}, "frequencies must be > 0"),
    ({"transient_time": -1.0}, "transient_time must be >= 0"),
])
def test_bad_input(model, kw, match):
    args = {"rate": RATE}
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        select_dither(model, **args)


def test_missing_rate_and_friction():
    p = two_mass_plant()
    with pytest.raises(ValueError, match="friction must be given"):
        select_dither(p, rate=RATE)
    with pytest.raises(ValueError, match="rate must be given"):
        select_dither(p, Karnopp(1e8, 1.25e8, 1e-5))


def test_unstable_loop_and_convention():
    p = two_mass_plant()
    A = np.array(p.A)
    A[7, 7] = +1.0  # negative damping on the dish mode
    bad = ct.ss(A, p.B, p.C, p.D, inputs=p.input_labels, outputs=p.output_labels)
    with pytest.raises(ValueError, match="model_or_plant: the linear loop"):
        select_dither(bad, Karnopp(1e8, 1.25e8, 1e-5), rate=RATE)
    nod = p[:, ["friction", "rate"]]
    with pytest.raises(ValueError, match="input named 'dither'"):
        select_dither(nod, Karnopp(1e8, 1.25e8, 1e-5), rate=RATE)


@pytest.mark.parametrize(("overrides", "rate_mdeg_s", "needed"), [
    ({}, 0.3, True),                 # the paper's case: stick-slip without dither
    ({"mu": 0.0012}, 0.3, True),     # the lightest published friction: still stick-slip
    ({"mu": 0.001}, 0.3, False),     # lighter than published: slides from rest
    ({}, 0.5, False),                # above the onset (about 0.35 mdeg/s from rest)
])
def test_dither_needed_agrees_with_the_simulator(overrides, rate_mdeg_s, needed):
    """The design says whether a dither is needed at all, and the reference simulator
    agrees: from rest (the paper's start), with the wheel held for more than 10 % of the
    time after the 20 s start-up exactly when stick-slip is predicted. (Measured: 0.78
    stuck at 0.3 mdeg/s on the GBT model, 0.67 with mu = 0.0012, 0 in the sliding
    cases.)"""
    from toolkit.models.telescope import gbt

    m = gbt(**overrides)
    d = select_dither(m, rate=rate_mdeg_s * MDEG)
    assert d.needed is needed
    assert d.undithered.startswith("dither needed" if needed else "no dither needed")
    assert d.feasible  # the design is computed either way
    run = m.track(rate_mdeg_s * MDEG)
    assert (run.stuck_fraction(20.0, 40.0) > 0.1) is needed


def test_dither_needed_can_be_skipped(model):
    d = select_dither(model, rate=0.3 * MDEG, check_need=False)
    assert d.needed is None and d.undithered == ""
    with pytest.raises(TypeError, match="check_need"):
        select_dither(model, rate=0.3 * MDEG, check_need="yes")


@pytest.mark.parametrize("budget", [None, 2e-9])
def test_feasible_only_grid_matches_the_full_evaluation(tmp_path, budget):
    """The design's search computes the output waves only where every constraint holds
    (``evaluate(feasible_only=True)``). The regions come from the same balance and are
    the same; on the feasible points the errors are the full evaluation's up to the
    rounding of a phase-synthesis matrix product of another size (summing 16 terms in
    another order: a few ulps, far below 1e-12 relative); elsewhere they are NaN, or,
    with a budget (which needs the errors everywhere), the whole grid's. And the design
    made from that search chooses the full grid's best point (an 18-m axis)."""
    from toolkit.design.selection import TIE, DesignSettings, DitherPredictor
    from toolkit.models.telescope import from_toml

    path = tmp_path / "a18.toml"
    path.write_text('name = "18-m azimuth"\nbase = "gbt"\n[parameters]\n'
                    'moving_mass = "6e4 kg"\ntrack_radius = "5.5 m"\n'
                    'wheel_radius = "0.25 m"\nmu = 0.003\n')
    model = from_toml(path)
    rtol = 1e-12
    pred = DitherPredictor(model, rate=RATE, settings=DesignSettings(budget=budget))
    d_break = pred.breakaway_amplitudes()
    amps = np.geomspace(0.5 * d_break.min(), 30.0 * d_break.max(), 60)
    full = pred.evaluate(amps)
    part = pred.evaluate(amps, feasible_only=True)
    f = full.feasible
    assert f.any() and not f.all()
    assert set(part.masks) == set(full.masks)
    for k in full.masks:
        assert np.array_equal(part.masks[k], full.masks[k]), k
    for name in ("cross_elevation_error", "elevation_error", "dither_leakage",
                 "harmonic_leakage", "residual"):
        a, b = getattr(part, name), getattr(full, name)
        np.testing.assert_allclose(a[f], b[f], rtol=rtol, atol=0, err_msg=name)
        if budget is None:
            assert np.isnan(a[~f]).all(), name
        else:
            np.testing.assert_allclose(a, b, rtol=rtol, atol=0, err_msg=name)
    # the choice over these candidates: the full grid's least error, ties within TIE to
    # the smallest amplitude, then the lowest frequency
    d = select_dither(model, rate=RATE, budget=budget, amplitudes=amps, check_need=False)
    score = np.where(f, full.cross_elevation_error, np.inf)
    cand = np.argwhere(score <= score.min() * TIE)
    i_f, i_a = cand[np.lexsort((cand[:, 0], amps[cand[:, 1]]))[0]]
    assert d.feasible and d.amplitude == amps[i_a] and d.frequency == full.frequencies[i_f]
    # and its margins are the full grid's at that point
    value = {c.name: c.value for c in d.constraints}
    assert value["breakaway"] == pytest.approx(full.breakaway[i_f, i_a], rel=rtol)
    assert value["linear_band"] == pytest.approx(full.band_ratio[i_f, i_a], rel=rtol)
    assert d.wheel_amplitude == pytest.approx(full.wheel_amplitude[i_f, i_a], rel=rtol)


def test_with_waveform_equals_a_predictor_built_for_it():
    # the waveform comparison shares the loop's responses between waveforms: the shared
    # predictor must give what one built for the waveform gives, bit for bit (the
    # two-mass axis)
    from toolkit.core import checks as check
    from toolkit.design.selection import DesignSettings, DitherPredictor

    plant, law = two_mass_plant(), Karnopp(1e8, 1.25e8, 1e-6)
    sine = DitherPredictor(plant, law, rate=1e-4, settings=DesignSettings())
    amps = np.geomspace(0.5, 30.0, 7) * sine.breakaway_amplitudes().min()
    for wf in ("triangle", "square"):
        shared = sine.with_waveform(wf)
        own = DitherPredictor(plant, law, rate=1e-4, settings=DesignSettings(waveform=wf))
        assert shared.settings == own.settings and shared.settings.waveform == wf
        a, b = shared.evaluate(amps), own.evaluate(amps)
        for name in ("cross_elevation_error", "wheel_amplitude", "breakaway", "feasible"):
            assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert sine.settings.waveform == "sine"  # the original is untouched
    with pytest.raises(check.ParameterError, match="waveform must be one of"):
        sine.with_waveform("gaussian")
