"""Logs of an axis: read, checked and put on a uniform time grid.

A log is a table with one column per signal, as CSV with a unit in every header
(``t [s],rate_command [mdeg/s],encoder_error [arcsec],pinion_torque [N m]``, the
``name [unit]`` headers ``dither simulate --out`` writes) or as Parquet (the unit in the
column name the same way, or in the field's metadata under ``unit``). The signals read
(:data:`SIGNALS`), each converted to SI with its unit:

==================  ======  ==============================================================
column              SI      meaning
==================  ======  ==============================================================
``t``               s       the clock of the samples; required, strictly increasing
``rate_command``    rad/s   azimuth rate command given to the servo; required
``encoder_error``   rad     encoder azimuth minus the commanded azimuth (the tracking
                            error the position loop sees)
``encoder_angle``   rad     encoder azimuth, absolute; read as ``encoder_error`` once
                            the integral of ``rate_command`` from the first sample is
                            taken off (the log starts on the command, see below)
``pinion_torque``   N m     torque one drive's pinion puts on its wheel, per drive
``motor_current``   A       one drive's motor current; read as ``pinion_torque`` with
                            ``torque_constant`` (N m of pinion torque per ampere)
==================  ======  ==============================================================

At least one of the measured signals (everything but ``t`` and ``rate_command``) must be
there. Other columns are kept out of the fit and listed in :attr:`AxisLog.ignored`.

Checks (each refusal is one :class:`~toolkit.errors.ParameterError` line naming the
file, the column and the row; rows count the data rows from 1, and a CSV's line in the
file is given beside): a column without a unit in its header; a unit that is not
understood, or of another dimension than the signal's (an angle in ``s``); a missing or
non-numeric value (a gap in a column); a clock that does not increase (a repeated or
earlier time); a gap in the clock, a sample interval more than :data:`MAX_GAP` times the
log's median interval. A log of fewer than :data:`MIN_SAMPLES` rows is refused.

The samples are then put on a uniform grid of the median interval starting at the first
sample, by linear interpolation (a log sampled at a steady rate is left as it is, to
rounding); :attr:`AxisLog.t` is that grid.

Assumptions (stated where the fit uses them, :mod:`toolkit.identification.fit`): a log
starts with the axis on the command, so ``encoder_angle`` at the first sample is the
commanded angle, and the rate command is held between samples.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.units import UNITS, split_quantity
from toolkit.errors import ParameterError

__all__ = ["AxisLog", "read_log", "log_from_columns", "SIGNALS", "MEASURED", "MAX_GAP",
           "MIN_SAMPLES", "MAX_LOG_BYTES"]

#: signal name -> (SI unit, dimension as the messages name it)
SIGNALS: dict[str, tuple[str, str]] = {
    "t": ("s", "a time (s, ms)"),
    "rate_command": ("rad/s", "an angular rate (rad/s, deg/s, mdeg/s, arcsec/s)"),
    "encoder_error": ("rad", "an angle (rad, deg, mdeg, arcsec)"),
    "encoder_angle": ("rad", "an angle (rad, deg, mdeg, arcsec)"),
    "pinion_torque": ("N m", "a torque (N m, kN m, lbf in)"),
    "motor_current": ("A", "a current (A, mA)"),
}

#: the signals a fit compares with the simulation, as the log gives them after reading
MEASURED = ("encoder_error", "pinion_torque")

#: the largest sample interval of a log, in median intervals: a longer one is a gap
MAX_GAP = 1.5

#: the fewest samples a log may have
MIN_SAMPLES = 16

#: the largest log file read, bytes (a 60 s log at 1 kHz of four columns is 4 MB as CSV)
MAX_LOG_BYTES = 2**30

# SI unit -> (pint unit, allowed exponents of radian)
_PINT = {"s": ("s", (0,)), "rad/s": ("rad/s", (1,)), "rad": ("rad", (1,)),
         "N m": ("N*m", (0,)), "A": ("A", (0,))}


@keywords
@dataclass(frozen=True, repr=False)
class AxisLog:
    """One log, checked, in SI on a uniform time grid.

    Parameters
    ----------
    name, path, sha256, t, rate_command, signals, ignored, units, rows
        The attributes of the same names.

    Attributes
    ----------
    name : str
        The file's name (``run.csv``), or the name given.
    path : pathlib.Path or None
        The file read (None for columns given in Python).
    sha256 : str
        SHA-256 of the file's bytes (of the columns' values for columns given in Python).
    t : ndarray
        The uniform grid, s, from the first sample's time.
    rate_command : ndarray
        Azimuth rate command on the grid, rad/s.
    signals : dict of str -> ndarray
        The measured signals on the grid, SI, by name (:data:`MEASURED`).
    ignored : tuple of str
        The columns not used.
    units : dict of str -> str
        The unit each column used was written in.
    rows : int
        Data rows of the file.
    """

    name: str
    path: Path | None
    sha256: str
    t: np.ndarray
    rate_command: np.ndarray
    signals: dict
    ignored: tuple = ()
    units: dict = field(default_factory=dict)
    rows: int = 0

    @property
    def dt(self) -> float:
        """The grid's interval, s."""
        return float(self.t[1] - self.t[0])

    @property
    def duration(self) -> float:
        """The time the log spans, s (samples times the interval)."""
        return self.t.size * self.dt

    def __repr__(self) -> str:
        sig = ", ".join(self.signals)
        return (f"AxisLog({self.name!r}, {self.t.size} samples at {self.dt * 1e3:.4g} ms, "
                f"{self.duration:.4g} s, signals: {sig})")


