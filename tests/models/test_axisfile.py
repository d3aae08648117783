"""Axis files: partial configs on a base, values with any unit, provenance, checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.core.units import DEG, MDEG
from toolkit.models.schema import GBT_TOML, SCHEMA, needs_unit
from toolkit.models.starter import template
from toolkit.models.telescope import from_toml, gbt

# exact definitions of the units used below (NIST SP 811)
LB = 0.45359237  # kg
FT = 0.3048  # m
IN = 0.0254  # m
LBF = 4.4482216152605  # N

#: a 70-m class azimuth axis, SI values
AXIS_70M = {
    "moving_mass": 2.7e6, "track_radius": 19.8, "wheel_radius": 0.35,
    "azimuth_inertia": 1.1e9, "wheel_inertia": 6.0e4, "motor_inertia": 0.2,
    "gear_stiffness": 8.0e7, "truck_stiffness": 3.0e8, "vc": 0.67 * MDEG,
    "elevation": 30 * DEG, "sample_rate": 200.0,
}


def _write(path, text: str):
    path.write_text(text)
    return path


def _si_file(tmp_path):
    """Plain SI numbers, except the angles and angular rates, which need their unit."""
    body = "\n".join(f'{k} = "{v!r} {SCHEMA[k][0]}"' if needs_unit(k) else f"{k} = {v!r}"
                     for k, v in AXIS_70M.items())
    return _write(tmp_path / "si.toml", f'name = "70-m azimuth"\nbase = "gbt"\n'
                  f"[parameters]\n{body}\n")


def _metric_file(tmp_path):
    return _write(tmp_path / "metric.toml", """
name = "70-m azimuth"
base = "gbt"
[parameters]
moving_mass = "2700 t"
track_radius = { value = "19800 mm", provenance = "measured", source = "site drawing" }
wheel_radius = "350 mm"
azimuth_inertia = "1.1e6 t m^2"
wheel_inertia = "60 t m^2"
motor_inertia = "2000 kg cm^2"
gear_stiffness = "8e4 kN m/rad"
truck_stiffness = { value = 3e5, unit = "kN m/rad" }
vc = "0.67 mdeg/s"
elevation = "30 deg"
sample_rate = "0.2 kHz"
""")


def _imperial_file(tmp_path):
    v = AXIS_70M
    return _write(tmp_path / "imperial.toml", f"""
