"""The robust design: a friction known only within a range (axes of
tests/design/family.py, not the GBT model).

The simulated check of the worst case (the chosen dither's simulated worst case over the
range's corners against the best of a simulated sweep) is the slow test at the end and
the benchmark benchmarks/bench_design_robust.py.
"""

from __future__ import annotations

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from tests.design.family import FAMILY, build, design, member
from toolkit.core.checks import ParameterError
from toolkit.design.robust import SCAN, law_at
from toolkit.design.search import TIE
from toolkit.design.selection import DesignSettings
from toolkit.models.ranges import friction_at, friction_ranges

PAPER = {"mu": (0.0012, 0.002), "a": (1.2, 1.3)}


def _design(key, **kw):
    # made once per options and shared (tests.design.family.design): the 64-m axis over
    # the paper's range is read by four tests, the nominal designs by test_design_family
    return design(key, check_need=False, **kw)


def test_without_a_range_the_design_is_the_nominal_one():
    """No range in the file and none given, or an empty one: the same design, field for
    field, with no worst case."""
    model, d = _design("34m-100Hz")
    _, d0 = _design("34m-100Hz", friction_range={})
    assert d.robust is None and d0.robust is None
    for f in ("amplitude", "frequency", "predicted_cross_elevation_error",
              "quench_amplitude", "reason"):
        assert getattr(d, f) == getattr(d0, f)
    assert friction_ranges(model) == {}


def test_the_robust_choice_meets_every_constraint_at_every_corner_and_says_which_sets_it():
    """On the 64-m axis the nominal design sits just above the nominal quench and falls
    below the quench at the high-friction corner; the robust one keeps the quench margin
    at every corner, names the corner of its worst predicted error and the least
    quench margin, and scans the box."""
    _, d = _design("64m-250Hz", friction_range=PAPER)
    r = d.robust
    assert d.feasible and r is not None
    labels = {c.label for c in r.cases}
    assert {"mu=0.0012, a=1.2", "mu=0.002, a=1.3"} <= labels and len(r.cases) >= 5
    qm = d.settings.quench_margin
    for c in r.cases:
        assert c.satisfied, (c.label, c.failed)
        assert c.quench_margin >= qm * (1 - 1e-9)
    assert r.worst.predicted_cross_elevation_error == max(
        c.predicted_cross_elevation_error for c in r.cases)
    assert r.scanned == SCAN ** 2 and r.scan_worst <= r.worst.predicted_cross_elevation_error * TIE
    # the quench is set by the high corner: it is the least margin
    least = min(r.cases, key=lambda c: c.quench_margin)
    assert least.label == "mu=0.002, a=1.3" and r.quench_monotone
    n = r.nominal_design
    assert n["least_quench_margin"] < 1.0 and not n["feasible_everywhere"]
    text = " ".join(r.lines())
    assert "worst case" in text and r.worst.label in text and "quench margin" in text


@pytest.mark.parametrize("key", [m.key for m in FAMILY if m.law == "karnopp"][:3])
def test_the_quench_amplitude_grows_with_mu_and_a(key):
    """What the scan checks on every design: the predicted quench amplitude at the chosen
    frequency is monotone in mu and a over the range, so the high corner sets it."""
    _, d = _design(key, friction_range=PAPER)
    assert d.robust.quench_monotone
    q = {c.label: c.quench_amplitude for c in d.robust.cases}
    assert q["mu=0.002, a=1.3"] == max(q.values())
    assert q["mu=0.0012, a=1.2"] == min(q.values())


def test_a_vanishing_range_gives_the_nominal_design():
    """A range a billionth wide around the nominal friction: the robust choice is the
    nominal one (within the ties of the search)."""
    model, d = _design("45m-400Hz-stribeck")
    mu, a = model.value("mu"), model.value("a")
    tiny = {"mu": (mu, mu * (1 + 1e-9)), "a": (a, a * (1 + 1e-9))}
    _, r = _design("45m-400Hz-stribeck", friction_range=tiny)
    assert r.frequency == d.frequency
    assert r.amplitude == pytest.approx(d.amplitude, rel=0.02)
    assert r.robust.worst.predicted_cross_elevation_error == pytest.approx(
        d.predicted_cross_elevation_error, rel=0.02)


