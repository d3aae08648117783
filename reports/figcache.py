"""The document's figures, drawn only when their inputs or the code changed.

A section names each figure as a :class:`LazyFigure`: the plotting function of
:mod:`toolkit.plotting` (by name: matplotlib and the plotting modules are imported only
when a figure is drawn) and the data it draws, not yet drawn. The build asks
:func:`figure_svg` for its SVG: the key is the report cache's
(:func:`reports.cache.fingerprint`: the code identity of ``toolkit/``, ``theory/`` and
``reports/``, the function's qualified name, every argument by value), and the record it
reads or writes is an entry of :class:`reports.cache.Cache`, authenticated by the HMAC
under the user's key like every other entry. The record holds the SVG bytes the build
that drew them made, with their SHA-256 and length: a record whose HMAC does not verify
is refused by the cache itself, and one whose bytes do not match their hash, or that is
not of this form, is reported as a :class:`reports.cache.CacheEntryWarning` and drawn
again. A figure whose data cannot be fingerprinted is drawn on every build (named in
:attr:`reports.cache.Cache.unstorable`).

Anything else a caller does with a :class:`LazyFigure` (``fig.axes``, ``fig.savefig``)
draws it first and is the :class:`matplotlib.figure.Figure`'s own.
"""

from __future__ import annotations

import hashlib
import io
import warnings
from collections.abc import Callable
from functools import cached_property

from reports.cache import CacheEntryWarning, fingerprint

__all__ = ["LazyFigure", "lazy", "setup_matplotlib", "render_svg", "figure_svg"]

#: the form of a figure's record (bump when it changes)
_FORMAT = "svg/1"

#: the module of the figures a section names by their function's name alone
_FIGURES = "toolkit.plotting.figures"


def setup_matplotlib() -> None:
    """matplotlib without a display, in the document's fonts and sizes (imported here,
    when the first figure is drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    # svg.hashsalt: the SVG's element ids the same at every drawing (no date either:
    # render_svg), so that a figure drawn again from the same data is the same file
    matplotlib.rcParams.update({"svg.fonttype": "path", "svg.hashsalt": "dither-report",
                                "font.size": 9,
                                "axes.titlesize": 9, "axes.labelsize": 9,
                                "legend.fontsize": 8})


class LazyFigure:
    """A figure named by its plotting function and data, drawn on first use.

    Parameters
    ----------
    fn : callable or str
        The plotting function, or its name: ``"module:function"``, or a function of
        :mod:`toolkit.plotting.figures` by its name alone (``"fig8_amplitude_sweep"``);
        returns a :class:`matplotlib.figure.Figure`.
    *args
        Its positional arguments (the data it draws).
    **kwargs
        Its keyword arguments.
    """

    def __init__(self, fn: Callable | str, /, *args, **kwargs):
        if isinstance(fn, str) and ":" not in fn:
            fn = f"{_FIGURES}:{fn}"
        self._fn = fn
        self._args = args
        self._kwargs = kwargs

    @cached_property
    def figure(self):
        """The :class:`matplotlib.figure.Figure`, drawn now (once)."""
        fn = self._fn
        if isinstance(fn, str):
            import importlib

            module, _, name = fn.partition(":")
            fn = getattr(importlib.import_module(module), name)
        return fn(*self._args, **self._kwargs)

    def key_parts(self) -> tuple:
        """What determines the drawing: the function's qualified name and its arguments
        (the code identity is added by :func:`reports.cache.fingerprint`).

        Returns
        -------
        tuple
            The parts of the key.
        """
        fn = self._fn
        name = fn.replace(":", ".") if isinstance(fn, str) else f"{fn.__module__}.{fn.__qualname__}"
        return (name, list(self._args),
                sorted(self._kwargs.items()))

    def __getattr__(self, name):
        if name.startswith("_"):  # not yet set (copy, pickle): never draw for those
            raise AttributeError(name)
        return getattr(self.figure, name)


def lazy(fn: Callable | str, /, *args, **kwargs) -> LazyFigure:
    """``fn(*args, **kwargs)`` as a :class:`LazyFigure`, drawn only if the build needs it.

    Parameters
    ----------
    fn : callable or str
        The plotting function, or its name (as :class:`LazyFigure` takes it).
    *args
        Its positional arguments.
    **kwargs
        Its keyword arguments.

    Returns
    -------
    LazyFigure
        The figure, not yet drawn.
    """
    return LazyFigure(fn, *args, **kwargs)


def render_svg(fig) -> bytes:
    """The SVG of a figure (a :class:`LazyFigure` is drawn); the figure is cleared after.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or LazyFigure
        The figure.

    Returns
    -------
    bytes
        Its SVG.
    """
    setup_matplotlib()
    if isinstance(fig, LazyFigure):
        fig = fig.figure
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", metadata={"Date": None})
    fig.clear()
    return buf.getvalue()


def _record(svg: bytes) -> dict:
    return {"format": _FORMAT, "sha256": hashlib.sha256(svg).hexdigest(), "size": len(svg),
            "svg": svg}


def _checked(record) -> bytes | None:
    """The SVG of a record of this form whose bytes are the ones hashed into it."""
    if not (isinstance(record, dict) and record.get("format") == _FORMAT
            and isinstance(record.get("svg"), bytes)):
        return None
    svg = record["svg"]
    if len(svg) != record.get("size") or hashlib.sha256(svg).hexdigest() != record.get(
            "sha256"):
        return None
    return svg


def figure_svg(name: str, fig, *, cache) -> bytes:
    """The SVG of the document's figure ``name``: the one an earlier build drew from the
    same data with the same code when the cache holds it, else drawn now and stored.

    Parameters
    ----------
    name : str
        The figure's name in the document (``"fig8"``).
    fig : LazyFigure or matplotlib.figure.Figure
        The figure; a drawn :class:`~matplotlib.figure.Figure` is saved as it is.
    cache : reports.cache.Cache
        The build's cache.

    Returns
    -------
    bytes
        The SVG.
    """
    if not isinstance(fig, LazyFigure):
        return render_svg(fig)
    if not cache.enabled:
        cache.misses += 1
        return render_svg(fig)
    kind = f"figure.{name}"
    try:
        key = fingerprint(kind, *fig.key_parts(), known=cache.derived)
    except TypeError:  # data the key cannot name: drawn on every build
        cache.unstorable.append(f"figure {name}")
        cache.misses += 1
        return render_svg(fig)
    svg = _checked(cache.get_keyed(kind, key, compute=lambda: _record(render_svg(fig))))
    if svg is None:  # authenticated, yet not of this form: drawn, never trusted
        warnings.warn(CacheEntryWarning(f"report cache record of figure {name!r} does not "
                                        "hold the SVG hashed into it; drawn again"),
                      stacklevel=2)
        svg = render_svg(fig)
    return svg
