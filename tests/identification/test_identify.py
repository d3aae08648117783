"""Friction identified from logs of a non-GBT axis made by an independent simulation
(the reference simulator at 0.25 ms, four times finer than the fit's 1 ms and 0.5 ms,
sampled at 1 kHz, with sensor noise; tests/identification/log_helpers.py)."""

from __future__ import annotations

import tomllib
import warnings

import numpy as np
import pytest

from tests.identification.log_helpers import (
    AXIS_45M,
    TRUE_A,
    TRUE_MU,
    breakaway,
    make_log,
    slow_track,
    true_law,
    write_csv,
)
from toolkit.core.units import MDEG
from toolkit.errors import IdentificationWarning
from toolkit.identification.fit import identify
from toolkit.identification.logs import log_from_columns
from toolkit.models import axisfile
from toolkit.models.telescope import from_toml


@pytest.fixture(scope="module")
def axis(tmp_path_factory):
    path = tmp_path_factory.mktemp("axis") / "axis-45m.toml"
    path.write_text(AXIS_45M)
    return path


@pytest.fixture(scope="module")
def model(axis):
    return from_toml(axis)


@pytest.fixture(scope="module")
def stick_slip_logs(model):
    track = make_log(model, slow_track(), duration=30.0, seed=1)
    test = make_log(model, breakaway(), duration=10.0, seed=2)
    return [log_from_columns(track, name="track.csv"),
            log_from_columns(test, name="breakaway.csv")]


@pytest.fixture(scope="module")
def fitted(model, stick_slip_logs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)  # a good fit has no notes
        return identify(model, stick_slip_logs)


@pytest.mark.slow
def test_the_logs_stick_and_slip(model, stick_slip_logs):
    # the premise: the track sticks often and the friction the file gives is 21 % off
    assert model.value("mu") == pytest.approx(0.0015) and TRUE_MU / 0.0015 > 1.2
    torque = stick_slip_logs[0].signals["pinion_torque"]
    assert np.max(torque) * model.drives > 1.3 * true_law(model).Tc


@pytest.mark.slow
def test_mu_and_a_are_recovered_within_their_intervals_and_3_percent(fitted):
    for key, truth in (("mu", TRUE_MU), ("a", TRUE_A)):
        assert fitted.identified[key]
        lo, hi = fitted.intervals[key]
        assert lo <= truth <= hi, (key, lo, truth, hi)
        assert fitted.values[key] == pytest.approx(truth, rel=0.03)
        assert lo < fitted.values[key] < hi
    # the intervals are informative: far narrower than the 3 % asked
    assert all(hi / lo - 1 < 0.01 for lo, hi in fitted.intervals.values())


@pytest.mark.slow
def test_the_fit_reaches_the_noise_of_every_log(fitted):
    # the fit at 0.5 ms against logs made at 0.25 ms: within 1.5 noise levels (rms)
    for res in fitted.residuals:
        for sig in res.values():
            assert sig["rms"] < 1.5 * sig["noise"]
    assert -1.0 <= fitted.correlation <= 1.0
    assert fitted.runs < 4000


def test_stiction_is_unidentified_without_a_stick_phase(model):
    # a fast track from steady sliding: the wheels never stop, the stiction never acts
    rate = 2.0 * MDEG
    law = true_law(model)
    x0 = np.linalg.solve(model.plant_matrices.A,
                         -model.plant_matrices.B @ np.array([-law.Tc, rate, 0.0]))
    cols = make_log(model, lambda t: np.full_like(t, rate), duration=10.0, seed=3, x0=x0)
    log = log_from_columns(cols, name="fast.csv")
    with pytest.warns(IdentificationWarning, match="a not identified: the logs have no stick"):
        res = identify(model, [log], start="steady", step_check=False)
    assert not res.identified["a"] and res.values["a"] is None and res.intervals["a"] is None
    assert res.identified["mu"]
    lo, hi = res.intervals["mu"]
    assert lo <= TRUE_MU <= hi and res.values["mu"] == pytest.approx(TRUE_MU, rel=0.03)
    assert any("a not identified" in line for line in res.lines())


