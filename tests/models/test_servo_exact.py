"""The exact limit-cycle method on an axis whose controller is sampled: the orbit is the
continuous loop's and says so (its notes, ``dither limit-cycle`` and its JSON), and the
sampled simulator measures the cycle the sampled loop really has beside it."""

from __future__ import annotations

import json

import pytest

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_70M
from toolkit.analysis.limitcycle import (
    compare_with_simulation,
    predict_limit_cycle,
    sampled_exact_note,
)
from toolkit.core.units import MDEG
from toolkit.errors import ParameterError
from toolkit.models.telescope import from_toml, gbt

SAMPLED = 'controller = "sampled"\ncomputation_delay = "1 sample"\n'
GBT_250 = ('name = "GBT-like azimuth, sampled"\nbase = "gbt"\n[parameters]\n'
           'sample_rate = "250 Hz"\n' + SAMPLED)


@pytest.mark.slow
def test_exact_orbit_of_a_sampled_axis_says_it_is_continuous():
    """The exact orbit of a sampled axis is the continuous loop's (the same numbers as
    the continuous axis's, bit for bit) and its notes say so and name what holds for
    the sampled loop; a continuous axis's result has no such note."""
    model = gbt(controller="sampled", sample_rate=250.0, computation_delay=1 / 250)
    lc = predict_limit_cycle(model, rate=0.3 * MDEG, method="exact", samples=None)
    ref = predict_limit_cycle(gbt(), rate=0.3 * MDEG, method="exact", samples=None)
    assert lc.period == ref.period and lc.stuck_fraction == ref.stuck_fraction
    note = sampled_exact_note(model)
    assert note in lc.notes and "continuous loop" in note and "250 Hz" in note
    assert "1 sample of computation delay" in note and 'method "df"' in note
    assert not any("continuous loop's" in n for n in ref.notes)
    assert sampled_exact_note(gbt()) is None
    # the describing function of the sampled axis carries no such note: it is sampled
    df = predict_limit_cycle(model, rate=0.3 * MDEG, method="df")
    assert note not in df.notes


@pytest.mark.slow
def test_sampled_simulator_checks_the_exact_orbit():
    """compare_with_simulation runs a sampled axis's own sampled servo: at 250 Hz with a
    sample of delay the settled cycle differs from the continuous orbit by far more
    than the continuous simulator does at the same step (the sampling's effect, not
    the step's), and as the sample rate grows without delay it converges to the exact
    orbit (measured: 6.4e-4 at 1 kHz, 1.9e-4 at 10 kHz, the continuous simulator's
    1.4e-4 at the same 0.1 ms step the floor)."""
    rate = 0.3 * MDEG
    exact = predict_limit_cycle(gbt(), rate=rate, method="exact")
    cont = compare_with_simulation(gbt(), prediction=exact, rate=rate, dt=1e-4)
    assert cont.simulator == "continuous"
    slow = gbt(controller="sampled", sample_rate=250.0, computation_delay=1 / 250)
    cyc = compare_with_simulation(slow, prediction=exact, rate=rate, dt=1e-4)
    assert cyc.simulator == "sampled"
    xel = "cross_elevation_error"
    assert abs(cyc.peak_to_peak_error[xel]) > 5 * abs(cont.peak_to_peak_error[xel])
    errs = []
    for fs in (1e3, 1e4):
        m = gbt(controller="sampled", sample_rate=fs)
        errs.append(abs(compare_with_simulation(m, prediction=exact, rate=rate,
                                                dt=1e-4).period_error))
    assert errs[1] < errs[0] < 1e-3
    assert errs[1] < 2 * abs(cont.period_error) + 1e-4


def test_sampled_comparison_refuses_what_the_servo_cannot_run():
    """The sampled run starts from rest with the model's own law and the rate alone."""
    model = gbt(controller="sampled", sample_rate=250.0)
    exact = predict_limit_cycle(gbt(), rate=0.3 * MDEG, method="exact", samples=None)
    with pytest.raises(ParameterError, match="x0"):
        compare_with_simulation(model, prediction=exact, rate=0.3 * MDEG,
                                x0=[0.0] * model.plant.nstates)


