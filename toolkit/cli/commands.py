"""The ``dither`` command line.

Subcommands (each with ``--help``)::

    dither select       the chosen dither for a tracking rate, with its reasoning
    dither limit-cycle  the predicted friction limit cycle at a rate (exact and DF)
    dither simulate     one reference simulation, written as CSV or NPZ (+ PNG plot)
    dither sweep        a grid or Monte Carlo study on the reference simulator (CSV)
    dither report       the design PDF
    dither calibrate    fit named parameters of an axis file to measured numbers
    dither config       check an axis file (``config check FILE``) or write a starter one
                        (``config template``)

Every subcommand uses the built-in GBT-like model unless ``--config model.toml`` names a
model of the user's. Quantities carry their unit (``--rate 0.3mdeg/s``,
``--amplitude 0.18deg/s``, ``--frequency 30Hz``, ``--duration 40s``); ``--json`` prints
one JSON object (SI values, with a ``units`` map) instead of text.

Exit status: 0 on success, including a decided verdict that no dither is feasible
(``dither select`` then names the conflicting constraints and the options that relax
them; ``--json`` says ``"verdict": "infeasible"``); 2 on bad input (unknown unit or
option, a value out of range, a missing or malformed configuration, an unwritable
output path, ...), with one line on stderr naming the option or key; 1 on any other
failure (a run that diverged, a resource limit, a bug), also one line (``--traceback``
for the details); 130 when interrupted. Warnings and dask logs stay off stderr unless
``--verbose``.

Imports are lazy so that ``dither select`` starts fast: matplotlib only when plotting,
sympy never.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from toolkit.core.units import ANGLE_UNITS, MDEG, SIGNAL_UNITS, UNITS, counted, parse_quantity
from toolkit.core.units import display_units as _user_units
from toolkit.friction.waveforms import PERIODIC_WAVEFORMS, WAVEFORMS

__all__ = ["main", "build_parser", "UsageError"]


class UsageError(Exception):
    """Bad input found by the command line (exit status 2)."""


class _HelpFormatter(argparse.HelpFormatter):
    """Help whose ``{monte_carlo}`` field is the default range of the option's Monte Carlo
    axis, read from :mod:`toolkit.studies.sweeps` when help is printed (so that the defaults have
    one source and a plain command never loads the sweep module)."""

    def _get_help_string(self, action):
        text = super()._get_help_string(action)
        if text and "{monte_carlo}" in text:
            text = text.replace("{monte_carlo}", _monte_carlo_default(action.dest))
        return text


def _monte_carlo_default(dest: str) -> str:
    """The default range of a Monte Carlo axis (``rate_range``, ``mu_range``, ...) as the
    option would be written."""
    from toolkit.studies import sweeps as sweep

    if dest == "rate_range":
        lo, hi = (x / MDEG for x in sweep.RATE_RANGE)
        return f"{lo:g},{hi:g}mdeg/s"
    if dest == "vc_range":
        return f"{sweep.VC_SCALE[0]:g} to {sweep.VC_SCALE[1]:g} x the model's"
    lo, hi = {"mu_range": sweep.MU_RANGE, "a_range": sweep.A_RANGE}[dest]
    return f"{lo:g},{hi:g}"


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2; options must be
    spelled out (no abbreviations, so that ``--a`` never means ``--amplitude``)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        raise UsageError(f"{self.prog}: error: {message}")


# ---------------------------------------------------------------------------------------
# option types
# ---------------------------------------------------------------------------------------

def _quantity(dimension: str, *, minimum: str = "positive"):
    """An argparse type: text with a unit -> SI float, checked against ``minimum``."""

    def parse(text: str) -> float:
        try:
            value = parse_quantity(text, dimension, name="value")
        except ValueError as exc:
            raise argparse.ArgumentTypeError(_strip(str(exc))) from None
        if minimum == "positive" and not value > 0.0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
        if minimum == "nonnegative" and not value >= 0.0:
            raise argparse.ArgumentTypeError(f"must be >= 0, got {text.strip()!r}")
        if dimension in _MAXIMUM and abs(value) > _MAXIMUM[dimension][0]:
            raise argparse.ArgumentTypeError(
                f"must be <= {_MAXIMUM[dimension][1]}, got {text!r}")
        return value

    parse.__name__ = dimension
    return parse


#: largest magnitude a quantity of the command line may have (SI, as written): a rate
#: of 1000 deg/s is over 1000 times the azimuth slew rate of a large wheel-and-track
#: telescope (the GBT's is 0.59 deg/s); far beyond it the friction, 16 orders of
#: magnitude below the drive torques, is lost in rounding and the predictions divide
#: by zero (the GBT-like model's exact predictor fails between 1e15 and 1e18 deg/s).
_MAXIMUM = {"rate": (1000.0 * math.pi / 180.0, "1000deg/s")}


def _strip(msg: str) -> str:
    return msg[len("value: "):] if msg.startswith("value: ") else msg


def _number(*, lo: float | None = None, hi: float | None = None, integer: bool = False):
    """An argparse type: a plain (dimensionless) number, optionally bounded."""

    def parse(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            kind = "an integer" if integer else "a number"
            raise argparse.ArgumentTypeError(f"must be {kind}, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if lo is not None and value < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo:g}, got {text!r}")
        if hi is not None and value > hi:
            raise argparse.ArgumentTypeError(f"must be <= {hi:g}, got {text!r}")
        return value

    parse.__name__ = "integer" if integer else "number"
    return parse


def _values(dimension: str | None, *, minimum: str = "positive", lo=None):
    """An argparse type for a list of values.

    ``a,b,c<unit>`` (a trailing unit applies to the bare numbers before it; each value may
    also carry its own) or ``start:stop:count<unit>`` (evenly spaced, ends included).
    ``dimension`` None for dimensionless lists (mu, a).
    """
    import re

    one = (_quantity(dimension, minimum=minimum) if dimension is not None
           else _number(lo=lo))
    unit_re = re.compile(r"^(.*?\d\.?)\s*([A-Za-z][A-Za-z/\- ]*)$")

    def parse(text: str) -> list[float]:
        text = text.strip()
        unit = ""
        m = unit_re.match(text)
        if dimension is not None and m:
            unit = m.group(2)
        if ":" in text:
            body = text[: len(text) - len(unit)] if unit else text
            parts = body.split(":")
            if len(parts) != 3:
                raise argparse.ArgumentTypeError(
                    f"a range is start:stop:count, got {text!r}")
            try:
                count = int(parts[2])
            except ValueError:
                raise argparse.ArgumentTypeError(
                    f"the count of start:stop:count must be an integer, got {text!r}") from None
            if count < 1:
                raise argparse.ArgumentTypeError(f"the count must be >= 1, got {text!r}")
            start, stop = (one(p + unit) for p in parts[:2])
            if count == 1:
                return [start]
            span = _Span(start, stop, count)
            return list(span) if count <= 10_000 else span  # a long one is checked first
        items = [p.strip() for p in text.split(",")]
        if any(not p for p in items):
            raise argparse.ArgumentTypeError(f"empty value in list {text!r}")
        out = []
        for p in items:
            if dimension is not None and not re.search(r"[A-Za-z]\s*$", p) and unit:
                p = p + unit
            out.append(one(p))
        return out

    parse.__name__ = "list"
    return parse


class _Span(Sequence):
    """``start:stop:count`` as a lazy sequence, so that a count of 1e8 costs nothing
    until the sweep's case limit (``--max-cases``) has been checked."""

    def __init__(self, start: float, stop: float, count: int):
        self.start, self.stop, self.count = start, stop, count

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(self.count))]
        if not -self.count <= k < self.count:
            raise IndexError(k)
        k %= self.count
        return self.start + (self.stop - self.start) * k / (self.count - 1)

    def __repr__(self) -> str:
        return f"{self.start!r}:{self.stop!r}:{self.count}"


