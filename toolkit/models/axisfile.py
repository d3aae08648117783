"""Axis files: a user's telescope axis as a short TOML file with units.

An axis file names the axis, may start from a base model and gives only what differs::

    name = "70-m azimuth"
    base = "gbt"                  # the built-in GBT-like model, or another file
    [parameters]
    moving_mass = "2.7e6 kg"
    track_radius = { value = "19.8 m", provenance = "measured", source = "site drawing" }
    gear_stiffness = "8e4 kN m/rad"
    sample_rate = "200 Hz"

Rules (each violation is a ``ValueError`` naming the key, the value and what is
expected, raised while the file is read):

- Top level: ``name`` (text), ``kind`` (``"azimuth"``, the default; a file with
  ``kind = "elevation"`` is an elevation axis, read by :mod:`toolkit.models.elevation`),
  ``base`` (``"gbt"`` or a path relative to this file),
  ``description`` (text), the table ``[parameters]`` and the table ``[plausibility]``
  (below), the ``[[drives]]`` tables (:mod:`toolkit.models.drives`); nothing else.
- A parameter is a plain number (in the SI unit of :data:`toolkit.models.schema.SCHEMA`,
  e.g. ``moving_mass = 7.7e6`` is in kg), a text with any unit of the right dimension
  (``"0.67 mdeg/s"``, ``"2700 t"``, ``"60 lbf ft/rad"``; checked against the grammar
  of :func:`toolkit.core.units.split_quantity`, a number and a unit of unit names,
  ``*``, ``/``, parentheses and small integer exponents, nothing evaluated, then read
  with pint), a list of
  either (per-mode parameters, one entry per structural mode), or a table
  ``{ value = ..., unit = ..., provenance = ..., coordinate = ..., source = ...,
  reason = ..., target = ... }`` where only ``value`` is required and ``unit`` applies
  to a plain-number ``value``.
- A friction parameter known only within a range (:data:`toolkit.models.schema.RANGED`:
  ``mu``, ``a``, ``vc``) is a table with ``min`` and ``max``, ``mu = { min = 0.0012,
  max = 0.002 }``, and optionally the nominal ``value`` inside it (default the middle
  of the range); both ends are checked as a value is. The model is built at the nominal
  value; the range is kept (``Parameter.low``, ``high``) for the robust design
  (:mod:`toolkit.design.robust`). A range on any other key is refused.
- ``provenance``: ``published``, ``measured``, ``assumed`` or ``calibrated``; a value
  given without one is taken as ``assumed``. ``coordinate``, when given, must be the
  parameter's own (:data:`COORDINATES`): a rate written for the azimuth axis where the
  model wants the wheel rate is an error, not a conversion.
- Angles and angular rates need their unit (:func:`toolkit.models.schema.needs_unit`):
  a bare number (``elevation = 45``, ``vc = 1.17e-5``) is refused, naming the units to
  write it in, since it could mean degrees as well as radians. Frequencies must not
  carry an angle: ``Hz`` is cycles per second, so ``"2 rad/s"`` for a bandwidth (or
  ``"1 Hz"`` for an angular rate) is rejected rather than silently read as the other.
  A stiffness may be written per radian (``"N m/rad"``) or without the radian
  (``"N m"``, per radian implied), and as a plain number in N m/rad.
- A value outside what the model allows is refused with the range and the value in the
  unit the file wrote it in (``moving_mass must be > 0 t, got -2 t``).
- A value outside the range of real telescope axes
  (:data:`toolkit.models.schema.PLAUSIBLE`) is read as written, with a
  :class:`toolkit.errors.PlausibilityWarning` naming the file, the key, the value and the
  range in the file's unit (most such values are unit slips: ``moving_mass = 3000``, in
  kg, for a 100-m dish). A file silences the warnings of the keys it means with
  ``[plausibility] ignore = ["mu", ...]``, for the values it sets and those it inherits
  from its bases.
- A file on a built-in base whose ``name`` does not start with the built-in model's
  (``"GBT-like azimuth"``; a name that extends it names a variant of the GBT) is
  another axis: what it inherits as published or calibrated *for the GBT* (its mass,
  track, servo tuning, ...) becomes ``assumed`` for it, with the GBT's provenance kept
  in the note; only the general friction law (``mu``, ``a``, ``vc``, from the paper's
  ranges for hard steel) and ``gravity`` keep theirs. A base that is a file passes its
  provenance on unchanged (a calibrated file on the user's own file).
- Without ``base`` the file must give every parameter. Per-mode lists must keep one
  length: changing the number of modes means giving all six ``mode_*`` lists.
- Size, refused before the work it would cost: at most :data:`MAX_FILE_BYTES` bytes,
  :data:`MAX_DEPTH` levels of nested tables and arrays, :data:`MAX_BASE_CHAIN` files in
  a chain of bases and :data:`MAX_MODES` structural modes.

Files of the earlier schema (one top-level table per parameter with ``value``,
``unit``, ``coordinate`` and ``provenance``, as ``toolkit/models/data/gbt.toml`` and files
written by earlier calibrations) still load; they may carry a top-level ``name`` too.

pint is imported only when a value carries a unit outside the few the toolkit knows
itself (:data:`toolkit.core.units.UNITS`), so loading the built-in model stays light.
"""