@pytest.mark.slow
@pytest.mark.parametrize("axis,rate", [("gbt", 0.3 * MDEG), ("70m", 0.02 * MDEG)])
def test_limit_cycle_cli_on_a_sampled_axis(tmp_path, capsys, axis, rate):
    """``dither limit-cycle`` on a sampled axis: the exact orbit's note in the text, the
    sampled simulator's cycle beside it, and in the JSON ``loop`` (continuous for the
    exact method, sampled for the DF) and ``sampled_simulation`` with the exact orbit's
    errors; the sampled cycle within 1 % of the continuous orbit in period on both
    axes (measured 0.11 % on the GBT-like axis at 250 Hz, 0.02 % on the 70-m at 200 Hz)
    but not equal to it."""
    path = tmp_path / f"{axis}.toml"
    path.write_text(GBT_250 if axis == "gbt" else AXIS_70M + SAMPLED)
    argv = ["limit-cycle", "--config", str(path), "--rate", f"{rate / MDEG:g} mdeg/s"]
    status, out, _ = run_main(argv, capsys)
    assert status == 0
    assert "the exact orbit is the continuous loop's" in out
    assert "sampled simulator (the loop as sampled" in out
    status, out, _ = run_main([*argv, "--json"], capsys)
    assert status == 0
    data = json.loads(out)
    assert data["exact"]["loop"] == "continuous" and data["df"]["loop"] == "sampled"
    sim = data["exact"]["sampled_simulation"]
    assert sim["measured"] and sim["simulator"] == "sampled"
    assert sim["exact_period_error"] == pytest.approx(
        data["exact"]["period"] / sim["period"] - 1.0, rel=1e-9)
    assert 0.0 < abs(sim["exact_period_error"]) < 0.01
    assert data["units"]["exact_period_error"] == "1 (relative)"
    model = from_toml(path)
    assert any("continuous loop's" in n for n in data["exact"]["notes"])
    assert model.controller == "sampled"


def test_limit_cycle_cli_on_a_continuous_axis_is_unchanged(capsys):
    """A continuous axis's JSON has no ``loop`` nor ``sampled_simulation``."""
    status, out, _ = run_main(["limit-cycle", "--method", "exact", "--json"], capsys)
    assert status == 0
    data = json.loads(out)
    assert "loop" not in data["exact"] and "sampled_simulation" not in data["exact"]
    assert "exact_period_error" not in data["units"]


def test_document_says_what_the_exact_orbits_error_is():
    """The design document's sentence on the exact orbit's error against the settled
    cycle: the simulator's step for a continuous axis (as before), the sampling the
    orbit does not model for a sampled one."""
    from types import SimpleNamespace

    from reports.snippets import exact_error_cause

    model = gbt(controller="sampled", sample_rate=250.0, computation_delay=1 / 250)
    ctx = SimpleNamespace(model=model)
    cont = SimpleNamespace(simulator="continuous", dt=1e-3)
    assert exact_error_cause(ctx, cont).startswith("the simulator's own discretisation error")
    text = exact_error_cause(ctx, SimpleNamespace(simulator="sampled", dt=1e-3))
    assert "sampled at #box[250 Hz]" in text and "1 sample of computation delay" in text
    assert "continuous loop" in text


@pytest.mark.slow
def test_critical_rate_of_a_sampled_axis_says_it_is_continuous(tmp_path, capsys):
    """``--critical`` on a sampled axis bisects the continuous plant and says so."""
    path = tmp_path / "gbt.toml"
    path.write_text(GBT_250)
    argv = ["limit-cycle", "--config", str(path), "--method", "exact", "--critical"]
    status, out, _ = run_main(argv, capsys)
    assert status == 0 and "the critical rate is the continuous loop's" in out
    status, out, _ = run_main([*argv, "--json"], capsys)
    assert status == 0 and json.loads(out)["critical_rate"]["loop"] == "continuous"
