"""Designs explained: an infeasible design names its conflicting constraints with their
numbers and the options that relax them; a feasible one says what binds; the design
margin is applied and reported; ``dither select`` exits 0 for either verdict."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.cli_helpers import assert_usage_error, run_main
from tests.design.test_design_plants import two_mass_plant
from toolkit.core.units import MDEG
from toolkit.design.selection import MARGIN, select_dither
from toolkit.friction.karnopp import Karnopp
from toolkit.models.telescope import gbt

RATE = 0.3 * MDEG


@pytest.fixture(scope="module")
def slow_controller():
    """The GBT model with a 200 Hz controller: 10 samples per period allow <= 20 Hz,
    3 x its 7.5 Hz highest structural mode needs >= 22.5 Hz."""
    return gbt(sample_rate=200.0)


def test_infeasible_names_the_conflict_with_numbers(slow_controller):
    d = select_dither(slow_controller, rate=RATE, check_need=False)
    assert not d.feasible and d.verdict == "infeasible"
    by = {c.constraint: c for c in d.conflicts}
    assert set(by) == {"structure", "sampling"}
    f_mode = max(slow_controller.params["mode_frequency"].value)
    assert by["structure"].kind == ">=" and by["structure"].unit == "Hz"
    assert by["structure"].limit == pytest.approx(3.0 * f_mode, rel=1e-12)
    assert by["sampling"].kind == "<=" and by["sampling"].limit == pytest.approx(20.0)
    assert "structure needs >= 22.5 Hz" in d.reason
    assert "sampling allows <= 20 Hz at 200 Hz" in d.reason
    keywords = {r.keyword: r for c in d.conflicts for r in c.relax}
    assert {"min_mode_ratio", "samples_per_period", "sample_rate"} <= set(keywords)
    assert keywords["min_mode_ratio"].flag == "--min-mode-ratio"
    assert keywords["sample_rate"].flag == "--sample-rate"
    # the table is the conflicts and their remedies, not an empty constraint table
    assert "--samples-per-period" in d.table() and "22.5 Hz" in d.table()


@pytest.mark.parametrize("relax", [
    {"min_mode_ratio": 2.6},        # advice: <= 20 / 7.5 = 2.667
    {"samples_per_period": 8.8},    # advice: <= 200 / 22.5 = 8.889
    {"sample_rate": 230.0},         # advice: >= 10 x 22.5 = 225 Hz
])
def test_each_advised_relaxation_gives_a_feasible_design(slow_controller, relax):
    d = select_dither(slow_controller, rate=RATE, check_need=False, **relax)
    assert d.feasible, d.reason
    assert all(c.satisfied for c in d.constraints)


def test_budget_conflict_on_a_non_gbt_plant():
    p = two_mass_plant()
    law = Karnopp(1e8, 1.25e8, 0.67 * MDEG / 50)
    free = select_dither(p, law, rate=RATE, sample_rate=1000.0, check_need=False)
    assert free.feasible, free.reason
    tight = 0.1 * free.predicted_cross_elevation_error
    d = select_dither(p, law, rate=RATE, sample_rate=1000.0, budget=tight, check_need=False)
    assert not d.feasible
    (c,) = d.conflicts
    assert c.constraint == "budget" and c.unit == "rad" and c.limit == tight
    (r,) = c.relax
    assert r.keyword == "budget" and r.flag == "--budget"
    # the advised budget (the smallest max error meeting every other constraint,
    # printed to 4 digits in mdeg) makes it feasible again once rounded up by them
    advised = float(r.advice.split(">= ")[1].split(" mdeg")[0]) * MDEG
    assert advised > tight
    ok = select_dither(p, law, rate=RATE, sample_rate=1000.0, budget=advised * 1.001,
                       check_need=False)
    assert ok.feasible, ok.reason


def test_feasible_design_says_what_binds_and_applies_the_margin(model, design):
    assert design.settings.margin == MARGIN
    br = next(c for c in design.constraints if c.name == "breakaway")
    # on the built-in model the drive limit binds, and the reason says so; with the
    # paper's highest friction coefficient the optimum lies inside the region: nothing
    # binds, and the reason names the nearest constraint
    assert design.binding == ("drive",) and "binds: drive" in design.reason
    inside = select_dither(gbt(mu=0.002), rate=RATE, check_need=False)
    assert inside.binding == () and "nearest:" in inside.reason
    assert br.value >= br.bound and br.unit == "N m"
    # a margin above the optimum's breakaway ratio pushes the choice onto that edge
    ratio = br.value / (br.bound / MARGIN)
    big = select_dither(model, rate=RATE, margin=1.2 * ratio, check_need=False)
    assert big.feasible, big.reason
    assert "breakaway" in big.binding and "binds: breakaway" in big.reason
    b2 = next(c for c in big.constraints if c.name == "breakaway")
    assert b2.value >= b2.bound and b2.value / b2.bound < 1.02


def test_margin_is_checked(model):
    with pytest.raises(ValueError, match="margin must be >= 1"):
        select_dither(model, rate=RATE, margin=0.5)
    with pytest.raises(ValueError, match="margin must be finite"):
        select_dither(model, rate=RATE, margin=math.nan)


def test_cli_infeasible_is_a_decided_verdict(capsys):
    status, out, err = run_main(["select", "--sample-rate", "200Hz", "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    assert data["feasible"] is False and data["verdict"] == "infeasible"
    names = {c["constraint"] for c in data["conflicts"]}
    assert names == {"structure", "sampling"}
    flags = {r["flag"] for c in data["conflicts"] for r in c["relax"]}
    assert {"--min-mode-ratio", "--samples-per-period", "--sample-rate"} <= flags
    status, out, err = run_main(["select", "--sample-rate", "200Hz"], capsys)
    assert status == 0, err
    assert "no feasible dither" in out and "structure needs >= 22.5 Hz" in out
    assert "relax with --sample-rate" in out


def test_cli_feasible_reports_binding_and_margin(capsys):
    status, out, err = run_main(["select", "--frequency", "30Hz", "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    assert data["verdict"] == "feasible" and data["margin"] == MARGIN
    assert isinstance(data["binding"], list)
    assert all("unit" in c for c in data["constraints"])


def test_cli_bad_margin_is_bad_input(capsys):
    status, out, err = run_main(["select", "--margin", "0.5"], capsys)
    assert_usage_error(status, out, err, "--margin")


@pytest.mark.parametrize("key", ["gbt", "64m-250Hz"])
def test_a_breakaway_conflict_quotes_the_bound_the_dwell_rule_uses(key):
    """With the dwell rule the breakaway bound at margin 1 is the torque at the wheel's
    reversal at the predicted quench amplitude, one value per frequency: the conflict
    quotes those values (not the no-hold torque of the breakaway rule), and its advised
    margin makes the same candidates feasible."""
    from tests.design.family import build, member
    from toolkit.core.units import DEG
    from toolkit.design.predictor import DitherPredictor

    model, law = build(key)
    rate = member(key).rate
    d0 = select_dither(model, rate=rate, law=law, check_need=False)
    # two frequencies around the nominal choice, one amplitude just above its quench
    f = [0.8 * d0.frequency, d0.frequency]
    amp = [1.2 * d0.quench_amplitude]
    ok = select_dither(model, rate=rate, law=law, frequencies=f, amplitudes=amp,
                       check_need=False)
    assert ok.feasible, ok.reason
    br = next(c for c in ok.constraints if c.name == "breakaway")
    ratio = br.value / br.bound  # the chosen candidate's breakaway ratio at margin 1
    d = select_dither(model, rate=rate, law=law, frequencies=f, amplitudes=amp,
                      margin=1.5 * ratio, check_need=False)
    assert not d.feasible
    (c,) = [c for c in d.conflicts if c.constraint == "breakaway"]
    pred = DitherPredictor(model, rate=rate, settings=d.settings).at_frequencies(f)
    bounds = pred.engine.breakaway_bounds()
    assert np.max(np.abs(bounds / pred.torque_required - 1.0)) > 0.05  # the rules differ
    assert "dwell rule" in c.text and f"{bounds.min():.4g}" in c.text
    assert c.limit == pytest.approx(1.5 * ratio * bounds.min(), rel=1e-12)
    (m,) = [r for r in c.relax if r.keyword == "margin"]
    advised = float(m.advice.split("<= ")[1].split(" ")[0])
    assert advised >= ratio * (1 - 1e-3)  # the chosen candidate's own ratio, to 4 digits
    relaxed = select_dither(model, rate=rate, law=law, frequencies=f, amplitudes=amp,
                            margin=advised * (1 - 1e-3), check_need=False)
    assert relaxed.feasible, relaxed.reason
    # the breakaway rule quotes its no-hold torque, as before
    b = select_dither(model, rate=rate, law=law, frequencies=f, amplitudes=[1e-6 * DEG],
                      quench_rule="breakaway", check_need=False)
    assert f"{pred.torque_required:.4g} N m" in b.reason and "dwell" not in b.reason
