"""The design document's reading of the paper's case: the built-in model's errors with
the paper's dither beside the paper's dithered maxima (reports.summary._reading), computed
from the document's context, never typed."""

from __future__ import annotations

import pytest

from reports import summary
from reports.context import Context, Options
from reports.markup import mdeg
from reports.snippets import fmt_ratio, window_stats


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    # quick runs (16 s) of the built-in model: two simulations, a few seconds
    return Context(Options(out=tmp_path_factory.mktemp("reading"), quick=True),
                   progress=lambda s: None)


def _reading(ctx) -> tuple[str, dict, dict]:
    off, pap = window_stats(ctx.run_off, ctx), window_stats(ctx.run_paper, ctx)
    # the chosen dither's runs are not needed here: its column reads the paper's
    return " ".join(summary._reading(ctx, off, pap, pap).split()), off, pap


def test_the_reading_holds_the_models_dithered_numbers(ctx):
    assert ctx.paper_case
    text, off, pap = _reading(ctx)
    assert (f"maximum cross-elevation error is {mdeg(pap['max_xel'])} (paper: 0.08 mdeg)"
            in text)
    assert f"maximum elevation error {mdeg(pap['max_el'])} (paper: 0.014 mdeg)" in text
    assert (f"{fmt_ratio(off['max_xel'], pap['max_xel'])} and "
            f"{fmt_ratio(off['max_el'], pap['max_el'])} smaller than without dither" in text)
    assert f"the dithered maximum is {fmt_ratio(off['pp_xel'], pap['max_xel'])} smaller" in text
    # the comparison with a variant's numbers is gone: the built-in model is comparable
    assert "@tab-stiff" not in text and "gbt_dithered" not in text


def test_ratios_follow_the_context_not_typed_numbers(ctx, monkeypatch):
    # the same run in both places: every model ratio must read 1 x
    monkeypatch.setitem(ctx.__dict__, "run_paper", ctx.run_off)
    text, off, _ = _reading(ctx)
    assert "1~× and 1~× smaller than without dither" in text
    assert f"the dithered maximum is {fmt_ratio(off['pp_xel'], off['max_xel'])} smaller" in text
