"""`dither config check` and `dither config template` on a 70-m class axis file."""

from __future__ import annotations

import json

from tests.cli_helpers import assert_usage_error, run_main
from tests.example_axes import AXIS_70M
from toolkit.models.telescope import from_toml, gbt

AXIS = AXIS_70M


def test_check_prints_table_and_margins(tmp_path, capsys):
    path = tmp_path / "my.toml"
    path.write_text(AXIS)
    status, out, err = run_main(["config", "check", "--config", str(path)], capsys)
    assert status == 0, err
    assert "axis: 70-m azimuth" in out
    row = next(ln for ln in out.splitlines() if ln.startswith("gear_stiffness"))
    assert "8e+07 N m/rad" in row and "my.toml" in row and "8e4 kN m/rad" in row
    row = next(ln for ln in out.splitlines() if ln.startswith("track_radius"))
    assert "measured" in row
    row = next(ln for ln in out.splitlines() if ln.startswith("vc "))
    assert "0.67 mdeg/s" in row and "base gbt (built-in)" in row
    m = from_toml(path).margins()
    assert "stable" in out and f"phase margin {m.position_phase_margin:.1f} deg" in out
    # JSON carries the same, SI with units
    status, out, _ = run_main(["config", "check", "--config", str(path), "--json"], capsys)
    data = json.loads(out)
    assert data["name"] == "70-m azimuth" and data["margins"]["stable"] is True
    rows = {r["name"]: r for r in data["parameters"]}
    assert rows["gear_stiffness"]["value"] == 8e7
    assert rows["gear_stiffness"]["origin"] == "my.toml"


def test_check_bad_file_one_line(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('base = "gbt"\n[parameters]\ngear_stiffness = "8e4 kN"\n')
    status, out, err = run_main(["config", "check", "--config", str(path)], capsys)
    assert_usage_error(status, out, err, "bad.toml", "gear_stiffness", "8e4 kN",
                       "torsional stiffness")
    # the same from any subcommand's --config
    status, out, err = run_main(["select", "--config", str(path)], capsys)
    assert_usage_error(status, out, err, "--config", "gear_stiffness")


def test_template_writes_a_loadable_file(tmp_path, capsys):
    out_path = tmp_path / "start.toml"
    status, out, err = run_main(["config", "template", "--out", str(out_path)], capsys)
    assert status == 0, err
    assert from_toml(out_path).name == "my azimuth axis"
    assert (from_toml(out_path).plant.A == gbt().plant.A).all()
    status, out, err = run_main(["config", "template", "--out", str(out_path)], capsys)
    assert_usage_error(status, out, err, "--out", "exists")
    status, out, err = run_main(["config", "template"], capsys)
    assert status == 0 and "[parameters]" in out and "# gear_stiffness = " in out


def test_check_takes_config_and_the_old_positional_with_a_note(tmp_path, capsys):
    """``--config FILE`` as every subcommand; the file as the positional argument still
    works, with a one-line note that it is deprecated; both at once are refused."""
    path = tmp_path / "my.toml"
    path.write_text(AXIS)
    status, new, err = run_main(["config", "check", "--config", str(path)], capsys)
    assert status == 0 and err == "", err
    status, old, err = run_main(["config", "check", str(path)], capsys)
    assert status == 0 and old == new
    assert err.strip() == (f"dither config check: note: the file as a positional argument "
                           f"is deprecated; write: dither config check --config {path}")
    status, out, err = run_main(["config", "check", "--config", str(path), str(path)], capsys)
    assert_usage_error(status, out, err, "given twice", "--config")
    status, out, err = run_main(["config", "check"], capsys)
    assert_usage_error(status, out, err, "--config")
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "gbt"\n[parameters]\nelevation = 45\n')
    status, out, err = run_main(["config", "check", "--config", str(bad)], capsys)
    assert_usage_error(status, out, err, f"dither config check: error: --config {bad}: "
                       f"elevation = 45: a bare number", '"45 deg"')
