"""A second build with nothing changed is served by the cache and writes the same
document; a changed value of the axis file rebuilds what depends on it and reuses the
rest (quick builds of a user's axis, not the built-in one)."""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

import pytest

from reports.build import Options, build
from reports.context import Context
from reports.estimate import check_document_time

ROOT = Path(__file__).resolve().parents[2]


def _axis(folder: Path, elevation: float) -> Path:
    """The built-in model's file observing at ``elevation`` deg, as a user's axis."""
    text = (ROOT / "toolkit" / "models" / "data" / "gbt.toml").read_text()
    head, tail = text.split("[elevation]\nvalue = 45.0", 1)
    path = folder / "site-b.toml"
    path.write_text(head + f"[elevation]\nvalue = {elevation!r}" + tail)
    return path


def pdf_text(path: Path) -> str:
    """A PDF's text without the build's date (the one line two builds may differ in)."""
    import pypdf

    text = "\n".join(p.extract_text() for p in pypdf.PdfReader(path).pages)
    return re.sub(r"\d{4}-\d{2}-\d{2} \d{2}:\d{2}(:\d{2})? UTC", "<date>",
                  unicodedata.normalize("NFKC", text))


def _entries(out: Path, name: str) -> list:
    return sorted((out / "cache").glob(f"{name}-*.entry"))


@pytest.mark.slow
def test_a_warm_build_is_the_cold_one_and_a_changed_value_rebuilds_its_part(tmp_path):
    out = tmp_path / "out"
    config = _axis(tmp_path, 30.0)
    opts = Options(config=config, out=out, quick=True)
    cold = build(opts, progress=lambda s: None)
    cold_text = pdf_text(cold.path)
    assert cold.cache_misses > 0
    # the estimate now says the cache serves the runs, and counts far less than before
    ctx = Context(opts, progress=lambda s: None)
    secs, line = check_document_time(ctx, max_time=None)
    assert "the cache of an earlier build serves" in line and "s" in line.split("about")[1]
    warm = build(opts, progress=lambda s: None)
    assert warm.cache_misses == 0 and warm.cache_hits >= cold.cache_misses
    assert pdf_text(warm.path) == cold_text
    figures = {p.name for p in (out / "site-b_quick.figures").glob("*.svg")}
    assert len(figures) == 13
    # one value of the axis file changed: the elevation moves the cross-elevation
    # coupling (the plant), not the friction law, whose figure is reused
    config.write_text(config.read_text().replace("value = 30.0", "value = 31.0", 1))
    changed = build(opts, progress=lambda s: None)
    assert changed.cache_misses > 0 and changed.cache_hits > 0
    assert pdf_text(changed.path) != cold_text
    assert len(_entries(out, "figure.fig2")) == 1  # the friction law: the same record
    assert len(_entries(out, "figure.fig4")) == 2  # the run's error: drawn again
    assert len(_entries(out, "track")) > 3
