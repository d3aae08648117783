"""Calibration of a user's axis to measured numbers (toolkit.calibration.fitting, dither
calibrate), on a 70-m class axis that is not the GBT: synthetic targets measured on a
known model, and the fit must give the known parameters back."""

from __future__ import annotations

import json
import math

import pytest

from tests.cli_helpers import assert_usage_error, run_main
from tests.example_axes import AXIS_70M
from toolkit.calibration import fitting as cal
from toolkit.core.units import ARCSEC, MDEG
from toolkit.models.schema import GBT_TOML
from toolkit.models.telescope import from_toml

AXIS = AXIS_70M
#: short runs, for quantities linear in the parameter fitted (elevation gains)
FAST = cal.Settings(duration=20.0, window=(15.0, 20.0), transient=10.0)


@pytest.fixture()
def axis(tmp_path):
    path = tmp_path / "my.toml"
    path.write_text(AXIS)
    return path


def test_recover_rate_bandwidth_from_pp(axis):
    """One free parameter, one stick-slip target: the p-p cross-elevation error at
    0.05 mdeg/s (window 35-40 s from rest) of the axis with rate_bandwidth = 0.3 Hz
    gives 0.3 Hz back within 1 %. Over 0.27-0.34 Hz that p-p error falls smoothly and
    steeply (2.96 to 2.25 mdeg, about 1.2 % per 1 % of bandwidth), so a 1 % miss would
    cost far above the fit's; outside it the stick-slip from rest at this low rate is
    irregular, which is why the bounds bracket the answer (as the module asks)."""
    truth = from_toml(axis, rate_bandwidth=0.3)
    t = cal.Target("cross_elevation_pp", value=1.0, rate=0.05 * MDEG)
    pp = cal.measure(truth, targets=[t])[0]
    assert pp > 1.0 * MDEG  # it does stick-slip there
    target = cal.Target("cross_elevation_pp", value=pp, rate=0.05 * MDEG, tolerance=0.01)
    res = cal.fit(from_toml(axis),
                  free=[cal.FreeParameter("rate_bandwidth", bounds=(0.27, 0.34))],
                  targets=[target])
    assert res.values["rate_bandwidth"] == pytest.approx(0.3, rel=0.01)
    assert res.met and res.after[0] == pytest.approx(pp, rel=0.01)
    # the report of the fit in arcsec: the same numbers, 3.6 x larger than in mdeg
    (line,) = res.lines(angle_unit="arcsec")
    assert f"{res.after[0] / ARCSEC:.4g} arcsec after" in line and "mdeg " not in line
    assert res.model.params["rate_bandwidth"].provenance == "calibrated"


@pytest.mark.slow
def test_closed_form_targets_recover_two_parameters(axis):
    """Breakaway torque (sets mu) and the rate-loop crossover (sets rate_bandwidth) of
    a known model: both come back to 0.2 % (the search's 0.1 % in log, per axis)."""
    truth = from_toml(axis, rate_bandwidth=0.3, mu=0.0018)
    probe = [cal.Target("breakaway_torque", value=1.0), cal.Target("rate_bandwidth", value=1.0)]
    vals = cal.measure(truth, targets=probe)
    assert vals[0] == pytest.approx(truth.pinion_friction[1], rel=1e-15)
    targets = [cal.Target(t.quantity, value=v, tolerance=0.005)
               for t, v in zip(probe, vals, strict=True)]
    res = cal.fit(from_toml(axis), free=[cal.FreeParameter("rate_bandwidth", bounds=(0.1, 2.0)),
                                         cal.FreeParameter("mu", bounds=(0.0008, 0.003))],
                  targets=targets)
    assert res.values["mu"] == pytest.approx(0.0018, rel=2e-3)
    assert res.values["rate_bandwidth"] == pytest.approx(0.3, rel=2e-3)
    assert res.met


def test_crossover_refined_between_grid_points(axis):
    """The bandwidth quantity is |L| = 1 solved to 1e-9, not the 0.2 % frequency grid of
    margins(): it moves continuously with the gain."""
    m = from_toml(axis)
    f = cal.measure(m, targets=[cal.Target("rate_bandwidth", value=1.0)])[0]
    L_rate, _ = m.loop_responses(f)
    assert abs(abs(L_rate) - 1.0) < 1e-8
    assert f == pytest.approx(m.margins().rate_crossover, rel=3e-3)


def test_onset_brackets_the_simulator(axis):
    """The onset rate: a run from rest 2 % below it still sticks after the transient, one
    2 % above does not (the search's final bracket is 0.2 % wide)."""
    m = from_toml(axis)
    settings = cal.Settings(onset_bracket=(0.01 * MDEG, 10 * MDEG))
    onset = cal.stick_slip_onset(m, settings=settings)
    assert 0.01 * MDEG < onset < 10 * MDEG
    frac = cal.measure(m, targets=[cal.Target("stuck_fraction", rate=0.98 * onset, value=1.0),
                                   cal.Target("stuck_fraction", rate=1.02 * onset, value=1.0)],
                       settings=settings)
    assert frac[0] > 0.0 and frac[1] == 0.0


