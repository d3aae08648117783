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

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords

__all__ = ["SCHEMA", "SERVO_SCHEMA", "FULL_SCHEMA", "OPTIONAL", "CONTROLLERS",
           "WIND_SPECTRA", "TEXT_CHOICES", "default_parameter",
           "Parameter", "check_value", "check_modes", "state_names", "INPUTS",
           "OUTPUTS", "PROVENANCES", "COORDINATES", "COORDINATE_NAMES", "DESCRIPTIONS",
           "GBT_TOML", "GBT_DITHERED_TOML", "BUILT_IN_FILES", "is_built_in"]

#: the built-in GBT-like model's parameter file
GBT_TOML = Path(__file__).resolve().parent / "data" / "gbt.toml"
#: the GBT-like axis with the stiff drive chain calibrated to the paper's dithered
#: results too (an axis file on the built-in base; docs/guide/gbt-dithered.md)
GBT_DITHERED_TOML = GBT_TOML.with_name("gbt_dithered.toml")
#: the package's own model files, never written by the toolkit
BUILT_IN_FILES = (GBT_TOML, GBT_DITHERED_TOML)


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


@keywords
@dataclass(frozen=True)
class Parameter:
    """One model parameter with its unit, coordinate and provenance.

    Parameters
    ----------
    value, unit, coordinate, provenance, note, origin, given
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


@keywords
def check_value(key: str, value):
    """A parameter's value (already SI) checked against :data:`SCHEMA`.

    Parameters
    ----------
    key : str
        The parameter's name, a key of :data:`FULL_SCHEMA`.
    value : float or sequence of float
        The value in the parameter's SI unit; a non-empty sequence (one entry per
        structural mode) for the per-mode parameters.

    Returns
    -------
    float or tuple of float
        The value, as the model stores it.

    Raises
    ------
    ParameterError
        When the value is outside what the schema allows (a negative stiffness, a
        damping outside [0, 1), a fractional wheel count, ...); the message names
        ``key`` and the value.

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
        if not isinstance(value, list | tuple | np.ndarray) or len(value) == 0:
            raise check.ParameterError(
                key, f"{key} must be a non-empty list with one entry per mode, "
                     f"got {value!r}")
        return tuple(_check_scalar(f"{key}[{i}]", v, kind[1:]) for i, v in enumerate(value))
    return _check_scalar(key, value, kind)


def _check_scalar(name: str, value, kind: str) -> float:
    if kind == "pos":
        return check.positive(name, value)
    if kind == "nonneg":
        return check.nonnegative(name, value)
    if kind == "damp":
        return check.in_range(name, value, 0.0, 1.0, hi_open=True)
    if kind == "angle":
        return check.in_range(name, value, 0.0, math.pi / 2, hi_open=True)
    if kind == "stiction":
        x = check.real_scalar(name, value)
        if x < 1.0:
            raise check.ParameterError(
                name, f"{name} must be >= 1 (stiction at least Coulomb), got {value!r}")
        return x
    if kind == "count":
        x = check.positive(name, value)
        if x != int(x):
            raise check.ParameterError(name, f"{name} must be a positive integer, got {value!r}")
        return float(int(x))
    return check.real_scalar(name, value)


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