def _waveforms(text: str) -> list[str]:
    """An argparse type: a comma-separated list of dither waveforms."""
    items = [w.strip() for w in text.split(",")]
    for w in items:
        if w not in WAVEFORMS:
            raise argparse.ArgumentTypeError(
                f"waveform must be one of {', '.join(WAVEFORMS)}, got {w!r}")
    return items


# ---------------------------------------------------------------------------------------
# paths
# ---------------------------------------------------------------------------------------

def _config_path(text: str) -> Path:
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"no such file {text!r}")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"not a file: {text!r}")
    if not os.access(path, os.R_OK):
        raise argparse.ArgumentTypeError(f"cannot read {text!r} (permission denied)")
    return path


def _output_path(suffixes: tuple[str, ...]):
    """An argparse type: a file path to write, with one of ``suffixes``, in an existing,
    writable folder (checked before any computing)."""

    def parse(text: str) -> Path:
        path = Path(text)
        if suffixes and path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"must end in {' or '.join(suffixes)}, got {text!r}")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r} is a directory, not a file")
        parent = path.parent if str(path.parent) else Path(".")
        if not parent.is_dir():
            raise argparse.ArgumentTypeError(f"folder {str(parent)!r} does not exist")
        if not os.access(parent, os.W_OK):
            raise argparse.ArgumentTypeError(f"folder {str(parent)!r} is not writable")
        return path

    parse.__name__ = "path"
    return parse


def _output_dir(text: str) -> Path:
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a folder")
    base = path if path.exists() else path.parent
    if not base.exists():
        raise argparse.ArgumentTypeError(f"folder {str(base)!r} does not exist")
    if not os.access(base, os.W_OK):
        raise argparse.ArgumentTypeError(f"folder {str(base)!r} is not writable")
    return path


# ---------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------

def _load_model(args):
    """The built-in GBT model, or the user's ``--config``; errors name the file and key."""
    from toolkit.models import telescope

    if getattr(args, "config", None) is None:
        return telescope.gbt()
    prog = f"dither {args.command}: error: --config {args.config}"
    if getattr(args, "action", None) == "check":
        prog = f"dither config check: error: {args.config}"
    from toolkit.core.checks import ParameterError

    try:
        return telescope.from_toml(args.config)
    except ParameterError as exc:  # bad input; any other exception is a program failure
        raise UsageError(f"{prog}: {_one_line(exc)}") from None
    except OSError as exc:
        raise UsageError(f"{prog}: {exc.strerror or exc}") from None


def _check_model_memory(args, samples: int, what: str, extra: float = 0.0) -> None:
    """Refuse, before the model is built, an analysis of it that would exceed the
    memory limit (``--max-memory``): a model's size grows with its structural modes."""
    from toolkit.models.telescope import GBT_TOML
    from toolkit.simulation.resources import check_model_memory

    path = GBT_TOML if getattr(args, "config", None) is None else args.config
    check_model_memory(path, getattr(args, "max_memory", None), samples, what, extra)


def _one_line(exc: BaseException) -> str:
    text = str(exc) if str(exc) else type(exc).__name__
    if isinstance(exc, KeyError) and exc.args:
        text = f"key {exc.args[0]!r}"
    return " ".join(text.split())


# ---------------------------------------------------------------------------------------
# output helpers
# ---------------------------------------------------------------------------------------

def _jsonable(obj):
    """numpy scalars and arrays, dataclasses, tuples -> plain JSON values."""
    import dataclasses

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not f.name.startswith("_")}
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and hasattr(obj, "dtype"):
        return _jsonable(obj.tolist())
    if isinstance(obj, complex):
        return {"real": _jsonable(obj.real), "imag": _jsonable(obj.imag)}
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    return repr(obj)


#: SI unit of the result fields the commands print as JSON, by field name, beside the
#: signals, table columns and statistics of :data:`toolkit.core.units.SIGNAL_UNITS` and the
#: model parameters of :data:`toolkit.models.telescope.SCHEMA` ("1": a ratio or a count)
_FIELD_UNITS = {
    # select: the design, its settings and the averaged system
    "predicted_cross_elevation_error": "rad", "predicted_elevation_error": "rad",
    "wheel_amplitude": "rad/s", "dither_leakage": "rad", "harmonic_leakage": "rad",
    "residual": "rad", "transient": "rad", "margin": "1", "mode_frequency": "Hz",
    "frequencies": "Hz", "amplitudes": "rad/s", "budget": "rad", "min_mode_ratio": "1",
    "samples_per_period": "1", "min_delivery": "1", "transient_time": "s",
    "start_error": "rad", "commanded_amplitude": "rad/s", "wheel_phasor": "rad/s",
    "k": "N m s/rad", "k_o": "N m s/rad", "slow_wheel_rate": "rad/s",
    "linear_band_ratio": "1", "linear_band_limit": "1", "roots": "rad/s",
    "fundamental_ratio": "1",
    # limit-cycle and its critical rate
    "period": "s", "bias": "rad/s", "events_per_period": "1", "sliding_velocity": "rad/s",
    "multipliers_abs": "1", "lower": "rad/s", "upper": "rad/s",
    # simulate, sweep
    "dt_needed": "s", "window": "s", "samples": "1", "cases": "1",
    # the Monte Carlo study
    "n": "1", "n_cycling": "1", "n_quenched": "1", "quenched_fraction": "1",
    "worst_max_el": "rad", "worst_max_xel": "rad", "max_pp_ratio": "1",
    # calibrate, config check
    "evaluations": "1", "wheel_ratio": "1", "coulomb_torque_total": "N m",
    "stiction_torque_total": "N m", "coulomb_torque_per_drive": "N m",
    "stiction_torque_per_drive": "N m", "rate_gain_margin": "1",
    "position_gain_margin": "1", "rate_phase_margin": "deg", "position_phase_margin": "deg",
    "rate_crossover": "Hz", "position_crossover": "Hz", "min_damping": "1",
    "poles": "rad/s",
}


def _json_units(data, own: dict | None = None) -> dict:
    """The ``units`` map of a command's JSON: the SI unit of every number in ``data``
    (nested ones too), by field name; a list of records that carry their own ``unit``
    field is marked so. ``own``: the command's entries, always given, for names whose
    unit differs from the tables' (a limit cycle's angular frequency) or needs a word."""
    from toolkit.core.units import SIGNAL_UNITS
    from toolkit.models.telescope import SCHEMA

    table = {**{k: u for k, (u, _) in SCHEMA.items()}, **SIGNAL_UNITS, **_FIELD_UNITS,
             **(own or {})}
    found: dict = dict(own or {})

    def walk(obj, key):
        if isinstance(obj, dict) and set(obj) == {"real", "imag"}:
            obj = 0.0  # a complex number (see _jsonable)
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


def _emit_json(data: dict, units: dict | None = None) -> None:
    """Print ``data`` as one JSON object, SI values, with a ``units`` map
    (:func:`_json_units`; entries ``data`` already has stay as they are)."""
    data = _jsonable(data)
    data["units"] = {**_json_units(data, units), **data.get("units", {})}
    sys.stdout.write(json.dumps(data, indent=2) + "\n")


def _angle_unit(args) -> str:
    """The unit of printed angles (pointing errors): ``--units``, default mdeg."""
    return getattr(args, "units", None) or "mdeg"


def _units_option(p):
    """``--units``: the unit of printed pointing errors."""
    p.add_argument("--units", choices=ANGLE_UNITS, default="mdeg",
                   help="unit of the printed pointing errors (default mdeg); JSON and CSV "
                   "stay SI")


def _fmt(value: float | None, unit: str, digits: int = 4) -> str:
    if value is None:
        return "-"
    if not math.isfinite(value):
        return f"{value} {unit}"
    return f"{value / UNITS[unit][1]:.{digits}g} {unit}"


