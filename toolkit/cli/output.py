"""What the ``dither`` commands print and write: text in the user's units, JSON with a
``units`` map, CSV and NPZ files written atomically, the step notes, and the one-line
messages on stderr.
"""

from __future__ import annotations

import io
import math
import sys
import warnings
from pathlib import Path

from toolkit.core.files import atomic_write, check_output_path
from toolkit.core.units import ANGLE_UNITS, SIGNAL_UNITS, UNITS
from toolkit.errors import StepWarning, UsageError

__all__ = ["FIELD_UNITS", "VERBOSE", "jsonable", "json_units", "emit_json", "angle_unit",
           "output_bytes", "size_text", "column_unit",
           "units_option", "fmt", "writing", "atomic_save_npz", "atomic_save_csv",
           "save_figure", "step_notes", "progress", "one_line", "error", "quiet_logs",
           "axis_terms", "for_axis"]


def for_axis(text: str, kind: str) -> str:
    """A design's or an analysis's text in the words of the axis's kind: for an
    elevation axis the friction body is the structure on its bearings, so the azimuth's
    wheel (and its rate) reads as the bearing, its azimuth rate as the elevation rate.

    Parameters
    ----------
    text : str
        The text, written for an azimuth axis.
    kind : str
        ``"azimuth"`` (returned as it is) or ``"elevation"``.
    """
    if kind != "elevation":
        return text
    for old, new in (("wheels", "bearings"), ("wheel", "bearing"), ("Wheel", "Bearing"),
                     ("azimuth rate", "elevation rate")):
        text = text.replace(old, new)
    return text


def axis_terms(kind: str) -> dict:
    """The words of an axis's kind in the commands' text: the axis, its error output
    first and the other pointing error, where the friction acts and what it reads.

    Parameters
    ----------
    kind : str
        ``"azimuth"`` or ``"elevation"`` (a model's ``kind``; azimuth when it has none).
    """
    if kind == "elevation":
        return {"axis": "elevation", "errors": (("elevation_error", "elevation"),
                                                ("cross_elevation_error", "cross-elevation")),
                "rate": "bearing rate", "friction": "all bearings"}
    return {"axis": "azimuth", "errors": (("cross_elevation_error", "cross-elevation"),
                                          ("elevation_error", "elevation")),
            "rate": "wheel rate", "friction": "all wheels"}


def one_line(exc: BaseException) -> str:
    """An exception's message on one line (a ``KeyError`` as the key it names).

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    str
        The message, whitespace collapsed.
    """
    text = str(exc) if str(exc) else type(exc).__name__
    if isinstance(exc, KeyError) and exc.args:
        text = f"key {exc.args[0]!r}"
    return " ".join(text.split())


def error(line: str) -> None:
    """Write ``line`` to stderr, whitespace collapsed to one line.

    Parameters
    ----------
    line : str
        The message.
    """
    sys.stderr.write(" ".join(line.split()) + "\n")
    sys.stderr.flush()


#: whether this run of the command line was given --verbose
VERBOSE = [False]


def quiet_logs() -> None:
    """dask.distributed logs (connection retries, worker deaths) off stderr: the sweep
    reports the failure that matters itself."""
    import logging  # lazy: not for the help of the command line

    prefixes = ("distributed", "tornado", "asyncio", "bokeh")
    names = [n for n in logging.root.manager.loggerDict if n.split(".", 1)[0] in prefixes]
    for name in (*prefixes, *names):
        logger = logging.getLogger(name)
        if logger.level != logging.CRITICAL:  # each setLevel clears every logger's cache
            logger.setLevel(logging.CRITICAL)


# ---------------------------------------------------------------------------------------
# JSON
# ---------------------------------------------------------------------------------------