def test_a_range_the_drive_cannot_cover_is_infeasible_with_the_reason():
    """A drive limit below the high corner's quench: no dither meets the quench at every
    corner, and the design says the range is why."""
    _, d = _design("64m-250Hz", friction_range=PAPER)
    q_high = max(c.quench_amplitude for c in d.robust.cases)
    q_nominal = d.robust.cases[0].quench_amplitude  # the nominal case comes first
    # a drive limit between the nominal choice's least amplitude and the high corner's
    # quench: the nominal friction alone admits a dither, the range does not
    limit = 0.5 * (d.settings.quench_margin * q_nominal + q_high)
    _, bad = _design("64m-250Hz", friction_range=PAPER, max_amplitude=limit,
                     frequencies=[d.frequency])
    assert not bad.feasible and "every corner" in bad.reason
    # what the nominal choice fails, and where
    assert re.search(r"quench(, \w+)* at mu=0\.002, a=1\.3", bad.reason), bad.reason


def test_a_range_of_one_parameter_or_of_vc_alone():
    """A range of mu alone has two corners; a range of vc alone, which the prediction
    does not read, only the nominal point, and the design is the nominal one."""
    model, d = _design("20m-1kHz-slow")
    _, one = _design("20m-1kHz-slow", friction_range={"mu": (0.0012, 0.002)})
    assert [c.kind for c in one.robust.cases] == ["nominal", "corner", "corner"]
    assert one.robust.scanned == SCAN
    vc = model.value("vc")
    _, only_vc = _design("20m-1kHz-slow", friction_range={"vc": (0.5 * vc, 2 * vc)})
    assert [c.kind for c in only_vc.robust.cases] == ["nominal"]
    assert only_vc.amplitude == d.amplitude and only_vc.frequency == d.frequency
    assert "vc does not enter the prediction" in only_vc.robust.lines()[0]


def test_a_law_s_levels_are_scaled_to_the_corner():
    """A Stribeck law at a corner keeps its Stribeck speed and takes the corner's Tc and
    Ts (those of the model's Karnopp law there)."""
    model, law = build("12m-1kHz-stribeck")
    at = law_at(model, law, {"mu": 0.002, "a": 1.3})
    k = friction_at(model, mu=0.002, a=1.3)
    assert at.vs == law.vs and type(at) is type(law)
    assert at.Tc == pytest.approx(k.Tc, rel=1e-12) and at.Ts == pytest.approx(k.Ts, rel=1e-12)


@pytest.mark.slow
def test_a_lugre_design_slides_the_contact_at_the_hardest_corner():
    """With a range, the LuGre sliding check is made at the corner of the largest mu and
    a (the largest Ts, the smallest wheel amplitude), which asks a larger dither than
    the nominal check."""
    # the member's law and rate (the nominal design is test_design_family's too)
    _, nominal = _design("70m-200Hz-lugre")
    _, ranged = _design("70m-200Hz-lugre", friction_range=PAPER)
    c = next(c for c in ranged.constraints if c.name == "lugre_sliding")
    assert c.satisfied and "corner mu=0.002, a=1.3" in c.explanation
    c0 = next(c for c in nominal.constraints if c.name == "lugre_sliding")
    assert c0.satisfied and "corner" not in c0.explanation
    assert c.bound > c0.bound and ranged.amplitude > nominal.amplitude


