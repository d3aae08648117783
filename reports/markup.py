"""Typst markup helpers of the design document: escaping, numbers with units, tables,
equations, and the :class:`Section` a section function returns.

The bottom of the report's one-way imports: ``markup`` <- :mod:`reports.context` <-
:mod:`reports.sections` <- :mod:`reports.build`; it imports nothing of ``reports``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from toolkit.core.units import MDEG

__all__ = ["ReportError", "esc", "num", "plain", "fmt", "pretty_unit", "mdeg", "table", "equation",
           "Section"]


class ReportError(RuntimeError):
    """A section cannot be written: its inputs are missing or not trustworthy."""


_ESCAPE = str.maketrans({c: "\\" + c for c in "\\#$*_@<>`[]~="})


def esc(text) -> str:
    """Plain text as typst markup (special characters escaped; ``//`` would open a
    comment).

    Parameters
    ----------
    text : object
        The text (``str()`` of it).

    Returns
    -------
    str
        The markup.
    """
    return str(text).translate(_ESCAPE).replace("//", "/\\/")


def num(value, unit: str = "", *, digits: int = 3, what: str = "a number",
        factor: float = 1.0) -> str:
    """A finite number in ``unit`` (``value`` in SI divided by ``factor``), as markup.

    Raises :class:`ReportError` for a missing or non-finite value: a report never prints
    "nan" where a number belongs.

    Parameters
    ----------
    value : float
        The value, SI.
    unit : str
        The unit printed after it ("" for none).
    digits : int
        Significant digits (:func:`fmt`).
    what : str
        What the value is, for the error message.
    factor : float
        The unit's size in SI (``MDEG`` for mdeg).

    Returns
    -------
    str
        The markup.

    See Also
    --------
    fmt, mdeg
    """
    if value is None:
        raise ReportError(f"{what} is missing")
    try:
        x = float(value) / factor
    except (TypeError, ValueError):
        raise ReportError(f"{what} is not a number: {value!r}") from None
    if not math.isfinite(x):
        raise ReportError(f"{what} is not finite: {value!r}")
    text = fmt(x, digits)
    # one box: a line never breaks between the number and its unit, nor inside the unit
    # ("deg/s" would otherwise break after its slash)
    return f"#box[{text} {esc(pretty_unit(unit))}]" if unit else text


def plain(markup: str) -> str:
    """The text a piece of this module's markup typesets to (boxes and non-breaking
    spaces as plain text): what a reader, or a test reading the PDF, sees of it.

    Parameters
    ----------
    markup : str
        Markup of :func:`num`, :func:`fmt` and the like.

    Returns
    -------
    str
        The text.
    """
    import re

    text = re.sub(r"#super\[([^\[\]]*)\]", r"\1", markup)
    text = re.sub(r"#box\[([^\[\]]*)\]", r"\1", text)
    return text.replace("~", " ").replace("\\/", "/")


def fmt(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits: fixed point from 1e-4 to 1e6, else
    ``m × 10^e``; trailing zeros dropped; a true minus sign.

    Parameters
    ----------
    x : float
        The number.
    digits : int
        Significant digits.

    Returns
    -------
    str
        The text.
    """
    if x == 0:
        return "0"
    # the exponent of the rounded number: 9.9996e8 to 3 digits is 1 × 10^9, not 10 × 10^8
    e = math.floor(math.log10(abs(float(f"{x:.{max(digits - 1, 0)}e}"))))
    if -4 <= e < 6:
        text = f"{x:.{max(digits - 1 - e, 0)}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
    else:
        mant = f"{x / 10**e:.{digits - 1}f}"
        if "." in mant:
            mant = mant.rstrip("0").rstrip(".")
        text = f"{mant} × 10#super[{e}]"
    return text.replace("-", "−")


def pretty_unit(unit: str) -> str:
    """``kg m^2`` -> ``kg m²`` and the like.

    Parameters
    ----------
    unit : str
        The unit as written in the toolkit.

    Returns
    -------
    str
        The unit with superscripts.
    """
    for a, b in (("^-1", "⁻¹"), ("^2", "²"), ("^3", "³")):
        unit = unit.replace(a, b)
    return unit


def mdeg(value, what="an angle", digits=3) -> str:
    """An angle (rad) in mdeg, as markup (:func:`num`).

    Parameters
    ----------
    value : float
        The angle, rad.
    what : str
        What it is, for the error message.
    digits : int
        Significant digits.

    Returns
    -------
    str
        The markup.
    """
    return num(value, "mdeg", factor=MDEG, what=what, digits=digits)


def table(header: list[str], rows: list[list[str]], *, caption: str, label: str = "",
          align: str | None = None, columns: str | None = None) -> str:
    """A typst table in a figure (cells are markup; ``columns`` a typst column spec).

    A table of more than 12 rows may break across pages (its header repeats); a shorter
    one stays in one piece and floats to the top or bottom of a page.

    Parameters
    ----------
    header : list of str
        The column heads (markup).
    rows : list of list of str
        The rows, as many cells each as the header.
    caption : str
        The caption (markup).
    label : str
        The label (``tab-...``), or "" for none.
    align : str, optional
        A typst alignment spec (default: the first column left, the others right).
    columns : str, optional
        A typst column spec (default: as many automatic columns as the header).

    Returns
    -------
    str
        The markup.
    """
    cols = len(header)
    for r in rows:
        if len(r) != cols:
            raise ValueError(f"table row {r!r} has {len(r)} cells, header has {cols}")
    al = align or "(" + ", ".join(["left"] + ["right"] * (cols - 1)) + ")"
    lab = f" <{label}>" if label else ""
    fig = (f"#figure(table(columns: {columns or cols}, align: {al}, "
           f"table.header(..({', '.join(f'[{c}]' for c in header)},)), "
           f"{', '.join(f'[{c}]' for r in rows for c in r)}),\n"
           f"  caption: [{caption}], kind: table){lab}\n")
    if len(rows) > 12:
        return "#[#show figure: set block(breakable: true)\n" + fig + "]\n"
    # a short table floats (top or bottom of a page, as the figures): in the flow, one
    # that does not fit the rest of a page would leave it empty below the text
    return fig.replace(", kind: table)", ", kind: table, placement: auto)", 1)


def equation(markup: str, label: str = "", tag: str | None = None) -> str:
    """A display equation; ``tag`` (for example "eq. 6") is printed at the right, so
    the document's equations carry the paper's numbers.

    Parameters
    ----------
    markup : str
        The equation's typst math.
    label : str
        The label (``eq-...``), or "" for none.
    tag : str, optional
        The tag printed at the right.

    Returns
    -------
    str
        The markup.
    """
    lab = f" <{label}>" if label else ""
    if tag is None:
        return f"$ {markup} ${lab}\n"
    return (f'#math.equation(block: true, numbering: _ => "({esc(tag)})", '
            f"$ {markup} $){lab}\n")


@dataclass
class Section:
    """One section of the document: its heading, markup and figures (name -> Figure)."""

    title: str
    body: str
    figures: dict = field(default_factory=dict)