from __future__ import annotations

import functools
import math
import re
import tomllib
import warnings
from collections.abc import Mapping
from pathlib import Path

from toolkit.core import checks as check
from toolkit.core.checks import ParameterError, ParameterTypeError
from toolkit.core.signature import keywords
from toolkit.core.units import FILE_UNITS, UNITS, quantity_to_si, split_quantity
from toolkit.errors import PlausibilityWarning
from toolkit.models.schema import (  # noqa: F401 (COORDINATES and the rest re-exported)
    COORDINATE_NAMES,
    COORDINATES,
    DESCRIPTIONS,
    FULL_SCHEMA,
    GBT_TOML,
    PROVENANCES,
    RANGED,
    SCHEMA,
    Parameter,
    Shown,
    check_modes,
    check_value,
    default_parameter,
    needs_unit,
    plausibility,
)

# COORDINATES, DESCRIPTIONS and PROVENANCES live in toolkit.models.schema and stay
# importable from here; the starter file is toolkit.models.starter.template.
__all__ = ["load", "builtin_path", "BUILTIN_BASES", "GENERAL",
           "format_value", "display_unit", "quantity_in_si", "MAX_FILE_BYTES", "MAX_DEPTH",
           "MAX_BASE_CHAIN", "MAX_MODES"]

#: names a ``base`` may use for the built-in models
BUILTIN_BASES = ("gbt",)

#: parameters of the built-in model that hold for any steel wheel-and-track axis (the
#: paper's friction law and standard gravity); a file of another name on a built-in base
#: inherits every other published or calibrated value as "assumed" (see :func:`load`)
GENERAL = ("gravity", "mu", "a", "vc")

#: the largest axis file read, bytes (the built-in model's is 7 KiB; a file of
#: :data:`MAX_MODES` modes with long notes stays far below)
MAX_FILE_BYTES = 2**20

#: the deepest nesting of tables and arrays in an axis file (an axis file needs 3:
#: ``[parameters]``, a parameter's table, its per-mode list)
MAX_DEPTH = 16

#: the most files in a chain of ``base`` files, the file itself included
MAX_BASE_CHAIN = 32

#: the most structural modes of an axis file (entries of a per-mode list): a model of
#: 1000 modes has 2008 states, whose design plans 655 MiB and whose exact limit cycle
#: 2.73 GiB (:func:`toolkit.core.resources.analysis_memory`), so that the memory check
#: (:func:`toolkit.models.size.check_model_memory`) still decides on a workstation;
#: a longer list is refused before any of it is read
MAX_MODES = 1000

_TOP_KEYS = ("name", "kind", "base", "description", "parameters", "plausibility",
             "drives")
_ENTRY_KEYS = ("value", "unit", "coordinate", "provenance", "source", "reason", "target",
               "min", "max")

# SI unit of the schema -> (pint unit, allowed exponents of radian, what it is)
_SI = {
    "kg": ("kg", (0,), "a mass (kg, t, lb)"),
    "m/s^2": ("m/s**2", (0,), "an acceleration (m/s^2, ft/s^2)"),
    "m": ("m", (0,), "a length (m, mm, in, ft)"),
    "1": ("dimensionless", (0,), "a plain number (or %)"),
    "rad/s": ("rad/s", (1,), "an angular rate (rad/s, deg/s, mdeg/s, arcsec/s)"),
    "kg m^2": ("kg*m**2", (0,), "a moment of inertia (kg m^2, t m^2, lb ft^2, slug ft^2)"),
    "N m/rad": ("N*m/rad", (-1, 0), "a torsional stiffness (N m/rad, kN m/rad, lbf ft/rad)"),
    "rad": ("rad", (1,), "an angle (rad, deg, mdeg, arcsec)"),
    "Hz": ("Hz", (0,), "a frequency in cycles per second (Hz, kHz)"),
    "N m": ("N*m", (0,), "a torque (N m, kN m, lbf ft, lbf in)"),
    "m/s": ("m/s", (0,), "a speed (m/s, km/h, knot)"),
    "m^2": ("m**2", (0,), "an area (m^2, ft^2)"),
    "s": ("s", (0,), "a time (s, ms, us) or a number of samples (\"1 sample\")"),
    "rad/s/Hz^0.5": ("rad/s", (1,), "a rate noise density, an angular rate per square root "
                     "of Hz (\"2e-4 deg/s/sqrt(Hz)\", \"1e-5 rad/s/rtHz\")"),
}

