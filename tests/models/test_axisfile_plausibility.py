"""Axis files: angles need their unit, range errors speak the file's unit, and values
outside the range of real telescope axes are read with a warning that a file can silence
per key."""

from __future__ import annotations

import math
import warnings

import pytest

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.errors import ParameterError, PlausibilityWarning
from toolkit.models.schema import (
    GBT_SOFT_DRIVE_TOML,
    PLAUSIBLE,
    SCHEMA,
    Shown,
    check_value,
    needs_unit,
    plausibility,
)
from toolkit.models.telescope import from_toml, gbt

#: a 20-m class axis of our own (light structure, fast servo, few wheels)
AXIS_20M = """name = "20-m azimuth"
base = "gbt"
[parameters]
moving_mass = "180 t"
track_radius = "6.5 m"
wheel_radius = "300 mm"
wheels = 4
azimuth_inertia = "4e6 kg m^2"
wheel_inertia = "500 kg m^2"
gear_stiffness = "5e3 kN m/rad"
truck_stiffness = "5e4 kN m/rad"
mode_frequency = ["4 Hz", "6.5 Hz", "9 Hz", "14 Hz"]
rate_bandwidth = "2 Hz"
sample_rate = "500 Hz"
elevation = { value = 30, unit = "deg" }
vc = "0.5 mdeg/s"
"""


def _load(tmp_path, text, name="axis.toml"):
    path = tmp_path / name
    path.write_text(text)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = from_toml(path)
    return model, [w for w in caught if issubclass(w.category, PlausibilityWarning)]


def _file(body: str, extra: str = "") -> str:
    return f'name = "test axis"\nbase = "gbt"\n{extra}[parameters]\n{body}\n'


def test_only_angles_and_angular_rates_need_their_unit():
    assert {k for k in SCHEMA if needs_unit(k)} == {
        k for k, (unit, _) in SCHEMA.items() if unit in ("rad", "rad/s")}
    assert needs_unit("elevation") and needs_unit("vc")
    assert not needs_unit("gear_stiffness")  # N m/rad: per radian, the SI number is meant


@pytest.mark.parametrize("body", ["elevation = 45", "elevation = 0.5", 'elevation = "45"',
                                  "elevation = { value = 45 }", "vc = 1.17e-5",
                                  "vc = { value = 0.67, provenance = \"measured\" }"])
def test_a_bare_angle_is_refused_with_the_unit_to_write(tmp_path, body):
    """Neither 0.5 (read as 28.6 deg before) nor 45 (refused as out of [0, 1.5708)
    before) is guessed at: the message names the key, the number and two ways to write
    it with its unit."""
    with pytest.raises(ParameterError) as info:
        _load(tmp_path, _file(body))
    msg = str(info.value)
    key = body.split(" =")[0]
    assert info.value.parameter == key
    assert "a bare number is not read" in msg
    unit = "deg" if key == "elevation" else "mdeg/s"
    assert f' {unit}"' in msg and f"{key} = " in msg, msg


@pytest.mark.parametrize("body, elevation_deg", [
    ('elevation = "45 deg"', 45.0), ('elevation = { value = 45, unit = "deg" }', 45.0),
    ('elevation = "0.5 rad"', math.degrees(0.5)), ('elevation = "1800 arcmin"', 30.0)])
def test_angles_with_their_unit_read(tmp_path, body, elevation_deg):
    model, caught = _load(tmp_path, _file(body))
    assert math.degrees(model.params["elevation"].value) == pytest.approx(elevation_deg,
                                                                          rel=1e-12)
    assert caught == []


@pytest.mark.parametrize("body, message", [
    ("azimuth_inertia = -3e6", "azimuth_inertia must be > 0 kg m^2, got -3e+06 kg m^2"),
    ('azimuth_inertia = "-3e6 kg m^2"', "azimuth_inertia must be > 0 kg m^2, got -3e+06 kg m^2"),
    ('moving_mass = "-2700 t"', "moving_mass must be > 0 t, got -2700 t"),
    ('elevation = "100 deg"', "elevation must lie in [0, 90) deg, got 100 deg"),
    ('truck_damping = "120 %"', "truck_damping must lie in [0, 100) %, got 120 %"),
    ('rate_integral = "-5 mHz"', "rate_integral must be >= 0 mHz, got -5 mHz"),
    ('mode_frequency = ["1.2 Hz", "1.9 Hz", "3.4 Hz", "-7.5 Hz"]',
     "mode_frequency[3] must be > 0 Hz, got -7.5 Hz"),
])
def test_range_errors_show_the_unit_of_the_file(tmp_path, body, message):
    with pytest.raises(ParameterError) as info:
        _load(tmp_path, _file(body))
    assert str(info.value) == message


