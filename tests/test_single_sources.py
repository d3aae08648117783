"""One definition per idea: integer checks, the waveform registry, unit maps and the
command line's Monte Carlo defaults."""

from __future__ import annotations

import numpy as np
import pytest
from cli_helpers import run_main

from toolkit.analysis.limitcycle import predict_limit_cycle
from toolkit.core import units
from toolkit.core.checks import ParameterError, ParameterTypeError, integer
from toolkit.friction import generated as _generated_friction
from toolkit.friction import waveforms
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.models.examples import pid_mass
from toolkit.studies import sweeps as sweep
from toolkit.studies import uncertainty


@pytest.mark.parametrize("value", [3, np.int64(3), np.int32(3), np.uint8(3)])
def test_integer_accepts_python_and_numpy_integers(value):
    out = integer("n", value, minimum=1)
    assert out == 3 and type(out) is int


@pytest.mark.parametrize("value", [True, np.bool_(True), 3.0, np.float64(3.0), "3", None])
def test_integer_rejects_bools_floats_and_text(value):
    with pytest.raises(ParameterTypeError, match=r"n must be an integer >= 1, got") as exc:
        integer("n", value, minimum=1)
    assert exc.value.parameter == "n" and isinstance(exc.value, TypeError)


def test_integer_names_the_bound():
    with pytest.raises(ParameterError, match=r"max_events must be an integer >= 10, got 9"):
        integer("max_events", 9, minimum=10)


def test_public_counts_take_numpy_integers_on_a_non_gbt_plant():
    # a count read from a numpy array used to be refused by some checks and not others
    lc = predict_limit_cycle(pid_mass(), Karnopp(0.5, 0.8, 1e-7), inputs={"setpoint": 1.0},
                             max_events=np.int64(12), samples=np.int64(200))
    assert lc.exists
    with pytest.raises(ParameterError, match="max_events") as exc:
        predict_limit_cycle(pid_mass(), Karnopp(0.5, 0.8, 1e-7), inputs={"setpoint": 1.0},
                            max_events=True)
    assert exc.value.parameter == "max_events"
    assert Dither(1.0, 1.0, "gaussian", seed=np.int64(7)).seed == 7
    with pytest.raises(ParameterError, match="seed must be a non-negative integer"):
        Dither(1.0, 1.0, "gaussian", seed=False)


def test_waveform_registry_agrees_with_the_derivations():
    from theory.smooth_image import WAVEFORMS as derived

    assert waveforms.WAVEFORMS == tuple(derived) == _generated_friction.WAVEFORMS
    assert set(waveforms.PERIODIC_WAVEFORMS) | set(waveforms.RANDOM_WAVEFORMS) == \
        set(waveforms.WAVEFORMS)


def test_cli_waveform_choices_come_from_the_registry(capsys, monkeypatch):
    status, out, _ = run_main(["simulate", "--help"], capsys)
    assert status == 0
    assert "{" + ",".join(waveforms.WAVEFORMS) + "}" in out
    status, out, _ = run_main(["select", "--help"], capsys)
    assert "{" + ",".join(waveforms.PERIODIC_WAVEFORMS) + "}" in out


def test_monte_carlo_help_is_generated_from_the_sweep_ranges(capsys, monkeypatch):
    status, out, _ = run_main(["sweep", "--help"], capsys)
    assert status == 0
    out = " ".join(out.split())  # as read, whatever the line wrapping
    lo, hi = (x / units.MDEG for x in sweep.RATE_RANGE)
    assert f"default {lo:g},{hi:g}mdeg/s" in out
    assert f"default {sweep.MU_RANGE[0]:g},{sweep.MU_RANGE[1]:g}" in out
    # a changed range shows in the help without editing the command line
    # (their one definition, which the sweep re-exports and the help reads)
    assert sweep.A_RANGE is uncertainty.A_RANGE and sweep.VC_SCALE is uncertainty.VC_SCALE
    monkeypatch.setattr(uncertainty, "A_RANGE", (1.05, 1.45))
    monkeypatch.setattr(uncertainty, "VC_SCALE", (0.25, 2.0))
    _, out, _ = run_main(["sweep", "--help"], capsys)
    out = " ".join(out.split())
    assert "default 1.05,1.45" in out and "0.25 to 2 x the" in out


def test_column_units_have_one_map(tmp_path):
    # a header of an earlier version (no units) reads its units from the one map
    path = tmp_path / "old.csv"
    path.write_text("rate,max_xel,pinion_torque,waveform\n1e-06,1e-05,3.0,sine\n")
    table = sweep.Table.from_csv(path)
    assert table.units == {"rate": "rad/s", "max_xel": "rad", "pinion_torque": "N m",
                           "waveform": ""}
    assert all(table.units[c] == units.SIGNAL_UNITS[c] for c in table.columns)
    assert not hasattr(units, "to_si") and not hasattr(units, "from_si")
