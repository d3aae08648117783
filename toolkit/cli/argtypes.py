"""The argument types of the ``dither`` command line and its parser class.

Every option's text is checked and converted here, before any model is loaded: a
quantity with its unit (``0.3mdeg/s``) becomes an SI float, a list (``a,b,c<unit>`` or
``start:stop:count<unit>``) a list of them, a path is checked to be readable or writable.
A failure is an ``argparse.ArgumentTypeError``, which the parser (:class:`Parser`) turns
into a :class:`~toolkit.errors.UsageError` of one line.
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import re
from collections.abc import Sequence
from pathlib import Path

from toolkit.core.files import check_output_path
from toolkit.core.magnitudes import MAGNITUDES
from toolkit.core.resources import check_workers, parse_bytes
from toolkit.core.units import MDEG, parse_quantity
from toolkit.errors import ParameterError, UsageError, WriteError
from toolkit.friction.waveforms import WAVEFORMS

__all__ = ["HelpFormatter", "Parser", "MAXIMUM", "MAX_POINTS", "quantity", "number", "values",
           "Span", "worker_count",
           "waveforms", "config_path", "output_path", "output_dir", "size",
           "monte_carlo_default"]


class HelpFormatter(argparse.HelpFormatter):
    """Help whose ``{monte_carlo}`` field is the default range of the option's Monte Carlo
    axis, read from :mod:`toolkit.studies.uncertainty` when help is printed (so that the
    defaults have one source and no help loads numpy or the sweep module)."""

    def _get_help_string(self, action):
        text = super()._get_help_string(action)
        if text and "{monte_carlo}" in text:
            text = text.replace("{monte_carlo}", monte_carlo_default(action.dest))
        return text


def monte_carlo_default(dest: str) -> str:
    """The default range of a Monte Carlo axis as the option would be written.

    Parameters
    ----------
    dest : str
        The option's destination: ``"rate_range"``, ``"mu_range"``, ``"a_range"`` or
        ``"vc_range"``.

    Returns
    -------
    str
        The range, e.g. ``"0.05,0.5mdeg/s"``.
    """
    # lazy: the study's defaults (no numpy, not the sweep) only when the help is printed
    from toolkit.studies import uncertainty as mc

    if dest == "rate_range":
        lo, hi = (x / MDEG for x in mc.RATE_RANGE)
        return f"{lo:g},{hi:g}mdeg/s"
    if dest == "vc_range":
        return f"{mc.VC_SCALE[0]:g} to {mc.VC_SCALE[1]:g} x the model's"
    lo, hi = {"mu_range": mc.MU_RANGE, "a_range": mc.A_RANGE}[dest]
    return f"{lo:g},{hi:g}"


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump) and exit status 2; options must be
    spelled out (no abbreviations, so that ``--a`` never means ``--amplitude``)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        raise UsageError(f"{self.prog}: error: {message}")


# ---------------------------------------------------------------------------------------
# numbers and quantities
# ---------------------------------------------------------------------------------------

def quantity(dimension: str, *, minimum: str = "positive"):
    """An argparse type: text with a unit -> SI float, checked against ``minimum``.

    Parameters
    ----------
    dimension : str
        The dimension the unit must have (``"rate"``, ``"time"``, ``"frequency"``,
        ``"angle"``; :func:`toolkit.core.units.parse_quantity`).
    minimum : {"positive", "nonnegative", "any"}
        The smallest value allowed.

    Returns
    -------
    callable
        The type: text -> float (SI).

    See Also
    --------
    number : a plain number.
    values : a list of quantities.
    """

    def parse(text: str) -> float:
        try:
            value = parse_quantity(text, dimension, name="value")
        except ValueError as exc:
            raise argparse.ArgumentTypeError(_strip(str(exc))) from None
        if minimum == "positive" and not value > 0.0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
        if minimum == "nonnegative" and not value >= 0.0:
            raise argparse.ArgumentTypeError(f"must be >= 0, got {text.strip()!r}")
        # the bound itself is allowed: "1000deg/s" read through its unit lands an ulp
        # or two either side of the radians the bound was computed in
        if dimension in MAXIMUM and abs(value) > MAXIMUM[dimension][0] * (1.0 + 1e-12):
            raise argparse.ArgumentTypeError(
                f"must be <= {MAXIMUM[dimension][1]}, got {text!r}")
        _check_magnitude(value, text, unit=_SI_UNIT.get(dimension, ""))
        return value

    parse.__name__ = dimension
    return parse


#: largest magnitude a quantity of the command line may have (SI, as written): a rate
#: of 1000 deg/s is over 1000 times the azimuth slew rate of a large wheel-and-track
#: telescope (the GBT's is 0.59 deg/s); far beyond it the friction, 16 orders of
#: magnitude below the drive torques, is lost in rounding and the predictions divide
#: by zero (the GBT-like model's exact predictor fails between 1e15 and 1e18 deg/s).
MAXIMUM = {"rate": (1000.0 * math.pi / 180.0, "1000deg/s")}

#: the SI unit of each dimension of :func:`quantity`, for the messages
_SI_UNIT = {"rate": "rad/s", "time": "s", "frequency": "Hz", "angle": "rad"}


def _check_magnitude(value: float, text: str, *, unit: str = "") -> None:
    """Refuse a number other than 0 outside :data:`toolkit.core.magnitudes.MAGNITUDES` (SI):
    beyond them the products of the numerics overflow or underflow (a step of 5e-324 s
    has no friction impulse, a sample rate of 1e300 Hz no finite amplitude), and no
    telescope axis or its servo comes near them."""
    small, large = MAGNITUDES
    if value != 0.0 and not small <= abs(value) <= large:
        u = f" {unit}" if unit else ""
        raise argparse.ArgumentTypeError(
            f"{text.strip()!r} is outside the magnitudes the numerics hold, {small:g} to "
            f"{large:g}{u} (or 0 where 0 is allowed)")


def _strip(msg: str) -> str:
    return msg[len("value: "):] if msg.startswith("value: ") else msg


def number(*, lo: float | None = None, hi: float | None = None, integer: bool = False):
    """An argparse type: a plain (dimensionless) number, optionally bounded.

    Parameters
    ----------
    lo, hi : float, optional
        The smallest and largest value allowed (default: unbounded).
    integer : bool
        Read an integer instead of a float.

    Returns
    -------
    callable
        The type: text -> float or int.

    See Also
    --------
    quantity : a number with its unit.
    """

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
        if not integer:
            _check_magnitude(value, text)
        return value

    parse.__name__ = "integer" if integer else "number"
    return parse


def values(dimension: str | None, *, minimum: str = "positive", lo=None):
    """An argparse type for a list of values.

    ``a,b,c<unit>`` (a trailing unit applies to the bare numbers before it; each value may
    also carry its own) or ``start:stop:count<unit>`` (evenly spaced, ends included; a
    long one is a lazy :class:`Span`).

    Parameters
    ----------
    dimension : str or None
        The dimension of each value (:func:`quantity`); None for dimensionless lists
        (mu, a).
    minimum : {"positive", "nonnegative", "any"}
        The smallest value allowed of a quantity.
    lo : float, optional
        The smallest value allowed of a dimensionless one.

    Returns
    -------
    callable
        The type: text -> list of float (or a :class:`Span`).

    See Also
    --------
    quantity : one value.
    """
    one = (quantity(dimension, minimum=minimum) if dimension is not None
           else number(lo=lo))
    unit_re = re.compile(r"^(.*?\d\.?)\s*([A-Za-z][A-Za-z/\- ]*)$")

    def parse(text: str) -> list[float]:
        text = text.strip()
        unit = ""
        m = unit_re.match(text)
        if dimension is not None and m:
            unit = m.group(2)
        if ":" in text:
            return _range(text, unit, one)
        items = [p.strip() for p in text.split(",")]
        if len(items) > MAX_POINTS:
            raise argparse.ArgumentTypeError(
                f"{len(items)} values, more than the limit of {MAX_POINTS:.0e} of a list")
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


#: the most values of one list of the command line (``start:stop:count``): a list of
#: 10^9 runs of 13 ms takes 75 days on two cores; the sweep's case limit (``--max-cases``,
#: 100 000 by default) refuses far fewer, on the product of the lists
MAX_POINTS = 10**9


def _range(text: str, unit: str, one):
    """``start:stop:count<unit>`` of :func:`values`, each end read by ``one``."""
    body = text[: len(text) - len(unit)] if unit else text
    parts = body.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"a range is start:stop:count, got {text!r}")
    try:
        count = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"the count of start:stop:count must be an integer, got {text!r}") from None
    if count < 1:
        raise argparse.ArgumentTypeError(f"the count must be >= 1, got {text!r}")
    if count > MAX_POINTS:
        raise argparse.ArgumentTypeError(
            f"the count must be <= {MAX_POINTS:.0e} (the limit of points of a list), "
            f"got {text!r}")
    start, stop = (one(p + unit) for p in parts[:2])
    if count == 1:
        return [start]
    span = Span(start, stop, count)
    return list(span) if count <= 10_000 else span  # a long one is checked first


class Span(Sequence):
    """``start:stop:count`` as a lazy sequence, so that a count of 1e8 costs nothing
    until the sweep's case limit (``--max-cases``) has been checked.

    Parameters
    ----------
    start, stop : float
        The first and the last value.
    count : int
        The number of values (>= 2), evenly spaced.
    """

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


def worker_count(text: str) -> int:
    """An argparse type: a number of local worker processes, 1 to
    :func:`toolkit.core.resources.max_workers` (4 per CPU).

    Parameters
    ----------
    text : str
        The number as written.

    Returns
    -------
    int
        The number of workers.
    """
    value = number(lo=1, integer=True)(text)
    try:
        return check_workers(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("workers ")) from None


def waveforms(text: str) -> list[str]:
    """An argparse type: a comma-separated list of dither waveforms.

    Parameters
    ----------
    text : str
        The list as written, e.g. ``"sine,square"``.

    Returns
    -------
    list of str
        The waveforms, each one of :data:`toolkit.friction.waveforms.WAVEFORMS`.
    """
    items = [w.strip() for w in text.split(",")]
    for w in items:
        if w not in WAVEFORMS:
            raise argparse.ArgumentTypeError(
                f"waveform must be one of {', '.join(WAVEFORMS)}, got {w!r}")
    return items


def size(text: str) -> float:
    """An argparse type: a memory size (``4GiB``) in bytes.

    Parameters
    ----------
    text : str
        The size as written (:func:`toolkit.core.resources.parse_bytes`).

    Returns
    -------
    float
        The size in bytes.
    """
    try:
        return parse_bytes(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


# ---------------------------------------------------------------------------------------
# paths
# ---------------------------------------------------------------------------------------

def config_path(text: str) -> Path:
    """An argparse type: an existing, readable file to read (an axis file, targets).

    Parameters
    ----------
    text : str
        The path as written.

    Returns
    -------
    pathlib.Path
        The path.
    """
    path = Path(text)
    try:
        if not path.exists():
            raise argparse.ArgumentTypeError(f"no such file {text!r}")
        if not path.is_file():
            raise argparse.ArgumentTypeError(f"not a file: {text!r}")
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte, a symlink loop
        raise argparse.ArgumentTypeError(f"cannot read {text!r}: {_reason(exc)}") from None
    if not os.access(path, os.R_OK):
        raise argparse.ArgumentTypeError(f"cannot read {text!r} (permission denied)")
    return path


def _reason(exc: BaseException) -> str:
    """The system's reason of a failed file operation, without the path it repeats."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc)


