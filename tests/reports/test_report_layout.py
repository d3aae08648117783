"""The design document's layout, measured on the rendered pages and the drawn figures
(tests/report_layout.py): no page but the last is left part empty, and no text of a
figure covers a data line. Here for the 70-m axis of tests/example_axes.py; the GBT-like
document is checked in tests/reports/test_report_build.py. One quick build: slow."""

from __future__ import annotations

import pytest

from reports.build import Options, build
from tests.example_axes import AXIS_70M
from tests.report_layout import (
    MIN_FILL,
    body_fill,
    document_figures,
    render_pages,
    text_line_overlaps,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def axis70(tmp_path_factory):
    folder = tmp_path_factory.mktemp("report70")
    config = folder / "axis70.toml"
    config.write_text(AXIS_70M)
    opts = Options(config=config, out=folder / "out", quick=True)
    return build(opts, progress=lambda s: None), opts


def test_no_page_but_the_last_is_part_empty(axis70):
    result, _ = axis70
    fills = [body_fill(page) for page in render_pages(result.path)]
    assert len(fills) >= 5
    assert all(f >= MIN_FILL for f in fills[:-1]), fills


def test_no_figure_text_covers_a_data_line(axis70):
    _, opts = axis70
    figures = document_figures(opts)
    assert len(figures) >= 4
    found = {name: text_line_overlaps(fig) for name, fig in figures.items()}
    assert not any(found.values()), found
