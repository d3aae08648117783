"""How results print: one list of (label, value, unit) rows gives both the short text of
``repr`` and the HTML table a notebook renders (``_repr_html_``).

A result class derives from :class:`Summary` and defines ``_summary()``, returning a
title and its rows; values are in SI and each row names the unit it is shown in (one of
:data:`toolkit.core.units.UNITS`, or ``"%"``), so that the conversion is done here, once.
A unit the table does not know (``"Hz"``, ``"N m"``, ``"1"``, the plant's own) shows
the value as it is. The text is at most :data:`MAX_ROWS` rows under the title, so a
``repr`` is never longer than 14 lines, whatever the result holds.
"""

from __future__ import annotations

import html
import math
import re
from collections.abc import Sequence

import numpy as np

from toolkit.core.signature import keywords
from toolkit.core.units import SIGNAL_UNITS, UNITS

__all__ = ["MAX_ROWS", "MAX_TEXT", "PLANT_OWN", "PLANT_UNITS", "factor", "show", "display_unit",
           "signal_unit", "display_name", "text", "table_html", "Summary"]

#: most rows a summary shows (further ones are counted in a last line)
MAX_ROWS = 12
#: longest text value shown, characters (longer ones are cut with an ellipsis)
MAX_TEXT = 72

#: a summary row: label, value (SI, or text, bool, None, array), display unit
Row = tuple[str, object, str]


@keywords
def factor(unit: str) -> float:
    """The factor from SI to ``unit`` (one of :data:`toolkit.core.units.UNITS` or ``"%"``; 1 for
    any other unit, whose values are shown as they are).

    Parameters
    ----------
    unit : str
        The display unit.
    """
    if unit == "%":
        return 0.01
    return UNITS[unit][1] if unit in UNITS else 1.0


def _number(x: float) -> str:
    if not math.isfinite(x):
        return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")
    return f"{x:.4g}"


@keywords
def show(value, *, unit: str = "") -> str:
    """A value as the summary prints it, in ``unit`` (``value`` in SI).

    Parameters
    ----------
    value : object
        The value, in SI: a number, bool, None, text, complex number or array.
    unit : str
        The display unit (``""``: as it is).

    Examples
    --------
    >>> from toolkit.core.summary import show
    >>> from toolkit.core.units import DEG
    >>> show(0.18 * DEG, unit="deg/s"), show(True), show(None), show([1e-3, 4e-3], unit="ms")
    ('0.18', 'yes', '-', '2 values, 1 to 4')
    """
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, str):
        return value if len(value) <= MAX_TEXT else value[:MAX_TEXT - 1] + "\u2026"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return _number(float(value) / factor(unit))
    if isinstance(value, complex | np.complexfloating):
        return _number(abs(complex(value)) / factor(unit)) + " (magnitude)"
    if isinstance(value, Sequence) and value and all(isinstance(v, str) for v in value):
        return show(", ".join(value))
    arr = np.asarray(value)
    if arr.dtype.kind in "biuf" and arr.size:
        vals = arr.astype(float).ravel() / factor(unit)
        finite = vals[np.isfinite(vals)]
        if finite.size == 0:
            return f"{arr.size} values, none finite"
        return f"{arr.size} values, {_number(finite.min())} to {_number(finite.max())}"
    if arr.size == 0:
        return "none"
    return show(str(value))


#: the unit an SI angle or rate is shown in
_DISPLAY = {"rad": "mdeg", "rad/s": "mdeg/s"}
#: signals the plant convention names but whose unit is the plant's own
PLANT_OWN = ("velocity", "friction", "applied")
#: the unit shown for them
PLANT_UNITS = "plant units"


@keywords
def display_unit(si_unit: str) -> str:
    """The unit an SI quantity is shown in: mdeg for rad, mdeg/s for rad/s, else itself.

    Parameters
    ----------
    si_unit : str
        The quantity's SI unit.
    """
    return _DISPLAY.get(si_unit, si_unit)


