"""Unit conversions at the edges of the toolkit.

Everything inside is SI: rad, rad/s, N m, N, s, Hz. These helpers convert to and from
the units servo engineers quote (mdeg, arcsec, deg/s, mdeg/s, lb-in), and parse
quantities written with their unit. One parser reads the quantities of the command line
(``"0.3mdeg/s"``, ``"5kHz"``; :func:`parse_quantity`) and of the axis files
(``"8e4 kN m/rad"``; :func:`toolkit.models.axisfile.quantity_in_si`): the text is checked
against :data:`QUANTITY_GRAMMAR` (nothing is evaluated), a unit of :data:`UNITS` is read
from that table, and any other is read by pint (:func:`quantity_to_si`), which is
imported only then.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping

from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["DEG", "MDEG", "ARCSEC", "LBF_IN", "UNITS", "FILE_UNITS", "ANGLE_UNITS",
           "SIGNAL_UNITS", "parse_quantity", "split_quantity", "quantity_to_si", "DIMENSIONS",
           "QUANTITY_GRAMMAR",
           "MAX_QUANTITY_CHARS", "MAX_UNIT_EXPONENT", "MAX_UNIT_NAMES", "MAX_UNIT_NESTING",
           "counted", "display_units"]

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
    "min": ("time", 60.0),
    "h": ("time", 3600.0),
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
    # one drive group's signals of a run with the meshes' play (``mesh_torque[east]``)
    "mesh_torque": "N m", "motor_torque": "N m",
    # sweep parameters
    "amplitude": "rad/s", "frequency": "Hz", "waveform": "", "rate": "rad/s", "mu": "1",
    "a": "1", "vc": "rad/s", "seed": "1",
    # window statistics
    "max_el": "rad", "max_xel": "rad", "pp_el": "rad", "pp_xel": "rad",
    "stuck_fraction": "1", "max_stuck_time": "s",
}


_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/\- ]+?)\s*$")

#: the dimensions :func:`parse_quantity` reads: name -> (pint unit of the SI value,
#: allowed exponents of the radian in the unit's root units, what it is, an example)
DIMENSIONS: dict[str, tuple[str, tuple[int, ...], str, str]] = {
    "angle": ("rad", (1,), "an angle (rad, deg, mdeg, arcsec)", "1.4mdeg"),
    "rate": ("rad/s", (1,), "an angular rate (rad/s, deg/s, mdeg/s, arcsec/s)", "0.3mdeg/s"),
    "frequency": ("Hz", (0,), "a frequency in cycles per second (Hz, kHz)", "30Hz"),
    "time": ("s", (0,), "a time (s, ms, min)", "40s"),
    "torque": ("N*m", (0,), "a torque (N m, kN m, lbf ft, lbf in)", "5642Nm"),
}


@keywords
def parse_quantity(text: str, dimension: str, *, name: str = "quantity") -> float:
    """Parse ``"0.3mdeg/s"``-style text of the given dimension into SI.

    A unit of :data:`UNITS` (``mdeg/s``, ``ms``, ``lb-in``) is read from that table;
    any other unit of the right dimension (``kHz``, ``min``, ``arcmin/s``, ``kN m``) by
    pint, as in the axis files (:func:`quantity_to_si`). A space between the number and
    the unit is optional.

    Raises ``ValueError`` naming ``name`` when the text has no unit, an unknown unit, or
    a unit of another dimension.

    Parameters
    ----------
    text : str
        A number followed by its unit.
    dimension : str
        The dimension the unit must have, a key of :data:`DIMENSIONS` (``"angle"``,
        ``"rate"``, ``"frequency"``, ``"time"``, ``"torque"``).
    name : str
        What the text is, for the error message.

    Examples
    --------
    >>> from toolkit.core.units import MDEG, parse_quantity
    >>> round(parse_quantity("0.3mdeg/s", "rate") / MDEG, 12)
    0.3
    >>> parse_quantity("5kHz", "frequency")
    5000.0
    >>> try:
    ...     parse_quantity("0.3", "rate", name="--rate")
    ... except ValueError as exc:
    ...     print(exc)
    --rate: cannot read '0.3'; write a number followed by its unit, ...
    """
    pint_unit, radians, what, example = DIMENSIONS[dimension]
    m = _QUANTITY.match(str(text))
    if m:  # a unit of the toolkit's own table: no pint
        number, unit = float(m.group(1)), m.group(2).strip()
        if unit in UNITS and UNITS[unit][0] == dimension:
            if not math.isfinite(number):
                raise ParameterError(name, f"{name}: value must be finite, got {text!r}")
            return number * UNITS[unit][1]
    try:
        number, unit = split_quantity(text, name=name)
    except ParameterError as exc:
        if not re.search(r"[^\W\d_]", str(text)):  # no unit at all
            unit = ""
        else:  # outside the grammar: the reason, from "name: 'text': ..."
            raise ParameterError(name, f"{name}: {str(exc)[len(name) + 3:]}") from None
    if not unit:
        raise ParameterError(
            name, f"{name}: cannot read {text!r}; write a number followed by its unit, "
                  f"for example {example!r}")
    return quantity_to_si(text, pint_unit, radians=radians, what=what, example=example,
                          name=name, prefix=f"{name}: {str(text).strip()!r}")


@functools.lru_cache(maxsize=1)
def _registry():
    import pint  # pint: only for a unit the toolkit does not know itself

    return pint.UnitRegistry()


@keywords
def quantity_to_si(text: str, pint_unit: str, *, radians: tuple[int, ...] = (0,),
                   what: str, example: str, name: str, prefix: str | None = None,
                   fast: Mapping[str, float] | None = None) -> float:
    """The text of a quantity in the SI unit ``pint_unit``, read by pint: the one
    conversion of the command line's and the axis files' quantities.

    The text is first split into its number and its unit by :func:`split_quantity`
    (nothing is evaluated), and pint is given the two separately. Radians are
    dimensionless to pint, so the unit's exponent of the radian is checked apart:
    ``"2 rad/s"`` is not a frequency, ``"0.67 Hz"`` not an angular rate.

    Parameters
    ----------
    text : str
        The quantity as written, ``"8e4 kN m/rad"``.
    pint_unit : str
        The SI unit of the result, as pint spells it (``"N*m/rad"``).
    radians : tuple of int
        The exponents of the radian the unit may have (``(1,)`` for an angle or an
        angular rate, ``(-1, 0)`` for a stiffness per radian or without it).
    what : str
        What the quantity is, with its usual units, for messages
        (``"an angle (rad, deg, mdeg, arcsec)"``).
    example : str
        A quantity of the right kind, for messages (``"45 deg"``).
    name : str
        The parameter, as :class:`~toolkit.errors.ParameterError` names it.
    prefix : str, optional
        How the messages start (default ``name = 'text'``).
    fast : mapping of str to float, optional
        Units read without pint: spelling -> its size in ``pint_unit``.

    Returns
    -------
    float
        The value in ``pint_unit``, finite.

    Raises
    ------
    ParameterError
        Naming ``name`` and the text: on text outside the grammar, an unknown unit, a
        unit of another dimension (or with the radian where none belongs), a value
        that is not finite.

    Examples
    --------
    >>> from toolkit.core.units import quantity_to_si
    >>> quantity_to_si("8e4 kN m/rad", "N*m/rad", radians=(-1, 0), what="a stiffness",
    ...       example="8e4 kN m/rad", name="gear_stiffness")
    80000000.0
    """
    prefix = prefix if prefix is not None else f"{name} = {text!r}"
    expected = f"expected {what}"
    number, tail = split_quantity(text, name=name)

    def finite(value: float) -> float:
        if not math.isfinite(value):
            raise ParameterError(name, f"{prefix}: must be finite")
        return value

    if fast and tail in fast:
        return finite(number * fast[tail])
    import pint  # pint: only for a unit the toolkit does not know itself

    ureg = _registry()
    try:
        q = ureg.Quantity(number, tail or "dimensionless")
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError) as exc:
        raise ParameterError(name, f"{prefix}: unknown unit ({exc}); {expected}") from None
    except Exception:  # pint's parser raises assorted errors on malformed text
        raise ParameterError(name, f"{prefix}: cannot read it as a number with a unit; "
                                   f"{expected}, e.g. {example!r}") from None
    if not isinstance(q, ureg.Quantity):
        q = ureg.Quantity(q)
    if not isinstance(q.magnitude, int | float) or isinstance(q.magnitude, bool):
        raise ParameterError(name, f"{prefix}: not a single number with a unit; {expected}")
    root = dict(ureg.get_root_units(q.units)[1]._units)
    if root.get("radian", 0) not in radians:
        hint = ""
        if pint_unit == "Hz":
            hint = " (an angular frequency in rad/s is 2 pi times the frequency in Hz)"
        elif radians == (1,) and not tail:
            hint = (" (a bare number is not read for an angle; give the angle unit, "
                    f"e.g. {example!r})")
        raise ParameterError(name, f"{prefix}: unit {str(q.units)!r} is not {what[2:]}"
                                   f"; {expected}{hint}")
    try:
        value = q.to(pint_unit).magnitude
    except pint.errors.DimensionalityError:
        raise ParameterError(
            name, f"{prefix}: unit {str(q.units)!r} has the wrong dimension "
                  f"({q.dimensionality}); {expected}") from None
    return finite(float(value))


#: the longest text of a quantity in a file, characters
MAX_QUANTITY_CHARS = 100
#: the largest magnitude of a unit's exponent, counting those of enclosing parentheses
#: (``m^4``, ``(m^2)^2``)
MAX_UNIT_EXPONENT = 4
#: the most unit names in one unit (``kg m^2/s^2`` has three)
MAX_UNIT_NAMES = 8
#: the deepest nesting of parentheses in a unit
MAX_UNIT_NESTING = 3

#: what :func:`split_quantity` accepts, for messages and the documentation
QUANTITY_GRAMMAR = (
    f"a number (decimal or scientific, optional sign: 2700, -0.5, 8e4) followed by a unit "
    f"made only of unit names (kg, kN, mdeg, lbf, %), '*', '/', spaces, parentheses and "
    f"integer exponents ('^2', '**2', '^-1') of at most {MAX_UNIT_EXPONENT} in magnitude, "
    f"at most {MAX_UNIT_NAMES} names, e.g. '8e4 kN m/rad'")

# a number; inf and nan are read to be refused as not finite
_NUMBER_HEAD = re.compile(r"\s*([-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
                          r"|(?i:infinity|inf|nan)(?![^\W\d])))")
_UNIT_TOKEN = re.compile(r"\s*(?:(?P<name>%|[^\W\d]+)|(?P<pow>\*\*|\^)|(?P<op>[*/])"
                         r"|(?P<open>\()|(?P<close>\))|(?P<int>-?\d+)|(?P<other>\S))")


@keywords
def split_quantity(text: str, *, name: str = "quantity") -> tuple[float, str]:
    """Split the text of a quantity into its number and its unit, checking both against
    :data:`QUANTITY_GRAMMAR` without evaluating anything.

    The number is read by ``float`` and the unit is only checked to be unit names joined
    by ``*``, ``/``, spaces and parentheses with small integer exponents, so that a text
    such as ``"9**9**9 kg"`` is refused at once instead of being computed; a unit library
    may then be given the number and the unit separately.

    Parameters
    ----------
    text : str
        The quantity as written, ``"8e4 kN m/rad"``.
    name : str
        What the text is, for the error message (``"gear_stiffness"``).

    Returns
    -------
    number : float
        The number, finite.
    unit : str
        The unit as written, stripped (``""``: none).

    Raises
    ------
    ParameterError
        Naming ``name``, the text and what is allowed, on anything else.

    Examples
    --------
    >>> from toolkit.core.units import split_quantity
    >>> split_quantity("8e4 kN m/rad")
    (80000.0, 'kN m/rad')
    >>> try:
    ...     split_quantity("9**9**9 kg", name="moving_mass")
    ... except ValueError as exc:
    ...     print(str(exc)[:62])
    moving_mass = '9**9**9 kg': '**' after the number; a quantity
    """
    text = str(text)

    def refuse(reason: str):
        return ParameterError(name, f"{name} = {text!r}: {reason}; a quantity is "
                                    f"{QUANTITY_GRAMMAR}")

    if len(text) > MAX_QUANTITY_CHARS:
        raise refuse(f"longer than {MAX_QUANTITY_CHARS} characters")
    m = _NUMBER_HEAD.match(text)
    if not m:
        raise refuse("no number first")
    number = float(m.group(1))
    if not math.isfinite(number):
        raise ParameterError(name, f"{name} = {text!r}: must be finite")
    unit = text[m.end():].strip()
    if unit:
        _check_unit(unit, refuse)
    return number, unit


def _check_unit(unit: str, refuse) -> None:
    """Refuse (``refuse(reason)`` is the error) a unit outside the grammar."""
    tokens, pos = [], 0
    while pos < len(unit):
        m = _UNIT_TOKEN.match(unit, pos)
        if m is None:  # only trailing blanks are left
            break
        tokens.append((m.lastgroup, m.group(m.lastgroup)))
        pos = m.end()
    tokens.append(("end", ""))
    state = {"i": 0, "names": 0}

    def peek():
        return tokens[state["i"]]

    def take():
        state["i"] += 1
        return tokens[state["i"] - 1]

    def factor(depth: int) -> int:
        kind, tok = take()
        if kind == "name":
            state["names"] += 1
            if state["names"] > MAX_UNIT_NAMES:
                raise refuse(f"more than {MAX_UNIT_NAMES} unit names")
            power = 1
        elif kind == "open":
            if depth >= MAX_UNIT_NESTING:
                raise refuse(f"parentheses nested deeper than {MAX_UNIT_NESTING}")
            power = product(depth + 1)
            if take()[0] != "close":
                raise refuse("a '(' without its ')'")
        else:
            where = "after the number" if state["i"] == 1 else "where a unit name belongs"
            raise refuse(f"{tok!r} {where}" if tok else "a unit ends with an operator")
        if peek()[0] == "pow":
            take()
            kind, tok = take()
            if kind != "int":
                raise refuse(f"the exponent {tok!r} is not an integer")
            power *= abs(int(tok))
            if power > MAX_UNIT_EXPONENT:
                raise refuse(f"an exponent above {MAX_UNIT_EXPONENT} in magnitude")
        return power

    def product(depth: int) -> int:
        power = factor(depth)
        while True:
            kind = peek()[0]
            if kind == "op":
                take()
            elif kind not in ("name", "open"):
                return power
            power = max(power, factor(depth))

    product(0)
    kind, tok = peek()
    if kind != "end":
        raise refuse(f"{tok!r} where a unit name, '*' or '/' belongs")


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

