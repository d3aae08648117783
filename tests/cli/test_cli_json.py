"""Every command's JSON carries a ``units`` map naming the SI unit of each number in it,
from one helper; on a 34-m class axis file (not the built-in model)."""

from __future__ import annotations

import json

import pytest

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_34M
from toolkit.cli import commands as cli
from toolkit.cli.output import json_units, jsonable
from toolkit.cli.sweep import SWEEP_AXES
from toolkit.core.units import MDEG

SHORT = ["--duration", "6s", "--window", "3s", "6s"]
TARGETS = """
[parameters.mu]
bounds = [0.001, 0.002]
[[target]]
quantity = "breakaway_torque"
value = "180 N m"
tolerance = "1 %"
"""

COMMANDS = {
    "select": ["select"],
    "select infeasible": ["select", "--sample-rate", "50Hz"],
    "limit-cycle": ["limit-cycle", "--rate", "0.02mdeg/s"],
    "limit-cycle critical": ["limit-cycle", "--method", "exact", "--critical"],
    "simulate": ["simulate", "--rate", "0.02mdeg/s", "--amplitude", "0.1deg/s", *SHORT],
    "sweep": ["sweep", "--rate", "0.02,0.05mdeg/s", *SHORT, "--workers", "1",
              "--no-progress"],
    "monte carlo": ["sweep", "--monte-carlo", "2", "--amplitude", "0.1deg/s", *SHORT,
                    "--workers", "1", "--no-progress"],
    "calibrate": ["calibrate", "--targets", "TARGETS", "--out", "OUT", "--force"],
    "config check": ["config", "check", "--config", "AXIS"],
}


def _unitless(data) -> list[str]:
    """Paths of the numbers in ``data`` whose field name the ``units`` map lacks (records
    with their own ``unit`` field, and complex numbers as real/imag pairs, count as one)."""
    units, missing = data["units"], []

    def walk(obj, key, path):
        if isinstance(obj, dict) and set(obj) == {"real", "imag"}:
            obj = 0.0
        if isinstance(obj, dict):
            if "unit" in obj:
                return
            for k, v in obj.items():
                if k != "units":
                    walk(v, k, f"{path}.{k}")
        elif isinstance(obj, list):
            for v in obj:
                walk(v, key, f"{path}[]")
        elif (isinstance(obj, int | float) and not isinstance(obj, bool)
              or obj in ("inf", "-inf")) and key not in units:
            missing.append(path)

    walk(data, None, "")
    return missing


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_number_of_every_command_has_its_unit(name, tmp_path, capsys):
    axis = tmp_path / "axis34.toml"
    axis.write_text(AXIS_34M)
    (tmp_path / "targets.toml").write_text(TARGETS)
    argv = [{"TARGETS": str(tmp_path / "targets.toml"), "OUT": str(tmp_path / "cal.toml"),
             "AXIS": str(axis)}.get(a, a) for a in COMMANDS[name]]
    if name != "config check":
        argv += ["--config", str(axis)]
    status, out, err = run_main([*argv, "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    assert _unitless(data) == [], name
    assert all(isinstance(u, str) for u in data["units"].values())


def test_units_of_nested_fields_and_overrides():
    data = jsonable({"rate": 1e-6, "peak": {"velocity": 2.0, "pinion_torque": 3.0},
                          "pole": complex(-1.0, 2.0), "rows": [{"value": 1.0, "unit": "Hz"}],
                          "frequency": 4.0, "text": "x", "flag": True})
    assert data["pole"] == {"real": -1.0, "imag": 2.0}
    units = json_units(data, {"frequency": "rad/s"})
    assert units == {"frequency": "rad/s", "rate": "rad/s", "velocity": "rad/s",
                     "pinion_torque": "N m", "rows": "each entry's own unit field"}


def test_sweep_axes_give_a_list_and_a_monte_carlo_range_each(capsys):
    status, out, _ = run_main(["sweep", "--help"], capsys)
    assert status == 0
    text = " ".join(out.split())
    for name, _, _, values, one, example in SWEEP_AXES:
        assert f"--{name} LIST {values}, e.g. {example}" in text
        assert f"--{name}-range LO,HI Monte Carlo range of the {one} (default " in text
    args = cli.build_parser().parse_args(
        ["sweep", "--rate", "0.1,0.3mdeg/s", "--mu", "0.0012:0.002:3", "--a-range", "1.2,1.3",
         "--vc-range", "0.5,0.8mdeg/s"])
    assert args.rate == pytest.approx([0.1 * MDEG, 0.3 * MDEG])
    assert args.mu == pytest.approx([0.0012, 0.0016, 0.002])
    assert args.a_range == [1.2, 1.3] and args.vc_range == pytest.approx(
        [0.5 * MDEG, 0.8 * MDEG])
    with pytest.raises(cli.UsageError, match="--a"):
        cli.build_parser().parse_args(["sweep", "--a", "0.9"])  # below its bound, 1
