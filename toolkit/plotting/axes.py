"""The axes the toolkit's figures and its results' ``.plot()`` methods draw on.

Figures are made without pyplot (no global state, no display touched), one width for
the design document's page; long traces are thinned for vector output without changing
what they look like; log axes are labelled with plain numbers. The paper's figures
themselves are :mod:`toolkit.plotting.figures`, which re-exports these helpers.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.summary import signal_unit
from toolkit.core.units import UNITS

__all__ = ["WIDTH", "MAX_POINTS", "new_figure", "decimate", "trace", "plain_log_ticks",
           "result_axes", "titled", "signal_scale", "unit_factor"]

#: width of a figure in the design document, inches (the text width of an A4 page)
WIDTH = 6.3


@keywords
def new_figure(*, rows: int = 1, cols: int = 1, height: float = 2.0, sharex: bool = True):
    """A new figure of :data:`WIDTH` with a grid of ``rows`` x ``cols`` gridded axes.

    Parameters
    ----------
    rows, cols : int
        The grid.
    height : float
        Height of each row, inches.
    sharex : bool
        Whether the axes share their x axis.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : numpy.ndarray of matplotlib.axes.Axes
        Shaped ``(rows, cols)``.

    See Also
    --------
    result_axes : the figure and axes of a result's ``.plot()``.
    """
    fig = Figure(figsize=(WIDTH, height * rows), layout="constrained")
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    for ax in axes.flat:
        ax.grid(True, lw=0.4, alpha=0.5)
    return fig, axes


#: Longest trace drawn point for point; longer ones keep each bin's minimum and maximum.
MAX_POINTS = 4000


@keywords
def decimate(t: np.ndarray, y: np.ndarray, *, max_points: int = MAX_POINTS):
    """Thin a long trace for vector output without changing what it looks like.

    The trace is cut into ``max_points / 2`` bins; each keeps its minimum and maximum in
    time order, so the envelope of a 30 Hz dither over 40 s (40,001 samples) is drawn
    exactly at any printable resolution, with a tenth of the points.

    Parameters
    ----------
    t, y : numpy.ndarray
        Times and values of the trace, 1-D float arrays of one length.
    max_points : int
        Longest trace returned unchanged.

    Returns
    -------
    t, y : numpy.ndarray
        The thinned trace.

    See Also
    --------
    trace : draws a trace thinned so.
    """
    n = t.size
    if n <= max_points:
        return t, y
    bins = max_points // 2
    k = n // bins
    m = bins * k
    tb, yb = t[:m].reshape(bins, k), y[:m].reshape(bins, k)
    i_lo, i_hi = np.argmin(yb, axis=1), np.argmax(yb, axis=1)
    first = np.minimum(i_lo, i_hi)
    second = np.maximum(i_lo, i_hi)
    rows = np.arange(bins)
    tt = np.column_stack([tb[rows, first], tb[rows, second]]).ravel()
    yy = np.column_stack([yb[rows, first], yb[rows, second]]).ravel()
    return np.concatenate([tt, t[m:]]), np.concatenate([yy, y[m:]])


@keywords
def trace(ax, t, y, **kw):
    """Draw the trace ``y(t)`` on ``ax``, thinned by :func:`decimate`.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    t, y : array_like
        Times and values.
    **kw
        Passed to ``ax.plot`` (``lw=``, ``color=``, ``label=``, ...).

    Returns
    -------
    list of matplotlib.lines.Line2D
        What ``ax.plot`` returns.
    """
    tt, yy = decimate(np.asarray(t, dtype=float), np.asarray(y, dtype=float))
    return ax.plot(tt, yy, **kw)


@keywords
def plain_log_ticks(axis, values) -> None:
    """Log-axis tick labels as plain numbers (0.02, 30, 400), the minor ones at 2 and 5
    only when the axis spans less than two decades, so that labels never collide.

    Parameters
    ----------
    axis : matplotlib.axis.Axis
        The axis (``ax.xaxis`` or ``ax.yaxis``), on a log scale.
    values : array_like
        The positive values the axis shows (their span chooses the minor ticks).
    """
    span = np.log10(np.max(values) / np.min(values))
    axis.set_major_locator(LogLocator(base=10.0))
    axis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
    if span < 2.0:
        axis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))
        axis.set_minor_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
    else:
        axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(2, 10)))
        axis.set_minor_formatter(NullFormatter())


@keywords
def result_axes(ax, rows: int, *, height: float = 2.0, sharex: bool = True):
    """The figure and axes a result's ``.plot()`` draws on.

    Without ``ax``: a new :class:`~matplotlib.figure.Figure` (no pyplot) with ``rows``
    axes stacked. With ``ax`` (one axes, or a sequence of at least ``rows`` axes): those
    and the figure holding them, so that ``.plot(ax=...)`` returns the caller's figure.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, sequence of them, or None
        The caller's axes (None: a new figure).
    rows : int
        Number of axes wanted, stacked.
    height : float
        Height of each axes of a new figure, inches.
    sharex : bool
        Whether the axes of a new figure share their x axis.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : list of matplotlib.axes.Axes

    See Also
    --------
    titled : gives the figure its title.
    """
    if ax is None:
        fig, axes = new_figure(rows=rows, height=height, sharex=sharex)
        return fig, list(axes[:, 0])
    axes = list(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) < rows or not all(hasattr(a, "plot") for a in axes):
        raise check.ParameterError(
            "ax", f"ax must be a matplotlib Axes or a sequence of {rows}, got {ax!r}")
    return axes[0].figure, axes[:rows]


@keywords
def titled(fig: Figure, title: str, ax) -> Figure:
    """Give a result's figure its title: the figure's own (``suptitle``) when the plot
    made it, the first axes' when it drew on the caller's ``ax``; wrapped to the
    figure's width, so that no part of it is cut off.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    title : str
        The title (lines separated by ``"\\n"``).
    ax : matplotlib.axes.Axes, sequence of them, or None
        The caller's axes the plot drew on (None: the plot made the figure).

    See Also
    --------
    result_axes : the figure and axes a plot draws on.
    """
    width = max(int(fig.get_figwidth() * 12), 40)  # characters of 10 pt text per line
    # a number and its unit held together while wrapping (textwrap breaks only at ASCII
    # whitespace, not at a no-break space), then written with a plain space
    joined = [re.sub(r"(\d) (?=[A-Za-zμ°%×])", "\\1\u00a0", line)
              for line in title.split("\n")]
    text = "\n".join(textwrap.fill(line, width, break_on_hyphens=False) for line in joined)
    text = text.replace("\u00a0", " ")
    if ax is None:
        fig.suptitle(text, fontsize=10)
    else:
        np.ravel(np.asarray(ax, dtype=object))[0].set_title(text, fontsize=9)
    return fig


@keywords
def signal_scale(name: str) -> tuple[float, str]:
    """``(factor, unit)`` a named signal is drawn in (its SI value / factor is in unit):
    mdeg and mdeg/s for the telescope model's angles and rates, the plant's own unit
    for ``velocity``, ``friction`` and outputs the toolkit does not know.

    Parameters
    ----------
    name : str
        The signal's name (an output of the plant, ``friction`` or ``velocity``).

    See Also
    --------
    toolkit.core.summary.signal_unit : the unit alone.
    unit_factor : the factor of a unit the caller chose.
    """
    unit = signal_unit(name)
    return (UNITS[unit][1] if unit in UNITS else 1.0), unit


@keywords
def unit_factor(name: str, unit: str, allowed: Sequence[str]) -> float:
    """The size in SI of a display unit chosen by a ``.plot()`` keyword.

    Parameters
    ----------
    name : str
        The keyword's name, for the error message.
    unit : str
        The unit chosen; one of ``allowed``.
    allowed : sequence of str
        The units the keyword allows, all in :data:`toolkit.core.units.UNITS`.

    See Also
    --------
    signal_scale : the unit a signal is drawn in by default.
    """
    return UNITS[check.choice(name, unit, allowed)][1]