@pytest.mark.slow
def test_the_command_writes_an_axis_file_that_loads(model, axis, tmp_path, capsys):
    from toolkit.cli.commands import main

    track = write_csv(tmp_path / "track.csv", make_log(model, slow_track(), duration=12.0,
                                                       seed=4))
    test = write_csv(tmp_path / "breakaway.csv", make_log(model, breakaway(), duration=8.0,
                                                          seed=5))
    out = tmp_path / "identified.toml"
    assert main(["identify", "--config", str(axis), "--log", str(track), "--log", str(test),
                 "--out", str(out), "--plot", str(tmp_path / "fig.png")]) == 0
    text = capsys.readouterr().out
    assert "95 % interval" in text and f"wrote {out}" in text
    name, params, _ = axisfile.load(out)
    assert name == "45-m azimuth (identified)"
    import hashlib

    for key, truth in (("mu", TRUE_MU), ("a", TRUE_A)):
        p = params[key]
        assert p.provenance == "measured"
        assert p.value == pytest.approx(truth, rel=0.03)
        for f in (track, test):
            assert f"{f.name} (sha256 {hashlib.sha256(f.read_bytes()).hexdigest()})" in p.note
        assert "95 % interval" in p.note
    assert params["moving_mass"].value == pytest.approx(1.2e6)  # the rest from the base
    assert (tmp_path / tomllib.loads(out.read_text())["base"]).resolve() == axis.resolve()
    assert (tmp_path / "fig.png").stat().st_size > 1000