class _writing:
    """A write to an output path: an ``OSError`` (read-only folder, full disk, a
    directory in the way) is bad input of ``option``, one line, exit status 2."""

    def __init__(self, args, option: str, path):
        self.prog, self.option, self.path = f"dither {args.command}", option, path

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if exc is not None and isinstance(exc, OSError):
            raise UsageError(f"{self.prog}: error: {self.option}: cannot write "
                             f"{str(self.path)!r}: {exc.strerror or exc}") from None
        return False


def _atomic_save_npz(path: Path, arrays: dict) -> None:
    import io

    import numpy as np

    from toolkit.studies.sweeps import atomic_write

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write(path, buf.getvalue())


def _atomic_save_csv(path: Path, columns: dict) -> None:
    """Columns of equal length as CSV: a header of names with their SI unit
    (``cross_elevation_error [rad]``), floats to 17 significant digits (they read back to
    the same bits), booleans as 0/1."""
    import io

    import numpy as np

    from toolkit.studies.sweeps import atomic_write, column_header

    data = np.column_stack([np.asarray(v, dtype=float) for v in columns.values()])
    buf = io.StringIO()
    header = ",".join(column_header(c, SIGNAL_UNITS.get(c, "")) for c in columns)
    np.savetxt(buf, data, fmt="%.17g", delimiter=",", header=header, comments="")
    atomic_write(path, buf.getvalue())


def _save_figure(fig, path: Path) -> None:
    import io

    from toolkit.studies.sweeps import atomic_write

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    atomic_write(path, buf.getvalue())


# ---------------------------------------------------------------------------------------
# subcommands
# ---------------------------------------------------------------------------------------

def _cmd_select(args) -> int:
    from toolkit.design.selection import select_dither

    _check_model_memory(args, 0, "the design")  # its no-dither check samples no orbit
    model = _load_model(args)
    kw = {"waveform": args.waveform, "choose_waveform": args.choose_waveform,
          "min_mode_ratio": args.min_mode_ratio, "samples_per_period": args.samples_per_period,
          "min_delivery": args.min_delivery}
    if args.margin is not None:
        kw["margin"] = args.margin
    if args.frequency is not None:
        kw["frequencies"] = [args.frequency]
    if args.budget is not None:
        kw["budget"] = args.budget
    if args.sample_rate is not None:
        kw["sample_rate"] = args.sample_rate
    design = select_dither(model, rate=args.rate, **kw)
    data = _jsonable(design)
    averaged = data.get("averaged")
    if isinstance(averaged, dict):  # its scalars; the averaged system stays in Python
        averaged.pop("matrices", None)
    data["verdict"] = design.verdict  # a decided verdict either way: exit status 0
    data["margin"] = design.settings.margin
    if args.json:
        _emit_json(data, {"constraints": "each constraint's own unit field",
                          "conflicts": "each conflict's own unit field"})
        return 0
    ang = _angle_unit(args)
    print(f"tracking at {_fmt(args.rate, 'mdeg/s')}")
    if design.undithered:
        print(f"without dither: {_user_units(design.undithered, ang)}")
    if not design.feasible:
        print("verdict: no feasible dither"
              + (" (none is needed at this rate)" if design.needed is False else ""))
        print(design.table())
        return 0
    print(f"chosen dither: {design.waveform}, {_fmt(design.amplitude, 'deg/s')} at "
          f"{design.frequency:.4g} Hz (commanded, azimuth rate)"
          + (" (not needed at this rate: the design if one is wanted)"
             if design.needed is False else ""))
    print(f"  wheel dither amplitude        {_fmt(design.wheel_amplitude, 'deg/s')}")
    print(f"  predicted max |cross-elev.|   {_fmt(design.predicted_cross_elevation_error, ang)}")
    print(f"  predicted max |elevation|     {_fmt(design.predicted_elevation_error, ang)}")
    print(f"why: {_user_units(design.reason, ang)}")
    print(f"binding constraint: {', '.join(design.binding) or 'none'}; design margin "
          f"{design.settings.margin:g} x on the breakaway bound")
    print(design.table())
    for c in design.constraints:
        print(f"  {c.name}: {_user_units(c.explanation, ang)}")
    for w in design.waveforms:
        print(f"  waveform {w.waveform}: {_user_units(w.explanation, ang)}")
    return 0


def _cmd_limit_cycle(args) -> int:
    from toolkit.analysis.limitcycle import ORBIT_SAMPLES, critical_rate, predict_limit_cycle
    from toolkit.linear.plant import plant_of

    _check_model_memory(args, ORBIT_SAMPLES if args.method != "df" else 0,
                        "the limit-cycle prediction")
    model = _load_model(args)
    plant = plant_of(model)  # the model's matrices: no python-control object needed
    methods = ("exact", "df") if args.method == "both" else (args.method,)
    results = {}
    for m in methods:
        results[m] = predict_limit_cycle(plant, model.friction,
                                         inputs={"rate": args.rate}, method=m)
    crit = None
    if args.critical:
        crit = critical_rate(plant, model.friction, method=methods[0])
    if args.json:
        data = {"rate": args.rate}
        for m, lc in results.items():
            d = _jsonable({k: getattr(lc, k) for k in (
                "exists", "period", "frequency", "amplitude", "peak_to_peak",
                "stuck_fraction", "stable", "reason", "intersections", "events_per_period",
                "sliding_velocity", "sliding_stable", "motion", "notes")})
            d["multipliers_abs"] = [abs(complex(z)) for z in lc.multipliers]
            data[m] = d
        if crit is not None:
            data["critical_rate"] = _jsonable({k: getattr(crit, k) for k in (
                "rate", "lower", "upper", "method", "sliding_stable", "reason")})
        _emit_json(data, {"frequency": "rad/s", "amplitude": "rad/s (wheel)",
                          "peak_to_peak": "each output's own unit, by its name"})
        return 0
    print(f"tracking at {_fmt(args.rate, 'mdeg/s')}")
    for m, lc in results.items():
        name = {"exact": "exact stick-slip orbit", "df": "describing function"}[m]
        if not lc.exists:  # most reasons state the verdict ("no limit cycle: ...")
            why = _user_units(lc.reason.removeprefix("describing function "))
            if not why.startswith("no limit cycle"):
                why = f"no limit cycle found ({why})"
            print(f"{name}: {why}")
            continue
        pp = lc.peak_to_peak
        stable = {True: "stable", False: "unstable", None: "stability undecided"}[lc.stable]
        print(f"{name}: limit cycle, period {lc.period:.4g} s, {stable}")
        for key, label in (("cross_elevation_error", "p-p cross-elevation error"),
                           ("elevation_error", "p-p elevation error")):
            if key in pp:
                print(f"  {label:<28}{_fmt(pp[key], _angle_unit(args))}")
        if m == "exact":
            print(f"  {'stuck fraction':<28}{lc.stuck_fraction:.3f} (of the period)")
        else:
            print(f"  {'wheel-rate amplitude':<28}{_fmt(lc.amplitude, 'mdeg/s')}")
        for note in lc.notes:
            print(f"  note: {note}")
    if crit is not None:
        print(f"critical rate ({crit.method}): {_fmt(crit.rate, 'mdeg/s')}, "
              f"stick-slip below it: {_user_units(crit.reason)}")
    return 0


def _cmd_report(args) -> int:
    try:
        from reports.build import main as build_report
    except ImportError:
        raise UsageError("dither report: error: the report builder (package reports) is not "
                         "part of this installation; run from a checkout of dither-toolkit"
                         ) from None
    from reports.context import LC_SAMPLES

    _check_model_memory(args, LC_SAMPLES, "the design document")
    if args.config is not None:
        _load_model(args)  # a bad configuration is bad input: one line, status 2
    argv = ["--rate", f"{args.rate!r}rad/s"]
    if args.out is not None:
        argv += ["--out", str(args.out.resolve())]
    if args.config is not None:
        argv += ["--config", str(args.config.resolve())]
    if args.quick:
        argv.append("--quick")
    if args.no_cache:
        argv.append("--no-cache")
    if args.max_memory is not None:
        argv += ["--max-memory", f"{args.max_memory!r}"]
    try:  # the entry point of `make report`, in this process
        status = build_report(argv)
    except SystemExit as exc:  # its bad input (status 2), said on stderr already
        status = exc.code
    return status if status in (0, 2) else 1