# the ways a rate noise density may write "per square root of hertz"
_PER_ROOT_HZ = re.compile(r"\s*/\s*(sqrt\(\s*Hz\s*\)|rtHz|Hz\s*\^\s*0?\.5|Hz\s*\*\*\s*0?\.5)\s*$")
# a number of samples (computation_delay)
_SAMPLES = re.compile(r"^\s*([0-9]+(?:\.0*)?)\s*samples?\s*$")

#: units shown by `config check` and the template (SI ones except angles)
_DISPLAY = {"rad/s": ("mdeg/s", UNITS["mdeg/s"][1]), "rad": ("deg", UNITS["deg"][1]),
            "rad/s/Hz^0.5": ("deg/s/sqrt(Hz)", UNITS["deg"][1])}


@keywords
def display_unit(si_unit: str) -> tuple[str, float]:
    """The unit a parameter is shown in and its factor to SI (angles in deg, mdeg/s).

    Parameters
    ----------
    si_unit : str
        The parameter's SI unit (:data:`toolkit.models.schema.SCHEMA`).

    See Also
    --------
    format_value : a value as text in this unit.
    """
    return _DISPLAY.get(si_unit, (si_unit, 1.0))


@keywords
def format_value(value, si_unit: str) -> str:
    """A parameter's SI value as text with its display unit, e.g. ``"0.67 mdeg/s"``.

    Parameters
    ----------
    value : float or sequence of float
        The value in ``si_unit`` (a sequence for a per-mode parameter).
    si_unit : str
        The parameter's SI unit.

    See Also
    --------
    display_unit : the unit shown.
    quantity_in_si : the way back, from text with a unit to SI.
    """
    if isinstance(value, str):  # controller
        return value
    unit, factor = display_unit(si_unit)
    if si_unit == "rad" and not isinstance(value, tuple | list) and \
            0.0 < abs(value) < 0.01 * UNITS["deg"][1]:
        unit, factor = "arcsec", UNITS["arcsec"][1]  # an encoder's resolution, say
    if isinstance(value, tuple | list):
        body = "[" + ", ".join(f"{v / factor:.6g}" for v in value) + "]"
    else:
        body = f"{value / factor:.6g}"
    return body if unit == "1" else f"{body} {unit}"


def _quantity_to_si(key: str, text: str, si_unit: str) -> float:
    """Text with a unit -> float in ``si_unit``; ValueError naming ``key`` otherwise
    (:func:`toolkit.core.units.quantity_to_si`, the command line's parser too)."""
    pint_unit, rad_exp, what = _SI[si_unit]
    fast = None
    number, tail = split_quantity(text, name=key)
    # fast path: a number, a space and a unit the toolkit knows (no pint import)
    if tail and text.strip().partition(" ")[2].strip() == tail:
        kind = {"rad": "angle", "rad/s": "rate"}.get(si_unit)
        fast = {si_unit: 1.0, **{u: f for u, (dim, f) in UNITS.items() if kind and dim == kind}}
    return quantity_to_si(text, pint_unit, radians=rad_exp, what=what,
                          example=_example(si_unit), name=key, fast=fast)


def _finite(key: str, value: float, text) -> float:
    if not math.isfinite(value):
        raise ParameterError(key, f"{key} = {text!r}: must be finite")
    return value


def _example(si_unit: str) -> str:
    return {"kg": "2.7e6 kg", "m/s^2": "9.81 m/s^2", "m": "19.8 m", "1": "0.0015",
            "rad/s": "0.67 mdeg/s", "kg m^2": "4e9 kg m^2", "N m/rad": "8e4 kN m/rad",
            "rad": "45 deg", "Hz": "200 Hz", "N m": "1400 N m", "s": "4 ms",
            "rad/s/Hz^0.5": "2e-4 deg/s/sqrt(Hz)", "m/s": "12 m/s",
            "m^2": "7850 m^2"}[si_unit]


@keywords
def quantity_in_si(key: str, raw, unit: str | None, si_unit: str) -> float:
    """One number of a file (a plain number, or text with its unit) in SI, unchecked.

    Parameters
    ----------
    key : str
        Where it was written (``"gear_stiffness"``, ``"mode_frequency[1]"``), for messages.
    raw : float or str
        The number as read: a plain number (in ``unit``, or SI when ``unit`` is None)
        or a text with its unit, ``"8e4 kN m/rad"``.
    unit : str or None
        The unit given beside a plain number (None: none given).
    si_unit : str
        The SI unit the value must have (``"N m/rad"``, ``"rad/s"``, ``"1"``, ...).

    Returns
    -------
    float
        The value in ``si_unit``; its range is not checked
        (:func:`toolkit.models.schema.check_value`).

    Raises
    ------
    ParameterError
        On a unit of another dimension, text beside an explicit unit, a non-number or a
        non-finite one; the message names ``key``.

    See Also
    --------
    format_value : an SI value as text with its display unit.
    """
    if isinstance(raw, bool):
        raise ParameterTypeError(key, f"{key} must be a number or a text with a unit, got {raw!r}")
    if isinstance(raw, str):
        if unit is not None:
            raise ParameterTypeError(
                key, f"{key}: value {raw!r} is text although unit = {unit!r} is "
                     f"given; write a plain number with the unit, or the unit in "
                     f"the text alone")
        return _quantity_to_si(key, raw, si_unit)
    if not isinstance(raw, int | float):
        raise ParameterTypeError(key, f"{key} must be a number or a text with a unit, got {raw!r}")
    if unit is None or unit.strip() == si_unit:
        return _finite(key, float(raw), raw)
    u = unit.strip()
    if u in FILE_UNITS and FILE_UNITS[u][0] == si_unit:
        return float(raw) * FILE_UNITS[u][1]
    return _quantity_to_si(key, f"{raw!r} {u}", si_unit)


