"""The design document's time estimate: counted from the model's size and the runs the
document makes, refused over ``--max-time`` (default an hour) before the first run, and
printed with its unit; on the built-in model, an axis of many structural modes and an
axis of its own. The estimate's agreement with real builds is measured (a build takes
minutes) and recorded in the docs, not timed here."""

from __future__ import annotations

import re

import pytest
from cli_helpers import assert_usage_error, run_main

from reports import estimate
from reports.context import Context, Options
from tests.example_axes import AXIS_34M
from toolkit.errors import ResourceLimitError
from toolkit.models.size import COMMAND_COST, PROBE_STATES

#: a small axis of this test's own: a 12-m class azimuth on the built-in base
AXIS_12M = """name = "12-m azimuth"
base = "gbt"
[parameters]
moving_mass = "1.2e5 kg"
track_radius = "4.5 m"
gear_stiffness = "6e3 kN m/rad"
rate_bandwidth = "1.2 Hz"
position_bandwidth = "0.15 Hz"
azimuth_inertia = "3e7 kg m^2"
"""


def _modes(n: int) -> str:
    """An axis file of ``n`` structural modes on the built-in base (as the reliability
    guide's ``big<n>.toml``): 8 + 2 n states."""
    freqs = ", ".join(f"{1.2 + 0.001 * k:.4f}" for k in range(n))
    ones, gains = ", ".join(["0.02"] * n), ", ".join(["0.01"] * n)
    return (f'name = "{n} modes"\nbase = "gbt"\n[parameters]\n'
            f"mode_frequency = [{freqs}]\nmode_damping = [{ones}]\n"
            f"mode_participation = [{gains}]\nmode_encoder_gain = [{gains}]\n"
            f"mode_cross_elevation_gain = [{gains}]\nmode_elevation_gain = [{gains}]\n")


def test_the_estimate_counts_each_part_at_its_cost():
    """Probe units: the fixed part, the analyses' size-dependent parts and each step."""
    runs = [("a", 2, 1000), ("b", 3, 500)]
    p = 0.05
    x = 64 / PROBE_STATES
    sel, lc = COMMAND_COST["select"], COMMAND_COST["limit-cycle"]
    analyses = 2 * (sel[0] * x * x + sel[1] * x ** 3) + lc[0] * x * x + lc[1] * x ** 3
    steps = 3500 * (estimate.STEP_COST[0] + estimate.STEP_COST[1] * x * x)
    want = p * (estimate.BUILD_COST + analyses + steps)
    assert estimate.document_time(64, runs, probe=p) == pytest.approx(want, rel=1e-12)
    # linear in the probe (the machine's speed now) and growing with the model and runs
    assert estimate.document_time(64, runs, probe=2 * p) == pytest.approx(2 * want, rel=1e-12)
    assert estimate.document_time(128, runs, probe=p) > want
    assert estimate.document_time(64, [*runs, ("c", 1, 10)], probe=p) > want


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["gbt", "34m", "12m"])
def test_the_runs_are_those_the_document_makes(axis, tmp_path):
    config = None
    if axis != "gbt":
        config = tmp_path / "axis.toml"
        config.write_text({"34m": AXIS_34M, "12m": AXIS_12M}[axis])
    full = Context(Options(config=config, out=tmp_path), progress=lambda s: None)
    quick = Context(Options(config=config, out=tmp_path, quick=True), progress=lambda s: None)
    runs, qruns = dict(((w, (c, s)) for w, c, s in estimate.document_runs(full))), \
        dict(((w, (c, s)) for w, c, s in estimate.document_runs(quick)))
    assert "run_off" not in full.__dict__  # counted before any run
    assert runs["undithered"] == (1, 40_000)  # 40 s at 1 ms
    assert qruns["undithered"] == (1, 16_000)  # the quick build's 16 s
    assert runs["settled limit cycle"] == (1, 200_000)
    if full.feasible and full.design.needed is not False:
        # the study's 48 cases (8 quick), with and without the dither; the validation's
        # 17 amplitudes and the chosen one (7 and the chosen one quick)
        assert runs["robustness"][0] == 96 and qruns["robustness"][0] == 16
        assert runs["validation sweep"][0] == 18 and qruns["validation sweep"][0] == 8
        on = runs["chosen dither, and at 1 ms"][1]
        assert on == round(40.0 / full.dither_dt(full.chosen_dither))
        # the robustness cases at the finest step any of them takes: the slowest rate
        assert runs["robustness"][1] >= on
    else:  # a document without a dithered run (its design finds no cycle to remove)
        assert "robustness" not in runs
    # the document's estimate, printed with its unit, under the default bound
    secs, line = estimate.check_document_time(quick, max_time=None)
    assert 0 < secs < estimate.DOCUMENT_MAX_TIME
    # an upper figure for what must run; "about" a range where an earlier build's cache
    # (the user's, shared by the suite's builds) serves some of the runs, and says so
    m = re.search(r"(at most )?about ([\d.e+]+)(-[\d.e+]+)? (s|min|h)\b", line)
    assert m, line
    assert m.group(1) or "the cache of an earlier build serves" in line, line