def test_range_errors_from_python_show_the_si_unit():
    with pytest.raises(ParameterError, match=r"^elevation must lie in \[0, 1.5708\) rad, "
                                             r"got 2 rad$"):
        check_value("elevation", 2.0)
    with pytest.raises(ParameterError, match=r"^a must be >= 1 \(stiction at least "
                                             r"Coulomb\), got 0.5$"):
        check_value("a", 0.5)
    with pytest.raises(ParameterError, match=r"^elevation must lie in \[0, 90\) "
                                             r"deg, got 91 deg$"):
        check_value("elevation", math.radians(91), shown=Shown("deg", math.radians(1)))


@pytest.mark.parametrize("body, key, words", [
    ("mu = 0.5", "mu", ["mu = 0.5 is above", "0.0002 to 0.01"]),
    ("moving_mass = 3000", "moving_mass", ["moving_mass = 3000 kg is below",
                                           "10000 to 2e+07 kg"]),
    ('moving_mass = "3 t"', "moving_mass", ["moving_mass = 3 t is below", "10 to 20000 t"]),
    ('vc = "0.67 deg/s"', "vc", ["vc = 0.67 deg/s is above", "1e-05 to 0.1 deg/s"]),
    ('mode_frequency = ["1.2 Hz", "1.9 Hz", "3.4 Hz", "750 Hz"]', "mode_frequency",
     ["mode_frequency[3] = 750 Hz is above", "0.2 to 100 Hz"]),
    ('sample_rate = "2 Hz"', "sample_rate", ["sample_rate = 2 Hz is below"]),
])
def test_implausible_values_are_read_with_a_warning(tmp_path, body, key, words):
    """The value is read as written (it may be right), with one warning that names the
    file, the key, the value and the range in the file's unit, and how to silence it."""
    model, caught = _load(tmp_path, _file(body))
    assert len(caught) == 1
    msg = str(caught[0].message)
    assert msg.startswith("axis.toml: ")
    for w in words:
        assert w in msg, msg
    assert f'[plausibility] ignore = ["{key}"]' in msg
    assert model.params[key].given  # read, not refused
    # silenced by the file, for that key only
    _, caught = _load(tmp_path, _file(body, f'[plausibility]\nignore = ["{key}"]\n'))
    assert caught == []
    _, caught = _load(tmp_path, _file(body + "\nmotor_inertia = \"500 kg m^2\"",
                                      f'[plausibility]\nignore = ["{key}"]\n'))
    assert [str(w.message).split(": ")[1].split(" =")[0] for w in caught] == [
        "motor_inertia"]


def test_a_file_silences_the_warning_of_a_value_it_inherits(tmp_path):
    (tmp_path / "parent.toml").write_text(_file("mu = 0.05"))
    _, caught = _load(tmp_path, 'name = "child"\nbase = "parent.toml"\n', "child.toml")
    assert len(caught) == 1 and str(caught[0].message).startswith("parent.toml: mu = 0.05")
    _, caught = _load(tmp_path, 'name = "child"\nbase = "parent.toml"\n'
                      '[plausibility]\nignore = ["mu"]\n', "child.toml")
    assert caught == []


@pytest.mark.parametrize("extra, match", [
    ('[plausibility]\nignore = ["mux"]\n', r"plausibility.ignore: unknown parameter 'mux'"),
    ('[plausibility]\nignore = "mu"\n', r"plausibility.ignore must be a list"),
    ('[plausibility]\nsilence = ["mu"]\n', r"plausibility: unknown key 'silence'"),
    ('plausibility = 3\n', r"plausibility must be a table"),
])
def test_a_malformed_plausibility_table_is_refused(tmp_path, extra, match):
    with pytest.raises(ParameterError, match=match):
        _load(tmp_path, _file("mu = 0.002", extra))


@pytest.mark.parametrize("text", [AXIS_70M, AXIS_34M, AXIS_20M,
                                  GBT_SOFT_DRIVE_TOML.read_text()])
def test_real_axes_raise_no_warning(tmp_path, text):
    """The built-in axis, its compliant-drive variant and three axes of other sizes lie in
    the ranges."""
    _, caught = _load(tmp_path, text)
    assert caught == []


def test_every_range_is_a_schema_key_and_holds_the_built_in_model():
    model = gbt()
    for key, (lo, hi, basis) in PLAUSIBLE.items():
        assert key in SCHEMA and lo < hi and basis
        assert plausibility(key, model.params[key].value) is None, key
    assert "rate_integral" in PLAUSIBLE and PLAUSIBLE["rate_integral"][0] == 0.0


def test_the_command_line_shows_each_warning_once(tmp_path, capsys):
    path = tmp_path / "odd.toml"
    path.write_text(_file("mu = 0.5\nmoving_mass = 3000"))
    status, out, err = run_main(["config", "check", "--config", str(path)], capsys)
    assert status == 0, err
    lines = err.strip().splitlines()
    assert len(lines) == 2, err
    assert all(line.startswith("dither config check: warning: odd.toml: ") for line in lines)
    assert "mu = 0.5 is above" in err and "moving_mass = 3000 kg is below" in err
    # the limit-cycle command reads the file twice (its size, then its model): once each
    status, out, err = run_main(["limit-cycle", "--config", str(path), "--method", "df"],
                                capsys)
    assert len(err.strip().splitlines()) == 2, err
