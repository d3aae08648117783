"""The design document's comparable numbers: the paper's dithered maxima beside those of
the GBT-like model with stiff drives (reports.summary.stiff_table), computed from the
document's context; and absent from a user's axis's document."""

from __future__ import annotations

import re

import numpy as np
import pytest

from reports import snippets, summary
from reports.context import PAPER, Context, Options
from toolkit.models import telescope


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    # quick runs (16 s) of the stiff-drive model: two simulations, a few seconds
    return Context(Options(out=tmp_path_factory.mktemp("stiff"), quick=True),
                   progress=lambda s: None)


def _rows(tab: str) -> dict:
    """Label -> cells of each body row of the table markup (seven cells a row)."""
    cells = re.findall(r"\[([^\[\]]*)\]", tab.split("table.header", 1)[1].split("),", 1)[1])
    return {r[0]: r[1:] for r in (cells[i:i + 7] for i in range(0, len(cells) - 6, 7))}


def test_rows_hold_the_stiff_model_and_its_ratios(ctx):
    tab, off, pap = summary.stiff_table(ctx)
    # the runs are of gbt_dithered(), not of the document's own (built-in) model
    a = ctx.stiff_model.plant.A
    assert np.array_equal(a, telescope.gbt_dithered().plant.A)
    assert a.shape != ctx.model.plant.A.shape or not np.array_equal(a, ctx.model.plant.A)
    # the statistics are the window statistics of the context's cached runs
    assert off == snippets.window_stats(ctx.stiff_run_off, ctx)
    assert pap == snippets.window_stats(ctx.stiff_run_paper, ctx)
    rows = _rows(tab)
    assert set(rows) == {"max elevation error (mdeg)", "max cross-elevation error (mdeg)",
                         "peak-to-peak cross-elevation error (mdeg)"}
    for label, key in (("max elevation error (mdeg)", "max_el"),
                       ("max cross-elevation error (mdeg)", "max_xel"),
                       ("peak-to-peak cross-elevation error (mdeg)", "pp_xel")):
        r = rows[label]
        assert r[2] == (snippets.fmt_ratio(PAPER[f"{key}_off"], PAPER[f"{key}_on"])
                        if f"{key}_on" in PAPER else "—")
        assert r[5] == snippets.fmt_ratio(off[key], pap[key])
        assert float(r[5].split("~")[0]) == pytest.approx(off[key] / pap[key], rel=5e-3)
    # the dithered run uses the step resolving the paper's dither on this model
    assert f"step {snippets.fmt_ms(ctx.dither_dt(ctx.run_paper_dither, ctx.stiff_model))}" in tab
    assert "0.104 ms" in tab  # 320.618 steps per 30 Hz period


def test_ratios_follow_the_context_not_typed_numbers(ctx, monkeypatch):
    # the same run in both places: every model ratio must read 1 x
    monkeypatch.setitem(ctx.__dict__, "stiff_run_paper", ctx.stiff_run_off)
    rows = _rows(summary.stiff_table(ctx)[0])
    assert [r[5] for r in rows.values()] == ["1~×", "1~×", "1~×"]
