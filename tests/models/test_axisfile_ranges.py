"""Axis files: a friction parameter known only within a range (``mu = { min = ..., max =
... }``), its nominal value, its refusals, and what ``dither config check`` and
``config template`` say of it."""

from __future__ import annotations

import json
import math

import pytest

from tests.design.family import AXIS_34M_100HZ
from toolkit.core.checks import ParameterError
from toolkit.core.units import MDEG
from toolkit.models.ranges import friction_at, friction_ranges
from toolkit.models.schema import RANGED
from toolkit.models.starter import template
from toolkit.models.telescope import from_toml

RANGE = 'mu = { min = 0.0012, max = 0.002 }\na = { min = 1.2, max = 1.3, value = 1.22 }\n'


def _axis(tmp_path, extra: str, name="axis.toml"):
    """The 34-m family axis (not the GBT model) with ``extra`` lines in its parameters."""
    path = tmp_path / name
    path.write_text(AXIS_34M_100HZ.replace("[parameters]\n", "[parameters]\n" + extra))
    return path


def test_a_range_is_read_with_its_nominal_value_and_the_model_built_there(tmp_path):
    """Without ``value`` the nominal is the middle of the range, with it the value; the
    model's friction is the nominal one, and ``friction_at`` gives a corner's law."""
    ranged = from_toml(_axis(tmp_path, RANGE))
    assert friction_ranges(ranged) == {"mu": (0.0012, 0.002), "a": (1.2, 1.3)}
    assert ranged.value("mu") == pytest.approx(0.0016, rel=1e-15)
    assert ranged.value("a") == 1.22
    exact = from_toml(_axis(tmp_path, "mu = 0.0016\na = 1.22\n", "exact.toml"))
    assert friction_ranges(exact) == {}
    assert ranged.friction.Tc == pytest.approx(exact.friction.Tc, rel=1e-14)
    assert ranged.friction.Ts == pytest.approx(exact.friction.Ts, rel=1e-14)
    corner = friction_at(ranged, mu=0.002, a=1.3)
    assert corner.Tc == pytest.approx(ranged.friction.Tc * 0.002 / 0.0016, rel=1e-12)
    assert corner.Ts == pytest.approx(corner.Tc * 1.3, rel=1e-12)
    p = ranged.params["mu"]
    assert p.ranged and (p.low, p.high) == (0.0012, 0.002) and "0.0012 to 0.002" in p.given


def test_a_vc_range_takes_units_and_a_base_file_passes_its_range_on(tmp_path):
    """A rate's range needs its unit like its value; a file on a ranged file inherits
    the range."""
    _axis(tmp_path, 'vc = { min = "0.5 mdeg/s", max = "0.9 mdeg/s" }\n', "base.toml")
    child = tmp_path / "child.toml"
    child.write_text('name = "child"\nbase = "base.toml"\n[parameters]\nwheels = 8\n')
    m = from_toml(child)
    lo, hi = friction_ranges(m)["vc"]
    assert lo == pytest.approx(0.5 * MDEG) and hi == pytest.approx(0.9 * MDEG)
    assert m.value("vc") == pytest.approx(0.7 * MDEG)


@pytest.mark.parametrize("line, words", [
    ("truck_damping = { min = 0.01, max = 0.02 }\n", ["truck_damping", "mu, a, vc"]),
    ("mu = { min = 0.002, max = 0.0012 }\n", ["mu", "below"]),
    ("mu = { min = 0.0012, max = 0.0012 }\n", ["mu", "below"]),
    ("mu = { min = 0.0012 }\n", ["mu", "'max'"]),
    ("mu = { min = 0.0012, max = 0.002, value = 0.003 }\n", ["mu", "must lie in"]),
    ("a = { min = 0.9, max = 1.3 }\n", ["a", "stiction"]),
    ("mu = { min = -0.001, max = 0.002 }\n", ["mu", "> 0"]),
    ('vc = { min = 1e-5, max = 2e-5 }\n', ["vc", "unit"]),
])
def test_a_bad_range_is_refused_naming_the_key(tmp_path, line, words):
    """A range on a parameter that cannot take one, ends in the wrong order or equal, a
    missing end, a nominal outside, an end the schema refuses, a bare rate: each a
    ParameterError naming the key."""
    with pytest.raises(ParameterError) as err:
        from_toml(_axis(tmp_path, line))
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_the_ranged_keys_are_the_friction_law_s():
    assert RANGED == ("mu", "a", "vc")


def test_config_check_states_the_range_and_template_documents_it(tmp_path, capsys):
    """``config check`` prints the ranges with the friction levels at their ends and
    what the design does with them; its JSON has each row's min and max; the template
    shows the range form and still loads as it stands."""
    from tests.cli_helpers import run_main

    path = _axis(tmp_path, RANGE)
    status, out, err = run_main(["config", "check", "--config", str(path)], capsys)
    assert status == 0, err
    line = next(ln for ln in out.splitlines() if ln.startswith("friction ranges:"))
    assert "mu 0.0012 to 0.002 (nominal 0.0016)" in line and "a 1.2 to 1.3" in line
    assert "N m" in line and "worst-case" in line
    status, out, err = run_main(["config", "check", "--config", str(path), "--json"], capsys)
    data = json.loads(out)
    row = next(r for r in data["parameters"] if r["name"] == "mu")
    assert (row["min"], row["max"]) == (0.0012, 0.002)
    assert data["friction_ranges"]["a"] == [1.2, 1.3]
    text = template()
    assert "mu = { min = 0.0012, max = 0.002 }" in text
    out_file = tmp_path / "template.toml"
    out_file.write_text(text)
    assert friction_ranges(from_toml(out_file)) == {}
    assert math.isfinite(from_toml(out_file).friction.Tc)
