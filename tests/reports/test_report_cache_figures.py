"""The document's figures reused between builds: drawn once for their data and code,
keyed by value (or by the cache key of a cached run they draw), and never reused from a
record that was edited, forged or does not hold the SVG hashed into it."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from reports import figcache
from reports.cache import Cache, CacheEntryWarning, fingerprint
from reports.figcache import LazyFigure, figure_svg, lazy


@pytest.fixture(autouse=True)
def _key_file(tmp_path_factory, monkeypatch):
    """Each test under a cache key of its own, outside its cache folder."""
    monkeypatch.setenv("DITHER_TOOLKIT_KEY_FILE",
                       str(tmp_path_factory.mktemp("config") / "cache.key"))


DRAWN: list = []


def _plot(y, *, label="torque (N m)"):
    """A small figure of ``y``; each drawing is counted in DRAWN."""
    from matplotlib.figure import Figure  # matplotlib: when a test draws

    DRAWN.append(1)
    fig = Figure(figsize=(2, 1.5))
    ax = fig.add_subplot()
    ax.plot(np.asarray(y))
    ax.set_ylabel(label)
    return fig


@pytest.fixture(autouse=True)
def _count():
    DRAWN.clear()


def test_a_figure_is_drawn_once_for_its_data_and_reused_byte_for_byte(tmp_path):
    y = np.linspace(0.0, 1.0, 50)
    first = figure_svg("fig-a", lazy(_plot, y), cache=Cache(tmp_path))
    assert len(DRAWN) == 1 and first.startswith(b"<?xml") and b"<path" in first
    again = Cache(tmp_path)
    second = figure_svg("fig-a", lazy(_plot, y.copy()), cache=again)
    assert second == first and len(DRAWN) == 1 and again.hits == 1
    # a changed input (the last sample by one ulp, or a keyword) draws it again
    y2 = y.copy()
    y2[-1] = np.nextafter(1.0, 2.0)
    figure_svg("fig-a", lazy(_plot, y2), cache=Cache(tmp_path))
    figure_svg("fig-a", lazy(_plot, y, label="rate (mdeg/s)"), cache=Cache(tmp_path))
    assert len(DRAWN) == 3


def test_without_the_cache_every_figure_is_drawn(tmp_path):
    c = Cache(tmp_path, enabled=False)
    for _ in range(2):
        figure_svg("fig-a", lazy(_plot, [1.0, 2.0]), cache=c)
    assert len(DRAWN) == 2 and not list(tmp_path.glob("*.entry"))


def test_an_edited_svg_with_its_hash_redone_is_not_used(tmp_path):
    y = [0.0, 1.0, 0.5]
    true_svg = figure_svg("fig-a", lazy(_plot, y), cache=Cache(tmp_path))
    (entry,) = tmp_path.glob("figure.fig-a-*.entry")
    head, _, payload = entry.read_bytes().partition(b"\n")
    # a forger's record: their SVG with its SHA-256 and size inside the payload, the
    # header's checksum left (an HMAC under a key the forger does not have)
    import base64

    from reports import serial

    forged_svg = true_svg.replace(b"<path", b"<path data-forged='1'", 1)
    record = serial.loads(payload)
    record.update(svg=forged_svg, sha256=hashlib.sha256(forged_svg).hexdigest(),
                  size=len(forged_svg))
    forged = serial.dumps(record)
    assert base64.b64encode(forged_svg)[:40] in forged
    entry.write_bytes(head + b"\n" + forged)
    c = Cache(tmp_path)
    with pytest.warns(CacheEntryWarning, match="not authenticated"):
        svg = figure_svg("fig-a", lazy(_plot, y), cache=c)
    # drawn again (the same file: the ids are salted, the date left out), and stored
    assert svg == true_svg and b"data-forged" not in svg and len(DRAWN) == 2
    assert figure_svg("fig-a", lazy(_plot, y), cache=Cache(tmp_path)) == true_svg
    assert len(DRAWN) == 2


def test_an_authenticated_record_whose_svg_is_not_its_hash_is_drawn_again(tmp_path):
    """Bytes that do not match the SHA-256 hashed into the record (a truncated write
    under the right key, another version's record) are never served."""
    y = [3.0, 1.0]
    fig = lazy(_plot, y)
    c = Cache(tmp_path)
    key = fingerprint("figure.fig-b", *fig.key_parts(), known=c.derived)
    good = figcache._record(b"<svg>the figure</svg>")
    c.get_keyed("figure.fig-b", key, compute=lambda: {**good, "svg": b"<svg>another</svg>"})
    with pytest.warns(CacheEntryWarning, match="does not hold the SVG hashed into it"):
        svg = figure_svg("fig-b", lazy(_plot, y), cache=Cache(tmp_path))
    assert b"<path" in svg and len(DRAWN) == 1


def test_data_the_key_cannot_name_is_drawn_on_every_build(tmp_path):
    class Opaque:
        def __array__(self, dtype=None, copy=None):
            return np.arange(3.0)

    for _ in range(2):
        c = Cache(tmp_path)
        figure_svg("fig-c", lazy(_plot, Opaque()), cache=c)
        assert c.unstorable == ["figure fig-c"]
    assert len(DRAWN) == 2 and not list(tmp_path.glob("figure.fig-c-*"))


def test_a_cached_run_is_keyed_by_its_entry_not_its_arrays(tmp_path):
    """A figure of a value the cache returned is keyed by that value's key (which names
    its inputs and the code), so a long run is not hashed again for each figure."""
    c = Cache(tmp_path)
    run = c.get("track", (1.0,), lambda: {"y": np.arange(5.0)})
    other = c.get("track", (2.0,), lambda: {"y": np.arange(5.0)})  # same data, other run
    k1 = fingerprint("figure.x", run, known=c.derived)
    assert k1 != fingerprint("figure.x", other, known=c.derived)
    assert k1 != fingerprint("figure.x", {"y": np.arange(5.0)}, known=c.derived)
    # read back by a later build: the same key, so the figure's record is found
    later = Cache(tmp_path)
    again = later.get("track", (1.0,), lambda: pytest.fail("recomputed"))
    assert fingerprint("figure.x", again, known=later.derived) == k1


def test_a_lazy_figure_is_the_figure_for_whoever_reads_it():
    from matplotlib.figure import Figure

    fig = lazy(_plot, [1.0, 2.0], label="error (mdeg)")
    assert isinstance(fig, LazyFigure) and not DRAWN
    assert fig.axes[0].get_ylabel() == "error (mdeg)" and len(DRAWN) == 1
    assert isinstance(fig.figure, Figure) and len(DRAWN) == 1
    # by name: a figure of toolkit.plotting.figures, its module imported when drawn
    named = lazy("fig_robustness", np.array([1e-5, 2e-5]), np.array([0.1, 0.2]),
                 np.array([True, False]), np.array([False, True]))
    assert named.key_parts()[0] == "toolkit.plotting.figures.fig_robustness"
    assert named.axes


def _failing_plot(y):
    raise ValueError(f"cannot draw {len(y)} samples")


def test_a_figure_that_fails_to_draw_fails_its_section(tmp_path, monkeypatch):
    """Drawn after its section returned, a figure's failure is still that section's."""
    from reports import build as rb
    from reports.markup import ReportError, Section

    def section(ctx):
        return Section("Summary", "text", {"fig-x": lazy(_failing_plot, [1.0, 2.0])})

    monkeypatch.setattr(rb, "_sections", lambda: [("1", "Summary", section)])
    with pytest.raises(ReportError, match=r"section 1 \(Summary\): ValueError: cannot draw 2"):
        rb.build(rb.Options(out=tmp_path, quick=True), progress=lambda s: None)
    assert not (tmp_path / "dither-design_quick.pdf").exists()