def test_a_bad_log_stops_the_command_with_one_line(axis, tmp_path, capsys):
    from toolkit.cli.commands import main

    bad = tmp_path / "bad.csv"
    bad.write_text("t [s],rate_command,pinion_torque [N m]\n" +
                   "".join(f"{i * 1e-3},0.1,1\n" for i in range(30)))
    assert main(["identify", "--config", str(axis), "--log", str(bad),
                 "--out", str(tmp_path / "o.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--log" in err and "'rate_command'" in err and "row 0" in err
    assert not (tmp_path / "o.toml").exists()


@pytest.mark.slow
def test_the_guides_numbers_are_what_the_command_prints(tmp_path, capsys):
    """docs/guide/identify.md shows the output of `dither identify` on the shipped logs."""
    import runpy
    from pathlib import Path

    from toolkit.cli.commands import main

    root = Path(__file__).resolve().parents[2]
    logs = root / "docs" / "examples" / "logs"
    page = (root / "docs" / "guide" / "identify.md").read_text()
    assert sum(f.stat().st_size for f in logs.iterdir()) < 1_000_000
    assert main(["identify", "--config", str(logs / "axis-45m.toml"),
                 "--log", str(logs / "track.csv"), "--log", str(logs / "breakaway.csv"),
                 "--out", str(tmp_path / "identified.toml")]) == 0
    printed = capsys.readouterr().out.splitlines()
    for line in printed[1:-1]:  # every line between the heading and the files written
        assert line in page, line
    cli_page = (root / "docs" / "cli.md").read_text()
    for line in printed[1:3]:  # the command line's page quotes the values and intervals
        assert line in cli_page, line
    readme = (root / "README.md").read_text()
    for line in printed[1:3]:  # the README quotes the values and intervals
        assert line in readme, line
    truth = runpy.run_path(str(logs / "make_logs.py"), run_name="logs")
    name, params, _ = axisfile.load(tmp_path / "identified.toml")
    text = (tmp_path / "identified.toml").read_text()
    for key, true in (("mu", truth["MU"]), ("a", truth["A"])):
        entry = tomllib.loads(text)["parameters"][key]
        lo, hi = (float(x) for x in entry["source"].split("95 % interval ")[1]
                  .split(";")[0].split(" to "))
        assert lo <= true <= hi and params[key].value == pytest.approx(true, rel=0.03)
    assert f"`mu = {truth['MU']}` and `a = {truth['A']}`" in page


@pytest.mark.slow
def test_the_json_output_names_every_unit(model, axis, tmp_path, capsys):
    import json

    from toolkit.cli.commands import main

    track = write_csv(tmp_path / "short.csv", make_log(model, slow_track(), duration=5.0,
                                                       seed=6))
    out = tmp_path / "short.toml"
    assert main(["identify", "--config", str(axis), "--log", str(track), "--out", str(out),
                 "--no-step-check", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["values"]) == {"mu", "a"} and data["out"] == str(out)
    assert data["logs"][0]["name"] == "short.csv" and len(data["logs"][0]["sha256"]) == 64
    for key in ("values", "intervals", "errors", "Ts", "Tc", "dt", "residuals"):
        assert key in data["units"], key
    assert data["units"]["Ts"] == "N m" and data["units"]["dt"] == "s"
    assert out.is_file()


@pytest.mark.slow
def test_nothing_is_identified_from_a_log_that_never_breaks_away(model, tmp_path):
    # the first 2 s of a breakaway test: the drives load the stuck wheels, nothing moves
    cols = make_log(model, breakaway(), duration=2.0, seed=9)
    log = log_from_columns(cols, name="loading.csv")
    with pytest.warns(IdentificationWarning, match="not identified"):
        res = identify(model, [log], step_check=False)
    assert not any(res.identified.values())
    assert all(v is None for v in res.values.values())
    from toolkit.identification.writer import write_identified

    out = write_identified(res, out=tmp_path / "none.toml", base=model.path)
    _, params, _ = axisfile.load(out)
    assert params["mu"].value == model.value("mu") and params["mu"].provenance != "measured"
    assert "# mu: not identified" in out.read_text()


@pytest.mark.slow
def test_a_70m_axis_from_encoder_angle_and_motor_current(tmp_path):
    """Another axis and regime (3 long stick-slip cycles in 40 s), a 500 Hz log of the
    absolute encoder angle and the motor current: mu and a within their 95 % intervals
    and 3 %, and the fit at the logs' noise. (A search without the basins' grid ended
    0.11 % off in mu here, outside its interval; docs/guide/identify.md, "Limits".)"""
    from tests.example_axes import AXIS_70M
    from tests.identification.log_helpers import make_angle_current_log

    path = tmp_path / "axis-70m.toml"
    path.write_text(AXIS_70M)
    model = from_toml(path)
    mu, a, kt = 0.0016, 1.3, 95.0
    logs = [log_from_columns(make_angle_current_log(
                model, cmd, duration=dur, seed=seed, mu=mu, a=a, torque_constant=kt),
                name=name, torque_constant=kt)
            for name, cmd, dur, seed in (("track", slow_track(0.1 * MDEG), 40.0, 1),
                                         ("breakaway", breakaway(0.02 * MDEG, 0.1 * MDEG),
                                          15.0, 2))]
    assert logs[0].dt == pytest.approx(2e-3, rel=1e-9)
    res = identify(model, logs)
    for key, true in (("mu", mu), ("a", a)):
        lo, hi = res.intervals[key]
        assert lo <= true <= hi, (key, lo, true, hi)
        assert res.values[key] == pytest.approx(true, rel=0.03)
    for r in res.residuals:
        for sig in r.values():
            assert sig["rms"] < 1.3 * sig["noise"]
    # the guide's "Limits" quotes this run
    from pathlib import Path

    page = (Path(__file__).resolve().parents[2] / "docs" / "guide" / "identify.md").read_text()
    assert f"`mu = {res.values['mu']:.6g}` ({100 * (res.values['mu'] / mu - 1):+.3f} %)" in page
    assert f"`a = {res.values['a']:.6g}` ({100 * (res.values['a'] / a - 1):+.3f} %)" in page


@pytest.mark.slow
def test_the_fit_prints_and_plots_with_units(fitted):
    from tests.plot_checks import assert_result_figure

    text = repr(fitted)
    assert text.startswith("Identification of 45-m azimuth") and " N m" in text
    fig = fitted.plot()
    assert_result_figure(fig, "45-m azimuth", "identified friction")
    assert len(fig.axes) == 4  # two logs, two signals each
    meas, sim = fitted.traces[0]["pinion_torque"]
    assert meas.shape == sim.shape == fitted.logs[0].t.shape