@functools.lru_cache(maxsize=1)
def _registry():
    import pint  # pint: only for a unit the toolkit does not know itself

    return pint.UnitRegistry()


def _factor(where: str, unit: str, si_unit: str, what: str) -> float:
    """The factor from ``unit`` to ``si_unit``; a ParameterError naming ``where``."""
    if unit == si_unit or (unit in ("Nm", "N*m") and si_unit == "N m"):
        return 1.0
    if unit in UNITS:
        dim = {"rad": "angle", "rad/s": "rate", "s": "time", "N m": "torque"}.get(si_unit)
        if UNITS[unit][0] == dim:
            return UNITS[unit][1]
    split_quantity(f"1 {unit}", name=where)  # the grammar: nothing evaluated
    import pint  # pint: only for a unit the toolkit does not know itself

    ureg = _registry()
    pint_unit, rad_exp = _PINT[si_unit]
    try:
        q = ureg.Quantity(1.0, unit)
    except Exception:  # pint's parser raises assorted errors on malformed text
        raise ParameterError(where, f"{where}: unknown unit {unit!r}; expected {what}") from None
    root = dict(ureg.get_root_units(q.units)[1]._units)
    try:
        if root.get("radian", 0) not in rad_exp:
            raise pint.errors.DimensionalityError(q.units, pint_unit)
        return float(q.to(pint_unit).magnitude)
    except pint.errors.DimensionalityError:
        raise ParameterError(
            where, f"{where}: unit {unit!r} has the wrong dimension; expected {what}") from None


def _split_header(text: str) -> tuple[str, str | None]:
    text = text.strip()
    if text.endswith("]") and "[" in text:
        name, _, unit = text[:-1].rpartition("[")
        return name.strip(), unit.strip() or None
    return text, None


def _read_csv(path: Path, data: bytes) -> tuple[list[str], list[list[str]], int]:
    """Headers and the data rows (as text) of a CSV log; the line of the header."""
    text = data.decode("utf-8-sig", errors="replace")
    rows = [r for r in csv.reader(io.StringIO(text))]
    head = 0
    while head < len(rows) and (not rows[head] or rows[head][0].lstrip().startswith("#")):
        head += 1  # comment lines before the header
    if head >= len(rows):
        raise ParameterError("log", f"{path.name}: no header line; the first line names "
                                    f"the columns, e.g. 't [s],rate_command [mdeg/s],...'")
    return rows[head], rows[head + 1:], head + 1