def _value(key: str, raw, unit: str | None):
    """A parameter's value (scalar or per-mode list) in SI, validated by the schema, and
    the unit it was written in (:class:`toolkit.models.schema.Shown`, one per entry of a
    list) for the messages about it."""
    si_unit, kind = FULL_SCHEMA[key]
    if kind in ("controller", "wind_spectrum", "path"):
        if unit not in (None, "text"):
            raise ParameterError(key, f"{key}: takes no unit, got unit = {unit!r}")
        return check_value(key, raw), Shown("", 1.0)
    if si_unit == "rad/s/Hz^0.5":
        raw, unit = _per_root_hz(key, raw, unit)
    if isinstance(raw, list):
        if not kind.startswith("*"):
            raise ParameterError(key, f"{key} = {raw!r}: takes one value, not a list")
        if len(raw) > MAX_MODES:
            raise ParameterError(key, f"{key}: {len(raw)} structural modes, more than the "
                                      f"limit of MAX_MODES = {MAX_MODES} modes of an axis file")
        vals, shown = [], []
        for i, r in enumerate(raw):
            _refuse_bare(key, f"{key}[{i}]", r, unit)
            vals.append(quantity_in_si(f"{key}[{i}]", r, unit, si_unit))
            shown.append(_shown(f"{key}[{i}]", r, unit, si_unit))
        return check_value(key, vals, shown=shown), shown
    if kind.startswith("*"):
        raise ParameterError(key, f"{key} = {raw!r}: must be a non-empty list with one entry per "
                         f"structural mode, e.g. [1.2, 1.9] or [\"1.2 Hz\", \"1.9 Hz\"]")
    _refuse_bare(key, key, raw, unit)
    value = quantity_in_si(key, raw, unit, si_unit)
    shown = _shown(key, raw, unit, si_unit)
    return check_value(key, value, shown=shown), shown


#: units a bare angle or angular rate may have been meant in, for the refusal's example
_BARE_EXAMPLES = {"rad": (("deg", "degrees"), ("rad", "radians")),
                  "rad/s/Hz^0.5": (("deg/s/sqrt(Hz)", "degrees per second per root hertz"),
                                   ("rad/s/sqrt(Hz)", "radians per second per root hertz")),
                  "rad/s": (("mdeg/s", "millidegrees per second"),
                            ("deg/s", "degrees per second"), ("rad/s", "radians per second"))}


def _refuse_bare(key: str, name: str, raw, unit: str | None) -> None:
    """Refuse a bare number (no unit, in the text or beside it) for a parameter that
    needs its unit (:func:`toolkit.models.schema.needs_unit`): an angle or an angular
    rate, whose number alone could mean degrees as well as radians."""
    if not needs_unit(key) or unit is not None or isinstance(raw, bool):
        return
    if isinstance(raw, str):
        try:
            number, tail = split_quantity(raw, name=name)
        except ParameterError:
            return  # refused, with the grammar, where it is read
        if tail:
            return
        written, text = repr(raw), raw.strip()
    elif isinstance(raw, int | float):
        written = text = f"{raw!r}"
    else:
        return
    try:
        if float(text) == 0.0:
            return  # zero is zero in every unit of the dimension (no source, no offset)
    except ValueError:
        pass
    si_unit = FULL_SCHEMA[key][0]
    examples = " or ".join(f'"{text} {u}" ({what})'
                           for u, what in _BARE_EXAMPLES.get(si_unit, ((si_unit, si_unit),)))
    what = _SI[si_unit][2] if si_unit in _SI else f"a quantity in {si_unit}"
    raise ParameterError(
        name, f"{name} = {written}: a bare number is not read for {what}, "
              f"which needs its unit; write, e.g., {key} = {examples}")


def _shown(name: str, raw, unit: str | None, si_unit: str) -> Shown:
    """The unit a value was written in and its size in ``si_unit``, for messages; the SI
    unit for a bare number."""
    if isinstance(raw, str):
        _, tail = split_quantity(raw, name=name)
    else:
        tail = (unit or "").strip()
    if not tail or tail == si_unit or FILE_UNITS.get(tail) == (si_unit, 1.0):
        return Shown(si_unit, 1.0)
    return Shown(tail, quantity_in_si(name, 1.0, tail, si_unit))


