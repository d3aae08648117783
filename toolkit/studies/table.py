"""The tidy table of a sweep: one row per case, one column per parameter or statistic,
read and written as CSV with the SI unit in each header.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.files import atomic_write, check_output_path
from toolkit.core.signature import keywords
from toolkit.core.units import SIGNAL_UNITS, UNITS

__all__ = ["Table", "column_header", "split_header"]


@keywords
@dataclass(repr=False)
class Table(_summary.Summary):
    """A tidy table: one row per case, one column per parameter or statistic.

    Parameters
    ----------
    rows : list of dict
        The rows; every row has the same keys, in the order of ``columns``.
    columns : tuple of str
        Column names, in order.
    units : dict
        Column name -> unit (SI; ``"1"`` for dimensionless, ``""`` for text).

    Notes
    -----
    ``table["max_xel"]`` returns a column as a numpy array (text columns as an object
    array); ``table[i]`` returns row ``i`` as a dict. pandas is deliberately not needed.
    """

    rows: list[dict]
    columns: tuple[str, ...]
    units: dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, key):
        if isinstance(key, str):
            if key not in self.columns:
                raise KeyError(f"column must be one of {', '.join(self.columns)}, got {key!r}")
            values = [row[key] for row in self.rows]
            if all(isinstance(v, bool | np.bool_) for v in values) and values:
                return np.asarray(values, dtype=bool)
            if all(isinstance(v, int | float | np.integer | np.floating) for v in values):
                return np.asarray(values, dtype=float)
            return np.asarray(values, dtype=object)
        return self.rows[key]

    def __iter__(self):
        return iter(self.rows)

    def _summary(self):
        rows = []
        for c in self.columns:
            col = self[c]
            si = self.units.get(c, "")
            if col.dtype == bool:
                rows.append((c, f"{int(col.sum())} of {col.size} true", ""))
            elif col.dtype == object:
                rows.append((c, tuple(dict.fromkeys(str(v) for v in col)), ""))
            else:
                unit = "deg/s" if c == "amplitude" else _summary.display_unit(si)
                rows.append((c, col, unit))
        return f"Table: {len(self)} rows x {len(self.columns)} columns", rows

    def to_csv(self, path=None) -> str:
        """Write the table as CSV (header = column names with their SI unit, as
        ``max_xel [rad]``; text and boolean columns without; see ``units``).

        Floats are written with ``repr`` so that reading them back gives the same
        bits. The file is written atomically (temporary file, then ``os.replace``).

        Parameters
        ----------
        path : path, optional
            The file to write (never inside the distribution's packages:
            :func:`toolkit.core.files.check_output_path`); None writes nothing and only
            returns the text.

        Returns
        -------
        str
            The CSV text.

        See Also
        --------
        from_csv : reads it back.
        """
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow([column_header(c, unit=self.units.get(c, "")) for c in self.columns])
        for row in self.rows:
            writer.writerow([_cell(row[c]) for c in self.columns])
        text = buf.getvalue()
        if path is not None:  # never inside the distribution's packages
            atomic_write(check_output_path(path, parameter="path"), text)
        return text

    @classmethod
    def from_csv(cls, path) -> Table:
        """Read a table written by :meth:`to_csv` (numbers come back as floats).

        Headers with a unit (``max_xel [rad]``) and without (files of earlier versions,
        SI by the column's documented unit) both read; ``units`` comes from the header
        when it has one.

        Parameters
        ----------
        path : path
            A CSV file written by :meth:`to_csv`.

        See Also
        --------
        to_csv, split_header
        """
        with open(path, newline="") as fh:
            reader = csv.reader(fh)
            parsed = [split_header(h) for h in next(reader)]
            header = tuple(name for name, _ in parsed)
            rows = [{c: _parse_cell(v) for c, v in zip(header, line, strict=True)}
                    for line in reader]
        units = {c: (u if u is not None else SIGNAL_UNITS.get(c, "")) for c, u in parsed}
        return cls(rows=rows, columns=header, units=units)

    def plot(self, x: str, y: str, *, hue: str | None = None, ax=None, scale: float = 1.0,
             ylabel: str | None = None, unit: str | None = None):
        """Plot column ``y`` against ``x``, one line per value of ``hue``; returns a
        ``matplotlib.figure.Figure``.

        Parameters
        ----------
        x, y : str
            Columns of the horizontal and the vertical axis.
        hue : str, optional
            A column whose values each get their own line.
        ax : matplotlib.axes.Axes, optional
            An axes to draw on.
        scale : float
            Factor on ``y`` (when ``unit`` is not given).
        ylabel : str, optional
            Label of the vertical axis (default the column with its SI unit).
        unit : str, optional
            Draw ``y`` in that unit of :data:`toolkit.core.units.UNITS` (``"mdeg"`` for
            ``max_xel``) instead of ``scale``.
        """
        from toolkit.plotting import figures  # matplotlib: only when a table is drawn

        for c in (x, y) + (() if hue is None else (hue,)):
            if c not in self.columns:
                raise check.ParameterError(
                    "x" if c == x else "y" if c == y else "hue",
                    f"columns are {', '.join(self.columns)}; got {c!r}")
        if unit is not None:
            check.choice("unit", unit, tuple(UNITS))
            scale, ylabel = 1.0 / UNITS[unit][1], ylabel or f"{y} [{unit}]"
        fig, (a,) = figures.result_axes(ax, 1, height=3.2)
        groups = {None: list(range(len(self)))} if hue is None else {}
        if hue is not None:
            for i, row in enumerate(self.rows):
                groups.setdefault(row[hue], []).append(i)
        xs, ys = self[x], self[y] * scale
        for key, idx in groups.items():
            order = sorted(idx, key=lambda i: xs[i])
            label = None if key is None else f"{hue} = {key:g}" if isinstance(key, float) \
                else f"{hue} = {key}"
            a.plot(xs[order], ys[order], marker="o", label=label)
        a.set_xlabel(f"{x} [{self.units.get(x, '') or '1'}]")
        a.set_ylabel(ylabel or f"{y} [{self.units.get(y, '') or '1'}]")
        if hue is not None:
            a.legend()
        by = "" if hue is None else f", by {hue}"
        return figures.titled(fig, f"{y} against {x}{by} ({len(self)} cases)", ax)


@keywords
def column_header(name: str, *, unit: str) -> str:
    """A CSV column header with its unit: ``"max_xel [rad]"`` (``name`` alone for text
    or boolean columns, whose unit is "").

    Parameters
    ----------
    name : str
        The column.
    unit : str
        Its SI unit ("" for none).

    See Also
    --------
    split_header : the inverse.
    """
    return f"{name} [{unit}]" if unit else name


@keywords
def split_header(text: str) -> tuple[str, str | None]:
    """``"max_xel [rad]"`` -> ``("max_xel", "rad")``; a header without a unit gives
    ``(name, None)``.

    Parameters
    ----------
    text : str
        A CSV column header.

    See Also
    --------
    column_header : the inverse.
    """
    text = text.strip()
    if text.endswith("]") and " [" in text:
        name, _, unit = text[:-1].rpartition(" [")
        return name.strip(), unit
    return text, None


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool | np.bool_):
        return "true" if v else "false"
    if isinstance(v, float | np.floating):
        return repr(float(v))
    return v


def _parse_cell(text: str):
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return float(text)
    except ValueError:
        return text