def _read_parquet(path: Path) -> tuple[list[str], dict]:
    """Headers (with units) and columns of a Parquet log."""
    try:
        import pyarrow.parquet as pq  # pyarrow: only for a Parquet log
    except ImportError:
        raise ParameterError("log", f"{path.name}: reading Parquet needs pyarrow "
                                    f"(pip install pyarrow)") from None
    try:
        table = pq.read_table(path)
    except Exception as exc:  # pyarrow raises its own errors on a bad file
        raise ParameterError("log", f"{path.name}: not a readable Parquet file ({exc})") from None
    headers, cols = [], {}
    for fld in table.schema:
        name = fld.name
        meta = fld.metadata or {}
        unit = meta.get(b"unit")
        if unit is not None and "[" not in name:
            name = f"{name} [{unit.decode()}]"
        headers.append(name)
        cols[name] = table.column(fld.name).to_pylist()
    return headers, cols


@keywords
def read_log(path, *, torque_constant: float | None = None, name: str | None = None
             ) -> AxisLog:
    """Read a log (CSV or Parquet), check it and put it on a uniform grid.

    Parameters
    ----------
    path : str or os.PathLike
        The file: ``.parquet`` (or ``.pq``) is read as Parquet, anything else as CSV.
    torque_constant : float, optional
        N m of pinion torque per ampere of ``motor_current`` (needed only for a log with
        that column and no ``pinion_torque``).
    name : str, optional
        The log's name in reports (default the file's name).

    Returns
    -------
    AxisLog

    Raises
    ------
    ParameterError
        One line naming the file, the column and the row, for anything the module
        docstring refuses.
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError("log", f"log: no such file {str(path)!r}")
    size = p.stat().st_size
    if size > MAX_LOG_BYTES:
        raise ParameterError("log", f"{p.name}: {size} bytes, more than the limit of "
                                    f"MAX_LOG_BYTES = {MAX_LOG_BYTES} bytes of a log")
    data = p.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    if p.suffix.lower() in (".parquet", ".pq"):
        headers, cols = _read_parquet(p)
        rows = len(next(iter(cols.values()), []))
        values = {h: cols[h] for h in headers}
        line0 = None
    else:
        headers, body, line0 = _read_csv(p, data)
        body = [r for r in body if r and any(c.strip() for c in r)]
        rows = len(body)
        values = {h: [r[j] if j < len(r) else "" for r in body] for j, h in enumerate(headers)}
    return _build(name or p.name, p, digest, headers, values, rows=rows, line0=line0,
                  torque_constant=torque_constant)


@keywords
def log_from_columns(columns: dict, *, name: str = "log",
                     torque_constant: float | None = None) -> AxisLog:
    """A log from columns given in Python, checked as a file's would be.

    Parameters
    ----------
    columns : dict
        Header (``"t [s]"``, ``"pinion_torque [N m]"``) -> values.
    name : str
        The log's name in messages and reports.
    torque_constant : float, optional
        As for :func:`read_log`.

    Returns
    -------
    AxisLog
    """
    if not isinstance(columns, dict) or not columns:
        raise ParameterError("columns", "columns must be a non-empty dict of header -> values")
    values = {str(h): list(np.asarray(v, dtype=object).reshape(-1)) for h, v in columns.items()}
    digest = hashlib.sha256(repr(sorted((h, [str(x) for x in v]) for h, v in
                                        values.items())).encode()).hexdigest()
    rows = len(next(iter(values.values())))
    return _build(name, None, digest, list(values), values, rows=rows, line0=None,
                  torque_constant=torque_constant)


def _where(name: str, header: str, row: int, line0: int | None) -> str:
    line = "" if line0 is None else f" (line {line0 + row})"
    return f"{name}: column {header!r}, row {row}{line}"


def _numbers(name: str, header: str, raw: list, line0: int | None) -> np.ndarray:
    """A column's values as floats; a gap or a non-number refused, naming the row."""
    try:
        fast = np.asarray(raw, dtype=float)
        if fast.ndim == 1 and np.all(np.isfinite(fast)):
            return fast
    except (TypeError, ValueError):
        pass  # the loop below names the row
    out = np.empty(len(raw))
    for i, v in enumerate(raw):
        try:
            x = float(v.strip() if isinstance(v, str) else v)
        except (TypeError, ValueError):
            x = math.nan
            if not (v is None or (isinstance(v, str) and not v.strip())):
                raise ParameterError(
                    header, f"{_where(name, header, i + 1, line0)}: {v!r} is not a number"
                ) from None
        if not math.isfinite(x):
            raise ParameterError(
                header, f"{_where(name, header, i + 1, line0)}: no value (a gap in the log); "
                        f"every row needs a finite number in every column")
        out[i] = x
    return out