def _takes_files(folder: Path) -> OSError | None:
    """None when a new file can be made in ``folder``, else the system's error, worded as
    :func:`toolkit.core.files.atomic_write` words it.

    Tried by making (and at once removing) an empty temporary file there: permission
    bits do not tell (root passes them, /proc and read-only mounts refuse anyway)."""
    import tempfile

    try:
        fd, name = tempfile.mkstemp(prefix=".dither-probe-", dir=folder)
    except OSError as exc:
        if exc.errno == errno.ENOENT and folder.is_dir():
            return OSError(exc.errno, f"the folder {str(folder)!r} takes no new files")
        return exc
    os.close(fd)
    try:
        os.unlink(name)
    except OSError:
        pass
    return None


def _outside_package(path: Path) -> Path:
    """``path``, unless it lies inside the distribution's packages
    (:func:`toolkit.core.files.check_output_path`)."""
    try:
        return check_output_path(path, parameter="path")
    except ParameterError as exc:  # argparse names the option itself
        raise argparse.ArgumentTypeError(str(exc).removeprefix("path: ")) from None


def output_path(suffixes: tuple[str, ...]):
    """An argparse type: a file path to write, with one of ``suffixes``, in an existing,
    writable folder outside the distribution's packages (checked before any computing;
    :func:`toolkit.core.files.check_output_path`). The folder is tried (an empty
    temporary file made and removed there), the file name must fit its file system, and
    an existing FIFO, device or socket is refused, so that the write cannot fail there
    after the work; a folder that takes no files raises
    :class:`~toolkit.errors.WriteError` from the type (exit status 2, naming the path).

    Parameters
    ----------
    suffixes : tuple of str
        The suffixes allowed (``(".csv", ".npz")``); empty: any.

    Returns
    -------
    callable
        The type: text -> pathlib.Path.

    See Also
    --------
    output_dir : a folder to write into.
    """

    def parse(text: str) -> Path:
        path = Path(text)
        if suffixes and path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"must end in {' or '.join(suffixes)}, got {text!r}")
        try:
            if path.is_dir():
                raise argparse.ArgumentTypeError(f"{text!r} is a directory, not a file")
            if path.exists() and not path.is_file():  # a FIFO, a device: never replaced
                raise argparse.ArgumentTypeError(
                    f"{text!r} exists and is not a regular file (a device, a FIFO or a "
                    f"socket is never replaced); choose a file path")
            parent = path.parent if str(path.parent) else Path(".")
            if not parent.is_dir():
                raise argparse.ArgumentTypeError(f"folder {str(parent)!r} does not exist")
            if not os.access(parent, os.W_OK):
                raise argparse.ArgumentTypeError(f"folder {str(parent)!r} is not writable")
            checked = _outside_package(path)
            _name_fits(path, text)
            why = _takes_files(parent)
        except (OSError, ValueError) as exc:  # a name too long, a NUL byte, a loop
            raise argparse.ArgumentTypeError(f"cannot write {text!r}: {_reason(exc)}") from None
        if why is not None:  # a fault of the place, as a failed write says it (exit 2)
            raise WriteError(text, why)
        return checked

    parse.__name__ = "path"
    return parse


