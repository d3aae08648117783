"""Unit conversions at the edges of the toolkit.

Everything inside is SI: rad, rad/s, N m, N, s, Hz. These helpers convert to and from
the units servo engineers quote (mdeg, arcsec, deg/s, mdeg/s, lb-in), and parse
quantities written with their unit, as on the command line (``"0.3mdeg/s"``).
"""

from __future__ import annotations

import math
import re

from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["DEG", "MDEG", "ARCSEC", "LBF_IN", "UNITS", "FILE_UNITS", "ANGLE_UNITS",
           "SIGNAL_UNITS", "parse_quantity", "counted", "display_units"]

DEG = math.pi / 180.0  #: one degree in rad
MDEG = DEG * 1e-3  #: one millidegree in rad
ARCSEC = DEG / 3600.0  #: one arcsecond in rad
LBF_IN = 4.4482216152605 * 0.0254  #: one pound-force inch in N m (exact by definition)

#: unit name -> (dimension, factor to SI)
UNITS: dict[str, tuple[str, float]] = {
    "rad": ("angle", 1.0),
    "deg": ("angle", DEG),
    "mdeg": ("angle", MDEG),
    "arcsec": ("angle", ARCSEC),
    "rad/s": ("rate", 1.0),
    "deg/s": ("rate", DEG),
    "mdeg/s": ("rate", MDEG),
    "arcsec/s": ("rate", ARCSEC),
    "deg/min": ("rate", DEG / 60.0),
    "Hz": ("frequency", 1.0),
    "rad/s_freq": ("angular_frequency", 1.0),
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "Nm": ("torque", 1.0),
    "N m": ("torque", 1.0),
    "kNm": ("torque", 1e3),
    "lb-in": ("torque", LBF_IN),
    "lbf-in": ("torque", LBF_IN),
}


#: units an axis file may write for a parameter besides its SI unit and the angle and
#: rate units of :data:`UNITS`: spelling -> (the SI unit it means, factor to SI)
FILE_UNITS: dict[str, tuple[str, float]] = {
    "kg m2": ("kg m^2", 1.0), "kg*m^2": ("kg m^2", 1.0), "Nm/rad": ("N m/rad", 1.0),
    "-": ("1", 1.0), "": ("1", 1.0)}

#: units the printed pointing errors may take (``--units``, ``describe(angle_unit=...)``)
ANGLE_UNITS: tuple[str, ...] = ("mdeg", "arcsec")

#: SI unit of every named signal, table column and statistic the toolkit writes (CSV
#: headers ``max_xel [rad]``, JSON ``units`` maps): outputs of the GBT model, the
#: simulator's recorded signals, the sweep's parameters and window statistics. ``"1"``
#: is dimensionless, ``""`` text or a flag.
SIGNAL_UNITS: dict[str, str] = {
    # time and the simulator's signals
    "t": "s", "dt": "s", "duration": "s", "t0": "s", "t1": "s", "ramp": "s",
    "velocity": "rad/s", "friction": "N m", "applied": "N m", "stuck": "0/1",
    # outputs of the telescope model
    "elevation_error": "rad", "cross_elevation_error": "rad", "encoder_error": "rad",
    "pinion_torque": "N m", "pinion_angle": "rad", "pinion_rate": "rad/s",
    # sweep parameters
    "amplitude": "rad/s", "frequency": "Hz", "waveform": "", "rate": "rad/s", "mu": "1",
    "a": "1", "vc": "rad/s", "seed": "1",
    # window statistics
    "max_el": "rad", "max_xel": "rad", "pp_el": "rad", "pp_xel": "rad",
    "stuck_fraction": "1", "max_stuck_time": "s",
}


_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/\- ]+?)\s*$")


