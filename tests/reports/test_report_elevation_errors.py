"""Every validation, summary and figure of an elevation axis's document speaks of its
elevation error, and of the cross-elevation error only as its cross-coupling: the
built-in elevation example and the invented 64-m elevation axis of
tests/design/test_validation_elevation.py, both dithered at 0.03 mdeg/s."""

from __future__ import annotations

import re

import pytest

from reports import error_budget, friction_model, sections
from reports.context import Context, Options
from tests.design.test_validation_elevation import AXIS_64M_EL
from toolkit.core.units import MDEG
from toolkit.models.elevation import ELEVATION_TOML

SECTIONS = (sections.summary, sections.without_dither, sections.dither_design,
            sections.validation, sections.reproducibility, friction_model.friction_model,
            error_budget.error_budget_section)


@pytest.fixture(scope="module", params=["elevation100", "64-m"])
def ctx(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("el")
    path = ELEVATION_TOML
    if request.param == "64-m":
        path = tmp / "el64.toml"
        path.write_text(AXIS_64M_EL)
    c = Context(Options(config=path, out=tmp / "out", rate=0.03 * MDEG, quick=True),
                progress=lambda s: None)
    assert c.axis == "elevation" and c.dithered
    return c


@pytest.mark.slow
def test_the_sections_judge_the_elevation_error(ctx):
    for fn in SECTIONS:
        sec = fn(ctx)
        body = sec.body.replace("\n", " ")
        for m in re.finditer(r"[Cc]ross.elevation", body):
            near = body[max(0, m.start() - 80):m.end() + 80]
            # the cross-elevation error is named only as the cross-coupling, or beside
            # the elevation error in the parameter table's own coupling gains
            assert "cross-coupling" in near or "elevation gain" in near, (fn.__name__, near)
    val = sections.validation(ctx).body.replace("\n", " ")
    v = ctx.validation
    assert v.error_output == "elevation_error"
    assert "smallest maximum elevation error" in val
    assert "peak-to-peak elevation error is at most" in val
    assert "max elevation error, chosen dither" in val
    assert "max cross-elevation error (its cross-coupling), chosen dither" in val
    design = sections.dither_design(ctx)
    assert "Maximum elevation error over" in design.body
    # the figures draw the elevation error
    fig8 = design.figures["fig8"]
    assert any("elevation" in a.get_ylabel() and "cross" not in a.get_ylabel()
               for a in fig8.axes)
    fig9 = design.figures["fig9"]
    assert "elevation\nerror" in fig9.axes[0].get_ylabel()
    assert "cross" not in fig9.axes[0].get_ylabel()
    summary = sections.summary(ctx).body
    assert "simulated maximum elevation error is" in summary.replace("\n", " ")