def output_dir(text: str) -> Path:
    """An argparse type: a folder to write into, existing or to be made in a writable one,
    outside the distribution's packages (:func:`toolkit.core.files.check_output_path`);
    tried as :func:`output_path` tries the folder of a file.

    Parameters
    ----------
    text : str
        The path as written.

    Returns
    -------
    pathlib.Path
        The path.

    See Also
    --------
    output_path : a file to write.
    """
    path = Path(text)
    try:
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r} exists and is not a folder")
        base = path if path.exists() else path.parent
        if not base.exists():
            raise argparse.ArgumentTypeError(f"folder {str(base)!r} does not exist")
        if not base.is_dir():
            raise argparse.ArgumentTypeError(f"{str(base)!r} is not a folder")
        if not os.access(base, os.W_OK):
            raise argparse.ArgumentTypeError(f"folder {str(base)!r} is not writable")
        checked = _outside_package(path)
        _name_fits(path, text)
        why = _takes_files(base)
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte, a loop
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: {_reason(exc)}") from None
    if why is not None:  # a fault of the place, as a failed write says it (exit 2)
        raise WriteError(text, why)
    return checked


def _name_fits(path: Path, text: str) -> None:
    """Refuse a file name longer than its folder's file system takes (``NAME_MAX``), so
    that the write fails here, not after the work."""
    parent = path.parent if str(path.parent) else Path(".")
    try:
        limit = os.pathconf(parent, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = 255
    # the temporary file of toolkit.core.files.atomic_write: "." + name + "." + 8 + ".tmp"
    if len(os.fsencode(path.name)) + 14 > limit:
        raise argparse.ArgumentTypeError(
            f"cannot write {text!r}: its file name is {len(os.fsencode(path.name))} bytes, "
            f"more than the {limit - 14} the folder's file system takes")