def _per_root_hz(key: str, raw, unit: str | None):
    """A rate noise density's number and unit with the "per root hertz" taken off (the
    rest is read as an angular rate); a plain number is in rad/s/sqrt(Hz)."""
    if isinstance(raw, str) and unit is None:
        m = _PER_ROOT_HZ.search(raw)
        if not m:
            raise ParameterError(key, f"{key} = {raw!r}: expected {_SI['rad/s/Hz^0.5'][2]}")
        return raw[:m.start()].strip(), None
    if unit is not None and unit.strip() != "rad/s/Hz^0.5":
        m = _PER_ROOT_HZ.search(unit)
        if not m:
            raise ParameterError(key, f"{key}: unit {unit!r}: expected "
                                      f"{_SI['rad/s/Hz^0.5'][2]}")
        return raw, unit[:m.start()].strip()
    return raw, None


def _series_path(par: Parameter, folder: Path) -> Parameter:
    """``wind_series`` resolved against the axis file's folder ("" stays "": no series;
    the model reads the file when it is built, :func:`toolkit.models.servo.check_wind`)."""
    if not par.value:
        return par
    path = (folder / par.value).resolve()
    return Parameter(str(path), par.unit, par.coordinate, par.provenance, par.note,
                     origin=par.origin, given=par.given)


def _delay_samples(params: dict) -> None:
    """A ``computation_delay`` written as a number of samples, in seconds at the
    file's ``sample_rate`` (the value is stored in s)."""
    par = params.get("computation_delay")
    if par is None or par.unit != "sample":
        return
    seconds = par.value / params["sample_rate"].value
    params["computation_delay"] = Parameter(seconds, "s", par.coordinate, par.provenance,
                                            par.note, origin=par.origin, given=par.given)


def _given_text(raw, unit: str | None) -> str:
    if isinstance(raw, list):
        return "[" + ", ".join(_given_text(r, None) for r in raw) + "]" + (
            f" {unit}" if unit else "")
    if isinstance(raw, str):
        return raw
    return f"{raw!r}" + (f" {unit}" if unit else "")


def _entry(key: str, entry, origin: str, *, legacy: bool):
    """One parameter of a file -> toolkit.models.schema.Parameter."""
    si_unit = FULL_SCHEMA[key][0]
    if isinstance(entry, Mapping):
        extra = sorted(set(entry) - set(_ENTRY_KEYS))
        if extra:
            raise ParameterError(key, f"{key}: unknown field {extra[0]!r}; allowed: "
                             f"{', '.join(_ENTRY_KEYS)}")
        ranged = "min" in entry or "max" in entry
        required = ("value", "unit", "coordinate", "provenance") if legacy else (
            () if ranged else ("value",))
        for fld in required:
            if fld not in entry:
                raise ParameterError(key, f"{key}: missing {fld!r}")
        unit = entry.get("unit")
        if unit is not None and not isinstance(unit, str):
            raise ParameterError(key, f"{key}: unit must be a text, got {unit!r}")
        if ranged:
            return _ranged_entry(key, entry, unit, origin)
        raw = entry["value"]
        provenance = check.choice(f"{key}.provenance", entry.get("provenance", "assumed"),
                                  PROVENANCES)
        coordinate = entry.get("coordinate", COORDINATES[key])
        check.choice(f"{key}.coordinate", coordinate, COORDINATE_NAMES)
        if coordinate != COORDINATES[key]:
            raise ParameterError(
                f"{key}.coordinate", f"{key}.coordinate = {coordinate!r}: {key} is given in the "
                                     f"{COORDINATES[key]!r} coordinate ({DESCRIPTIONS[key]}); "
                                     f"convert the value instead")
        notes = [str(entry[k]) for k in ("source", "reason", "target") if k in entry]
    else:
        if legacy:
            raise ParameterError(key, f"{key} must be a table with value, unit, coordinate and "
                             f"provenance, got {entry!r}")
        raw, unit, provenance, notes = entry, None, "assumed", []
    note = "; ".join(notes) if notes else f"set in {origin}"
    if key == "computation_delay" and isinstance(raw, str) and _SAMPLES.match(raw):
        count = float(_SAMPLES.match(raw).group(1))  # converted to s by _delay_samples
        return Parameter(count, "sample", COORDINATES[key], provenance, note, origin=origin,
                         given=raw), Shown("sample", 1.0)
    value, shown = _value(key, raw, unit)
    return Parameter(value, si_unit, COORDINATES[key], provenance, note, origin=origin,
                     given=_given_text(raw, unit)), shown


