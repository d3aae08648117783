"""Bad input on the command line: exit status 2, one line on stderr naming the option or
key, never a traceback, and nothing computed or written."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from reports import cli
from tests.cli_helpers import assert_usage_error, run_main
from toolkit.cli import loading
from toolkit.models.axisfile import quantity_in_si

GOOD_TOML_KEY = "not_a_parameter"


def _tmp_dir_file(tmp_path):
    d = tmp_path / "adir.toml"
    d.mkdir()
    return str(d)


# Each case: argv (with {tmp} for a temporary folder), and the words the error line must
# contain (the option or key it is about).
CASES = {
    "unknown subcommand": (["frobnicate"], ["frobnicate"]),
    "no subcommand": ([], ["COMMAND"]),
    "unknown option": (["simulate", "--speed", "3"], ["--speed"]),
    "abbreviated option": (["simulate", "--amp", "0.18deg/s"], ["--amp"]),
    "unknown unit": (["simulate", "--rate", "0.3mdeg/blink"], ["--rate", "mdeg/blink",
                                                                "unknown unit"]),
    "angular frequency for a frequency": (["simulate", "--frequency", "30rad/s"],
                                          ["--frequency", "2 pi"]),
    "unit of another dimension": (["simulate", "--rate", "30Hz"], ["--rate", "Hz"]),
    "number without unit": (["simulate", "--rate", "0.3"], ["--rate"]),
    "negative rate": (["simulate", "--rate=-0.3mdeg/s"], ["--rate", "> 0"]),
    "negative rate, separate value": (["simulate", "--rate", "-0.3mdeg/s"], ["--rate"]),
    "zero rate": (["simulate", "--rate", "0mdeg/s"], ["--rate"]),
    "negative amplitude": (["simulate", "--amplitude=-0.18deg/s"], ["--amplitude"]),
    "zero step": (["simulate", "--dt", "0ms"], ["--dt"]),
    "window beyond the run": (["simulate", "--duration", "10s", "--window", "35s", "40s"],
                              ["--window"]),
    "unknown waveform": (["simulate", "--waveform", "saw"], ["--waveform", "saw"]),
    "negative seed": (["simulate", "--seed", "-1"], ["--seed"]),
    "missing config file": (["simulate", "--config", "{tmp}/nope.toml"], ["--config",
                                                                           "nope.toml"]),
    "config is a folder": (["simulate", "--config", "{dir}"], ["--config"]),
    "output folder missing": (["simulate", "--out", "{tmp}/no/such/run.csv"], ["--out"]),
    "output of unknown type": (["simulate", "--out", "{tmp}/run.txt"], ["--out", ".csv"]),
    "output is a folder": (["simulate", "--out", "{dir}"], ["--out"]),
    "plot not png": (["simulate", "--plot", "{tmp}/run.pdf"], ["--plot", ".png"]),
    "sweep without axes": (["sweep"], ["--amplitude"]),
    "sweep list with a hole": (["sweep", "--amplitude", "0,,0.2deg/s"], ["--amplitude"]),
    "sweep range count not integer": (["sweep", "--amplitude", "0:0.3:xdeg/s"],
                                      ["--amplitude"]),
    "sweep stiction ratio below 1": (["sweep", "--a", "0.9"], ["--a"]),
    "sweep mu not a number": (["sweep", "--mu", "low"], ["--mu"]),
    "sweep zero workers": (["sweep", "--rate", "0.3mdeg/s", "--workers", "0"], ["--workers"]),
    "sweep workers above the limit": (["sweep", "--rate", "0.3mdeg/s", "--workers",
                                       "100000"], ["--workers", "must be <=", "per CPU"]),
    "sweep range count beyond any grid": (
        ["sweep", "--amplitude", "0:0.3:" + "1" + "0" * 30 + "deg/s"],
        ["--amplitude", "1e+09", "limit of points"]),
    "rate with an expression for a number": (["simulate", "--rate", "9**9**9mdeg/s"],
                                             ["--rate"]),
    "monte carlo of no cases": (["sweep", "--monte-carlo", "0"], ["--monte-carlo"]),
    "monte carlo without a dither": (["sweep", "--monte-carlo", "4"], ["--amplitude"]),
    "monte carlo range reversed": (["sweep", "--monte-carlo", "4", "--amplitude", "0.18deg/s",
                                    "--mu-range", "0.002,0.0012"], ["--mu-range"]),
    "monte carlo with a grid axis": (["sweep", "--monte-carlo", "4", "--amplitude",
                                      "0.18deg/s", "--rate", "0.3mdeg/s"], ["--rate"]),
    "sweep scheduler address without port": (["sweep", "--rate", "0.3mdeg/s", "--scheduler",
                                              "nonsense"], ["--scheduler"]),
    "sweep unknown waveform in a list": (["sweep", "--amplitude", "0.18deg/s", "--waveform",
                                          "sine,saw"], ["--waveform", "saw"]),
    "monte carlo of two waveforms": (["sweep", "--monte-carlo", "4", "--amplitude",
                                      "0.18deg/s", "--waveform", "sine,square"],
                                     ["--waveform"]),
    "sweep output not csv": (["sweep", "--rate", "0.3mdeg/s", "--out", "{tmp}/t.npz"],
                             ["--out"]),
    "option without its value": (["simulate", "--rate"], ["--rate"]),
    "select budget zero": (["select", "--budget", "0mdeg"], ["--budget"]),
    "select budget in a rate unit": (["select", "--budget", "1mdeg/s"], ["--budget"]),
    "select mode ratio below 1": (["select", "--min-mode-ratio", "0.5"], ["--min-mode-ratio"]),
    "select waveform it cannot design": (["select", "--waveform", "gaussian"], ["--waveform"]),
    "limit-cycle unknown method": (["limit-cycle", "--method", "fourier"], ["--method"]),
    "limit-cycle rate without unit": (["limit-cycle", "--rate", "0.3"], ["--rate"]),
    "report output under a file": (["report", "--out", "{tmp}/adir.toml/x/y"], ["--out"]),
    "report missing config": (["report", "--config", "{tmp}/nope.toml"], ["--config"]),
    "report rate as a frequency": (["report", "--rate", "1Hz"], ["--rate"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_exits_2_with_one_line(case, tmp_path, capsys, monkeypatch):
    argv, names = CASES[case]
    folder = _tmp_dir_file(tmp_path)
    argv = [a.replace("{tmp}", str(tmp_path)).replace("{dir}", folder) for a in argv]
    # nothing may be computed: a model would be needed for that, so make loading it fail
    monkeypatch.setattr(loading, "load_model", _no_model)
    status, out, err = run_main(argv, capsys)
    assert_usage_error(status, out, err, *names)
    assert sorted(os.listdir(tmp_path)) == ["adir.toml"]  # nothing written


def _no_model(args):
    raise AssertionError("the model was loaded before the input was checked")


def test_help_of_every_subcommand(capsys):
    parser = cli.build_parser()
    subs = parser._subparsers._group_actions[0].choices
    assert set(cli.COMMANDS) <= set(subs)
    for name in subs:
        status, out, err = run_main([name, "--help"], capsys)
        assert status == 0 and err == ""
        assert out.startswith("usage: dither " + name)


def test_version(capsys):
    from toolkit import __version__

    status, out, _ = run_main(["--version"], capsys)
    assert status == 0 and __version__ in out


@pytest.mark.slow
@pytest.mark.parametrize("module", ["reports.cli", "toolkit"])
def test_console_script_reports_bad_input_without_traceback(module, tmp_path):
    """The installed entry point (reports.cli) and ``python -m toolkit``, in a fresh
    process, behave like main()."""
    proc = subprocess.run([sys.executable, "-m", module, "simulate", "--rate", "1furlong"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60,
                          env={**os.environ, "PYTHONPATH": str(Path(cli.__file__).parents[1])})
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "--rate" in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""


def test_workers_limit_is_four_per_cpu(capsys, monkeypatch):
    from toolkit.core.resources import max_workers

    monkeypatch.setattr(loading, "load_model", _no_model)
    limit = max_workers()
    assert limit == 4 * (os.cpu_count() or 1)
    status, out, err = run_main(["sweep", "--rate", "0.3mdeg/s", "--workers",
                                 str(limit + 1)], capsys)
    assert_usage_error(status, out, err, "--workers", f"<= {limit}", f"got {limit + 1}")


@pytest.mark.parametrize("text", ["9**9**9 kg", "2**2**2**2**2 kg"])
def test_config_check_refuses_an_expression_at_once(text, tmp_path):
    """An axis file whose number is an expression is refused in a fresh process within a
    few seconds (pint's evaluation of 9**9**9 grew past 1 GB until killed)."""
    path = tmp_path / "axis.toml"
    path.write_text(f'name = "x"\nbase = "gbt"\n[parameters]\nmoving_mass = "{text}"\n')
    proc = subprocess.run([sys.executable, "-m", "reports.cli", "config", "check", str(path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=20,
                          env={**os.environ, "PYTHONPATH": str(Path(cli.__file__).parents[1])})
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "moving_mass" in proc.stderr and repr(text) in proc.stderr
    assert "a quantity is a number" in proc.stderr


@pytest.mark.parametrize("text, dimension, si", [
    ("5kHz", "frequency", 5000.0), ("5 kHz", "frequency", 5000.0),
    ("30Hz", "frequency", 30.0), ("0.5min", "time", 30.0), ("100 us", "time", 1e-4),
    ("0.3mdeg/s", "rate", 0.3e-3 * math.pi / 180), ("18 mdeg/min", "rate",
                                                     0.3e-3 * math.pi / 180),
    ("1.08 arcsec/s", "rate", 0.3e-3 * math.pi / 180), ("2 kN m", "torque", 2000.0),
    ("1 lb-in", "torque", 4.4482216152605 * 0.0254)])
def test_the_command_line_reads_units_as_the_axis_files_do(text, dimension, si):
    """One parser for both: any unit of the dimension, with or without a space; the file
    reader gives the same number for the same text."""
    from toolkit.cli.argtypes import quantity

    assert quantity(dimension)(text) == pytest.approx(si, rel=1e-12)
    if dimension in ("frequency", "rate") and "-" not in text:
        si_unit = {"frequency": "Hz", "rate": "rad/s"}[dimension]
        spaced = re.sub(r"^([-+.\deE]+)\s*", r"\1 ", text)
        assert quantity_in_si("x", spaced, None, si_unit) == pytest.approx(si, rel=1e-12)


def test_select_takes_a_frequency_in_khz(capsys):
    """``--frequency 5kHz`` is read (and then refused by the design for the GBT's 1 kHz
    controller, naming its Nyquist frequency), where it was refused as 'allowed: Hz'."""
    status, out, err = run_main(["select", "--frequency", "5kHz"], capsys)
    assert_usage_error(status, out, err, "--frequency", "5000 Hz", "Nyquist")
