"""The command line's design and limit-cycle paths start without the slow imports.

``dither select`` and ``dither limit-cycle`` need neither python-control (the model
keeps its plant as checked matrices, ``TelescopeModel.plant_matrices``) nor
scipy.signal, scipy.optimize, matplotlib or numba: each of those costs more to import
than the command's whole analysis of a model of the GBT's size
(``benchmarks/bench_startup.py`` measures the start against ``import control``). Each
case runs in a fresh interpreter, on the 70-m axis file as well as the built-in model.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.example_axes import AXIS_70M

HEAVY = ("control", "scipy.signal", "scipy.optimize", "matplotlib", "numba")

_CHILD = r"""
import contextlib, io, json, sys
from toolkit.cli.commands import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    code = main(sys.argv[1:])
print(json.dumps({"code": code, "out": out.getvalue(),
                  "loaded": [m for m in HEAVY if m in sys.modules]}))
""".replace("HEAVY", repr(HEAVY))


def _run(args):
    res = subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True,
                         text=True, check=True, timeout=300)
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.slow
@pytest.mark.parametrize("command", [["select"], ["limit-cycle", "--method", "both"]],
                         ids=["select", "limit-cycle"])
@pytest.mark.parametrize("axis", ["gbt", "70m"])
def test_command_imports_no_heavy_module(command, axis, tmp_path):
    args = [*command, "--rate", "0.3mdeg/s"]
    if axis == "70m":
        path = tmp_path / "axis.toml"
        path.write_text(AXIS_70M)
        args += ["--config", str(path)]
    got = _run(args)
    assert got["code"] == 0
    assert got["out"].strip()  # it printed its result
    assert got["loaded"] == []


def test_model_still_gives_a_statespace_and_its_matrices_agree():
    """The python-control plant is built on first use, from the same matrices."""
    import control as ct
    import numpy as np

    from toolkit.models.telescope import gbt

    m = gbt(moving_mass=2.7e6)
    pm = m.plant_matrices
    assert isinstance(m.plant, ct.StateSpace) and m.plant is m.plant
    for name in "ABCD":
        np.testing.assert_array_equal(np.asarray(getattr(m.plant, name)), getattr(pm, name))
    assert list(m.plant.input_labels) == list(pm.inputs)
    assert list(m.plant.output_labels) == list(pm.outputs)
    assert list(m.plant.state_labels) == list(pm.states)
