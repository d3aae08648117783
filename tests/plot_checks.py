"""What every result's ``.plot()`` must give: a Figure, titled, with units on its axes."""

from __future__ import annotations

import re

_UNIT = re.compile(r"\[[^\]]+\]$")


def assert_result_figure(fig, *title_words):
    """A matplotlib Figure whose title holds ``title_words`` and whose labelled axes end
    their labels with a unit in brackets; returns the title."""
    from matplotlib.figure import Figure  # matplotlib: when a test draws

    assert isinstance(fig, Figure), type(fig)
    raw = fig._suptitle.get_text() if fig._suptitle is not None else fig.axes[0].get_title()
    # wrapped to the figure's width (about 12 characters of 10 pt text per inch)
    assert max(len(line) for line in raw.splitlines()) <= 12 * fig.get_figwidth(), raw
    title = " ".join(raw.split())
    assert "sys[" not in title, title
    for word in title_words:
        assert word in title, (word, title)
    labelled = [ax for ax in fig.axes if ax.get_ylabel()]
    assert labelled, "no axes has a label"
    for ax in labelled:
        assert _UNIT.search(ax.get_ylabel().strip()), ax.get_ylabel()
        if ax.get_xlabel():
            assert _UNIT.search(ax.get_xlabel().strip()), ax.get_xlabel()
    assert any(ax.get_xlabel() for ax in fig.axes), "no axes has an x label"
    return title
