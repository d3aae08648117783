"""The design document for any verdict: an axis that slides steadily without dither and
an axis for which no dither is feasible (the cycling case is the quick build of
tests/reports/test_report_build.py). Each is one quick build (about a minute): slow."""

from __future__ import annotations

import unicodedata

import pytest

from reports.build import SECTION_TITLES, Options, build

pytestmark = pytest.mark.slow


def _text(pdf) -> str:
    import pypdf

    reader = pypdf.PdfReader(pdf)
    text = "\n".join(p.extract_text() for p in reader.pages)
    return " ".join(unicodedata.normalize("NFKC", text).split()).replace("−", "-")


def _sections_present(text):
    for i, title in enumerate(SECTION_TITLES, start=1):
        assert f"{i} {title}" in text, title


def test_sliding_axis(tmp_path):
    from toolkit.core.units import MDEG

    # the built-in model at 1 mdeg/s: steady sliding attracts from rest
    result = build(Options(out=tmp_path, rate=1.0 * MDEG, quick=True), progress=lambda s: None)
    # the built-in model at another rate, quick: both in the name
    assert result.path.name == "dither-design_1mdeg-s_quick.pdf"
    text = _text(result.path)
    _sections_present(text)
    assert "moves continuously" in text and "no dither needed" in text
    assert "No settled cycle to compare" in text
    # the reasons speak the document's units, not SI
    assert "mdeg/s at the friction law" in " ".join(text.split())
    assert "rad/s at the friction law" not in " ".join(text.split())
    # not the paper's case (another rate): no comparison with its numbers
    assert "(paper: 1.4 mdeg)" not in text and "paper, no dither" not in text
    assert "(paper: 0.08 mdeg)" not in text  # the dithered comparison: the paper's case


def test_infeasible_design(tmp_path):
    cfg = tmp_path / "slow.toml"
    cfg.write_text('name = "Slow controller"\nbase = "gbt"\n[parameters]\n'
                   'sample_rate = "200 Hz"\n')
    out = tmp_path / "out"
    result = build(Options(config=cfg, out=out, quick=True), progress=lambda s: None)
    # named after the axis (its slug, and a hash of the name the slug does not keep)
    assert result.path.name.startswith("slow-controller-") and result.path.parent == out
    assert result.path.name.endswith("_quick.pdf")
    text = _text(result.path)
    _sections_present(text)
    assert "no feasible dither" in text
    assert "structure needs >= 22.5 Hz" in text and "sampling allows <= 20 Hz at 200 Hz" in text
    assert "--sample-rate" in text and "--min-mode-ratio" in text
    assert "reproduces the paper" not in text and "paper, no dither" not in text
    assert "(paper: 0.08 mdeg)" not in text
    assert "limit-cycles" in text  # the undithered verdict still comes
