"""Values no real axis has and the numerics cannot hold (mu = 1e-300, a = 1e300, the
smallest subnormal) are refused where they are read, in one line naming the key, never
a traceback from deep inside an analysis; the bound of an option is itself allowed."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import pytest

from toolkit.cli import commands as cli
from toolkit.cli.argtypes import MAXIMUM, quantity
from toolkit.errors import ParameterError
from toolkit.models.schema import MAGNITUDES, check_value
from toolkit.models.telescope import gbt

ROOT = Path(__file__).resolve().parents[2]

HEAD = 'name = "extreme axis"\nbase = "gbt"\n[plausibility]\nignore = ["{key}"]\n' \
       '[parameters]\n'


@pytest.mark.parametrize("key, text", [("mu", "1e-300"), ("mu", "5e-324"), ("mu", "1e300"),
                                       ("a", "1e300"), ("moving_mass", '"1e40 kg"'),
                                       ("gear_stiffness", '"1e-40 N m/rad"')])
def test_axis_file_magnitude_is_one_line_exit_2(tmp_path, capsys, key, text):
    path = tmp_path / "extreme.toml"
    path.write_text(HEAD.format(key=key) + f"{key} = {text}\n")
    status = cli.main(["select", "--config", str(path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1, err
    assert f"{key} = " in err[0] and "outside the magnitudes the numerics hold" in err[0]
    assert "Traceback" not in err[0] and "internal error" not in err[0]


@pytest.mark.parametrize("mu", [1e300, 1e-300, 5e-324])
def test_api_model_magnitude_names_the_parameter(mu):
    with pytest.raises(ParameterError) as info:
        gbt(mu=mu)
    assert info.value.parameter == "mu"


def test_the_magnitudes_hold_every_real_value():
    small, large = MAGNITUDES
    # the ends themselves pass; a real axis's values are many decades inside
    assert check_value("moving_mass", large) == large
    assert check_value("mu", small) == small
    assert check_value("mu", 0.0015) == 0.0015
    assert check_value("gear_stiffness", 8e7) == 8e7
    with pytest.raises(ParameterError, match="outside the magnitudes"):
        check_value("mu", small / 2)


def test_rate_bound_itself_is_allowed():
    parse = quantity("rate")
    limit = MAXIMUM["rate"][0]
    assert math.isclose(parse("1000deg/s"), limit, rel_tol=1e-15)
    assert math.isclose(parse(f"{limit!r}rad/s"), limit, rel_tol=0)
    with pytest.raises(Exception, match="must be <= 1000deg/s"):
        parse("1000.001deg/s")


def test_make_report_passes_a_negative_rate_as_one_argument():
    # `make report RATE=-1mdeg/s` must reach the report's own check ("must be > 0"),
    # not argparse's usage: the Makefile writes --rate=VALUE
    proc = subprocess.run(["make", "-n", "-C", str(ROOT), "report", "RATE=-1mdeg/s",
                           "CONFIG=axis.toml"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    line = [ln for ln in proc.stdout.splitlines() if "reports.build" in ln]
    assert line and "--rate=-1mdeg/s" in line[-1] and "--config=axis.toml" in line[-1]


@pytest.mark.parametrize("make, name", [
    (lambda: __import__("toolkit.friction", fromlist=["CoulombFriction"]).CoulombFriction(5e-320),
     "Tc"),
    (lambda: __import__("toolkit.friction.formulas", fromlist=["x"]).reversal_torque(
        Tc=1e308, Ts=1.7e308), "Tc"),
    (lambda: __import__("toolkit.friction.karnopp", fromlist=["x"]).Karnopp(1.0, 1e300, 1e-5),
     "Ts"),
])
def test_friction_sizes_beyond_float64_are_refused(make, name):
    # a subnormal Coulomb level passed the positivity check and an overflow followed;
    # now the size is refused where it is given, naming it
    with pytest.raises(ParameterError, match="outside the magnitudes") as info:
        make()
    assert info.value.parameter == name
