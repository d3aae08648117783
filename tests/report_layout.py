"""Layout checks of the design document, by measurement: how full each rendered page is,
and whether a text of a figure (a panel label, an annotation, a legend) covers a data
line as drawn.

Used by tests/reports/test_report_build.py (the GBT-like document) and
tests/reports/test_report_layout.py (the 70-m axis of tests/example_axes.py).
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

#: page geometry of reports/template.typ (A4, margins x 2.2 cm, top 2.4 cm, bottom
#: 2.2 cm): the body, where the text and the figures go, in cm from the top left
PAGE_CM = (21.0, 29.7)
BODY_TOP_CM, BODY_BOTTOM_CM, BODY_X_CM = 2.4, 29.7 - 2.2, 2.2

#: resolution of the rendered pages: 1 pixel = 0.7 mm, finer than a line of text
PPI = 36

#: the lowest fill (:func:`body_fill`) of a page but the last. Figures and short tables
#: float, so text fills what a float leaves; below the text there remains at most a
#: paragraph typst keeps together (with its widow and orphan control) or a heading kept
#: with what follows: a few lines, well under a quarter of the 25 cm body. Measured
#: 0.88-1.0 on the GBT-like document and 0.94-1.0 on the 70-m one (before floating the
#: short tables and dropping the flush of floats at each section: 0.64 and 0.80)
MIN_FILL = 0.75

#: a pixel is ink when its darkest channel is below this (0-255): text, rules and curves
#: are; the paper, and the pale "QUICK BUILD" mark of a quick build (red lightened 80 %,
#: darkest channel 215) are not
INK = 200


def render_pages(pdf: Path) -> list[np.ndarray]:
    """The pages of a built document as greyscale arrays (0 black - 255 white), rendered
    by typst from the source kept beside the PDF, with its template and figures."""
    import tempfile

    import matplotlib.image as mpimg
    import typst

    stem = pdf.stem
    out = pdf.parent
    figdir = out / ("figures" if stem == "dither-design" else f"{stem}.figures")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        shutil.copy(out / f"{stem}.typ", work / "main.typ")
        shutil.copy(ROOT / "reports" / "template.typ", work / "template.typ")
        for svg in figdir.glob("*.svg"):
            shutil.copy(svg, work / svg.name)
        pages = typst.compile(str(work / "main.typ"), format="png", ppi=PPI,
                              root=str(work), ignore_system_fonts=True)
    if isinstance(pages, bytes):
        pages = [pages]
    images = []
    for png in pages:
        rgb = mpimg.imread(io.BytesIO(png), format="png")[..., :3]
        images.append(rgb.min(axis=2) * 255.0)
    return images


def body_fill(page: np.ndarray) -> float:
    """Fraction of the body's height above the lowest ink on the page (1: the page is
    used to its bottom margin; 0.3: the last 70 % of the body are empty)."""
    h, w = page.shape
    px = h / PAGE_CM[1]  # pixels per cm
    top, bottom = int(round(BODY_TOP_CM * px)), int(round(BODY_BOTTOM_CM * px))
    left, right = int(round(BODY_X_CM * px)), int(round(w - BODY_X_CM * px))
    body = page[top:bottom, left:right] < INK
    rows = np.flatnonzero(body.any(axis=1))
    if rows.size == 0:
        return 0.0
    return float((rows[-1] + 1) / (bottom - top))


def _texts(fig):
    """Every visible, non-empty text of a figure with the axes it lies in (or None),
    legends as one box each."""
    items = []
    for ax in fig.axes:
        for t in ax.texts:
            items.append((t, ax))
        leg = ax.get_legend()
        if leg is not None and leg.get_visible():
            items.append((leg, ax))
    for t in fig.texts:
        items.append((t, None))
    return [(t, ax) for t, ax in items
            if t.get_visible() and (not hasattr(t, "get_text") or t.get_text().strip())]


def _segments_hit(xy: np.ndarray, box) -> bool:
    """Whether the polyline ``xy`` (display coordinates, NaN breaks it) enters ``box``."""
    from matplotlib.path import Path as MplPath

    ok = np.all(np.isfinite(xy), axis=1)
    if not ok.any():
        return False
    # split at the breaks; each piece is tested as an open path
    breaks = np.flatnonzero(~ok)
    for piece in np.split(xy, breaks):
        piece = piece[np.all(np.isfinite(piece), axis=1)]
        if len(piece) == 1:
            if box.contains(*piece[0]):
                return True
        elif len(piece) > 1 and MplPath(piece).intersects_bbox(box, filled=False):
            return True
    return False


def _points_in(xy: np.ndarray, box) -> bool:
    x, y = xy[:, 0], xy[:, 1]
    return bool(np.any((x >= box.x0) & (x <= box.x1) & (y >= box.y0) & (y <= box.y1)))


def text_line_overlaps(fig) -> list[str]:
    """Texts of ``fig`` whose box (with 1 pt of clearance) covers a data line as drawn,
    clipped to the line's axes; one description each ("text 'a)' covers line
    'simulated' in axes 0")."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.transforms import Bbox

    from reports.figcache import LazyFigure

    if isinstance(fig, LazyFigure):  # a figure the document names: drawn here
        fig = fig.figure
    if not hasattr(fig.canvas, "get_renderer"):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    pad = fig.dpi / 72.0  # 1 pt in pixels
    found = []
    for artist, _ in _texts(fig):
        box = artist.get_window_extent(renderer)
        box = Bbox.from_extents(box.x0 - pad, box.y0 - pad, box.x1 + pad, box.y1 + pad)
        label = artist.get_text() if hasattr(artist, "get_text") else "legend"
        for k, ax in enumerate(fig.axes):
            clip = Bbox.intersection(box, ax.bbox)
            if clip is None or clip.width <= 0 or clip.height <= 0:
                continue
            for line in ax.get_lines():
                if not line.get_visible() or line.get_label() == "_nolegend_rule":
                    continue
                xy = line.get_transform().transform(np.column_stack(line.get_data()))
                drawn = line.get_linestyle() not in ("None", "none", "", " ")
                hit = _segments_hit(xy, clip) if drawn else _points_in(xy, clip)
                if hit:
                    found.append(f"text {label!r} covers line {line.get_label()!r} in "
                                 f"axes {k}")
    return found


def document_figures(opts):
    """The figures of the document built with ``opts`` (its cache answers the runs),
    by name."""
    from reports import build as rb
    from reports.context import Context

    ctx = Context(opts, progress=lambda s: None)
    figures = {}
    for _, _, fn in rb._sections():
        figures.update(fn(ctx).figures)
    return figures
