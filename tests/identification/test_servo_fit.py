"""The servo fit (toolkit.identification.servo_fit): logs of non-GBT axes made by an
independent simulation (the reference simulator at 0.25 ms, against the fit's 1 ms and
0.5 ms, sampled at 1 kHz, with sensor noise), whose servo and friction differ from the
axis file the fit is given; the fit is not told them."""

from __future__ import annotations

import json
import tomllib
import warnings

import numpy as np
import pytest

from tests.example_axes import AXIS_34M
from tests.identification.log_helpers import AXIS_45M, TRUE_MU, make_log, true_law, write_csv
from toolkit.cli.commands import main
from toolkit.core.units import MDEG
from toolkit.errors import IdentificationWarning, ParameterError
from toolkit.identification.logs import log_from_columns
from toolkit.identification.servo_fit import identify_servo, parse_servo_names
from toolkit.models import axisfile
from toolkit.models.telescope import from_toml


def _model(tmp_path, text, name="axis.toml"):
    path = tmp_path / name
    path.write_text(text)
    return from_toml(path), path


def _steady(model, law, rate):
    pm = model.plant_matrices
    return np.linalg.solve(pm.A, -pm.B @ np.array([-law.Tc * np.sign(rate), rate, 0.0]))


def steps(t):
    """Rate steps the axis follows sliding (above its stick-slip rate): 0.4, 1.0, 0.6 and
    1.4 mdeg/s, 5 s each."""
    return MDEG * np.select([t < 5, t < 10, t < 15], [0.4, 1.0, 0.6], 1.4)


def _step_log(truth, *, seed, name="steps.csv"):
    law = true_law(truth)
    cols = make_log(truth, steps, duration=20.0, seed=seed, x0=_steady(truth, law, 0.4 * MDEG))
    return log_from_columns(cols, name=name), cols


CASES = {  # axis file, the truth's servo (not in the file), the parameters fitted
    "45m": (AXIS_45M, {"position_bandwidth": 0.22, "rate_integral": 0.1},
            ("position_bandwidth", "rate_integral")),
    "34m": (AXIS_34M, {"position_bandwidth": 0.15}, ("position_bandwidth",)),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("seed", [3, 4])
def test_servo_parameters_the_fit_is_not_told_are_recovered(tmp_path, case, seed):
    text, servo, names = CASES[case]
    model, _ = _model(tmp_path, text)
    truth = model.with_values(**servo)
    log, _ = _step_log(truth, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)  # no note: a good fit
        res = identify_servo(model, [log], parameters=names, start="steady")
    for k in names:
        assert res.identified[k]
        lo, hi = res.intervals[k]
        # within the reported 95 % interval and 3 % (the bar for the friction)
        assert lo <= servo[k] <= hi, (k, res.values[k], res.intervals[k])
        assert res.values[k] == pytest.approx(servo[k], rel=0.03)
        assert res.errors[k]["jacobian"] > 0 and res.errors[k]["bootstrap"] > 0
    # the Coulomb torque moves with the servo: the truth's, not the file's (mu 0.0015)
    assert res.Tc == pytest.approx(true_law(truth).Tc, rel=0.01)
    for sig in res.residuals[0].values():  # the fit reaches the noise
        assert sig["rms"] == pytest.approx(sig["noise"], rel=0.1)


def test_a_servo_parameter_a_log_does_not_excite_is_reported_not_identified(tmp_path):
    # a steady track from steady sliding: the loop never leaves its equilibrium, whose
    # encoder error and torque do not depend on the position loop's bandwidth
    model, _ = _model(tmp_path, AXIS_45M)
    truth = model.with_values(position_bandwidth=0.22)
    law = true_law(truth)
    rate = 1.0 * MDEG
    cols = make_log(truth, lambda t: np.full_like(t, rate), duration=4.0, seed=5,
                    x0=_steady(truth, law, rate))
    log = log_from_columns(cols, name="steady.csv")
    res = identify_servo(model, [log], parameters=["position_bandwidth"], start="steady",
                         step_check=False)
    assert not res.identified["position_bandwidth"]
    assert res.values["position_bandwidth"] is None
    assert res.intervals["position_bandwidth"] is None
    assert any("position_bandwidth not identified" in n for n in res.notes)
    assert any("not identified" in line for line in res.lines())
    assert res.fitted_model().value("position_bandwidth") == model.value("position_bandwidth")


def test_bad_servo_names_are_refused_naming_the_option(tmp_path):
    assert parse_servo_names("position_bandwidth, rate_integral,position_bandwidth") == (
        "position_bandwidth", "rate_integral")
    with pytest.raises(ParameterError, match="'gain' is not a servo parameter") as exc:
        parse_servo_names("position_bandwidth,gain")
    assert exc.value.parameter == "fit"
    with pytest.raises(ParameterError, match="name at least one"):
        parse_servo_names(" , ")
    model, _ = _model(tmp_path, AXIS_45M.replace('rate_integral = "0.08 Hz"',
                                                 'rate_integral = "0 Hz"'))
    log = log_from_columns({"t [s]": np.arange(100) * 1e-3,
                            "rate_command [mdeg/s]": np.full(100, 1.0),
                            "pinion_torque [N m]": np.zeros(100)}, name="x.csv")
    with pytest.raises(ParameterError, match="rate_integral is 0 Hz in the axis file"):
        identify_servo(model, [log], parameters=["rate_integral"])


def test_the_command_refuses_an_unknown_fit_name_in_one_line(tmp_path, capsys):
    _, axis = _model(tmp_path, AXIS_45M)
    log = write_csv(tmp_path / "x.csv", {"t [s]": np.arange(100) * 1e-3,
                                         "rate_command [mdeg/s]": np.full(100, 1.0),
                                         "pinion_torque [N m]": np.zeros(100)})
    code = main(["identify", "--config", str(axis), "--log", str(log), "--out",
                 str(tmp_path / "out.toml"), "--fit", "position_gain"])
    err = capsys.readouterr().err.strip()
    assert code != 0 and len(err.splitlines()) == 1
    assert "--fit" in err and "position_gain" in err
    assert not (tmp_path / "out.toml").exists()


@pytest.mark.slow
def test_the_command_writes_the_servo_measured_and_the_file_loads(tmp_path, capsys):
    model, axis = _model(tmp_path, AXIS_45M)
    truth = model.with_values(position_bandwidth=0.22)
    _, cols = _step_log(truth, seed=6)
    log = write_csv(tmp_path / "steps.csv", cols)
    out = tmp_path / "identified.toml"
    code = main(["identify", "--config", str(axis), "--log", str(log), "--out", str(out),
                 "--start", "steady", "--fit", "position_bandwidth", "--no-step-check",
                 "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["units"]["servo"].startswith("Hz")
    lo, hi = data["servo"]["intervals"]["position_bandwidth"]
    assert lo <= 0.22 <= hi
    loaded = from_toml(out)
    assert loaded.value("position_bandwidth") == pytest.approx(0.22, rel=0.03)
    assert loaded.value("position_bandwidth") == data["servo"]["values"]["position_bandwidth"]
    # the friction was fitted on the fitted servo: the truth's mu
    assert loaded.value("mu") == pytest.approx(TRUE_MU, rel=0.03)
    _, params, _ = axisfile.load(out)
    for key in ("position_bandwidth", "mu"):
        assert params[key].provenance == "measured" and "95 % interval" in params[key].note
    raw = tomllib.loads(out.read_text())
    assert raw["parameters"]["position_bandwidth"]["value"].endswith(" Hz")