def jsonable(obj):
    """numpy scalars and arrays, dataclasses, tuples -> plain JSON values.

    Parameters
    ----------
    obj : object
        A result of the toolkit (a dataclass, a dict, numbers, arrays).

    Returns
    -------
    object
        Plain dicts, lists, numbers, strings and None; a complex number is
        ``{"real": ..., "imag": ...}``, an infinity ``"inf"`` or ``"-inf"``, a NaN None.

    See Also
    --------
    emit_json : print one as JSON with its units.
    """
    import dataclasses  # lazy: not for the help of the command line

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not f.name.startswith("_")}
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):
        return jsonable(obj.tolist())
    if isinstance(obj, complex):
        return {"real": jsonable(obj.real), "imag": jsonable(obj.imag)}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    return repr(obj)


#: SI unit of the result fields the commands print as JSON, by field name, beside the
#: signals, table columns and statistics of :data:`toolkit.core.units.SIGNAL_UNITS` and the
#: model parameters of :data:`toolkit.models.schema.SCHEMA` ("1": a ratio or a count)
FIELD_UNITS = {
    # select: the design, its settings and the averaged system
    "predicted_cross_elevation_error": "rad", "predicted_elevation_error": "rad",
    "wheel_amplitude": "rad/s", "dither_leakage": "rad", "harmonic_leakage": "rad",
    "residual": "rad", "transient": "rad", "margin": "1", "mode_frequency": "Hz",
    "frequencies": "Hz", "amplitudes": "rad/s", "budget": "rad", "min_mode_ratio": "1",
    "samples_per_period": "1", "min_delivery": "1", "transient_time": "s",
    "start_error": "rad", "commanded_amplitude": "rad/s", "wheel_phasor": "rad/s",
    "k": "N m s/rad", "k_o": "N m s/rad", "slow_wheel_rate": "rad/s",
    "linear_band_ratio": "1", "linear_band_limit": "1", "roots": "rad/s",
    "fundamental_ratio": "1", "max_amplitude": "rad/s", "quench_margin": "1",
    "transient_weight": "1", "quench_amplitude": "rad/s",
    # limit-cycle and its critical rate
    "period": "s", "bias": "rad/s", "events_per_period": "1", "sliding_velocity": "rad/s",
    "multipliers_abs": "1", "lower": "rad/s", "upper": "rad/s",
    # simulate, sweep
    "dt_needed": "s", "window": "s", "samples": "1", "cases": "1", "decimate": "1",
    "samples_run": "1", "out_bytes": "B",
    # the Monte Carlo study
    "n": "1", "n_cycling": "1", "n_quenched": "1", "quenched_fraction": "1",
    "worst_max_el": "rad", "worst_max_xel": "rad", "max_pp_ratio": "1",
    # calibrate, config check
    "evaluations": "1", "wheel_ratio": "1", "coulomb_torque_total": "N m",
    "stiction_torque_total": "N m", "coulomb_torque_per_drive": "N m",
    "stiction_torque_per_drive": "N m", "rate_gain_margin": "1",
    "position_gain_margin": "1", "rate_phase_margin": "deg", "position_phase_margin": "deg",
    "rate_crossover": "Hz", "position_crossover": "Hz", "min_damping": "1",
    "poles": "rad/s", "unstable_poles": "rad/s",
}


def json_units(data, own: dict | None = None) -> dict:
    """The ``units`` map of a command's JSON: the SI unit of every number in ``data``.

    Nested numbers count too, by field name; a list of records that carry their own
    ``unit`` field is marked so.

    Parameters
    ----------
    data : dict
        The JSON object (:func:`jsonable`).
    own : dict, optional
        The command's entries, always given, for names whose unit differs from the tables'
        (a limit cycle's angular frequency) or needs a word.

    Returns
    -------
    dict
        Field name -> unit.
    """
    # lazy: the model package only when JSON is printed
    from toolkit.models.schema import SCHEMA

    table = {**{k: u for k, (u, _) in SCHEMA.items()}, **SIGNAL_UNITS, **FIELD_UNITS,
             **(own or {})}
    found: dict = dict(own or {})

    def walk(obj, key):
        if isinstance(obj, dict) and set(obj) == {"real", "imag"}:
            obj = 0.0  # a complex number (see jsonable)
        if obj in ("inf", "-inf"):
            obj = math.inf
        if isinstance(obj, dict):
            for k, v in obj.items():
                if k != "units":
                    walk(v, k)
        elif isinstance(obj, list | tuple):
            if obj and all(isinstance(x, dict) and "unit" in x for x in obj):
                found.setdefault(key, "each entry's own unit field")
                return
            for v in obj:
                walk(v, key)
        elif key in table and (obj is None or isinstance(obj, int | float | complex)
                               and not isinstance(obj, bool)):
            found.setdefault(key, table[key])

    walk(data, None)
    return found