def _cmd_simulate(args) -> int:
    import numpy as np

    from toolkit.studies.sweeps import window_statistics

    model = _load_model(args)
    dither = None
    if args.amplitude > 0.0:
        from toolkit.friction.dither import Dither

        dither = Dither(args.amplitude, args.frequency, waveform=args.waveform,
                        ramp=args.ramp, seed=args.seed)
    from toolkit.simulation.steps import resolving_step

    inputs = {"rate": args.rate} if dither is None else {"rate": args.rate, "dither": dither}
    need, rule = resolving_step(model.plant, model.friction, inputs)
    note = None
    if args.dt is None:
        dt, how = need, f"chosen to resolve the dither: {rule}" if dither else rule
    else:
        dt, how = args.dt, "given by --dt"
        if dither is not None and args.dt > need * (1.0 + 1e-9):
            note = (f"note: --dt {_fmt(args.dt, 'ms')} cannot resolve the dither; it needs "
                    f"--dt {need * 1e3:.4g}ms or less ({rule}); leave --dt out to use it")
    import warnings

    from toolkit.simulation.steps import StepWarning
    with warnings.catch_warnings():  # said once, as the note below
        warnings.simplefilter("ignore", StepWarning)
        res = model.track(args.rate, dither=dither, duration=args.duration, dt=dt,
                          start=args.start, max_memory=args.max_memory)
    names = list(res.outputs)
    columns = {"t": np.asarray(res.t)}
    for name in names:
        columns[name] = np.asarray(res[name])
    for extra in ("velocity", "friction", "applied", "stuck"):
        if extra not in columns:
            columns[extra] = np.asarray(getattr(res, extra))
    columns["dt"] = np.full(len(columns["t"]), float(res.dt))  # the step, in every row
    if args.out is not None:
        with _writing(args, "--out", args.out):
            if args.out.suffix.lower() == ".npz":
                _atomic_save_npz(args.out, columns)
            else:
                _atomic_save_csv(args.out, columns)
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        fig = _plot_run(res, model, args, dither)
        with _writing(args, "--plot", args.plot):
            _save_figure(fig, args.plot)
    t0, t1 = args.window
    summary = {
        "rate": args.rate, "amplitude": args.amplitude, "frequency": args.frequency,
        "waveform": args.waveform, "duration": args.duration, "dt": float(res.dt),
        "dt_rule": how, "dt_needed": need, "dt_note": note,
        "window": [t0, t1],
        **window_statistics(res, t0, t1),
        "start": args.start,
        "samples": int(len(columns["t"])),
        "out": None if args.out is None else str(args.out),
        "plot": None if args.plot is None else str(args.plot),
    }
    if args.json:
        _emit_json(summary)
        return 0
    dith = ("no dither" if dither is None else
            f"{args.waveform} dither {_fmt(args.amplitude, 'deg/s')} at {args.frequency:g} Hz")
    print(f"tracking at {_fmt(args.rate, 'mdeg/s')}, {dith}, {args.duration:g} s at "
          f"dt = {res.dt * 1e3:.4g} ms ({how})")
    if note:
        print(note)
    print(f"window {t0:g}-{t1:g} s:")
    ang = _angle_unit(args)
    print(f"  max |elevation error|        {_fmt(summary['max_el'], ang)}")
    print(f"  max |cross-elevation error|  {_fmt(summary['max_xel'], ang)}")
    print(f"  p-p cross-elevation error    {_fmt(summary['pp_xel'], ang)}")
    print(f"  stuck fraction               {summary['stuck_fraction']:.3f} (of the steps)")
    print(f"  longest stuck stretch        {1e3 * summary['max_stuck_time']:.4g} ms")
    if args.out is not None:
        print(f"wrote {args.out} ({counted(summary['samples'], 'sample')})")
    if args.plot is not None:
        print(f"wrote {args.plot}")
    return 0


