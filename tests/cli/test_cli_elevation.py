"""Every subcommand on an elevation axis: the built-in example's starter file and an
elevation axis of another size, with the elevation's names in the output."""

from __future__ import annotations

import json

import pytest

from tests.cli_helpers import run_main
from tests.models.test_elevation import AXIS_40M_EL
from toolkit.core.units import MDEG
from toolkit.models.elevation import from_toml


@pytest.fixture(scope="module")
def starter(tmp_path_factory):
    """The file ``dither config template --kind elevation`` writes, unedited."""
    return tmp_path_factory.mktemp("cli_el") / "el.toml"


def test_template_kind_elevation_writes_a_file_that_checks(starter, capsys):
    status, out, err = run_main(["config", "template", "--kind", "elevation", "--out",
                                 str(starter)], capsys)
    assert status == 0, err
    assert 'kind = "elevation"' in starter.read_text()
    status, out, err = run_main(["config", "check", "--config", str(starter)], capsys)
    assert status == 0, err
    assert "axis: my elevation axis" in out
    assert "derived (elevation axis): pinion ratio 60" in out
    assert "bearing friction, all bearings" in out and "gravity unbalance bias" in out
    assert "stable" in out
    assert "azimuth" not in out and "wheel" not in out
    status, out, _ = run_main(["config", "check", "--config", str(starter), "--json"], capsys)
    data = json.loads(out)
    assert data["kind"] == "elevation" and data["pinion_ratio"] == 60.0
    assert data["units"]["gravity_bias_per_drive"] == "N m"


def test_limit_cycle_names_the_elevation_error_first(starter, capsys):
    if not starter.exists():
        run_main(["config", "template", "--kind", "elevation", "--out", str(starter)], capsys)
    status, out, err = run_main(["limit-cycle", "--config", str(starter), "--rate",
                                 "0.03mdeg/s"], capsys)
    assert status == 0, err
    lines = out.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("exact stick-slip orbit: limit"))
    assert lines[i + 1].lstrip().startswith("p-p elevation error")
    assert lines[i + 2].lstrip().startswith("p-p cross-elevation error")
    assert "bearing-rate amplitude" in out and "wheel" not in out


def test_select_minimises_the_elevation_error(starter, capsys):
    if not starter.exists():
        run_main(["config", "template", "--kind", "elevation", "--out", str(starter)], capsys)
    status, out, err = run_main(["select", "--config", str(starter), "--rate", "0.03mdeg/s"],
                                capsys)
    assert status == 0, err
    assert "(commanded, elevation rate)" in out
    assert "minimum predicted elevation error" in out
    assert "error budget of the elevation error" in out
    assert "wheel" not in out and "azimuth" not in out


def test_simulate_reports_the_elevation_error(tmp_path, capsys):
    path = tmp_path / "el40.toml"
    path.write_text(AXIS_40M_EL)
    status, out, err = run_main(["simulate", "--config", str(path), "--rate", "0.03mdeg/s",
                                 "--duration", "20s", "--window", "10s", "20s"], capsys)
    assert status == 0, err
    assert "p-p elevation error" in out and "wheel" not in out
    # the command's p-p elevation error is the model's own run's
    res = from_toml(path).track(0.03 * MDEG, duration=20.0)
    pp = res.peak_to_peak("elevation_error", 10.0, 20.0) / MDEG
    row = next(ln for ln in out.splitlines() if "p-p elevation error" in ln)
    assert float(row.split()[-2]) == pytest.approx(pp, rel=1e-3)  # printed to 4 digits