def emit_json(data: dict, units: dict | None = None) -> None:
    """Print ``data`` as one JSON object, SI values, with a ``units`` map.

    Parameters
    ----------
    data : dict
        The result (:func:`jsonable` is applied).
    units : dict, optional
        The command's own unit entries (:func:`json_units`); entries ``data`` already
        has stay as they are.

    See Also
    --------
    jsonable, json_units
    """
    data = jsonable(data)
    data["units"] = {**json_units(data, units), **data.get("units", {})}
    import json  # lazy: not for the help of the command line

    sys.stdout.write(json.dumps(data, indent=2) + "\n")


# ---------------------------------------------------------------------------------------
# text
# ---------------------------------------------------------------------------------------

def angle_unit(args) -> str:
    """The unit of printed angles (pointing errors): ``--units``, default mdeg.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    str
        The unit.
    """
    return getattr(args, "units", None) or "mdeg"


def units_option(p) -> None:
    """Add ``--units``, the unit of printed pointing errors, to a parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument("--units", choices=ANGLE_UNITS, default="mdeg",
                   help="unit of the printed pointing errors (default mdeg); JSON and CSV "
                   "stay SI")


def fmt(value: float | None, unit: str, digits: int = 4) -> str:
    """A value in SI as text in ``unit`` (``"0.3 mdeg/s"``); None as ``"-"``.

    Parameters
    ----------
    value : float or None
        The value, SI.
    unit : str
        The unit to print it in (a key of :data:`toolkit.core.units.UNITS`).
    digits : int
        Significant digits.

    Returns
    -------
    str
        The text.
    """
    if value is None:
        return "-"
    if not math.isfinite(value):
        return f"{value} {unit}"
    return f"{value / UNITS[unit][1]:.{digits}g} {unit}"


# ---------------------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------------------

class writing:
    """A write to an output path: an ``OSError`` (read-only folder, full disk, a
    directory in the way) is bad input of ``option``, one line, exit status 2.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (its ``command`` names the program in the message).
    option : str
        The option that named the path (``"--out"``).
    path : pathlib.Path
        The path written.
    """

    def __init__(self, args, option: str, path):
        self.prog, self.option, self.path = f"dither {args.command}", option, path

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if exc is not None and isinstance(exc, OSError):
            raise UsageError(f"{self.prog}: error: {self.option}: cannot write "
                             f"{str(self.path)!r}: {exc.strerror or exc}") from None
        return False


def atomic_save_npz(path: Path, arrays: dict) -> None:
    """Write arrays as an NPZ file, atomically.

    Parameters
    ----------
    path : pathlib.Path
        The file to write (never inside the packages:
        :func:`~toolkit.core.files.check_output_path`).
    arrays : dict
        Name -> array.

    See Also
    --------
    atomic_save_csv
    """
    import numpy as np  # lazy: not for the help of the command line

    check_output_path(path, parameter="path")
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write(path, buf.getvalue())


def output_bytes(path: Path, columns: dict) -> int:
    """The size :func:`atomic_save_csv` or :func:`atomic_save_npz` will write, bytes,
    before anything is formatted: for a CSV, the rows' mean length measured on up to
    1000 rows spread over the run (within a few per cent), for an NPZ exact up to the
    archive's headers.

    Parameters
    ----------
    path : pathlib.Path
        The file (its suffix says the format).
    columns : dict
        Name -> values, of equal length.

    Returns
    -------
    int
        The estimated size.
    """
    import numpy as np  # lazy: not for the help of the command line

    # lazy: the sweep module only when a run is written
    from toolkit.studies.sweeps import column_header

    n = len(next(iter(columns.values()))) if columns else 0
    if path.suffix.lower() == ".npz":
        return sum(np.asarray(v).nbytes for v in columns.values()) + 200 * len(columns)
    header = ",".join(column_header(c, unit=column_unit(c)) for c in columns)
    if n == 0:
        return len(header) + 1
    rows = np.unique(np.linspace(0, n - 1, min(n, 1000)).astype(int))
    data = np.column_stack([np.asarray(v, dtype=float)[rows] for v in columns.values()])
    buf = io.StringIO()
    np.savetxt(buf, data, fmt="%.17g", delimiter=",")
    return len(header) + 1 + round(len(buf.getvalue()) / len(rows) * n)


def column_unit(name: str) -> str:
    """The SI unit of a run's column (:data:`toolkit.core.units.SIGNAL_UNITS`); a signal
    of one drive group, ``mesh_torque[east]``, has its kind's (``""``: none known).

    Parameters
    ----------
    name : str
        The column's name.
    """
    return SIGNAL_UNITS.get(name, SIGNAL_UNITS.get(name.split("[", 1)[0], "")
                            if name.endswith("]") else "")


def size_text(n: float) -> str:
    """A size in bytes as text, ``"276 MB"``, ``"3.1 kB"`` (decimal prefixes).

    Parameters
    ----------
    n : float
        The size, bytes.

    Returns
    -------
    str
        Three significant digits and the unit.
    """
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def atomic_save_csv(path: Path, columns: dict) -> None:
    """Columns of equal length as CSV, written atomically.

    The header holds the names with their SI unit (``cross_elevation_error [rad]``);
    floats have 17 significant digits (they read back to the same bits), booleans are 0/1.

    Parameters
    ----------
    path : pathlib.Path
        The file to write (never inside the packages).
    columns : dict
        Name -> values.

    See Also
    --------
    atomic_save_npz
    """
    import numpy as np  # lazy: not for the help of the command line

    # lazy: the sweep module only when a run is written
    from toolkit.studies.sweeps import column_header

    check_output_path(path, parameter="path")
    data = np.column_stack([np.asarray(v, dtype=float) for v in columns.values()])
    buf = io.StringIO()
    header = ",".join(column_header(c, unit=column_unit(c)) for c in columns)
    np.savetxt(buf, data, fmt="%.17g", delimiter=",", header=header, comments="")
    atomic_write(path, buf.getvalue())


def save_figure(fig, path: Path) -> None:
    """Write a matplotlib figure as PNG, atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : pathlib.Path
        The file to write (never inside the packages).
    """
    check_output_path(path, parameter="path")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    atomic_write(path, buf.getvalue())


# ---------------------------------------------------------------------------------------
# notes and progress of the runs
# ---------------------------------------------------------------------------------------

class step_notes:
    """Collect the toolkit's step warnings as notes (a list of lines) for the output,
    instead of Python warnings on stderr; every other warning goes on as it came."""

    def __enter__(self):
        self._ctx = warnings.catch_warnings(record=True)
        self._log = self._ctx.__enter__()
        warnings.simplefilter("always", StepWarning)
        self.notes: list[str] = []
        return self.notes

    def __exit__(self, *exc):
        self.notes.extend(f"note: {w.message}".replace("dt=", "--dt ") for w in self._log
                          if issubclass(w.category, StepWarning))
        out = self._ctx.__exit__(*exc)
        for w in self._log:  # every other warning goes on as it came
            if not issubclass(w.category, StepWarning):
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        return out


def progress(args):
    """The ``progress`` of a study: None (a bar after a second) on a terminal, False
    otherwise or with ``--no-progress``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    None or False
    """
    return None if args.progress and sys.stderr.isatty() else False
