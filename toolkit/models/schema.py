"""The schema of a telescope axis model: its parameters, their units and checks.

:data:`SCHEMA` names every parameter of the azimuth model of
:mod:`toolkit.models.telescope` with its SI unit and the range it must lie in;
:data:`COORDINATES` gives the coordinate each is written in and :data:`DESCRIPTIONS`
what it is. :class:`Parameter` holds one value with its unit, coordinate and
provenance, as :mod:`toolkit.models.axisfile` reads it from a file. The inputs, outputs
and state names of the model's closed loop (:data:`INPUTS`, :data:`OUTPUTS`,
:func:`state_names`) and the package's own model files (:data:`GBT_TOML`) are here too,
so that a file can be read and its model sized without building the model.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.units import MDEG

__all__ = ["SCHEMA", "SERVO_SCHEMA", "FULL_SCHEMA", "OPTIONAL", "CONTROLLERS",
           "WIND_SPECTRA", "TEXT_CHOICES", "default_parameter",
           "Parameter", "check_value", "check_modes", "state_names", "INPUTS",
           "OUTPUTS", "PROVENANCES", "COORDINATES", "COORDINATE_NAMES", "DESCRIPTIONS",
           "GBT_TOML", "GBT_SOFT_DRIVE_TOML", "BUILT_IN_FILES", "is_built_in", "PLAUSIBLE",
           "plausibility", "needs_unit", "Shown", "MAGNITUDES", "RANGED"]

#: the built-in GBT-like model's parameter file
GBT_TOML = Path(__file__).resolve().parent / "data" / "gbt.toml"
#: the GBT-like axis with the compliant drive chain of the undithered-only calibration,
#: kept for the study of what sets a dither's error (an axis file on the built-in base;
#: docs/guide/dither-error.md)
GBT_SOFT_DRIVE_TOML = GBT_TOML.with_name("gbt_soft_drive.toml")
#: the package's own model files, never written by the toolkit
BUILT_IN_FILES = (GBT_TOML, GBT_SOFT_DRIVE_TOML)


@keywords
def is_built_in(path) -> bool:
    """Whether ``path`` is one of the package's own model files (never written).

    Parameters
    ----------
    path : str or os.PathLike
        A file path (it need not exist).
    """
    return any(Path(path).resolve() == f.resolve() for f in BUILT_IN_FILES)


#: inputs of the model's closed loop (docs/conventions.md)
INPUTS = ("friction", "rate", "dither")
#: outputs of the model's closed loop, in order
OUTPUTS = ("velocity", "elevation_error", "cross_elevation_error", "encoder_error",
           "pinion_torque", "pinion_angle", "pinion_rate")


#: provenance a parameter may declare
PROVENANCES = ("published", "measured", "assumed", "calibrated")
#: the coordinates a parameter may be written in
COORDINATE_NAMES = ("azimuth", "wheel", "motor", "none")


#: name -> (SI unit, kind) of every parameter. Kinds: "pos" > 0, "nonneg" >= 0, "damp"
#: in [0, 1), "count" a positive integer, "stiction" >= 1, "angle" in [0, pi/2), "real"
#: any finite, "controller" and "wind_spectrum" one of :data:`TEXT_CHOICES` (a text),
#: "path" a file path (a text, relative to the axis file); a leading "*" means a
#: list with one entry per structural mode.
SCHEMA: Mapping[str, tuple[str, str]] = MappingProxyType({
    "moving_mass": ("kg", "pos"),
    "gravity": ("m/s^2", "pos"),
    "track_radius": ("m", "pos"),
    "wheel_radius": ("m", "pos"),
    "wheels": ("1", "count"),
    "mu": ("1", "pos"),
    "a": ("1", "stiction"),
    "vc": ("rad/s", "pos"),
    "azimuth_inertia": ("kg m^2", "pos"),
    "wheel_inertia": ("kg m^2", "pos"),
    "motor_inertia": ("kg m^2", "pos"),
    "gear_ratio": ("1", "pos"),
    "gear_stiffness": ("N m/rad", "pos"),
    "gear_damping": ("1", "damp"),
    "truck_stiffness": ("N m/rad", "pos"),
    "truck_damping": ("1", "damp"),
    "elevation": ("rad", "angle"),
    "mode_frequency": ("Hz", "*pos"),
    "mode_damping": ("1", "*damp"),
    "mode_participation": ("1", "*pos"),
    "mode_encoder_gain": ("1", "*real"),
    "mode_cross_elevation_gain": ("1", "*real"),
    "mode_elevation_gain": ("1", "*real"),
    "rate_bandwidth": ("Hz", "pos"),
    "rate_integral": ("Hz", "nonneg"),
    "position_bandwidth": ("Hz", "pos"),
    "position_integral": ("Hz", "nonneg"),
    "sample_rate": ("Hz", "pos"),
})

#: name -> (SI unit, kind) of the parameters of the axis's real servo: the controller's
#: sampling and delay, the sensors and the wind (kinds as for :data:`SCHEMA`). Optional
#: in an axis file (:data:`OPTIONAL`), kept apart from :data:`SCHEMA` so that what every
#: analysis of the continuous, ideal loop reads stays the same
SERVO_SCHEMA: Mapping[str, tuple[str, str]] = MappingProxyType({
    "controller": ("text", "controller"),
    "computation_delay": ("s", "nonneg"),
    "encoder_resolution": ("rad", "nonneg"),
    "rate_noise_density": ("rad/s/Hz^0.5", "nonneg"),
    "rate_noise_bandwidth": ("Hz", "pos"),
    "wind_torque_rms": ("N m", "nonneg"),
    "wind_corner_frequency": ("Hz", "pos"),
    "wind_spectrum": ("text", "wind_spectrum"),
    "wind_speed": ("m/s", "nonneg"),
    "wind_area": ("m^2", "nonneg"),
    "wind_drag_coefficient": ("1", "nonneg"),
    "wind_arm": ("m", "nonneg"),
    "wind_surface_drag": ("1", "pos"),
    "wind_series": ("text", "path"),
})

#: every parameter an axis file may give: :data:`SCHEMA`, then :data:`SERVO_SCHEMA`
FULL_SCHEMA: Mapping[str, tuple[str, str]] = MappingProxyType({**SCHEMA, **SERVO_SCHEMA})

#: the servo parameters an axis file may leave out, with the value they then take: the
#: ideal, continuous servo of the model before they existed (no sampling, no sensor
#: error, no wind), so that a file written without them means what it meant
OPTIONAL: Mapping[str, float | str] = MappingProxyType({
    "controller": "continuous",
    "computation_delay": 0.0,
    "encoder_resolution": 0.0,
    "rate_noise_density": 0.0,
    "rate_noise_bandwidth": 100.0,
    "wind_torque_rms": 0.0,
    "wind_corner_frequency": 0.1,
    "wind_spectrum": "first-order",
    "wind_speed": 0.0,
    "wind_area": 0.0,
    "wind_drag_coefficient": 0.0,
    "wind_arm": 0.0,
    "wind_surface_drag": 0.005,
    "wind_series": "",
})

#: the parameters an axis file may give as a range, ``mu = { min = 0.0012, max = 0.002 }``
#: (the friction law's: the paper gives mu 0.0012-0.002 and a 1.2-1.3 for hard steel);
#: the robust design (:mod:`toolkit.design.robust`) takes the worst case over it
RANGED = ("mu", "a", "vc")

#: the values ``controller`` may take
CONTROLLERS = ("continuous", "sampled")
#: the values ``wind_spectrum`` may take: the first-order torque of ``wind_torque_rms``
#: and ``wind_corner_frequency``, or Davenport's gust spectrum at ``wind_speed``
WIND_SPECTRA = ("first-order", "davenport")
#: the text parameters that take one of a few values
TEXT_CHOICES: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "controller": CONTROLLERS, "wind_spectrum": WIND_SPECTRA})

#: the coordinate each parameter is written in (see :mod:`toolkit.models.telescope`)
COORDINATES: Mapping[str, str] = {
    "moving_mass": "none", "gravity": "none", "track_radius": "none", "wheel_radius": "none",
    "wheels": "none", "mu": "wheel", "a": "wheel", "vc": "wheel",
    "azimuth_inertia": "azimuth", "wheel_inertia": "wheel", "motor_inertia": "motor",
    "gear_ratio": "none", "gear_stiffness": "wheel", "gear_damping": "none",
    "truck_stiffness": "wheel", "truck_damping": "none", "elevation": "none",
    "mode_frequency": "none", "mode_damping": "none", "mode_participation": "none",
    "mode_encoder_gain": "azimuth", "mode_cross_elevation_gain": "azimuth",
    "mode_elevation_gain": "azimuth", "rate_bandwidth": "none", "rate_integral": "none",
    "position_bandwidth": "none", "position_integral": "none", "sample_rate": "none",
    "controller": "none", "computation_delay": "none", "encoder_resolution": "azimuth",
    "rate_noise_density": "motor", "rate_noise_bandwidth": "none",
    "wind_torque_rms": "azimuth", "wind_corner_frequency": "none",
    "wind_spectrum": "none", "wind_speed": "none", "wind_area": "none",
    "wind_drag_coefficient": "none", "wind_arm": "none", "wind_surface_drag": "none",
    "wind_series": "azimuth",
}

#: one line per parameter: what it is (for messages, the template and `config check`)
DESCRIPTIONS: Mapping[str, str] = {
    "moving_mass": "mass carried by the azimuth wheels",
    "gravity": "gravitational acceleration",
    "track_radius": "radius of the azimuth track",
    "wheel_radius": "radius of one azimuth wheel",
    "wheels": "number of wheels, one drive each",
    "mu": "rolling friction coefficient (paper eq. 2: Tc = mu r F)",
    "a": "stiction ratio Ts / Tc (paper eq. 3)",
    "vc": "wheel-rate band of the stick law (a wheel rate, not an azimuth rate)",
    "azimuth_inertia": "inertia of the rigid azimuth body about the azimuth axis",
    "wheel_inertia": "inertia of wheels, trucks and local base, at the wheel angle",
    "motor_inertia": "inertia of one drive motor (rotor, brake, coupling)",
    "gear_ratio": "motor rate per wheel rate",
    "gear_stiffness": "torsional stiffness of one drive's gearbox and pinion, at the wheel",
    "gear_damping": "damping ratio of the gear compliance mode",
    "truck_stiffness": "total stiffness between the wheels and the alidade, at the wheel",
    "truck_damping": "damping ratio of the local wheel-truck mode",
    "elevation": "elevation of the tracked source",
    "mode_frequency": "structural mode frequencies seen from the azimuth drive",
    "mode_damping": "modal damping ratios",
    "mode_participation": "rigid inertia over each mode's effective inertia",
    "mode_encoder_gain": "encoder rotation per attachment rotation, per mode",
    "mode_cross_elevation_gain": "beam azimuth rotation per attachment rotation, per mode",
    "mode_elevation_gain": "beam elevation rotation per attachment rotation, per mode",
    "rate_bandwidth": "rate-loop bandwidth (proportional gain 2 pi f J_total)",
    "rate_integral": "rate-loop PI corner",
    "position_bandwidth": "position-loop bandwidth (proportional gain 2 pi f)",
    "position_integral": "position-loop PI corner",
    "sample_rate": "servo controller sample rate",
    "controller": "position and rate loops: \"continuous\" or \"sampled\" at sample_rate "
                  "(zero-order hold on the drive command)",
    "computation_delay": "delay from sampling to the drive command (a time or \"1 sample\"; "
                         "a whole number of samples, sampled controller only)",
    "encoder_resolution": "azimuth encoder resolution (quantisation step; 0: ideal encoder)",
    "rate_noise_density": "rate-sensor (motor tachometer) noise density, motor shaft rate "
                          "(0: no noise)",
    "rate_noise_bandwidth": "bandwidth of the rate sensor (first-order corner of its noise)",
    "wind_torque_rms": "rms of the wind torque about the azimuth axis (0: no wind)",
    "wind_corner_frequency": "corner frequency of the wind torque's first-order spectrum",
    "wind_spectrum": "the wind torque's spectrum: \"first-order\" (wind_torque_rms, "
                     "wind_corner_frequency) or \"davenport\" (gusts at wind_speed)",
    "wind_speed": "mean wind speed at 10 m (Davenport spectrum)",
    "wind_area": "area the wind loads, the dish's aperture (Davenport spectrum)",
    "wind_drag_coefficient": "drag coefficient of that area (Davenport spectrum)",
    "wind_arm": "azimuth torque per unit drag force, a moment arm (Davenport spectrum)",
    "wind_surface_drag": "surface drag coefficient kappa of the terrain (Davenport: 0.005 "
                         "open country)",
    "wind_series": "a CSV file of a measured disturbance torque about the azimuth axis "
                   "(time and torque columns, units in the header; \"\": none)",
}


#: name -> (low, high, basis): the range of each parameter in real wheel-and-track
#: telescope axes, in SI (entry by entry for a per-mode list). A value a file sets
#: outside it is read, with a :class:`toolkit.errors.PlausibilityWarning` naming the key,
#: the value and the range in the file's unit, since it is most often a unit slip
#: (``moving_mass = 3000`` in kg for a 100-m dish, ``mu = 0.5``); a file silences the
#: warning of a key it means with ``[plausibility] ignore = ["key", ...]``
#: (:mod:`toolkit.models.axisfile`). The ranges are assumed (not published): they
#: bracket the built-in GBT-like axis and axes from 12-m to 100-m class by about an
#: order of magnitude either way; a key without an entry has no plausibility check.
PLAUSIBLE: Mapping[str, tuple[float, float, str]] = MappingProxyType({
    "moving_mass": (1.0e4, 2.0e7, "10 t, a 12-m dish, to 20 000 t; the GBT's is 7 700 t"),
    "gravity": (9.76, 9.84, "at the Earth's surface, equator to poles, any altitude"),
    "track_radius": (1.0, 50.0, "the GBT's track has a 32 m radius"),
    "wheel_radius": (0.1, 1.5, "the GBT's wheels have a 0.457 m radius"),
    "wheels": (3.0, 64.0, "the GBT has 16"),
    "mu": (2.0e-4, 0.01, "rolling friction of steel wheels on a steel track; the paper "
                         "gives 0.0012-0.002 for hard steel"),
    "a": (1.0, 3.0, "breakaway over rolling friction; the paper gives 1.2-1.3 for steel"),
    "vc": (0.01 * MDEG, 100.0 * MDEG, "a wheel rate; the GBT-like model's is 0.67 mdeg/s"),
    "azimuth_inertia": (1.0e5, 1.0e11, "a 12-m dish's to well above the GBT's 4e9 kg m^2"),
    "wheel_inertia": (1.0, 1.0e7, "the GBT-like model's is 1.5e5 kg m^2"),
    "motor_inertia": (1.0e-3, 10.0, "one servo motor's rotor, brake and coupling"),
    "gear_ratio": (5.0, 5000.0, "the GBT-like model's is 250"),
    "gear_stiffness": (1.0e5, 1.0e11, "at the wheel; the GBT-like model's is 4.5e8 N m/rad"),
    "gear_damping": (1.0e-3, 0.3, "drive-chain modes are damped 0.1 % to 30 %"),
    "truck_stiffness": (1.0e6, 1.0e11, "at the wheel; the GBT-like model's is 2e10 N m/rad, "
                                       "its compliant-drive variant's 5e8 N m/rad"),
    "truck_damping": (1.0e-3, 0.3, "wheel-truck modes are damped 0.1 % to 30 %"),
    "mode_frequency": (0.2, 100.0, "locked-rotor modes of large dishes; the GBT's lowest "
                                   "is near 1.2 Hz"),
    "mode_damping": (1.0e-3, 0.2, "steel structures are damped 0.1 % to 20 %"),
    "mode_participation": (1.0e-4, 1.0, "a mode's effective inertia is at least the "
                                        "rigid inertia's 1/10 000 and at most all of it"),
    "mode_encoder_gain": (-20.0, 20.0, "rotations per rotation, of order 1"),
    "mode_cross_elevation_gain": (-20.0, 20.0, "rotations per rotation, of order 1"),
    "mode_elevation_gain": (-20.0, 20.0, "rotations per rotation, of order 1"),
    "rate_bandwidth": (0.05, 20.0, "rate loops of large telescopes close at 0.1-10 Hz"),
    "rate_integral": (0.0, 10.0, "below the rate-loop bandwidth"),
    "position_bandwidth": (0.01, 5.0, "position loops close at 0.1-0.5 Hz, Gawronski"),
    "position_integral": (0.0, 5.0, "below the position-loop bandwidth"),
    "sample_rate": (10.0, 1.0e5, "servo controllers sample at 20 Hz to 10 kHz"),
})


@keywords
def plausibility(key: str, value, *, shown=None) -> str | None:
    """Why a parameter's value lies outside the range of real telescope axes
    (:data:`PLAUSIBLE`), or None when it lies inside (or the key has no range).

    Parameters
    ----------
    key : str
        A key of :data:`SCHEMA`.
    value : float or sequence of float
        The value in SI (a sequence for a per-mode parameter: each entry is checked).
    shown : Shown or sequence of Shown, optional
        The unit the value and the range are shown in (one per entry of a per-mode
        list); default the SI unit.

    Returns
    -------
    str or None
        ``"mu = 0.5 is above the range of real telescope axes, 0.0002 to 0.01 (...)"``.

    Examples
    --------
    >>> from toolkit.models.schema import Shown, plausibility
    >>> print(plausibility("moving_mass", 3000.0, shown=Shown("kg", 1.0))[:76])
    moving_mass = 3000 kg is below the range of real telescope axes, 10000 to 2e
    >>> plausibility("mu", 0.0015) is None
    True
    """
    if key not in PLAUSIBLE:
        return None
    lo, hi, basis = PLAUSIBLE[key]
    many = isinstance(value, (list, tuple, *check.numpy_types("ndarray")))
    values = list(value) if many else [value]
    units = (list(shown) if isinstance(shown, list | tuple) and not isinstance(shown, Shown)
             else [shown] * len(values))
    for i, (v, u) in enumerate(zip(values, units, strict=False)):
        if lo <= v <= hi:
            continue
        u = u or _si_shown(key)
        unit = "" if u.unit in ("", "1") else f" {u.unit}"
        name = f"{key}[{i}]" if many else key
        side = "below" if v < lo else "above"
        return (f"{name} = {u.text(v)} is {side} the range of real telescope axes, "
                f"{lo / u.factor:.6g} to {hi / u.factor:.6g}{unit} ({basis})")
    return None


@keywords
@dataclass(frozen=True)
class Parameter:
    """One model parameter with its unit, coordinate and provenance.

    Parameters
    ----------
    value, unit, coordinate, provenance, note, origin, given, low, high
        The attributes of the same names.

    Attributes
    ----------
    value : float, tuple of float or str
        The value in SI (the unit below); a tuple for per-mode parameters; a text for
        ``controller``.
    unit : str
        SI unit of ``value``.
    coordinate : str
        ``"azimuth"``, ``"wheel"``, ``"motor"`` or ``"none"``.
    provenance : str
        ``"published"``, ``"measured"``, ``"assumed"`` or ``"calibrated"``.
    note : str
        The source (published, measured), the reason (assumed) or the calibration target.
    origin : str
        Where the value was set: the file's name, ``"base <file>"`` for a value inherited
        from a base, or ``"caller"`` for an override in Python ("" when unknown).
    given : str
        The value as written in the file, with its unit (e.g. ``"8e4 kN m/rad"``).
    low, high : float or None
        The range the parameter is known within, SI (a friction parameter of
        :data:`RANGED` written ``{ min = ..., max = ... }``); None for a value known
        exactly. ``value`` is then the nominal value (the file's ``value``, or the
        middle of the range).

    See Also
    --------
    check_value : the check a value passes before it is stored here.
    toolkit.models.axisfile.load : reads every parameter of a file.
    """

    value: float | tuple[float, ...] | str
    unit: str
    coordinate: str
    provenance: str
    note: str = ""
    origin: str = ""
    given: str = ""
    low: float | None = None
    high: float | None = None

    @property
    def ranged(self) -> bool:
        """Whether the parameter is given as a range (``low`` and ``high``)."""
        return self.low is not None and self.high is not None


class Shown(NamedTuple):
    """The unit a value is shown in by the messages about it, and that unit's size in SI:
    the unit the file wrote it in (``Shown("t", 1000.0)`` for ``"2700 t"``), or the SI
    unit itself.

    Parameters
    ----------
    unit : str
        The unit as written (``"t"``, ``"deg"``, ``"%"``); ``""`` or ``"1"`` for a plain
        number.
    factor : float
        One ``unit`` in the parameter's SI unit (``1000.0`` for t in kg).
    """

    unit: str
    factor: float

    def text(self, value: float) -> str:
        """``value`` (SI) as text in this unit, ``"-2 t"``.

        Parameters
        ----------
        value : float
            The value in the parameter's SI unit.

        Returns
        -------
        str
            The number (6 significant digits) and the unit.
        """
        number = f"{value / self.factor:.6g}"
        return number if self.unit in ("", "1") else f"{number} {self.unit}"


def _si_shown(key: str) -> Shown:
    return Shown(FULL_SCHEMA[key][0], 1.0)


#: the ends of each kind of :data:`SCHEMA` (SI): (low, high, low excluded, high
#: excluded, why), None where unbounded
_BOUNDS = {
    "pos": (0.0, None, True, False, ""),
    "nonneg": (0.0, None, False, False, ""),
    "damp": (0.0, 1.0, False, True, ""),
    "angle": (0.0, math.pi / 2, False, True, ""),
    "stiction": (1.0, None, False, False, " (stiction at least Coulomb)"),
    "count": (0.0, None, True, False, ""),
}


@keywords
def needs_unit(key: str) -> bool:
    """Whether a file must write ``key`` with its unit: angles and angular rates (an SI
    unit with radians above the line, ``rad``, ``rad/s``), whose bare number could as
    well be meant in degrees or millidegrees as in radians.

    Parameters
    ----------
    key : str
        A key of :data:`SCHEMA`.

    Returns
    -------
    bool
        True for a parameter in radians (or radians per second, ...).

    Examples
    --------
    >>> from toolkit.models.schema import needs_unit
    >>> needs_unit("elevation"), needs_unit("vc"), needs_unit("gear_stiffness")
    (True, True, False)
    """
    above = FULL_SCHEMA[key][0].split("/", 1)[0]
    return "rad" in above.replace("*", " ").split()


@keywords
def check_value(key: str, value, *, shown=None):
    """A parameter's value (already SI) checked against :data:`SCHEMA`.

    Parameters
    ----------
    key : str
        The parameter's name, a key of :data:`FULL_SCHEMA`.
    value : float or sequence of float
        The value in the parameter's SI unit; a non-empty sequence (one entry per
        structural mode) for the per-mode parameters.
    shown : Shown or sequence of Shown, optional
        The unit the messages show the value and the allowed range in: the unit the file
        wrote it in (one per entry of a per-mode list); default the SI unit.

    Returns
    -------
    float or tuple of float
        The value, as the model stores it.

    Raises
    ------
    ParameterError
        When the value is outside what the schema allows (a negative stiffness, a
        damping outside [0, 1), a fractional wheel count, ...); the message names
        ``key``, the value and the range, both with their unit.

    See Also
    --------
    check_modes : the check across the per-mode parameters.
    """
    _, kind = FULL_SCHEMA[key]
    if kind in ("controller", "wind_spectrum"):
        allowed = TEXT_CHOICES[key]
        if not isinstance(value, str):
            raise check.ParameterTypeError(
                key, f"{key} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
        return check.choice(key, value.strip(), allowed)
    if kind == "path":
        if not isinstance(value, str):
            raise check.ParameterTypeError(key, f"{key} must be a file path (a text), got "
                                                f"{value!r}")
        return value.strip()
    if kind.startswith("*"):
        if (not isinstance(value, (list, tuple, *check.numpy_types("ndarray")))
                or len(value) == 0):
            raise check.ParameterError(
                key, f"{key} must be a non-empty list with one entry per mode, "
                     f"got {value!r}")
        units = list(shown) if isinstance(shown, list | tuple) and not isinstance(
            shown, Shown) else [shown] * len(value)
        return tuple(_check_scalar(f"{key}[{i}]", v, kind[1:], u or _si_shown(key))
                     for i, (v, u) in enumerate(zip(value, units, strict=False)))
    return _check_scalar(key, value, kind, shown or _si_shown(key))


def _range_text(kind: str, shown: Shown) -> str:
    lo, hi, lo_open, hi_open, why = _BOUNDS[kind]
    u = "" if shown.unit in ("", "1") else f" {shown.unit}"
    low = f"{lo / shown.factor:.6g}"
    if hi is None:
        return f"{'>' if lo_open else '>='} {low}{u}{why}"
    return (f"lie in {'(' if lo_open else '['}{low}, {hi / shown.factor:.6g}"
            f"{')' if hi_open else ']'}{u}{why}")


#: the magnitudes (SI) a bounded parameter may have (:data:`toolkit.core.checks.MAGNITUDES`);
#: far wider than any real axis (the plausibility ranges, :data:`PLAUSIBLE`, warn long
#: before)
MAGNITUDES = check.MAGNITUDES


def _check_scalar(name: str, value, kind: str, shown: Shown) -> float:
    if kind not in _BOUNDS:
        return check.real_scalar(name, value)
    x = check.real_scalar(name, value)
    lo, hi, lo_open, hi_open, _ = _BOUNDS[kind]
    bad = (x <= lo if lo_open else x < lo) or (
        hi is not None and (x >= hi if hi_open else x > hi))
    if bad:
        raise check.ParameterError(
            name, f"{name} must {'be ' if hi is None else ''}{_range_text(kind, shown)}, "
                  f"got {shown.text(x)}")
    small, large = MAGNITUDES
    if x != 0.0 and not small <= abs(x) <= large:
        u = "" if shown.unit in ("", "1") else f" {shown.unit}"
        raise check.ParameterError(
            name, f"{name} = {shown.text(x)} is outside the magnitudes the numerics hold, "
                  f"{small / shown.factor:.3g} to {large / shown.factor:.3g}{u}; no real "
                  f"axis comes near them (check the value and its unit)")
    if kind == "count":
        if x != int(x):
            raise check.ParameterError(
                name, f"{name} must be a positive integer, got {shown.text(x)}")
        return float(int(x))
    return x


@keywords
def check_modes(params: Mapping[str, Parameter]) -> None:
    """Check that the per-mode parameters of ``params`` all have one entry per mode.

    Parameters
    ----------
    params : Mapping of str to Parameter
        Parameters by name (a complete set, or any part of one).

    Raises
    ------
    ParameterError
        Naming the first per-mode parameter and every list's length, when they differ.

    See Also
    --------
    check_value : the check of one parameter's value.
    """
    lengths = {k: len(p.value) for k, p in params.items()
               if FULL_SCHEMA[k][1].startswith("*")}
    if len(set(lengths.values())) > 1:
        raise check.ParameterError(
            next(iter(lengths)), "per-mode parameters must all have the same length, got "
                                 + ", ".join(f"{k}={n}" for k, n in lengths.items()))


@keywords
def state_names(n_modes: int) -> list[str]:
    """Names of the plant states, in order.

    ``position_integral`` (rad s, azimuth): integral of the encoder error fed to the
    position PI. ``rate_integral`` (rad, wheel): integral of the rate-loop error.
    ``motor_angle``, ``wheel_angle``, ``structure_angle`` (rad, wheel coordinate):
    angles of the motors (divided by the gear ratio), of the wheels and of the rigid
    azimuth body (times track_radius / wheel_radius), each *minus the commanded wheel
    angle* ``wheel_ratio * integral of rate``. ``motor_rate``, ``wheel_rate``,
    ``structure_rate`` (rad/s, wheel coordinate): absolute rates. ``mode<i>`` (rad,
    wheel coordinate): contribution of flexible mode i to the rotation of the wheel
    attachment point, and ``mode<i>_rate`` its rate.

    Parameters
    ----------
    n_modes : int
        Number of structural modes (the length of the ``mode_*`` lists).

    See Also
    --------
    toolkit.models.size.model_states : the number of states of an axis file's model.
    """
    names = ["position_integral", "rate_integral", "motor_angle", "motor_rate",
             "wheel_angle", "wheel_rate", "structure_angle", "structure_rate"]
    for i in range(1, n_modes + 1):
        names += [f"mode{i}", f"mode{i}_rate"]
    return names




@keywords
def default_parameter(key: str) -> Parameter:
    """The parameter an axis file that leaves out one of :data:`OPTIONAL` gets.

    Parameters
    ----------
    key : str
        A key of :data:`OPTIONAL`.

    Returns
    -------
    Parameter
        Its default value, ``assumed``, with a note saying it is the default.
    """
    value = OPTIONAL[key]
    return Parameter(value, FULL_SCHEMA[key][0], COORDINATES[key], "assumed",
                     "not given: the default (an ideal, continuous servo without wind)",
                     origin="default", given="")
