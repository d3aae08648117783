"""The targets file of a calibration (TOML): the parameters to fit with their bounds,
the measured numbers, the settings of the runs and the calibrated axis's name.
Values carry units as in axis files; bare numbers are SI.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path

from toolkit.calibration.targets import BOUNDS, QUANTITIES, FreeParameter, Settings, Target
from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.units import parse_quantity
from toolkit.models.axisfile import quantity_in_si
from toolkit.models.schema import SCHEMA

__all__ = ["read_targets"]


@keywords
def read_targets(path) -> tuple[list[FreeParameter], list[Target], Settings, str | None]:
    """Read a targets file: ``[parameters.NAME]`` with ``bounds`` (or ``values``, or
    ``scale`` for a per-mode list), ``[[target]]`` entries, optional ``[settings]``
    (``duration``, ``window``, ``transient``, ``dt``, ``onset_bracket``, ``method``,
    ``max_evaluations``, ``dither_ramp``, ``dither_dt``, ``dither_amplitudes``) and
    ``name`` (the calibrated axis's name).

    Parameters
    ----------
    path : path
        The TOML file.

    Returns
    -------
    (free, targets, settings, name)
        The :class:`FreeParameter` list, the :class:`Target` list, the
        :class:`Settings` and the name (None when the file gives none).

    Raises
    ------
    toolkit.errors.ParameterError
        Naming the key of anything else.

    See Also
    --------
    toolkit.calibration.optimiser.fit : the fit of what it reads.
    """
    table = _load(path)
    unknown = sorted(set(table) - {"parameters", "target", "settings", "name"})
    if unknown:
        raise check.ParameterError(
            unknown[0], f"unknown key {unknown[0]!r}; allowed: name, [parameters.NAME], "
                        f"[[target]], [settings]")
    pars = table.get("parameters", {})
    if not isinstance(pars, Mapping) or not pars:
        raise check.ParameterError(
            "parameters", "parameters: name the parameters to fit, e.g. "
                          "[parameters.rate_bandwidth] bounds = [\"0.1 Hz\", \"2 Hz\"]")
    free = [_free_parameter(name, spec) for name, spec in pars.items()]
    raw_targets = table.get("target", [])
    if not isinstance(raw_targets, list) or not raw_targets:
        raise check.ParameterError(
            "target", "target: give at least one [[target]] with quantity and value")
    targets = [_target(i, t) for i, t in enumerate(raw_targets)]
    settings = _settings(table.get("settings", {}))
    name = table.get("name")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise check.ParameterError(
            "name", f"name must be a non-empty text, got {name!r}")
    return free, targets, settings, name


def _load(path) -> dict:
    p = Path(path)
    if not p.is_file():
        raise check.ParameterError(
            "path", f"--targets must be an existing TOML file, got {str(path)!r}")
    with open(p, "rb") as fh:
        try:
            return tomllib.load(fh)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise check.ParameterError(
                "path", f"{p.name} is not valid TOML ({exc})") from None


def _free_parameter(name: str, spec) -> FreeParameter:
    """One ``[parameters.NAME]`` table."""
    if name not in SCHEMA:
        raise check.ParameterError(
            "parameters", f"parameters: unknown parameter {name!r}; allowed: "
                          f"{', '.join(SCHEMA)}")
    if not isinstance(spec, Mapping):
        raise check.ParameterError(
            f"parameters.{name}", f"parameters.{name} must be a table with bounds = [lo, hi], "
                                  f"got {spec!r}")
    is_list = SCHEMA[name][1].startswith("*")
    allowed = {"scale", "values"} if is_list else {"bounds", "values"}
    extra = sorted(set(spec) - allowed)
    if extra:
        raise check.ParameterError(
            f"parameters.{name}", f"parameters.{name}: unknown field {extra[0]!r}; allowed: "
                                  f"{', '.join(sorted(allowed))}"
                         + (" (a per-mode list is fitted as one factor: scale = "
                            "[lo, hi])" if is_list and extra[0] == "bounds" else ""))
    unit = "1" if is_list else SCHEMA[name][0]
    bkey = "scale" if is_list else "bounds"
    bounds = None
    if bkey in spec:
        b = spec[bkey]
        if not isinstance(b, list) or len(b) != 2:
            raise check.ParameterError(
                f"parameters.{name}.{bkey}",
                f"parameters.{name}.{bkey} must be [lo, hi], got {b!r}")
        bounds = (_si(f"parameters.{name}.{bkey}[0]", b[0], unit),
                  _si(f"parameters.{name}.{bkey}[1]", b[1], unit))
    values = None
    if "values" in spec:
        v = spec["values"]
        if not isinstance(v, list) or not v:
            raise check.ParameterError(
                f"parameters.{name}.values",
                f"parameters.{name}.values must be a non-empty list, "
                f"got {v!r}")
        values = tuple(_si(f"parameters.{name}.values[{i}]", x, unit)
                       for i, x in enumerate(v))
    return FreeParameter(name, bounds=bounds, values=values)


def _target(i: int, t) -> Target:
    """The ``i``-th ``[[target]]`` table."""
    key = f"target[{i}]"
    if not isinstance(t, Mapping):
        raise check.ParameterError(
            key, f"{key} must be a table, got {t!r}")
    extra = sorted(set(t) - {"quantity", "value", "rate", "tolerance", "name",
                             "dither_amplitude", "dither_frequency", *BOUNDS})
    if extra:
        raise check.ParameterError(
            key, f"{key}: unknown field {extra[0]!r}; allowed: quantity, value, "
                 f"rate, tolerance, name, dither_amplitude, dither_frequency, "
                 f"{', '.join(BOUNDS)}")
    q = t.get("quantity")
    if q not in QUANTITIES:
        raise check.ParameterError(
            f"{key}.quantity", f"{key}.quantity must be one of {', '.join(QUANTITIES)}, "
                               f"got {q!r}")
    unit = QUANTITIES[q][0]
    kw = {}
    for field, si_unit in (("value", unit), ("rate", "rad/s"), ("dither_amplitude", "rad/s"),
                           ("dither_frequency", "Hz")):
        if field in t:
            kw[field] = _si(f"{key}.{field}", t[field], si_unit)
    if "tolerance" in t:
        kw["tolerance"] = _tolerance(f"{key}.tolerance", t["tolerance"])
    if "name" in t:
        if not isinstance(t["name"], str):
            raise check.ParameterError(
                f"{key}.name", f"{key}.name must be a text, got {t['name']!r}")
        kw["name"] = t["name"]
    kw["bounds"] = {b: _si(f"{key}.{b}", t[b], unit) for b in BOUNDS if b in t}
    try:
        return Target(q, **kw)
    except (ValueError, TypeError) as exc:
        raise check.ParameterError(
            key, f"{key}: {exc}") from None


def _settings(s) -> Settings:
    """The ``[settings]`` table."""
    if not isinstance(s, Mapping):
        raise check.ParameterError(
            "settings", f"settings must be a table, got {s!r}")
    fields = {"duration": "s", "transient": "s", "dt": "s", "dither_ramp": "s",
              "dither_dt": "s"}
    extra = sorted(set(s) - {*fields, "window", "onset_bracket", "method", "max_evaluations",
                             "dither_amplitudes"})
    if extra:
        raise check.ParameterError(
            "settings", f"settings: unknown field {extra[0]!r}; allowed: duration, window, "
                        f"transient, dt, onset_bracket, method, max_evaluations, "
                        f"dither_ramp, dither_dt, dither_amplitudes")
    kw = {k: _time(f"settings.{k}", s[k]) for k in fields if k in s}
    if "window" in s:
        kw["window"] = _pair("settings.window", s["window"], _time)
    if "onset_bracket" in s:
        kw["onset_bracket"] = _pair("settings.onset_bracket", s["onset_bracket"],
                                    lambda k, v: _si(k, v, "rad/s"))
    for k in ("method", "max_evaluations"):
        if k in s:
            kw[k] = s[k]
    if "dither_amplitudes" in s:
        raw = s["dither_amplitudes"]
        if not isinstance(raw, list) or not raw:
            raise check.ParameterError(
                "settings.dither_amplitudes",
                f"settings.dither_amplitudes must be a non-empty list of rates, got {raw!r}")
        kw["dither_amplitudes"] = tuple(_si(f"settings.dither_amplitudes[{i}]", v, "rad/s")
                                        for i, v in enumerate(raw))
    return Settings(**kw)


def _si(key: str, raw, si_unit: str) -> float:
    return quantity_in_si(key, raw, None, si_unit)


def _tolerance(key: str, raw) -> float:
    if isinstance(raw, str):
        return _si(key, raw, "1")
    return check.positive(key, raw)


def _time(key: str, raw) -> float:
    if isinstance(raw, bool) or not isinstance(raw, int | float | str):
        raise check.ParameterError(
            key, f"{key} must be a time such as \"40 s\", got {raw!r}")
    if isinstance(raw, str):
        return parse_quantity(raw, "time", name=key)
    return float(raw)


def _pair(key: str, raw, conv) -> tuple[float, float]:
    if not isinstance(raw, list) or len(raw) != 2:
        raise check.ParameterError(
            key, f"{key} must be [lo, hi], got {raw!r}")
    return conv(f"{key}[0]", raw[0]), conv(f"{key}[1]", raw[1])