@keywords
def parse_quantity(text: str, dimension: str, *, name: str = "quantity") -> float:
    """Parse ``"0.3mdeg/s"``-style text of the given dimension into SI.

    Raises ``ValueError`` naming ``name`` when the text has no unit, an unknown unit, or
    a unit of another dimension.

    Parameters
    ----------
    text : str
        A number followed by its unit.
    dimension : str
        The dimension the unit must have, as in :data:`UNITS` (``"angle"``,
        ``"rate"``, ...).
    name : str
        What the text is, for the error message.

    Examples
    --------
    >>> from toolkit.core.units import MDEG, parse_quantity
    >>> round(parse_quantity("0.3mdeg/s", "rate") / MDEG, 12)
    0.3
    >>> try:
    ...     parse_quantity("0.3", "rate", name="--rate")
    ... except ValueError as exc:
    ...     print(exc)
    --rate: cannot read '0.3'; write a number followed by its unit, ...
    """
    m = _QUANTITY.match(str(text))
    if not m:
        raise ParameterError(
            name, f"{name}: cannot read {text!r}; write a number followed by its unit, "
                  f"for example {_EXAMPLE.get(dimension, '1s')!r}")
    number, unit = float(m.group(1)), m.group(2).strip()
    allowed = sorted(u for u, (dim, _) in UNITS.items() if dim == dimension)
    if unit not in UNITS or UNITS[unit][0] != dimension:
        raise ParameterError(
            name, f"{name}: unknown unit {unit!r} in {text!r}; "
                  f"allowed: {', '.join(allowed)}")
    if not math.isfinite(number):
        raise ParameterError(
            name, f"{name}: value must be finite, got {text!r}")
    return number * UNITS[unit][1]


@keywords
def counted(n, noun: str, *, plural: str | None = None) -> str:
    """``"1 case"``, ``"3 cases"``, ``"1 frequency"`` (with ``plural="frequencies"``): a
    count with its noun in the number it takes.

    Parameters
    ----------
    n : int
        The count.
    noun : str
        The noun, singular.
    plural : str, optional
        Its plural (default the noun with an ``s``).

    Examples
    --------
    >>> from toolkit.core.units import counted
    >>> counted(1, "case"), counted(2, "case"), counted(0, "frequency", plural="frequencies")
    ('1 case', '2 cases', '0 frequencies')
    """
    return f"{n} {noun if n == 1 else (plural or noun + 's')}"


_NUMBER = r"[-+]?\d[\d.]*(?:e[-+]?\d+)?"


@keywords
def display_units(text: str, *, angle: str = "mdeg") -> str:
    """A toolkit message with its SI quantities in the units the command line and the
    design document print: rates and amplitudes (``velocity 8.7e-05 rad/s``,
    ``at 6.7e-04 rad/s``) in mdeg/s, angles (``7.7e-07 rad``) in ``angle``; angular
    frequencies (``frequency 5.5 rad/s``) and compound units (``N m s/rad``) stay as
    they are.

    Parameters
    ----------
    text : str
        The message.
    angle : str
        The unit angles are shown in, a key of :data:`UNITS`.

    Examples
    --------
    >>> from toolkit.core.units import display_units
    >>> display_units("steady sliding velocity 0.000115192 rad/s, error 7.7e-07 rad")
    'steady sliding velocity 6.6 mdeg/s, error 0.04412 mdeg'
    """
    def shown(value: float, unit: str) -> str:
        return f"{value / UNITS[unit][1]:.4g} {unit}"

    text = re.sub(rf"(velocity|rate|amplitude|deviation|at) (\(?)({_NUMBER}) rad/s\b",
                  lambda m: f"{m[1]} {m[2]}{shown(float(m[3]), 'mdeg/s')}", text)
    return re.sub(rf"(?<![\w.])({_NUMBER}) rad\b(?![/\w])",
                  lambda m: shown(float(m[1]), angle), text)


_EXAMPLE = {"rate": "0.3mdeg/s", "angle": "1.4mdeg", "frequency": "30Hz", "time": "40s",
            "torque": "5642Nm"}