def _ranged_entry(key: str, entry: Mapping, unit: str | None, origin: str):
    """A friction parameter of :data:`toolkit.models.schema.RANGED` given as a range,
    ``{ min = ..., max = ..., value = ... }`` (``value``, the nominal, optional: the
    middle of the range by default) -> Parameter with ``low`` and ``high``."""
    if key not in RANGED:
        raise ParameterError(key, f"{key}: a range (min, max) is read only for the friction "
                                  f"parameters {', '.join(RANGED)}; give {key} one value")
    for fld in ("min", "max"):
        if fld not in entry:
            raise ParameterError(key, f"{key}: a range needs both 'min' and 'max', got only "
                                      f"{'max' if fld == 'min' else 'min'!r}")
    lo, shown = _value(f"{key}", entry["min"], unit)
    hi, _ = _value(f"{key}", entry["max"], unit)
    if not lo < hi:
        raise ParameterError(
            key, f"{key}: min = {shown.text(lo)} must be below max = {shown.text(hi)} (a "
                 f"parameter known exactly is written with value alone)")
    if "value" in entry:
        value, _ = _value(key, entry["value"], unit)
        if not lo <= value <= hi:
            raise ParameterError(
                key, f"{key}: value = {shown.text(value)} must lie in its range "
                     f"[{shown.text(lo)}, {shown.text(hi)}]")
        nominal = "the file's value"
    else:
        value, nominal = 0.5 * (lo + hi), "the middle of the range"
    provenance = check.choice(f"{key}.provenance", entry.get("provenance", "assumed"),
                              PROVENANCES)
    if entry.get("coordinate", COORDINATES[key]) != COORDINATES[key]:
        raise ParameterError(
            f"{key}.coordinate", f"{key}.coordinate = {entry['coordinate']!r}: {key} is given "
                                 f"in the {COORDINATES[key]!r} coordinate; convert the value")
    notes = [str(entry[k]) for k in ("source", "reason", "target") if k in entry]
    note = "; ".join(notes + [f"range {shown.text(lo)} to {shown.text(hi)}, nominal {nominal}"])
    given = (f"{_given_text(entry['min'], unit)} to {_given_text(entry['max'], unit)}"
             + (f" (nominal {_given_text(entry['value'], unit)})" if "value" in entry else ""))
    return Parameter(value, FULL_SCHEMA[key][0], COORDINATES[key], provenance, note,
                     origin=origin, given=given, low=lo, high=hi), shown