def test_over_the_bound_is_refused_naming_the_bound(tmp_path, monkeypatch):
    ctx = Context(Options(out=tmp_path, quick=True), progress=lambda s: None)
    with pytest.raises(ResourceLimitError, match=r"more than --max-time 0\.001 s") as exc:
        estimate.check_document_time(ctx, max_time=1e-3)
    assert exc.value.parameter == "max_time"
    monkeypatch.setattr(estimate, "DOCUMENT_MAX_TIME", 1e-3)
    with pytest.raises(ResourceLimitError, match=r"the default bound of .* \(--max-time\)") \
            as exc:
        estimate.check_document_time(ctx, max_time=None)
    assert exc.value.parameter == "config"


@pytest.mark.slow
def test_a_report_over_its_max_time_is_refused_before_any_run(tmp_path, capsys):
    """The built-in model's quick document with a bound of 1 s: refused once its design
    is made, naming --max-time and the estimate, and no PDF written."""
    status, out, err = run_main(["report", "--quick", "--out", str(tmp_path / "doc"),
                                 "--max-time", "1s"], capsys)
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--max-time" in lines[0] and "would take about" in lines[0]
    assert "simulating" not in out  # no run started
    assert not list((tmp_path / "doc").glob("*.pdf"))


def test_a_file_of_many_modes_is_refused_before_its_model_is_built(tmp_path, capsys):
    """1000 structural modes (2008 states): the design alone is estimated over the
    document's bound from the file's size, before the model or the report's builder."""
    path = tmp_path / "big1000.toml"
    path.write_text(_modes(1000))
    status, out, err = run_main(["report", "--config", str(path), "--out",
                                 str(tmp_path / "doc"), "--max-time", "2min"], capsys)
    err = "\n".join(x for x in err.splitlines() if "warning" not in x)
    assert_usage_error(status, out, err, "--max-time", "2008 states", "would take about")
    assert not (tmp_path / "doc").exists()


def test_runs_the_cache_serves_are_not_counted():
    """Served kinds are left out; with every kind the cache holds served, the fixed part
    is the warm build's and only the settled cycle's run (not looked up) is counted."""
    runs = [("undithered", 1, 40_000), ("settled limit cycle", 1, 200_000),
            ("robustness", 96, 400_000)]
    p = 0.05
    per_step = estimate.STEP_COST[0] + estimate.STEP_COST[1] * (16 / PROBE_STATES) ** 2
    cold = estimate.document_time(16, runs, probe=p)
    assert estimate.document_time(16, runs, probe=p, served=()) == cold
    part = estimate.document_time(16, runs, probe=p, served={"robustness"})
    assert part == pytest.approx(cold - p * 96 * 400_000 * per_step, rel=1e-12)
    warm = estimate.document_time(16, runs, probe=p, served={"undithered", "robustness"})
    assert warm == pytest.approx(p * (estimate.WARM_BUILD_COST + 200_000 * per_step),
                                 rel=1e-12)
    assert warm < part < cold  # serving more never counts more