def _plot_run(res, model, args, dither):
    """The figure of ``dither simulate --plot``: pointing errors (in ``--units``), wheel
    rate and friction torque against time, titled with the axis and the run."""
    import numpy as np
    from matplotlib.figure import Figure

    ang = _angle_unit(args)
    af = UNITS[ang][1]
    fig = Figure(figsize=(8, 7.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    t = np.asarray(res.t)
    ax = axes[0]
    ax.plot(t, np.asarray(res["cross_elevation_error"]) / af, label="cross-elevation")
    ax.plot(t, np.asarray(res["elevation_error"]) / af, label="elevation")
    ax.set_ylabel(f"pointing error [{ang}]")
    ax.legend(loc="upper right")
    axes[1].plot(t, np.asarray(res.velocity) / MDEG, color="C2")
    axes[1].set_ylabel("wheel rate [mdeg/s]")
    axes[2].plot(t, np.asarray(res.friction) / 1e3, color="C3")
    axes[2].set_ylabel("friction torque,\nall wheels [kN m]")
    axes[2].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    dith = ("no dither" if dither is None else
            f"{args.waveform} dither {_fmt(args.amplitude, 'deg/s')} at {args.frequency:g} Hz")
    fig.suptitle(f"{model.name}: tracking at {_fmt(args.rate, 'mdeg/s')}, {dith}, "
                 f"step {res.dt * 1e3:.4g} ms")
    return fig


#: the tracking-rate and friction axes of ``dither sweep``, each a grid list (``--mu``) and
#: a Monte Carlo range (``--mu-range``): name, dimension (None: a plain number), lower
#: bound of a plain number, what a list holds, what one value is, an example list
_SWEEP_AXES = (
    ("rate", "rate", None, "tracking rates", "tracking rate", "0.1,0.3mdeg/s"),
    ("mu", None, 0.0, "friction coefficients", "friction coefficient mu", "0.0012:0.002:3"),
    ("a", None, 1.0, "stiction ratios Ts/Tc", "stiction ratio Ts/Tc", "1.2,1.3"),
    ("vc", "rate", None, "wheel-rate thresholds", "wheel-rate threshold vc", "0.67mdeg/s"),
)
#: their names
_SWEEP_AXIS_NAMES = tuple(axis[0] for axis in _SWEEP_AXES)


def _sweep_grid(args) -> dict | None:
    """The grid of ``dither sweep`` (None for a Monte Carlo study), checked before any
    model is loaded."""
    if args.monte_carlo is not None:
        for axis in _SWEEP_AXIS_NAMES:
            if getattr(args, axis) is not None:
                raise UsageError(f"dither sweep: error: --{axis} is a grid axis; with "
                                 f"--monte-carlo use --{axis}-range LO,HI")
        if args.amplitude is None or len(args.amplitude) != 1 or args.amplitude[0] <= 0:
            raise UsageError("dither sweep: error: --monte-carlo needs one --amplitude > 0 "
                             "(the dither under test)")
        if args.frequency is not None and len(args.frequency) != 1:
            raise UsageError("dither sweep: error: --monte-carlo takes one --frequency")
        if args.waveform is not None and len(args.waveform) != 1:
            raise UsageError("dither sweep: error: --monte-carlo takes one --waveform")
        return None
    for axis in _SWEEP_AXIS_NAMES:
        if getattr(args, f"{axis}_range") is not None:
            raise UsageError(f"dither sweep: error: --{axis}-range needs --monte-carlo N")
    grid = {}
    for axis in ("amplitude", "frequency", *_SWEEP_AXIS_NAMES):
        value = getattr(args, axis)
        if value is not None:
            grid[axis] = value
    if not grid:
        raise UsageError("dither sweep: error: give at least one axis to sweep "
                         "(--amplitude, --frequency, --rate, --mu, --a or --vc), "
                         "or --monte-carlo N")
    if args.waveform is not None:
        grid["waveform"] = args.waveform
    return grid


def _cmd_sweep(args) -> int:
    from toolkit.studies import sweeps as sw

    grid = _sweep_grid(args)
    executor = None
    if args.scheduler is not None:
        executor = _dask_client(args.scheduler)
    try:
        model = _load_model(args)
        if grid is None:
            return _monte_carlo(args, model, executor)
        with _step_notes() as notes:
            table = sw.sweep(model, grid, executor=executor, cache_dir=args.cache,
                             progress=_progress(args), duration=args.duration,
                             dt=args.dt, window=tuple(args.window), ramp=args.ramp,
                             workers=args.workers, max_cases=args.max_cases,
                             max_memory=args.max_memory)
    finally:
        if executor is not None:
            executor.close()
    if args.out is not None:
        with _writing(args, "--out", args.out):
            table.to_csv(args.out)
    if args.json:
        _emit_json({"cases": len(table), "columns": list(table.columns), "units": table.units,
                    "rows": table.rows, "out": None if args.out is None else str(args.out),
                    "dt_notes": notes})
        return 0
    for line in notes:
        print(line)
    _print_table(table, angle=_angle_unit(args))
    if args.out is not None:
        print(f"wrote {args.out} ({counted(len(table), 'case')})")
    return 0


class _step_notes:
    """Collect the toolkit's step warnings as notes (a list of lines) for the output,
    instead of Python warnings on stderr."""

    def __enter__(self):
        import warnings

        self._ctx = warnings.catch_warnings(record=True)
        self._log = self._ctx.__enter__()
        from toolkit.simulation.steps import StepWarning
        warnings.simplefilter("always", StepWarning)
        self.notes: list[str] = []
        return self.notes

    def __exit__(self, *exc):
        import warnings

        from toolkit.simulation.steps import StepWarning
        self.notes.extend(f"note: {w.message}".replace("dt=", "--dt ") for w in self._log
                          if issubclass(w.category, StepWarning))
        out = self._ctx.__exit__(*exc)
        for w in self._log:  # every other warning goes on as it came
            if not issubclass(w.category, StepWarning):
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        return out


def _progress(args):
    """None (a bar after a second) on a terminal, False otherwise or with --no-progress."""
    return None if args.progress and sys.stderr.isatty() else False


def _print_table(table, limit: int = 40, angle: str = "mdeg") -> None:
    heads = ["amplitude", "frequency", "rate", "mu", "a", "vc", "dt", "max_el", "max_xel",
             "pp_xel", "stuck", "max_stuck"]
    units = ["deg/s", "Hz", "mdeg/s", "1", "1", "mdeg/s", "ms", angle, angle, angle,
             "fraction", "ms"]
    af = UNITS[angle][1]
    print("  ".join(f"{h:>10}" for h in heads))
    print("  ".join(f"{u:>10}" for u in units))
    shown = table.rows if len(table) <= limit else table.rows[:limit]
    for row in shown:
        cells = [row["amplitude"] / UNITS["deg/s"][1], row["frequency"], row["rate"] / MDEG,
                 row["mu"], row["a"], row["vc"] / MDEG, 1e3 * row["dt"], row["max_el"] / af,
                 row["max_xel"] / af, row["pp_xel"] / af, row["stuck_fraction"],
                 1e3 * row["max_stuck_time"]]
        print("  ".join("         -" if c is None else f"{c:>10.4g}" for c in cells))
    if len(shown) < len(table):
        print(f"... {counted(len(table) - len(shown), 'more case')} (all of them with --out "
              f"FILE.csv)")


def _monte_carlo(args, model, executor) -> int:
    from toolkit.friction.dither import Dither
    from toolkit.studies import sweeps as sw

    amp = args.amplitude[0]
    freq = args.frequency[0] if args.frequency else 30.0

    dither = Dither(amp, freq, waveform=(args.waveform or ["sine"])[0], ramp=args.ramp,
                    seed=args.seed)
    kw = {}
    for axis in _SWEEP_AXIS_NAMES:
        rng = getattr(args, f"{axis}_range")
        if rng is not None:
            kw[f"{axis}_range"] = tuple(rng)
    with _step_notes() as notes:
        result = sw.robustness(model, dither, n=args.monte_carlo, seed=args.seed,
                               executor=executor, cache_dir=args.cache,
                               progress=_progress(args),
                               duration=args.duration, dt=args.dt, window=tuple(args.window),
                               workers=args.workers, max_cases=args.max_cases,
                               max_memory=args.max_memory, **kw)
    if args.out is not None:
        with _writing(args, "--out", args.out):
            result.table.to_csv(args.out)
    summary = result.summary()
    if args.json:
        summary["out"] = None if args.out is None else str(args.out)
        summary["dt_notes"] = notes
        _emit_json(summary, result.table.units)  # the worst case is a row of the table
        return 0
    for line in notes:
        print(line)
    print(result.describe(angle_unit=_angle_unit(args)))
    if args.out is not None:
        print(f"wrote {args.out} ({counted(len(result.table), 'case')})")
    return 0


def _dask_client(address: str):
    try:
        from dask.distributed import Client

        if not _VERBOSE[0]:
            _quiet_logs()  # again: importing distributed set its loggers' own levels
    except ImportError:
        raise UsageError("dither sweep: error: --scheduler: dask.distributed is not installed "
                         "(pip install 'dither-toolkit[dask]')") from None
    try:
        return Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(f"dither sweep: error: --scheduler: cannot connect to {address!r}: "
                         f"{_one_line(exc)}") from None


def _cmd_calibrate(args) -> int:
    from toolkit.calibration import fitting as cal
    from toolkit.models.axisfile import format_value
    from toolkit.models.telescope import GBT_TOML, SCHEMA

    out = args.out
    if out.resolve() == GBT_TOML.resolve():
        raise UsageError("dither calibrate: error: --out: the built-in model file is never "
                         "written; choose another file")
    if args.config is not None and out.resolve() == args.config.resolve():
        raise UsageError(f"dither calibrate: error: --out: {str(out)!r} is the --config "
                         f"file itself; write the calibration to another file")
    if out.exists() and not args.force:
        raise UsageError(f"dither calibrate: error: --out: {str(out)!r} exists; choose "
                         f"another name or add --force")
    from toolkit.core.checks import ParameterError

    try:
        free, targets, settings, name = cal.read_targets(args.targets)
    except ParameterError as exc:
        raise UsageError(f"dither calibrate: error: --targets {args.targets}: "
                         f"{_one_line(exc)}") from None
    model = _load_model(args)
    if not args.json:
        print(f"calibrating {model.name} ({args.config or 'built-in'}): "
              f"{counted(len(free), 'parameter')}, {counted(len(targets), 'target')}")
        sys.stdout.flush()
    try:
        result = cal.fit(model, free, targets, settings, verbose=args.verbose)
    except ParameterError as exc:
        raise UsageError(f"dither calibrate: error: --targets {args.targets}: "
                         f"{_one_line(exc)}") from None
    source = f"dither calibrate --targets {Path(args.targets).name}"
    cal.write_calibrated(result, out, base=args.config, name=name, source=source)
    if args.json:
        _emit_json({"name": result.model.name, "values": result.values,
                    "targets": [{"target": t.describe(), "quantity": t.quantity,
                                 "unit": cal.QUANTITIES[t.quantity][0], "value": t.value,
                                 "before": b, "after": a, "met": t.met(a)}
                                for t, b, a in zip(result.targets, result.before,
                                                   result.after, strict=True)],
                    "met": result.met, "evaluations": result.evaluations,
                    "out": str(out)})
        return 0
    print(f"fitted ({counted(result.evaluations, 'model')} evaluated):")
    for k, v in result.values.items():
        unit = SCHEMA[k][0]
        print(f"  {k:<26} {format_value(model.params[k].value, unit)} -> "
              f"{format_value(v, unit)}")
    print("targets:")
    for line in result.lines(_angle_unit(args)):
        print(f"  {line}")
    if not result.met:
        print("  some targets are not met: widen the bounds, free another parameter, or "
              "check the measurement")
    print(f"wrote {out} (check it with: dither config check {out})")
    return 0


def _cmd_config_check(args) -> int:
    from toolkit.models.axisfile import DESCRIPTIONS, format_value

    args.config = args.file
    model = _load_model(args)
    rows = model.parameter_rows()
    m = model.margins()
    tc, ts = model.pinion_friction
    if args.json:
        _emit_json({
            "name": model.name, "file": str(args.file), "parameters": [
                {**{k: r[k] for k in ("name", "value", "unit", "coordinate", "provenance",
                                      "note")},
                 "origin": model.params[r["name"]].origin,
                 "given": model.params[r["name"]].given} for r in rows],
            "wheel_ratio": model.wheel_ratio, "coulomb_torque_total": model.friction.Tc,
            "stiction_torque_total": model.friction.Ts, "coulomb_torque_per_drive": tc,
            "stiction_torque_per_drive": ts, "margins": m},
            {"value": "the unit of each row", "margins.*_gain_margin": "1",  # as before
             "margins.*_phase_margin": "deg", "margins.*_crossover": "Hz",
             "margins.poles": "rad/s"})
        return 0
    print(f"axis: {model.name}  ({args.file})")
    if model.description:
        print(f"  {model.description}")
    head = f"{'parameter':<26} {'value':<34} {'provenance':<11} {'from':<22} as written"
    print(head)
    print("-" * len(head))
    for r in rows:
        p = model.params[r["name"]]
        given = "" if p.origin.startswith("base ") else p.given
        print(f"{r['name']:<26} {format_value(r['value'], r['unit']):<34} "
              f"{r['provenance']:<11} {p.origin:<22} {given}")
    if args.verbose:
        print()
        for r in rows:
            print(f"{r['name']}: {DESCRIPTIONS[r['name']]}; {r['note']}")
    print()
    print(f"derived: wheel ratio {model.wheel_ratio:.4g} (wheel rate per azimuth rate); "
          f"friction, all wheels, Tc = {model.friction.Tc:.4g} N m, Ts = "
          f"{model.friction.Ts:.4g} N m; per drive at the pinion Tc = {tc:.4g} N m, "
          f"Ts = {ts:.4g} N m")
    print(f"linear loop (friction removed): {'stable' if m.stable else 'UNSTABLE'}, "
          f"lowest closed-loop damping ratio {m.min_damping:.3g}")
    for loop, gm, pm, fc in (("rate", m.rate_gain_margin, m.rate_phase_margin,
                              m.rate_crossover),
                             ("position", m.position_gain_margin, m.position_phase_margin,
                              m.position_crossover)):
        gm_text = ("inf (the phase never reaches -180 deg)" if not math.isfinite(gm)
                   else f"{gm:.3g} ({20 * math.log10(gm):.1f} dB)")
        print(f"  {loop + ' loop:':<15}gain margin {gm_text}, phase margin {pm:.1f} deg, "
              f"crossover {fc:.3g} Hz")
    return 0


def _cmd_config_template(args) -> int:
    from toolkit.models.axisfile import template
    from toolkit.studies.sweeps import atomic_write

    text = template()
    if args.out is None:
        sys.stdout.write(text)
        return 0
    if args.out.exists() and not args.force:
        raise UsageError(f"dither config template: error: --out: {str(args.out)!r} exists; "
                         f"choose another name or add --force")
    atomic_write(args.out, text.encode())
    print(f"wrote {args.out} (check it with: dither config check {args.out})")
    return 0


# ---------------------------------------------------------------------------------------
# the parser
# ---------------------------------------------------------------------------------------

#: subcommands whose implementation is wired in; the others are not offered
_COMMANDS = ("select", "limit-cycle", "simulate", "sweep", "report", "calibrate", "config")


def _max_memory_option(p):
    p.add_argument("--max-memory", type=_size, metavar="SIZE",
                   help="memory the runs may take, e.g. 4GiB (default: half of what is "
                   "available); a larger run is refused before it starts")


def _size(text: str) -> float:
    from toolkit.simulation.resources import parse_bytes

    try:
        return parse_bytes(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _common(p, *, json_: bool = True):
    p.add_argument("--config", type=_config_path, metavar="MODEL.toml",
                   help="telescope model file (default: the built-in GBT-like model)")
    if json_:
        p.add_argument("--json", action="store_true", help="print machine-readable JSON")


def _subcommand(sub, name: str, help_: str, description: str, *, json_: bool = True):
    """A subcommand's parser with the options every one takes (:func:`_common`)."""
    p = sub.add_parser(name, help=help_, description=description,
                       formatter_class=_HelpFormatter)
    _common(p, json_=json_)
    return p


def _rate_option(p):
    """``--rate``: one azimuth tracking rate, default the paper's 0.3 mdeg/s."""
    p.add_argument("--rate", type=_quantity("rate"), default=0.3 * MDEG, metavar="RATE",
                   help="azimuth tracking rate, e.g. 0.3mdeg/s (default)")


def _run_options(p, *, window: bool = True):
    p.add_argument("--duration", type=_quantity("time"), default=40.0, metavar="T",
                   help="simulated time, e.g. 40s (default 40s)")
    p.add_argument("--dt", type=_quantity("time"), default=None, metavar="DT",
                   help="simulation step, e.g. 1ms (default: 1ms without dither, else a step "
                   "that resolves the dither, toolkit.simulation.steps)")
    if window:
        p.add_argument("--window", type=_quantity("time", minimum="nonnegative"), nargs=2,
                       default=[35.0, 40.0], metavar=("T0", "T1"),
                       help="window of the statistics, e.g. 35s 40s (default, the paper's)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``dither`` (subcommands as wired in)."""
    from toolkit import __version__

    parser = _Parser(prog="dither", description="Dither against dry-friction limit cycles "
                     "of wheel-and-track telescopes (Gawronski & Parvin 1997).")
    parser.add_argument("--version", action="version", version=f"dither-toolkit {__version__}")
    parser.add_argument("--traceback", action="store_true",
                        help="show the Python traceback of an internal failure")
    parser.add_argument("--verbose", action="store_true",
                        help="show warnings and the logs of dask.distributed on stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    if "select" in _COMMANDS:
        p = _subcommand(sub, "select", "the chosen dither and its reasoning",
                        "Choose the dither amplitude and frequency for a tracking rate from "
                        "linear analysis (no simulation), and print the constraints that bound "
                        "the choice.")
        _rate_option(p)
        p.add_argument("--waveform", choices=PERIODIC_WAVEFORMS, default="sine",
                       help="dither waveform (default sine)")
        p.add_argument("--choose-waveform", action="store_true",
                       help="compare sine, triangle, square and gaussian and pick the best")
        p.add_argument("--frequency", type=_quantity("frequency"), metavar="F",
                       help="fix the dither frequency, e.g. 30Hz (default: searched)")
        p.add_argument("--budget", type=_quantity("angle"), metavar="ERR",
                       help="pointing budget on the max errors, e.g. 0.1mdeg or 0.5arcsec")
        p.add_argument("--sample-rate", type=_quantity("frequency"), metavar="FS",
                       help="controller sample rate, e.g. 200Hz (default: the model's)")
        p.add_argument("--min-mode-ratio", type=_number(lo=1.0), default=3.0, metavar="R",
                       help="dither frequency over the highest structural mode (default 3)")
        p.add_argument("--samples-per-period", type=_number(lo=2.0), default=10.0,
                       metavar="N", help="controller samples per dither period (default 10)")
        p.add_argument("--margin", type=_number(lo=1.0), metavar="M",
                       help="design margin: factor >= 1 on the breakaway bound (default "
                       "toolkit.design.selection.MARGIN, 1.5)")
        p.add_argument("--min-delivery", type=_number(lo=0.0), default=0.1, metavar="R",
                       help="smallest delivery of the dither to the wheel, relative to the "
                       "lowest admissible frequencies (default 0.1)")
        _max_memory_option(p)
        _units_option(p)
        p.set_defaults(func=_cmd_select)

    if "limit-cycle" in _COMMANDS:
        p = _subcommand(sub, "limit-cycle", "the predicted limit cycle at a rate",
                        "Predict the friction limit cycle of the undithered axis at a tracking "
                        "rate: the exact stick-slip orbit and the describing-function estimate.")
        _rate_option(p)
        p.add_argument("--method", choices=("exact", "df", "both"), default="both",
                       help="prediction method (default both)")
        p.add_argument("--critical", action="store_true",
                       help="also find the critical rate below which stick-slip appears")
        _max_memory_option(p)
        _units_option(p)
        p.set_defaults(func=_cmd_limit_cycle)

    if "simulate" in _COMMANDS:
        p = _subcommand(sub, "simulate", "one reference simulation, CSV or NPZ, PNG plot",
                        "Run the reference simulator (raw friction law, paper eq. 1-7) on the "
                        "model tracking at a constant rate, with or without dither; print window "
                        "statistics and write the run.")
        _rate_option(p)
        p.add_argument("--amplitude", type=_quantity("rate", minimum="nonnegative"),
                       default=0.0, metavar="AMP",
                       help="commanded dither amplitude, e.g. 0.18deg/s (default 0: none)")
        p.add_argument("--frequency", type=_quantity("frequency"), default=30.0, metavar="F",
                       help="dither frequency, e.g. 30Hz (default)")
        p.add_argument("--waveform", choices=WAVEFORMS,
                       default="sine", help="dither waveform (default sine)")
        p.add_argument("--ramp", type=_quantity("time", minimum="nonnegative"), default=0.0,
                       metavar="T", help="ramp-in time of the dither, e.g. 2s (default 0s)")
        p.add_argument("--seed", type=_number(lo=0, integer=True), default=0,
                       help="seed of a gaussian dither (default 0)")
        p.add_argument("--start", choices=("rest", "steady"), default="rest",
                       help="initial state: at rest on the commanded angle (default, as in "
                       "the paper) or in steady sliding")
        _run_options(p)
        p.add_argument("--out", type=_output_path((".csv", ".npz")), metavar="FILE",
                       help="write the run: .csv or .npz (t, every output, velocity, "
                       "friction, applied, stuck; SI)")
        p.add_argument("--plot", type=_output_path((".png",)), metavar="FILE.png",
                       help="draw the run to a PNG file")
        _max_memory_option(p)
        _units_option(p)
        p.set_defaults(func=_cmd_simulate)

    if "sweep" in _COMMANDS:
        p = _subcommand(sub, "sweep", "grid or Monte Carlo study, CSV",
                        "Run the reference simulator over a grid of dither amplitude x frequency "
                        "x tracking rate x friction (mu, a, vc), or a seeded Monte Carlo "
                        "robustness study of one dither over friction uncertainty and tracking "
                        "rate. Lists: a,b,c<unit> or start:stop:count<unit>, e.g. --amplitude "
                        "0:0.3:7deg/s.")
        p.add_argument("--amplitude", type=_values("rate", minimum="nonnegative"),
                       metavar="LIST", help="dither amplitudes, e.g. 0,0.1,0.18deg/s")
        p.add_argument("--frequency", type=_values("frequency"), metavar="LIST",
                       help="dither frequencies, e.g. 20,30,40Hz")
        p.add_argument("--waveform", type=_waveforms, metavar="LIST",
                       help="dither waveforms, e.g. sine,square (default sine; one with "
                       "--monte-carlo)")
        for name, dimension, lo, values, _, example in _SWEEP_AXES:
            p.add_argument(f"--{name}", type=_values(dimension, lo=lo), metavar="LIST",
                           help=f"{values}, e.g. {example}")
        p.add_argument("--monte-carlo", type=_number(lo=1, integer=True), metavar="N",
                       help="Monte Carlo robustness of the dither --amplitude/--frequency "
                       "over N random friction and rate cases")
        for name, dimension, lo, _, one, _ in _SWEEP_AXES:
            p.add_argument(f"--{name}-range", type=_values(dimension, lo=lo), metavar="LO,HI",
                           help=f"Monte Carlo range of the {one} (default {{monte_carlo}})")
        p.add_argument("--seed", type=_number(lo=0, integer=True), default=0,
                       help="seed of the Monte Carlo draw and of a gaussian dither (default 0)")
        p.add_argument("--ramp", type=_quantity("time", minimum="nonnegative"), default=0.0,
                       metavar="T", help="ramp-in time of the dither (default 0s)")
        _run_options(p)
        p.add_argument("--workers", type=_number(lo=1, integer=True), default=2,
                       help="local worker processes (default 2)")
        p.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on a dask.distributed scheduler, e.g. tcp://127.0.0.1:8786")
        p.add_argument("--cache", type=_output_dir, metavar="DIR",
                       help="cache finished cases here; a rerun resumes without recomputing")
        p.add_argument("--no-progress", dest="progress", action="store_false",
                       help="no progress bar")
        p.add_argument("--max-cases", type=_number(lo=1, integer=True), metavar="N",
                       help="largest number of simulation runs (default 100000); a larger "
                       "study is refused before it starts")
        _max_memory_option(p)
        p.add_argument("--out", type=_output_path((".csv",)), metavar="FILE.csv",
                       help="write the table as CSV (SI units)")
        _units_option(p)
        p.set_defaults(func=_cmd_sweep)

    if "report" in _COMMANDS:
        p = _subcommand(sub, "report", "the design PDF",
                        "Build the dither design document (PDF) for the model: verdict, chosen "
                        "dither, predictions against simulation.", json_=False)
        p.add_argument("--out", type=_output_dir, metavar="DIR",
                       help="output folder (default reports/out of the checkout)")
        _rate_option(p)
        p.add_argument("--quick", action="store_true",
                       help="shortened runs and sweeps (a draft; marked in the document)")
        p.add_argument("--no-cache", action="store_true", help="recompute every simulation")
        _max_memory_option(p)
        p.set_defaults(func=_cmd_report)

    if "calibrate" in _COMMANDS:
        p = _subcommand(sub, "calibrate", "fit an axis file's parameters to measurements",
                        "Fit the parameters named in a targets file (with bounds) to the "
                        "measured numbers it lists (peak-to-peak cross-elevation error at a "
                        "rate, stick-slip onset rate, breakaway torque, rate-loop bandwidth, "
                        "...), and write a new axis file on the --config file whose fitted "
                        "parameters are marked calibrated.")
        p.add_argument("--targets", type=_config_path, required=True, metavar="TARGETS.toml",
                       help="the parameters to fit and the measured numbers")
        p.add_argument("--out", type=_output_path((".toml",)), required=True,
                       metavar="FILE.toml", help="the calibrated axis file to write")
        p.add_argument("--force", action="store_true", help="overwrite an existing --out")
        p.add_argument("--verbose", action="store_true", help="print every model evaluated")
        _units_option(p)
        p.set_defaults(func=_cmd_calibrate)

    if "config" in _COMMANDS:
        p = sub.add_parser("config", help="check an axis file or write a starter one",
                           description="Axis files: check one (the resolved parameters with "
                           "units, provenance and origin, and the linear loop's stability "
                           "and margins) or write an annotated starter file.")
        csub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
        c = csub.add_parser("check", help="print the resolved parameters and the margins",
                            description="Read an axis file (and its base), print every "
                            "parameter with its unit, provenance and where it came from, "
                            "and the friction-free loop's stability and margins.")
        c.add_argument("file", type=_config_path, metavar="FILE.toml", help="the axis file")
        c.add_argument("--verbose", action="store_true",
                       help="also print what each parameter is and its source or reason")
        c.add_argument("--json", action="store_true", help="print machine-readable JSON")
        c.set_defaults(func=_cmd_config_check)
        t = csub.add_parser("template", help="write an annotated starter axis file",
                            description="Write a starter axis file on the built-in base: "
                            "every parameter listed, commented out, with its unit.")
        t.add_argument("--out", type=_output_path((".toml",)), metavar="FILE.toml",
                       help="write here (default: print to the terminal)")
        t.add_argument("--force", action="store_true", help="overwrite an existing --out")
        t.set_defaults(func=_cmd_config_template)
    return parser


def _check_ranges(args) -> None:
    for name in (f"{axis}_range" for axis in _SWEEP_AXIS_NAMES):
        rng = getattr(args, name, None)
        if rng is not None and (len(rng) != 2 or not rng[0] <= rng[1]):
            raise UsageError(f"dither {args.command}: error: --{name.replace('_', '-')}: "
                             f"give LO,HI with LO <= HI, got {rng}")
    dt, duration = getattr(args, "dt", None), getattr(args, "duration", None)
    if dt is not None and duration is not None and not dt < duration:
        raise UsageError(f"dither {args.command}: error: --dt: must be < --duration "
                         f"({duration:g} s), got {dt:g} s")
    window = getattr(args, "window", None)
    if window is not None:
        t0, t1 = window
        if not (t0 < t1 <= args.duration):
            raise UsageError(f"dither {args.command}: error: --window: need T0 < T1 <= "
                             f"--duration ({args.duration:g} s), got {t0:g} s {t1:g} s")


#: the toolkit's parameter names (ParameterError.parameter, base name) -> the option
#: of the command line that sets them
_PARAM_OPTIONS = {
    "inputs['dither']": "--frequency", "inputs['rate']": "--rate",
    "frequency": "--frequency", "frequencies": "--frequency", "amplitude": "--amplitude",
    "budget": "--budget", "sample_rate": "--sample-rate",
    "samples_per_period": "--samples-per-period", "min_mode_ratio": "--min-mode-ratio",
    "rate": "--rate", "duration": "--duration", "dt": "--dt", "window": "--window",
    "t_start": "--window", "t_end": "--window", "ramp": "--ramp", "seed": "--seed",
    "mu": "--mu", "a": "--a", "vc": "--vc", "waveform": "--waveform",
    "n": "--monte-carlo", "workers": "--workers", "cache_dir": "--cache",
    "rate_range": "--rate-range", "mu_range": "--mu-range", "a_range": "--a-range",
    "vc_range": "--vc-range", "max_cases": "--max-cases", "max_memory": "--max-memory",
    "grid": "--amplitude/--frequency/--waveform/--rate/--mu/--a/--vc",
    "margin": "--margin", "min_delivery": "--min-delivery", "config": "--config",
}


def _option_for(exc) -> str | None:
    """The command-line option that a :class:`ParameterError` is about, if any: looked
    up by the parameter's API name (``exc.parameter``, then its base name)."""
    parameter = getattr(exc, "parameter", None)
    if parameter is None:
        return None
    return _PARAM_OPTIONS.get(parameter) or _PARAM_OPTIONS.get(exc.name)


#: options that take two values
_PAIR_OPTIONS = ("--window",)


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--rate -0.3mdeg/s`` -> ``--rate=-0.3mdeg/s``, so that a negative quantity is read
    as the option's value (and then rejected with a clear reason) instead of as an
    unknown option."""
    import re

    negative = re.compile(r"^-(\d|\.\d)")
    out: list[str] = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if tok in _PAIR_OPTIONS and i + 2 < len(argv) + 1:
            # a pair cannot take --opt=value; a leading space keeps argparse from taking
            # a negative value for an option (the value's parser strips it)
            out.append(tok)
            out.extend(f" {a}" if negative.match(a) else a for a in argv[i + 1:i + 3])
            i += 3
            continue
        if (tok.startswith("--") and "=" not in tok and i + 1 < len(argv)
                and negative.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``dither`` console script; returns the exit status.

    Exit status 2 for bad input (a :class:`UsageError` of the command line, or a
    :class:`~toolkit.errors.ParameterError` of the toolkit's input checks, reported
    with the option it belongs to); 1 for every other failure (a simulation that
    diverged, an exhausted resource, a bug), in one line unless ``--traceback``; 130
    when interrupted. Warnings and the logs of dask.distributed stay off stderr unless
    ``--verbose``; the cache's reports of damaged records are always shown, one line
    each.
    """
    import warnings

    from toolkit.core.checks import ParameterError

    argv = _join_negative_values(sys.argv[1:] if argv is None else list(argv))
    show_tb = "--traceback" in argv
    verbose = "--verbose" in argv
    _VERBOSE[0] = verbose
    prog = f"dither {argv[0]}" if argv and not argv[0].startswith("-") else "dither"
    with warnings.catch_warnings():
        warnings.simplefilter("always" if verbose else "ignore")
        for category in _reported_warnings():
            warnings.simplefilter("always", category)
        warnings.showwarning = functools.partial(_show_warning, prog, verbose)
        if not verbose:
            _quiet_logs()
        try:
            args = build_parser().parse_args(argv)
            _check_ranges(args)
            return args.func(args)
        except UsageError as exc:
            _error(str(exc))
            return 2
        except ParameterError as exc:
            # the toolkit's boundary checks: the message names the parameter and its
            # value; say which option of the command line that parameter came from
            opt = _option_for(exc)
            _error(f"{prog}: error: {opt + ': ' if opt else ''}{_one_line(exc)}")
            return 2
        except KeyboardInterrupt:
            _error(f"{prog}: interrupted")
            return 130
        except BrokenPipeError:
            # the reader went away (``dither select | head``): stop quietly, as shell
            # tools do; point stdout at devnull so the interpreter's final flush does
            # not fail too
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 141
        except SystemExit:
            raise
        except Exception as exc:  # a failure of the program: one line unless asked
            if show_tb:
                raise
            _error(f"{prog}: {_failure(exc)} (rerun with --traceback for details)")
            return 1


#: whether this run of main() was given --verbose
_VERBOSE = [False]


def _failure(exc: BaseException) -> str:
    """One line for a failure that is not bad input."""
    from toolkit.simulation.simulator import DivergenceError
    from toolkit.studies.sweeps import NoWorkerError

    if isinstance(exc, DivergenceError | NoWorkerError):
        return f"error: {_one_line(exc)}"
    if isinstance(exc, MemoryError):
        return ("error: out of memory (lower --duration, raise --dt or use fewer cases; "
                "--max-memory bounds what a command may plan to use)")
    name = type(exc).__name__
    if name in ("CancelledError", "CommClosedError", "FutureCancelledError"):
        return (f"error: the dask cluster went away while the sweep ran ({name}); "
                "cases finished so far are in --cache, if given")
    return f"internal error: {name}: {_one_line(exc)}"


def _reported_warnings() -> tuple:
    """Warning classes always shown (one line each): the caches' reports of records
    that were not used or not stored."""
    from toolkit.studies.sweeps import CacheRecordWarning

    return (CacheRecordWarning,)


def _show_warning(prog, verbose, message, category, filename, lineno, file=None,
                  line=None) -> None:
    if verbose or issubclass(category, _reported_warnings()):
        _error(f"{prog}: warning: {message}")


def _quiet_logs() -> None:
    """dask.distributed logs (connection retries, worker deaths) off stderr: the sweep
    reports the failure that matters itself."""
    import logging

    prefixes = ("distributed", "tornado", "asyncio", "bokeh")
    names = [n for n in logging.root.manager.loggerDict if n.split(".", 1)[0] in prefixes]
    for name in (*prefixes, *names):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _error(line: str) -> None:
    sys.stderr.write(" ".join(line.split()) + "\n")
    sys.stderr.flush()


if __name__ == "__main__":
    raise SystemExit(main())