def test_the_range_option_is_checked():
    for bad in ({"mass": (1, 2)}, {"mu": (0.002, 0.001)}, {"a": (0.5, 1.2)}, {"mu": 0.001}):
        with pytest.raises(ParameterError):
            DesignSettings(friction_range=bad)
    s = DesignSettings(friction_range={"a": (1.2, 1.3), "mu": (0.001, 0.002)})
    assert s.friction_range == (("mu", 0.001, 0.002), ("a", 1.2, 1.3))
    assert replace(s).friction_range == s.friction_range
    with pytest.raises(ParameterError, match="choose_waveform"):
        _design("34m-100Hz", friction_range=PAPER, choose_waveform=True)


def test_the_file_s_range_reaches_the_command_line_and_its_json(tmp_path, capsys):
    """``dither select`` on an axis file with ranges prints the worst case, its corner
    and its quench margin in units; the JSON carries them."""
    from tests.cli_helpers import run_main

    path = tmp_path / "axis.toml"
    path.write_text(member("64m-250Hz").toml.replace(
        "[parameters]\n", "[parameters]\nmu = { min = 0.0012, max = 0.002 }\n"
                          "a = { min = 1.2, max = 1.3 }\n"))
    args = ["select", "--config", str(path), "--rate", "0.1mdeg/s"]
    status, out, err = run_main(args, capsys)
    assert status == 0, err
    lines = [ln for ln in out.splitlines() if ln.startswith("robust: ")]
    worst = next(ln for ln in lines if "worst case:" in ln)
    assert "mdeg" in worst and "mu=0.002, a=1.3" in out and "quench margin" in worst
    status, out, err = run_main([*args, "--json"], capsys)
    data = json.loads(out)["robust"]
    assert data["worst_case"] in [c["label"] for c in data["cases"]]
    assert data["worst_case_quench_margin"] > 1.0
    assert set(data["ranges"]) == {"mu", "a"}
    units = json.loads(out)["units"]
    assert units["worst_case_error"] == "rad" and units["Tc"] == "N m"


def test_the_design_document_has_a_table_of_the_cases():
    """The design section's lines of the worst case: one row per case."""
    from reports.robust import robust_design as _robust_design

    _, d = _design("64m-250Hz", friction_range=PAPER)
    text = _robust_design(d)
    assert "tab-robust" in text and text.count(r"mu\=") >= len(d.robust.cases)
    _, d0 = _design("64m-250Hz")
    assert _robust_design(d0) == ""


@pytest.mark.slow
def test_the_worst_case_simulated_at_the_corners_is_near_the_best_of_a_sweep():
    """On at least eight axes of the family (not the GBT model): the chosen dither's
    simulated worst case over the four corners of the paper's range is within 1.5 x of
    the smallest simulated worst case of an amplitude sweep at the chosen frequency
    (11 amplitudes, a quarter to four times the chosen one, each at the four corners:
    benchmarks/bench_design_robust.py, or the cache that ``DITHER_ROBUST_CACHE`` names).
    Only the amplitudes that can set the sweep's best worst case are simulated, from the
    largest down to the first that sticks at a corner (``decisive=True``: the same
    ratios, 364 runs instead of the whole sweep's 480 at the recorded figures). The
    nominal design is worse at the corners on most of them: it sticks at a corner on at
    least five."""
    import os

    from benchmarks import bench_design_robust as B

    cache = B._Cache(os.environ.get("DITHER_ROBUST_CACHE"))
    # only the sweep's amplitudes that can set its best worst case are simulated: the
    # ratios and the nominal design's figures are those of the whole sweep
    recs = [B.study_axis(m.key, cache, decisive=True) for m in FAMILY]
    ratios = {r["axis"]: r.get("ratio") for r in recs}
    within = [k for k, v in ratios.items() if v is not None and v <= B.TARGET]
    assert len(within) >= 8, ratios
    assert all(np.isfinite(r["simulated_worst_mdeg"]) for r in recs if r["feasible"])
    assert sum(r["nominal_stuck_corners"] > 0 for r in recs) >= 5