def _columns(name: str, headers: list[str], line0: int | None) -> tuple[dict, list]:
    """Signal name -> (header, unit) of the signals read, and the columns ignored."""
    used, ignored = {}, []
    for h in headers:
        sig, unit = _split_header(h)
        if unit is None:
            line = "" if line0 is None else f", line {line0}"
            example = SIGNALS.get(sig, ("1",))[0]
            raise ParameterError(
                h, f"{name}: column {h!r}, row 0 (the header{line}): no unit; write it in "
                   f"brackets, e.g. '{sig} [{example}]'")
        if sig in SIGNALS:
            if sig in used:
                raise ParameterError(h, f"{name}: column {h!r}: signal {sig!r} is given twice")
            used[sig] = (h, unit)
        else:
            ignored.append(h)
    for required in ("t", "rate_command"):
        if required not in used:
            raise ParameterError("log", f"{name}: no column {required!r}; a log needs "
                                        f"'t [s]' and 'rate_command [mdeg/s]' (any unit)")
    measured = [s for s in SIGNALS if s not in ("t", "rate_command")]
    if not any(s in used for s in measured):
        raise ParameterError("log", f"{name}: no measured signal; give at least one of "
                                    f"{', '.join(measured)}")
    return used, ignored


def _clock(name: str, header: str, t: np.ndarray, line0: int | None) -> float:
    """The median interval of a checked clock: increasing, without gaps."""
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ParameterError(
            header, f"{_where(name, header, i + 1, line0)}: time {float(t[i])!r} s is not "
                    f"after the previous row's {float(t[i - 1])!r} s; the clock must increase")
    step = float(np.median(d))
    gap = np.flatnonzero(d > MAX_GAP * step)
    if gap.size:
        i = int(gap[0]) + 1
        raise ParameterError(
            header, f"{_where(name, header, i + 1, line0)}: {d[i - 1] * 1e3:.6g} ms after the "
                    f"previous row, a gap of more than MAX_GAP = {MAX_GAP} times the log's "
                    f"{step * 1e3:.6g} ms interval")
    return step


def _build(name, path, digest, headers, values, *, rows, line0, torque_constant) -> AxisLog:
    used, ignored = _columns(name, headers, line0)
    if rows < MIN_SAMPLES:
        raise ParameterError("log", f"{name}: {rows} rows; a log needs at least "
                                    f"MIN_SAMPLES = {MIN_SAMPLES}")
    si = {}
    for sig, (h, unit) in used.items():
        where = f"{name}: column {h!r}, row 0 (the header)"
        factor = _factor(where, unit, *SIGNALS[sig])
        si[sig] = _numbers(name, h, values[h], line0) * factor
    step = _clock(name, used["t"][0], si["t"], line0)
    grid = si["t"][0] + step * np.arange(rows)
    on_grid = {s: np.interp(grid, si["t"], x) for s, x in si.items() if s != "t"}
    cmd = on_grid.pop("rate_command")
    signals = {}
    if "encoder_error" in on_grid:
        signals["encoder_error"] = on_grid["encoder_error"]
    elif "encoder_angle" in on_grid:
        held = np.concatenate([[0.0], np.cumsum(cmd[:-1]) * step])
        signals["encoder_error"] = on_grid["encoder_angle"] - on_grid["encoder_angle"][0] - held
    if "pinion_torque" in on_grid:
        signals["pinion_torque"] = on_grid["pinion_torque"]
    elif "motor_current" in on_grid:
        if torque_constant is None:
            raise ParameterError(
                "torque_constant", f"{name}: column {used['motor_current'][0]!r} needs "
                                   f"torque_constant (N m of pinion torque per ampere)")
        k = check.positive("torque_constant", torque_constant)
        signals["pinion_torque"] = on_grid["motor_current"] * k
    return AxisLog(name=name, path=path, sha256=digest, t=grid, rate_command=cmd,
                   signals=signals, ignored=tuple(ignored),
                   units={s: u for s, (_, u) in used.items()}, rows=rows)