@functools.lru_cache(maxsize=32)
def _read_toml(path: str, mtime: float) -> dict:
    size = Path(path).stat().st_size
    if size > MAX_FILE_BYTES:
        raise ParameterError("path", f"path: {path} has {size} bytes, more than the limit of "
                                     f"MAX_FILE_BYTES = {MAX_FILE_BYTES} bytes of an axis file")
    with open(path, "rb") as fh:
        data = fh.read()
    deep = f"path: {path} nests tables and arrays deeper than the limit of MAX_DEPTH = " \
           f"{MAX_DEPTH} levels of an axis file"
    if _bracket_depth(data.decode("utf-8", errors="replace")) > MAX_DEPTH:
        raise ParameterError("path", deep)
    try:
        table = tomllib.loads(data.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError("path", f"path: {path} is not valid TOML ({exc})") from None
    except RecursionError:  # nesting the scan above did not see
        raise ParameterError("path", deep) from None
    if _depth(table) > MAX_DEPTH:  # dotted keys (a.b.c = 1) nest without brackets
        raise ParameterError("path", deep)
    return table


# a string or a comment of TOML (whose brackets do not nest), or a bracket
_TOML_TOKEN = re.compile(r'"""(?:\\.|[^\\])*?"""|\'\'\'.*?\'\'\'|"(?:\\.|[^"\\\n])*"'
                         r"|'[^'\n]*'|#[^\n]*|[\[\]{}]", re.S)


def _bracket_depth(text: str) -> int:
    """The deepest nesting of brackets and braces of a TOML text outside its strings and
    comments (an upper bound of its tables' nesting: ``[[x]]`` counts 2)."""
    depth = deepest = 0
    for m in _TOML_TOKEN.finditer(text):
        c = m.group()
        if c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(depth - 1, 0)
    return deepest


def _depth(value) -> int:
    """The nesting of tables and arrays of a parsed TOML document (iterative)."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict | list):
            deepest = max(deepest, d)
            if d <= MAX_DEPTH:
                stack.extend((c, d + 1) for c in (v.values() if isinstance(v, dict) else v))
    return deepest


@keywords
def builtin_path(name: str) -> Path:
    """The parameter file of the built-in model a ``base`` names.

    Parameters
    ----------
    name : str
        One of :data:`BUILTIN_BASES`.

    See Also
    --------
    load : reads a file, resolving its ``base``.
    """
    check.choice("name", name, BUILTIN_BASES)
    return {"gbt": GBT_TOML}[name]


@keywords
def load(path) -> tuple[str, dict, str]:
    """Read an axis file (either schema), resolving its base.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    name : str
        The file's ``name`` (its file name without suffix when it has none).
    params : dict of str -> toolkit.models.schema.Parameter
        Every parameter, SI, in schema order; ``origin`` says where each value was set
        (the file's name, or ``base <file>`` for one inherited); provenance as the
        module docstring says for a file of another axis on a built-in base.
    description : str
        The file's ``description`` ("" when it has none).

    Raises
    ------
    ValueError, TypeError
        For anything the module docstring forbids; the message names the key.

    See Also
    --------
    toolkit.models.telescope.from_toml : the model of a file.
    toolkit.models.starter.template : a starter file.
    """
    return _load(path, (), frozenset())


def _load(path, chain: tuple[str, ...], ignored: frozenset) -> tuple[str, dict, str]:
    """:func:`load`, with the files whose base is being read (a cycle is refused) and the
    keys whose plausibility warning they silence."""
    p = Path(path).resolve()
    if not p.is_file():
        raise ParameterError("path", f"path must be an existing TOML file, got {str(path)!r}")
    if len(chain) >= MAX_BASE_CHAIN:
        raise ParameterError("base", f"base: the chain of bases from {Path(chain[0]).name} is "
                                     f"longer than the limit of MAX_BASE_CHAIN = "
                                     f"{MAX_BASE_CHAIN} files")
    if str(p) in chain:
        raise ParameterError("base", f"base: {str(path)!r} is its own base (cycle "
                         + " -> ".join(Path(c).name for c in (*chain, str(p))) + ")")
    mtime = p.stat().st_mtime
    table = _read_toml(str(p), mtime)
    label = "gbt (built-in)" if p == GBT_TOML.resolve() else p.name
    name = table.get("name", "GBT-like azimuth" if p == GBT_TOML.resolve() else p.stem)
    if not isinstance(name, str) or not name.strip():
        raise ParameterError("name", f"name must be a non-empty text, got {name!r}")
    description = table.get("description", "")
    if not isinstance(description, str):
        raise ParameterError("description", f"description must be a text, got {description!r}")
    if "parameters" not in table and "base" not in table:
        params, shown = map(dict, _legacy_params(str(p), mtime, label))
        _warn_implausible(params, shown, label, ignored | _ignored(table, label))
        return name.strip(), params, description
    unknown = sorted(set(table) - set(_TOP_KEYS))
    if unknown:
        k = unknown[0]
        hint = " (parameters go under [parameters])" if k in FULL_SCHEMA else ""
        raise ParameterError(k, f"unknown key {k!r} at the top level{hint}; allowed: "
                         f"{', '.join(_TOP_KEYS)}")
    kind = check.choice("kind", table.get("kind", "azimuth"), ("azimuth", "elevation"))
    if kind != "azimuth":  # another topology: toolkit.models.elevation reads it
        raise ParameterError("kind", f"kind = {kind!r} in {label}: not an azimuth axis; load "
                                     f"it with toolkit.models.elevation.from_toml (or "
                                     f"load_axis, which reads either kind)")
    body = table.get("parameters", {})
    if not isinstance(body, Mapping):
        raise ParameterError("parameters", f"parameters must be a table, got {body!r}")
    _refuse_stray(body)
    ignored = ignored | _ignored(table, label)
    params = _inherited(table["base"], p, chain, name, ignored) if "base" in table else {}
    shown = {}
    for k in FULL_SCHEMA:
        if k in body:
            params[k], shown[k] = _entry(k, body[k], label, legacy=False)
    _refuse_missing(params)
    params = {k: params.get(k) or default_parameter(k) for k in FULL_SCHEMA}
    _delay_samples(params)
    if "wind_series" in body:
        params["wind_series"] = _series_path(params["wind_series"], p.parent)
    check_modes(params)
    _warn_implausible({k: params[k] for k in shown}, shown, label, ignored)
    return name.strip(), params, description


#: what an axis file's ``[plausibility]`` table may hold
_PLAUSIBILITY_KEYS = ("ignore",)


def _ignored(table: Mapping, label: str) -> frozenset:
    """The keys a file's ``[plausibility] ignore = [...]`` silences (checked)."""
    section = table.get("plausibility", {})
    if not isinstance(section, Mapping):
        raise ParameterError("plausibility", f"plausibility must be a table, e.g. "
                                             f"[plausibility] ignore = [\"mu\"], got "
                                             f"{section!r}")
    extra = sorted(set(section) - set(_PLAUSIBILITY_KEYS))
    if extra:
        raise ParameterError(f"plausibility.{extra[0]}",
                             f"plausibility: unknown key {extra[0]!r}; allowed: "
                             f"{', '.join(_PLAUSIBILITY_KEYS)}")
    keys = section.get("ignore", [])
    if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys):
        raise ParameterError("plausibility.ignore", f"plausibility.ignore must be a list of "
                                                    f"parameter names, got {keys!r}")
    for k in keys:
        if k not in SCHEMA:
            raise ParameterError("plausibility.ignore",
                                 f"plausibility.ignore: unknown parameter {k!r}; allowed: "
                                 f"{', '.join(SCHEMA)}")
    return frozenset(keys)


def _warn_implausible(params: Mapping, shown: Mapping, label: str, ignored) -> None:
    """A :class:`toolkit.errors.PlausibilityWarning` for each value a file sets outside
    the range of real telescope axes (:data:`toolkit.models.schema.PLAUSIBLE`), unless the
    file (or one based on it) lists its key in ``[plausibility] ignore``."""
    for k, par in params.items():
        if k in ignored or k not in shown:  # a default the file does not set
            continue
        why = plausibility(k, par.value, shown=shown[k])
        if why:
            warnings.warn(f"{label}: {why}; check the value and its unit, or, if it is "
                          f"right, silence this with [plausibility] ignore = [\"{k}\"] "
                          f"in {label}", PlausibilityWarning, stacklevel=4)


def _refuse_stray(body: Mapping) -> None:
    stray = sorted(k for k in body if k not in FULL_SCHEMA)
    if stray:
        raise ParameterError(
            stray[0], f"unknown parameter {stray[0]!r}; allowed: {', '.join(FULL_SCHEMA)}")


def _refuse_missing(params: Mapping) -> None:
    missing = [k for k in SCHEMA if k not in params]
    if missing:
        raise ParameterError(
            missing[0], f"missing parameter {missing[0]!r} (a file without base must give "
                        f"every parameter; or start from base = \"gbt\")")


@functools.lru_cache(maxsize=32)
def _legacy_params(path: str, mtime: float, label: str) -> tuple[dict, dict]:
    """The parameters of a file of the earlier schema (one table per parameter) read at
    ``mtime``, and the unit each was written in: once per process and file version
    (every file on ``base = "gbt"`` reads the built-in model's); the caller copies the
    dicts, whose parameters are frozen."""
    table = _read_toml(path, mtime)
    body = {k: v for k, v in table.items() if k not in ("name", "description",
                                                         "plausibility")}
    _refuse_stray(body)
    _refuse_missing(body)
    entries = {k: _entry(k, body[k], label, legacy=True) for k in FULL_SCHEMA if k in body}
    params = {k: entries[k][0] if k in entries else default_parameter(k) for k in FULL_SCHEMA}
    _delay_samples(params)
    check_modes(params)
    return params, {k: e[1] for k, e in entries.items()}


def _inherited(base, p: Path, chain: tuple[str, ...], name: str, ignored) -> dict:
    """The parameters the file ``p`` inherits from its ``base``, with their origin and,
    for another axis on a built-in base, their provenance made ``assumed``."""
    if not isinstance(base, str) or not base.strip():
        raise ParameterError(
            "base", f"base must be \"gbt\" or a path to an axis file, got {base!r}")
    base = base.strip()
    if base in BUILTIN_BASES:
        bpath = builtin_path(base)
    else:
        bpath = (p.parent / base)
        try:
            found = bpath.is_file()
        except (OSError, ValueError) as exc:  # a name too long, a NUL byte
            raise ParameterError("base", f"base = {base!r}: cannot read it: "
                                         f"{getattr(exc, 'strerror', None) or exc}") from None
        if not found:
            raise ParameterError(
                "base", f"base = {base!r}: no such file {str(bpath)!r} (a path is "
                        f"relative to the file that names it; built-in bases: "
                        f"{', '.join(BUILTIN_BASES)})")
    try:
        base_name, inherited, _ = _load(bpath, (*chain, str(p)), ignored)
    except ParameterError as exc:
        if exc.parameter != "path":  # an error of a key of the base file names that key
            raise
        # the base file itself cannot be read: the user's key is base
        raise ParameterError("base", f"base = {base!r}: "
                                     f"{str(exc).removeprefix('path: ')}") from None
    except OSError as exc:
        raise ParameterError("base", f"base = {base!r}: cannot read {str(bpath)!r}: "
                                     f"{exc.strerror or exc}") from None
    blabel = "gbt (built-in)" if base in BUILTIN_BASES else base
    # a name that extends the base's ("GBT-like azimuth (recalibrated)") names a
    # variant of the same axis; any other name, another axis
    other_axis = base in BUILTIN_BASES and not name.strip().startswith(base_name)
    params = {}
    for k, par in inherited.items():
        origin = par.origin if par.origin.startswith("base ") else f"base {blabel}"
        provenance, note = par.provenance, par.note
        if other_axis and k not in GENERAL and provenance != "assumed":
            # the GBT's published facts and calibrated values are, for another axis,
            # assumptions
            provenance, note = "assumed", f"GBT-like value ({provenance} for the GBT: {note})"
        params[k] = Parameter(par.value, par.unit, par.coordinate, provenance,
                              note, origin=origin, given=par.given, low=par.low,
                              high=par.high)
    return params
