"""No silent step artefacts: every dithered run picks a step that resolves the dither
unless one is given, a given step too long for it gets a warning (API) or a note (CLI),
and the step used is reported in every output."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from tests.cli_helpers import run_main
from tests.design.test_design_plants import two_mass_plant
from toolkit.core.units import MDEG
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate
from toolkit.simulation.steps import (
    BAND_STEPS,
    MAX_STEPS_PER_PERIOD,
    STEPS_PER_PERIOD,
    UNDITHERED_STEP,
    StepWarning,
    resolving_step,
)
from toolkit.studies import cases
from toolkit.studies import sweeps as sw

RATE = 0.3 * MDEG
TWO_MASS_LAW = Karnopp(1e8, 1.25e8, 0.67 * MDEG / 50)
#: the dither of the two-mass axis measured in toolkit.simulation.steps: 0.2807 deg/s at 100 Hz
TWO_MASS_DITHER = (0.0048990694893579585, 100.0)


def _chosen(design, ramp=5.0):
    return Dither(design.amplitude, design.frequency, design.waveform, ramp=ramp)


@pytest.mark.slow
def test_default_step_matches_a_fine_reference_on_gbt():
    """On the compliant-drive GBT variant with its design (0.786 deg/s at 41.9 Hz), a
    run at the default step is within 10 % of one at a quarter of it (measured 0.586
    against 0.555 udeg, 6 %). At the built-in model's design (94.0 Hz) it is not: 1.30
    against 1.87 udeg with this 5 s ramp, and in the paper's run 1.04 against 1.29 udeg
    (1.19 at an eighth; docs/guide/design-report.md)."""
    from toolkit.design.selection import select_dither
    from toolkit.models.telescope import gbt_soft_drive

    model = gbt_soft_drive()
    design = select_dither(model, rate=RATE, check_need=False)
    d = _chosen(design)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepWarning)  # the default never warns
        run = model.track(RATE, dither=d)
    assert run.dt == pytest.approx(1.0 / (STEPS_PER_PERIOD * design.frequency), rel=1e-12)
    fine = model.track(RATE, dither=d, dt=run.dt / 4)
    a = run.max_abs("cross_elevation_error", 35.0, 40.0)
    b = fine.max_abs("cross_elevation_error", 35.0, 40.0)
    assert abs(a / b - 1) < 0.10


@pytest.mark.slow
def test_default_step_matches_a_fine_reference_on_the_two_mass_axis():
    """This axis's wheel swings 283 times its slow rate. With the events located the
    default is rule 1 (320.6 steps per period), within 10 % of a run at a quarter of it;
    with them at the step boundaries the band-ratio rule decides (over 8 x as many
    steps)."""
    p = two_mass_plant()
    amp, freq = TWO_MASS_DITHER
    inputs = {"rate": RATE, "dither": Dither(amp, freq, ramp=2.0)}
    run = simulate(p, TWO_MASS_LAW, 20.0, inputs=inputs)
    assert 1.0 / (run.dt * freq) == pytest.approx(STEPS_PER_PERIOD, rel=1e-12)
    boundary = resolving_step(p, TWO_MASS_LAW, inputs=inputs, events=False)[0]
    assert 1.0 / (boundary * freq) > 8 * STEPS_PER_PERIOD
    fine = simulate(p, TWO_MASS_LAW, 20.0, dt=run.dt / 4, inputs=inputs)
    a = run.max_abs("cross_elevation_error", 15.0, 20.0)
    b = fine.max_abs("cross_elevation_error", 15.0, 20.0)
    assert abs(a / b - 1) < 0.10


def test_the_rule(model, design):
    assert resolving_step()[0] == UNDITHERED_STEP
    assert resolving_step(model.plant, model.friction, inputs={"rate": RATE})[0] == UNDITHERED_STEP
    dt, rule = resolving_step(model.plant, model.friction,
                              inputs={"rate": RATE, "dither": _chosen(design)})
    assert dt == pytest.approx(1 / (STEPS_PER_PERIOD * design.frequency), rel=1e-12)
    assert "steps per period" in rule
    # a slow dither never gets a step longer than the undithered one
    slow = Dither(design.amplitude, 0.1)
    assert resolving_step(model.plant, model.friction,
                          inputs={"dither": slow})[0] == UNDITHERED_STEP
    # the two-mass axis, with the events at the step boundaries: at least BAND_STEPS x
    # a / v_s steps per period; with them located (the default), rule 1 alone
    from toolkit.linear.averaged import averaged_system
    p = two_mass_plant()
    for amp, freq in (TWO_MASS_DITHER, (10 * TWO_MASS_DITHER[0], 100.0)):
        d2 = Dither(amp, freq)
        av = averaged_system(p, TWO_MASS_LAW, d2, rate=RATE)
        located, why = resolving_step(p, TWO_MASS_LAW, inputs={"rate": RATE, "dither": d2})
        assert located == pytest.approx(1 / (STEPS_PER_PERIOD * freq), rel=1e-12)
        assert "slow rate" not in why
        dt2, rule2 = resolving_step(p, TWO_MASS_LAW, inputs={"rate": RATE, "dither": d2},
                                    events=False)
        n = 1.0 / (dt2 * freq)
        ratio = av.wheel_amplitude / abs(av.slow_wheel_rate)
        if BAND_STEPS * ratio < MAX_STEPS_PER_PERIOD:
            assert BAND_STEPS * ratio <= n <= BAND_STEPS * ratio + 1
        else:  # a wheel swinging thousands of times its slow rate: the cap
            assert n == pytest.approx(MAX_STEPS_PER_PERIOD, rel=1e-12) and "capped" in rule2
        assert "slow rate" in rule2


def test_a_step_too_long_warns_with_the_step_needed(model, design):
    d = _chosen(design)
    need = resolving_step(model.plant, model.friction, inputs={"rate": RATE, "dither": d})[0]
    with pytest.warns(StepWarning, match=f"needs dt <= {need:.4g} s") as rec:
        res = model.track(RATE, dither=d, duration=1.0, dt=1e-3)
    assert rec[0].filename == __file__  # points at the caller's line
    assert res.dt == 1e-3  # the user's step is used, not replaced
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepWarning)
        model.track(RATE, duration=1.0, dt=1e-3)  # no dither: 1 ms is fine
        model.track(RATE, dither=d, duration=1.0, dt=need)


def test_sweep_steps_per_case_in_the_table_and_the_cache_key(model, design, tmp_path):
    grid = {"amplitude": [0.0, design.amplitude], "frequency": [design.frequency]}
    kw = dict(duration=2.0, window=(1.0, 2.0), workers=1, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepWarning)
        table = sw.sweep(model, grid=grid, cache_dir=tmp_path, **kw)
    dts = table["dt"]
    need = resolving_step(model.plant, model.friction,
                          inputs={"rate": RATE, "dither": _chosen(design)})[0]
    assert dts[0] == UNDITHERED_STEP and dts[1] == pytest.approx(need, rel=1e-12)
    # the step is part of the key: the same case at another step is another record
    nominal = cases.nominal_friction(model)
    settings = cases.run_settings(duration=2.0, dt=None, window=(1.0, 2.0), ramp=0.0)
    case = cases.complete_case({"amplitude": design.amplitude}, nominal=nominal,
                               settings=settings)
    fp = sw.model_fingerprint(model)
    k1 = sw.case_key({**case, "dt": need}, fingerprint=fp)
    k2 = sw.case_key({**case, "dt": 2 * need}, fingerprint=fp)
    assert k1 != k2
    with pytest.warns(StepWarning, match="cannot resolve the dither") as rec:
        coarse = sw.sweep(model, grid=grid, dt=1e-3, **kw)
    assert len([w for w in rec if issubclass(w.category, StepWarning)]) == 1
    assert np.all(coarse["dt"] == 1e-3)


def test_robustness_runs_each_pair_at_one_resolving_step(model, design):
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepWarning)
        rob = sw.robustness(model, design_or_dither=_chosen(design, ramp=0.0), n=2, seed=3,
                            duration=2.0, window=(1.0, 2.0), workers=1, progress=False)
    dts = rob.table["dt"]
    assert np.all(dts <= 1.0 / (STEPS_PER_PERIOD * design.frequency) * (1 + 1e-12))
    assert "simulator step" in rob.describe()


def test_cli_simulate_reports_the_step_everywhere(capsys, tmp_path, design):
    amp = f"{design.amplitude}rad/s"
    freq = f"{design.frequency}Hz"
    out_csv = tmp_path / "run.csv"
    status, out, err = run_main(["simulate", "--amplitude", amp, "--frequency", freq,
                                 "--duration", "2s", "--window", "1s", "2s", "--json",
                                 "--out", str(out_csv)], capsys)
    assert status == 0, err
    data = json.loads(out)
    need = 1.0 / (STEPS_PER_PERIOD * design.frequency)
    assert data["dt"] == pytest.approx(need, rel=1e-12) and data["dt_note"] is None
    assert "resolve the dither" in data["dt_rule"]
    header = out_csv.read_text().splitlines()[0].split(",")
    assert "dt [s]" in header
    col = np.loadtxt(out_csv, delimiter=",", skiprows=1)[:, header.index("dt [s]")]
    assert np.all(col == data["dt"])
    status, out, err = run_main(["simulate", "--amplitude", amp, "--frequency", freq,
                                 "--duration", "2s", "--window", "1s", "2s", "--dt", "1ms"],
                                capsys)
    assert status == 0 and err == ""  # a note on stdout, no Python warning on stderr
    assert "dt = 1 ms (given by --dt)" in out
    assert f"needs --dt {need * 1e3:.4g}ms or less" in out


def test_given_steps_takes_a_given_step_without_working_it_out(monkeypatch):
    # a sweep has worked each case's step out before its runs: inside given_steps a
    # given step is used as it is (no averaged-system analysis, no warning), outside it
    # a too-long step is still compared and warned of
    import warnings

    from toolkit.friction.dither import Dither
    from toolkit.friction.karnopp import Karnopp
    from toolkit.models.examples import two_mass
    from toolkit.simulation import steps

    calls = []
    real = steps.resolving_step
    monkeypatch.setattr(steps, "resolving_step",
                        lambda *a, **k: calls.append(a) or real(*a, **k))
    plant, law = two_mass(), Karnopp(1.0, 1.3, 1e-6)
    inputs = {"rate": 2e-4, "dither": Dither(2e-3, 30.0)}
    with warnings.catch_warnings():
        warnings.simplefilter("error", steps.StepWarning)
        with steps.given_steps():
            assert steps.step_for(plant, law, dt=1e-3, inputs=inputs) == 1e-3
        assert calls == []
        with pytest.raises(steps.StepWarning):
            steps.step_for(plant, law, dt=1e-3, inputs=inputs)
    assert len(calls) == 1