@keywords
def signal_unit(name: str) -> str:
    """The unit a named signal is shown in: mdeg and mdeg/s for the telescope model's
    angles and rates (:data:`toolkit.core.units.SIGNAL_UNITS`), ``"plant units"`` for the
    convention's ``velocity`` and ``friction`` and for outputs the toolkit does not know.

    Parameters
    ----------
    name : str
        The signal's name.
    """
    if name in PLANT_OWN or name not in SIGNAL_UNITS:
        return PLANT_UNITS
    return display_unit(SIGNAL_UNITS[name])


@keywords
def display_name(name) -> str:
    """A system's name as a title may show it: ``""`` for none and for python-control's
    generated ``sys[7]``, which names nothing.

    Parameters
    ----------
    name : str or None
        The system's name (anything else counts as none).
    """
    name = name if isinstance(name, str) else ""
    return "" if re.fullmatch(r"sys\[\d+\]", name.strip()) else name.strip()


def _cells(rows: Sequence[Row]) -> list[tuple[str, str, str]]:
    cells = [(str(label), show(value, unit=unit), "" if unit == "1" else unit)
             for label, value, unit in rows]
    if len(cells) > MAX_ROWS:
        cells = cells[:MAX_ROWS - 1] + [(f"... {len(cells) - MAX_ROWS + 1} more", "", "")]
    return cells


@keywords
def text(title: str, rows: Sequence[Row]) -> str:
    """The title and one aligned line per row: ``label  value unit``.

    Parameters
    ----------
    title : str
        The first line.
    rows : sequence of (str, object, str)
        The rows: label, value (SI, or text, bool, None, array) and display unit;
        past :data:`MAX_ROWS` the last row counts the rest.

    See Also
    --------
    table_html : the same rows as an HTML table.

    Examples
    --------
    >>> from toolkit.core.summary import text
    >>> print(text("Dither: sine", [("amplitude", 3.1416e-3, "deg/s"), ("frequency", 30.0, "Hz")]))
    Dither: sine
      amplitude  0.18 deg/s
      frequency  30 Hz
    """
    cells = _cells(rows)
    width = max((len(c[0]) for c in cells), default=0)
    lines = [title] + [f"  {label:<{width}}  {value} {unit}".rstrip()
                       for label, value, unit in cells]
    return "\n".join(lines)


@keywords
def table_html(title: str, rows: Sequence[Row]) -> str:
    """The same rows as an HTML table (caption = title; columns quantity, value, unit).

    Parameters
    ----------
    title : str
        The table's caption.
    rows : sequence of (str, object, str)
        The rows: label, value (SI, or text, bool, None, array) and display unit;
        past :data:`MAX_ROWS` the last row counts the rest.

    See Also
    --------
    text : the same rows as aligned text.
    """
    e = html.escape
    body = "".join(f"<tr><td style=\"text-align:left\">{e(label)}</td>"
                   f"<td style=\"text-align:right\">{e(value)}</td>"
                   f"<td style=\"text-align:left\">{e(unit)}</td></tr>"
                   for label, value, unit in _cells(rows))
    return (f"<table class=\"toolkit-summary\"><caption style=\"text-align:left\">"
            f"<b>{e(title)}</b></caption><thead><tr><th>quantity</th><th>value</th>"
            f"<th>unit</th></tr></thead><tbody>{body}</tbody></table>")


class Summary:
    """Mixin of a result that prints as a short summary: ``repr`` is :func:`text` and a
    notebook renders :func:`table_html`, both from the class's ``_summary()``, which
    returns ``(title, rows)``. Dataclasses using it are declared with ``repr=False``."""

    __slots__ = ()

    def _summary(self) -> tuple[str, list[Row]]:  # pragma: no cover - every user defines it
        raise NotImplementedError

    def __repr__(self) -> str:
        return text(*self._summary())

    def _repr_html_(self) -> str:
        return table_html(*self._summary())
