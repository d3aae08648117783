"""Sweeps run each case through the simulator's window statistics (no stored trace):
the table is the one the full traces give, to the last printed digit, on the GBT-like
model and on a 70-m class axis."""

from __future__ import annotations

import warnings

import pytest

from tests.example_axes import AXIS_70M
from toolkit.core.units import DEG, MDEG
from toolkit.models.telescope import from_toml, gbt
from toolkit.simulation.steps import StepWarning
from toolkit.studies import cases, runs
from toolkit.studies import sweeps as sw

RUN = {"duration": 3.0, "window": (2.0, 3.0)}
GRID = {"amplitude": [0.0, 0.18 * DEG], "rate": [0.1 * MDEG, 0.3 * MDEG],
        "waveform": ["sine", "gaussian"], "mu": [0.0015]}


def _from_traces(model, table):
    """The table computed the old way: each case's full trace, reduced in Python."""
    rows = []
    for row in table.rows:
        case = {k: row[k] for k in table.columns if k not in sw.STATISTICS}
        law = sw.friction_for(model, mu=case["mu"], a=case["a"], vc=case["vc"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StepWarning)
            res = runs.with_friction(model, friction=law).track(
                case["rate"], dither=cases.case_dither(case), duration=case["duration"],
                dt=case["dt"])
        rows.append({**case, **sw.window_statistics(res, t0=case["t0"], t1=case["t1"])})
    return sw.Table(rows=rows, columns=table.columns, units=table.units)


@pytest.mark.parametrize("axis", ["gbt", "70-m"])
def test_sweep_csv_equals_the_full_trace_csv(axis, tmp_path):
    if axis == "gbt":
        model = gbt()
    else:
        path = tmp_path / "axis.toml"
        path.write_text(AXIS_70M)
        model = from_toml(path)
    table = sw.sweep(model, grid=GRID, workers=1, progress=False, **RUN)
    assert len(table) == 8
    assert max(table["max_stuck_time"]) > 0.1  # stick-slip in the undithered cases
    assert table.to_csv() == _from_traces(model, table).to_csv()


def test_summary_of_another_window_is_refused():
    model = gbt()
    summ = model.track(0.3 * MDEG, duration=1.0, record="window", window=(0.5, 1.0))
    assert sw.window_statistics(summ, t0=0.5, t1=1.0)["max_stuck_time"] == summ.longest_stuck
    with pytest.raises(ValueError, match="not the window"):
        sw.window_statistics(summ, t0=0.4, t1=1.0)