name = "70-m azimuth"
base = "gbt"
[parameters]
moving_mass = "{v['moving_mass'] / LB!r} lb"
track_radius = "{v['track_radius'] / FT!r} ft"
wheel_radius = "{v['wheel_radius'] / IN!r} in"
azimuth_inertia = "{v['azimuth_inertia'] / (LB * FT**2)!r} lb ft^2"
wheel_inertia = "{v['wheel_inertia'] / (LB * FT**2)!r} lb ft^2"
motor_inertia = "{v['motor_inertia'] / (LB * IN**2)!r} lb in^2"
gear_stiffness = "{v['gear_stiffness'] / (LBF * FT)!r} lbf ft/rad"
truck_stiffness = "{v['truck_stiffness'] / (LBF * FT) * math.pi / 180!r} lbf ft/deg"
vc = "{v['vc'] / DEG * 3600!r} arcsec/s"
elevation = "{math.pi / 6!r} rad"
sample_rate = "200 Hz"
""")


def test_three_unit_systems_give_the_same_model(tmp_path):
    """SI numbers, metric units (t, mm, kN m/rad, kHz) and imperial ones (lb, ft, in,
    lbf ft/rad, lbf ft/deg, arcsec/s) describe one axis: the matrices agree to 1e-12
    relative, entry by entry (each conversion costs a few ulps; zeros stay exact)."""
    models = [from_toml(f(tmp_path)) for f in (_si_file, _metric_file, _imperial_file)]
    ref = models[0]
    assert ref.params["moving_mass"].value == 2.7e6
    for m in models[1:]:
        for M, R in ((m.plant.A, ref.plant.A), (m.plant.B, ref.plant.B),
                     (m.plant.C, ref.plant.C)):
            np.testing.assert_allclose(M, R, rtol=1e-12, atol=0)
        assert m.friction.Tc == pytest.approx(ref.friction.Tc, rel=1e-12)
        assert m.name == "70-m azimuth"
    # not the GBT: the partial file really changed the model
    assert not np.allclose(ref.plant.A, gbt().plant.A)


def test_name_origin_and_provenance(tmp_path):
    m = from_toml(_metric_file(tmp_path))
    assert m.name == "70-m azimuth" and gbt().name == "GBT-like azimuth"
    tr = m.params["track_radius"]
    assert (tr.provenance, tr.note, tr.origin, tr.given) == (
        "measured", "site drawing", "metric.toml", "19800 mm")
    ms = m.params["moving_mass"]
    assert ms.provenance == "assumed" and ms.origin == "metric.toml"
    mu = m.params["mu"]  # inherited, with the base's provenance and source
    assert mu.origin == "base gbt (built-in)" and mu.provenance == "published"
    assert m.path == (tmp_path / "metric.toml").resolve()


def test_base_chain_relative_path(tmp_path):
    """A base given as a path is relative to the file naming it; origins follow the
    chain to the file that set each value."""
    sub = tmp_path / "axes"
    sub.mkdir()
    _metric_file(sub)
    child = _write(tmp_path / "child.toml", 'name = "70-m, stiffer gears"\n'
                   'base = "axes/metric.toml"\n[parameters]\n'
                   'gear_stiffness = "1e5 kN m/rad"\n')
    m = from_toml(child)
    assert m.params["gear_stiffness"].value == pytest.approx(1e8, rel=1e-15)
    assert m.params["gear_stiffness"].origin == "child.toml"
    assert m.params["wheel_radius"].origin == "base axes/metric.toml"
    assert m.params["mu"].origin == "base gbt (built-in)"
    assert m.params["wheel_radius"].value == pytest.approx(0.35, rel=1e-15)


def test_complete_file_without_base_on_two_modes(tmp_path):
    """A complete file of the new schema, no base, two structural modes (a non-GBT
    structure): builds, with 12 states."""
    lines = ['name = "two-mode axis"', "[parameters]"]
    g = gbt()
    for k in SCHEMA:
        v = g.params[k].value
        if isinstance(v, tuple):
            v = list(v[:2])
        lines.append(f'{k} = "{v!r} {SCHEMA[k][0]}"' if needs_unit(k) else f"{k} = {v!r}")
    m = from_toml(_write(tmp_path / "full.toml", "\n".join(lines) + "\n"))
    assert m.plant.nstates == 12 and m.margins().stable


@pytest.mark.parametrize("body, match", [
    ('moving_mass = "2.7e6 m"', r"moving_mass = '2.7e6 m'.*mass"),
    ('gear_stiffness = "8e4 kN"', r"gear_stiffness = '8e4 kN'.*torsional stiffness"),
    ('sample_rate = "200 rad/s"', r"sample_rate = '200 rad/s'.*2 pi"),
    ('vc = "0.67 Hz"', r"vc = '0.67 Hz'.*angular rate"),
    ('elevation = "0.5"', r"elevation = '0.5'.*angle"),
    ('moving_mass = "inf kg"', r"moving_mass = 'inf kg'.*finite"),
    ("moving_mass = nan", r"moving_mass.*finite"),
    ('moving_mass = "-2 t"', r"moving_mass must be > 0 t, got -2 t$"),
    ("azimuth_inertia = -3e6", r"azimuth_inertia must be > 0 kg m\^2, got -3e\+06 kg m\^2$"),
    ('gear_damping = "150 %"', r"gear_damping must lie in \[0, 100\) %, got 150 %$"),
    ('gear_damping = 1.5', r"gear_damping must lie in \[0, 1\), got 1.5$"),
    ('elevation = "95 deg"', r"elevation must lie in \[0, 90\) deg, got 95 deg$"),
    ('elevation = "2 rad"', r"elevation must lie in \[0, 1.5708\) rad, got 2 rad$"),
    ('elevation = { value = 200000, unit = "mdeg" }', r"must lie in \[0, 90000\) mdeg"),
    ('mode_frequency = [1.2, 1.9, 3.4, "-7.5 Hz"]', r"mode_frequency\[3\] must be > 0 Hz"),
    ("elevation = 45", r'elevation = 45: a bare number .* angle .*"45 deg".*"45 rad"'),
    ("elevation = 0.5", r'elevation = 0.5: a bare number .*"0.5 deg".*"0.5 rad"'),
    ("elevation = { value = 45 }", r'elevation = 45: a bare number .*"45 deg"'),
    ("vc = 1.17e-5", r'vc = 1.17e-05: a bare number .* angular rate .*"1.17e-05 mdeg/s"'),
    ('moving_mass = "2.7e6 kilobananas"', r"moving_mass = '2.7e6 kilobananas': unknown unit"),
    ("bogus = 1", r"unknown parameter 'bogus'"),
    ('mu = { value = 0.002, provenance = "guessed" }', r"mu.provenance.*measured"),
    ('vc = { value = "0.67 mdeg/s", coordinate = "azimuth" }', r"vc.coordinate.*'wheel'"),
    ('mu = { value = 0.002, color = "red" }', r"mu: unknown field 'color'"),
    ("mode_frequency = [1.0, 2.0]", r"same length"),
    ('mode_frequency = "1 Hz"', r"mode_frequency.*list"),
    ('mu = [0.001]', r"mu.*not a list"),
])
def test_bad_values_named(tmp_path, body, match):
    path = _write(tmp_path / "bad.toml", f'base = "gbt"\n[parameters]\n{body}\n')
    with pytest.raises((ValueError, TypeError), match=match):
        from_toml(path)


@pytest.mark.parametrize("text, match", [
    ('base = "gbt"\nmu = 0.002\n', r"unknown key 'mu' at the top level \(parameters go"),
    ('base = "nowhere.toml"\n', r"base = 'nowhere.toml': no such file"),
    ('base = 3\n', r"base must be"),
    ('name = ""\nbase = "gbt"\n', r"name must be a non-empty text"),
    ('name = "x"\n[parameters]\nmu = 0.002\n', r"missing parameter 'moving_mass'"),
    ('base = "gbt"\nparameters = 3\n', r"parameters must be a table"),
])
def test_bad_files_named(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        from_toml(_write(tmp_path / "bad.toml", text))


def test_base_cycle(tmp_path):
    _write(tmp_path / "a.toml", 'base = "b.toml"\n')
    _write(tmp_path / "b.toml", 'base = "a.toml"\n')
    with pytest.raises(ValueError, match="cycle"):
        from_toml(tmp_path / "a.toml")


def test_legacy_file_with_measured_provenance(tmp_path):
    """A file of the earlier schema (the built-in one) with provenance "measured"."""
    text = GBT_TOML.read_text().replace('provenance = "published"\nsource = "64 m',
                                        'provenance = "measured"\nsource = "64 m')
    m = from_toml(_write(tmp_path / "legacy.toml", text))
    assert m.params["track_radius"].provenance == "measured"
    assert m.name == "legacy"
    np.testing.assert_array_equal(m.plant.A, gbt().plant.A)


def test_template_loads_as_the_base(tmp_path):
    """The starter file loads as it stands and is the base; every parameter is in it
    (commented out) with its unit, and uncommenting a line takes effect."""
    text = template()
    for k in SCHEMA:
        assert f"# {k} = " in text
    m = from_toml(_write(tmp_path / "start.toml", text))
    assert m.name == "my azimuth axis"
    np.testing.assert_array_equal(m.plant.A, gbt().plant.A)
    # each commented value, uncommented, reproduces the base to its printed 6 digits
    lines = [ln[2:] if ln.startswith("# ") and " = " in ln and ln[2:].split(" ")[0] in SCHEMA
             else ln for ln in text.splitlines()]
    m2 = from_toml(_write(tmp_path / "all.toml", "\n".join(lines) + "\n"))
    for k in SCHEMA:
        assert m2.params[k].origin == "all.toml"
        np.testing.assert_allclose(m2.params[k].value, gbt().params[k].value, rtol=5e-6)


def test_pickle_keeps_name(tmp_path):
    import pickle

    m = from_toml(_metric_file(tmp_path))
    m2 = pickle.loads(pickle.dumps(m))
    assert m2.name == "70-m azimuth"
    np.testing.assert_array_equal(m2.plant.A, m.plant.A)


def test_another_axis_on_the_gbt_base_inherits_assumptions(tmp_path):
    """The GBT's published facts and calibrated values are assumptions for another axis;
    the paper's general friction law and gravity keep their provenance; a file on the
    user's own file passes provenance on unchanged."""
    m = from_toml(_metric_file(tmp_path))
    rb = m.params["rate_bandwidth"]
    assert rb.provenance == "assumed" and "calibrated for the GBT" in rb.note
    assert m.params["wheels"].provenance == "assumed"  # the GBT's 16, published there
    assert m.params["mu"].provenance == "published"
    assert m.params["track_radius"].provenance == "measured"  # as the file says
    assert not [k for k, p in m.params.items() if p.provenance == "calibrated"]
    child = _write(tmp_path / "cal.toml", 'name = "70-m azimuth (calibrated)"\n'
                   'base = "metric.toml"\n[parameters]\n'
                   'rate_bandwidth = { value = "0.3 Hz", provenance = "calibrated" }\n')
    c = from_toml(child)
    assert c.params["rate_bandwidth"].provenance == "calibrated"
    assert c.params["track_radius"].provenance == "measured"
    # the GBT's own name keeps the GBT's provenance (a variant of the same axis)
    same = from_toml(_write(tmp_path / "gbt-variant.toml", 'name = "GBT-like azimuth"\n'
                            'base = "gbt"\n[parameters]\nelevation = "60 deg"\n'))
    assert same.params["rate_bandwidth"].provenance == "calibrated"
    variant = from_toml(_write(tmp_path / "gbt-cal.toml", 'name = "GBT-like azimuth (re'
                               'calibrated)"\nbase = "gbt"\n[parameters]\nmu = 0.0016\n'))
    assert variant.params["moving_mass"].provenance == "published"


def test_builtin_model_loads_without_pint():
    """Cold start stays light: the built-in file uses only units the toolkit knows, so
    pint is imported only for a file that needs it."""
    import subprocess
    import sys

    code = ("import sys; from toolkit.models.telescope import gbt; gbt(); "
            "print('pint' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
