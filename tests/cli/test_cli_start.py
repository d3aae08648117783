"""What the command line imports before it answers: a help needs neither numpy nor the
sweep, and an axis file whose quantity is an expression (a "unit bomb") is refused
before python-control, scipy, the compiled kernels or the model's module are imported.

Each check runs in a fresh interpreter (the installed ``dither``, :func:`reports.cli.main`)
and reads ``sys.modules`` after the command; the times these imports cost are measured
by ``benchmarks/bench_cli.py``.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: modules a help must not import: numpy and everything standing on it, the sweep
HELP_FORBIDDEN = ("numpy", "scipy", "control", "numba", "matplotlib", "pint", "sympy",
                  "dask", "toolkit.sweep", "toolkit.studies.sweeps", "toolkit.models",
                  "toolkit.simulation", "toolkit.core.checks")

#: modules a refused axis file must not have cost: the analyses' imports and the model's
BOMB_FORBIDDEN = ("scipy", "control", "numba", "matplotlib", "pint", "dask",
                  "toolkit.sweep", "toolkit.studies.sweeps", "toolkit.models.telescope",
                  "toolkit.models.elevation", "toolkit.simulation", "toolkit.linear")

_CHILD = r"""
import contextlib, io, json, sys
from reports.cli import main
FORBIDDEN = json.loads(sys.argv[1])
out = []
for argv in json.loads(sys.argv[2]):
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    loaded = sorted(m for m in sys.modules if any(m == f or m.startswith(f + ".")
                                                  for f in FORBIDDEN))
    out.append({"argv": argv, "code": code, "stderr": err.getvalue(), "loaded": loaded})
print(json.dumps(out))
"""


def _run(forbidden, commands):
    """Run ``commands`` one after the other in one fresh interpreter; what each left in
    ``sys.modules`` (cumulative: a later command sees the imports of the earlier)."""
    res = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(forbidden),
                          json.dumps(commands)], capture_output=True, text=True,
                         check=True, timeout=300)
    return json.loads(res.stdout.strip().splitlines()[-1])


HELPS = [["--help"], *([c, "--help"] for c in ("select", "limit-cycle", "simulate", "sweep",
                                               "report", "calibrate", "identify", "config")),
         ["config", "check", "--help"], ["config", "template", "--help"]]


def test_no_help_imports_numpy_or_the_sweep():
    results = _run(HELP_FORBIDDEN, HELPS)
    assert [r["argv"] for r in results] == HELPS
    for r in results:
        assert r["code"] == 0, r
        assert r["loaded"] == [], r  # none, after every help so far
    # the sweep's help still shows its Monte Carlo defaults, read without the sweep
    sweep_help = subprocess.run([sys.executable, "-m", "reports.cli", "sweep", "--help"],
                                capture_output=True, text=True, check=True, timeout=300)
    assert "default 0.06,0.4mdeg/s" in " ".join(sweep_help.stdout.split())


AZIMUTH = 'base = "gbt"\n[parameters]\n'
ELEVATION = 'kind = "elevation"\nbase = "elevation100"\n[parameters]\n'

#: (file head, parameter, text): the expressions the audit found unbounded (pint
#: evaluated them), on an azimuth file and on an elevation file, scalar and per mode
BOMBS = {
    "power tower": (AZIMUTH, "moving_mass", '"9**9**9 kg"'),
    "tall tower": (AZIMUTH, "moving_mass", '"2**2**2**2**2 kg"'),
    "caret tower": (AZIMUTH, "gear_stiffness", '"9^9^9 N m/rad"'),
    "in a mode list": (AZIMUTH, "mode_frequency", '["9**9**9 Hz", "2 Hz"]'),
    "elevation power tower": (ELEVATION, "elevating_mass", '"9**9**9 kg"'),
    "elevation mode list": (ELEVATION, "mode_frequency", '["3 Hz", "9**9**9 Hz"]'),
}


@pytest.mark.parametrize("command", [["config", "check"], ["select"], ["simulate"]],
                         ids=["config check", "select", "simulate"])
def test_unit_bombs_are_refused_before_the_analyses_are_imported(command, tmp_path):
    commands = []
    for i, (head, key, text) in enumerate(BOMBS.values()):
        path = tmp_path / f"bomb{i}.toml"
        path.write_text(f"{head}{key} = {text}\n")
        commands.append([*command, "--config", str(path)])
    results = _run(BOMB_FORBIDDEN, commands)
    for (what, (_, key, _)), r in zip(BOMBS.items(), results, strict=True):
        lines = r["stderr"].strip().splitlines()
        assert r["code"] == 2, (what, r)
        assert len(lines) == 1 and "--config" in lines[0] and key in lines[0], (what, r)
        assert "after the number" in lines[0], (what, r)  # the grammar's refusal
        assert r["loaded"] == [], (what, r)


@pytest.mark.slow
def test_a_good_file_still_runs_after_the_check(tmp_path):
    """The check reads the file without building the model; the command then builds it
    (numbers unchanged: the same loader)."""
    path = tmp_path / "axis.toml"
    path.write_text(AZIMUTH + 'moving_mass = "2700 t"\n')
    res = subprocess.run([sys.executable, "-m", "reports.cli", "config", "check", "--config",
                          str(path), "--json"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    rows = {r["name"]: r for r in json.loads(res.stdout)["parameters"]}
    assert rows["moving_mass"]["value"] == pytest.approx(2.7e6, rel=1e-12)


def test_an_elevation_file_of_too_many_modes_is_refused_before_its_model(tmp_path):
    """The mode limit of an axis file (MAX_MODES) holds for an elevation file too, checked
    on the list's length before any entry is read and before the model's module loads."""
    path = tmp_path / "el.toml"
    path.write_text(ELEVATION + "mode_frequency = [" + ", ".join(["3.0"] * 1001) + "]\n")
    (r,) = _run(BOMB_FORBIDDEN, [["config", "check", "--config", str(path)]])
    lines = r["stderr"].strip().splitlines()
    assert r["code"] == 2 and len(lines) == 1, r
    assert "mode_frequency: 1001 structural modes" in lines[0] and "MAX_MODES" in lines[0]
    assert r["loaded"] == [], r