TARGETS = """
[parameters.rate_bandwidth]
bounds = ["0.27 Hz", "0.34 Hz"]

[[target]]
quantity = "cross_elevation_pp"
rate = "0.05 mdeg/s"
value = "{pp} mdeg"
tolerance = "1 %"

[settings]
duration = "40 s"
window = ["35 s", "40 s"]
"""


def test_cli_writes_calibrated_partial_file(axis, tmp_path, capsys):
    """`dither calibrate` fits, writes a partial file on the user's file whose fitted
    parameter says calibrated and names its target; the file loads and reproduces the
    measurement; the built-in model file is never written."""
    truth = from_toml(axis, rate_bandwidth=0.3)
    pp = cal.measure(truth, targets=[cal.Target("cross_elevation_pp", value=1.0,
                                                rate=0.05 * MDEG)])[0]
    targets = tmp_path / "targets.toml"
    targets.write_text(TARGETS.format(pp=repr(pp / MDEG)))
    out = tmp_path / "my-calibrated.toml"
    before = GBT_TOML.read_bytes()
    status, text, err = run_main(["calibrate", "--config", str(axis), "--targets",
                                  str(targets), "--out", str(out), "--json"], capsys)
    assert status == 0, err
    data = json.loads(text)
    assert data["met"] and data["units"]["rate_bandwidth"] == "Hz"
    m = from_toml(out)
    p = m.params["rate_bandwidth"]
    assert p.provenance == "calibrated" and "cross_elevation_pp" in p.note
    assert p.value == pytest.approx(0.3, rel=0.01)
    assert m.params["track_radius"].provenance == "measured"  # the base's own values
    assert m.name == "70-m azimuth (calibrated)"
    assert 'base = "my.toml"' in out.read_text()
    assert GBT_TOML.read_bytes() == before
    # bad input: exit 2, one line naming the problem
    status, text, err = run_main(["calibrate", "--config", str(axis), "--targets",
                                  str(targets), "--out", str(out)], capsys)
    assert_usage_error(status, text, err, "--out", "exists")
    status, text, err = run_main(["calibrate", "--targets", str(targets), "--out",
                                  str(GBT_TOML), "--force"], capsys)
    assert_usage_error(status, text, err, "--out", "inside the package folder")
    bad = tmp_path / "bad.toml"
    bad.write_text(TARGETS.format(pp="1.0").replace('"0.27 Hz"', '"0.1 kg"'))
    status, text, err = run_main(["calibrate", "--targets", str(bad), "--out",
                                  str(tmp_path / "x.toml")], capsys)
    assert_usage_error(status, text, err, "--targets", "rate_bandwidth.bounds[0]", "0.1 kg")


@pytest.mark.parametrize("text, match", [
    ("[[target]]\nquantity = 'breakaway_torque'\nvalue = 1.0\n", "parameters: name"),
    ("[parameters.nope]\nbounds = [1, 2]\n[[target]]\nquantity = 'breakaway_torque'\n"
     "value = 1.0\n", "unknown parameter 'nope'"),
    ("[parameters.mu]\nbounds = [0.002, 0.001]\n[[target]]\nquantity = 'breakaway_torque'\n"
     "value = 1.0\n", "lo < hi"),
    ("[parameters.mu]\nbounds = [0.001, 0.002]\n", "at least one"),
    ("[parameters.mu]\nbounds = [0.001, 0.002]\n[[target]]\nquantity = 'speed'\n"
     "value = 1.0\n", "quantity must be one of"),
    ("[parameters.mu]\nbounds = [0.001, 0.002]\n[[target]]\nquantity = 'cross_elevation_pp'"
     "\nvalue = '1 mdeg'\n", "needs a rate"),
    ("[parameters.mu]\nbounds = [0.001, 0.002]\n[[target]]\nquantity = 'breakaway_torque'\n"
     "value = '1 mdeg'\n", "torque"),
    ("[parameters.mode_damping]\nbounds = [0.01, 0.03]\n[[target]]\n"
     "quantity = 'breakaway_torque'\nvalue = 1.0\n", "scale"),
])
def test_targets_file_errors(tmp_path, text, match):
    path = tmp_path / "t.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        cal.read_targets(path)


def test_list_parameter_fitted_as_a_factor(axis):
    """A per-mode list is fitted as one factor on all entries: the max elevation error is
    linear in the elevation gains, so a target of 2 x the current value is reached with
    a factor of 2 (to the search's 0.1 % in log)."""
    m = from_toml(axis)
    t = cal.Target("elevation_max", value=1.0, rate=0.05 * MDEG)
    e0 = cal.measure(m, targets=[t], settings=FAST)[0]
    target = cal.Target("elevation_max", value=2 * e0, rate=0.05 * MDEG, tolerance=0.01)
    res = cal.fit(m, free=[cal.FreeParameter("mode_elevation_gain", bounds=(0.2, 5.0))],
                  targets=[target], settings=FAST)
    g0 = m.params["mode_elevation_gain"].value
    assert [a / b for a, b in zip(res.values["mode_elevation_gain"], g0, strict=True)] == \
        pytest.approx([2.0] * len(g0), rel=2e-3)
    assert math.isclose(res.after[0], 2 * e0, rel_tol=2e-3)
