"""Checks of user input at the public boundary.

Every check raises :class:`ParameterError` (a ``ValueError``; :class:`ParameterTypeError`
is also a ``TypeError``) whose message names the parameter, the value received and what
is allowed, and whose ``.parameter`` holds the parameter's API name, so that nothing
downstream sees NaN or an out-of-range number and a caller (the command line) can tell
bad input from a failure of the program without reading the message.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable
from typing import TYPE_CHECKING

from toolkit.core.magnitudes import MAGNITUDES  # noqa: F401 (re-exported)
from toolkit.core.signature import keywords
from toolkit.errors import ParameterError, ParameterTypeError  # noqa: F401 (re-exported)

if TYPE_CHECKING:  # numpy is imported by the checks of arrays only, when they run
    import numpy as np

__all__ = ["ParameterError", "ParameterTypeError", "numpy_types", "show_value", "real_scalar",
           "positive", "magnitude", "MAGNITUDES",
           "nonnegative", "in_range", "time_window", "choice", "real_array", "scalar_or_array",
           "finite_array", "integer"]


@keywords
def numpy_types(*names: str) -> tuple:
    """numpy's types of these names while numpy is loaded, else none: a value can be of a
    numpy type only once numpy is imported, so that a check of a scalar (an axis file's
    value, a command-line option) need not import it.

    Parameters
    ----------
    *names : str
        The types' names in numpy (``"integer"``, ``"floating"``, ``"ndarray"``).

    Returns
    -------
    tuple of type
        The types, for ``isinstance``; empty while numpy is not loaded.
    """
    np_ = sys.modules.get("numpy")
    return () if np_ is None else tuple(getattr(np_, n) for n in names)


@keywords
def show_value(value) -> str:
    """``value`` as an error message shows it: its repr, or the shape of an array.

    Parameters
    ----------
    value : object
        The value refused.
    """
    import numpy as np  # lazy: an error message of an array only

    arr = np.asarray(value)
    if arr.ndim == 0:
        return repr(value)
    return f"array of shape {arr.shape}"


@keywords
def real_scalar(name: str, value) -> float:
    """Return ``value`` as a finite float, or raise naming ``name``.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    """
    if isinstance(value, bool) or not (isinstance(value, int | float) or isinstance(
            value, numpy_types("integer", "floating"))):
        raise ParameterTypeError(name, f"{name} must be a real number, got {value!r} of "
                                       f"type {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(name, f"{name} must be finite, got {value!r}")
    return x


@keywords
def positive(name: str, value) -> float:
    """A finite number > 0.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    """
    x = real_scalar(name, value)
    if x <= 0.0:
        raise ParameterError(name, f"{name} must be > 0, got {value!r}")
    return x




@keywords
def magnitude(name: str, value, *, unit: str = "") -> float:
    """A finite number > 0 within :data:`MAGNITUDES`.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    unit : str, optional
        Its SI unit, for the message.
    """
    x = positive(name, value)
    small, large = MAGNITUDES
    if not small <= x <= large:
        u = f" {unit}" if unit else ""
        raise ParameterError(name, f"{name} = {value!r}{u} is outside the magnitudes the "
                                   f"numerics hold, {small:g} to {large:g}{u}")
    return x


@keywords
def nonnegative(name: str, value) -> float:
    """A finite number >= 0.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    """
    x = real_scalar(name, value)
    if x < 0.0:
        raise ParameterError(name, f"{name} must be >= 0, got {value!r}")
    return x


@keywords
def in_range(name: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False) -> float:
    """A finite number in the interval [lo, hi] (ends open where asked).

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    lo, hi : float
        The ends of the interval.
    lo_open, hi_open : bool
        Whether the lower or upper end is excluded.
    """
    x = real_scalar(name, value)
    bad_lo = x <= lo if lo_open else x < lo
    bad_hi = x >= hi if hi_open else x > hi
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ParameterError(name, f"{name} must lie in {left}{lo:g}, {hi:g}{right}, "
                                   f"got {value!r}")
    return x


@keywords
def time_window(name: str, value, start: float, end: float) -> tuple[float, float]:
    """A ``(t_start, t_end)`` pair in s with ``start <= t_start < t_end <= end``; the
    entries are named ``name[0]`` and ``name[1]``.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    start, end : float
        The earliest ``t_start`` and the latest ``t_end``, s.
    """
    if not isinstance(value, tuple | list) or len(value) != 2:
        raise ParameterError(name, f"{name} must be a (t_start, t_end) pair in s, got "
                                   f"{value!r}")
    t0 = in_range(f"{name}[0]", value[0], start, end)
    return t0, in_range(f"{name}[1]", value[1], t0, end, lo_open=True)


@keywords
def choice(name: str, value, allowed: Iterable[str]) -> str:
    """One of a fixed set of strings.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    allowed : iterable of str
        The strings allowed.
    """
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise ParameterError(name, f"{name} must be one of "
                                   f"{', '.join(map(repr, allowed))}, got {value!r}")
    return value


@keywords
def real_array(name: str, value, *, what: str = "a real number or array of them") -> np.ndarray:
    """``value`` as a float array; anything that is not real numbers is a
    ``ParameterTypeError`` naming ``name`` and ``what`` it must be. NaN and inf pass.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    what : str
        What the value must be, for the error message.
    """
    import numpy as np  # lazy: the checks of scalars need no numpy

    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterTypeError(name, f"{name} must be {what}, got {value!r}") from None


@keywords
def scalar_or_array(value, *, dtype=None):
    """``value`` as an array, or as a numpy scalar when it has no dimension: what a
    function of a scalar-or-array argument returns.

    Parameters
    ----------
    value : array_like
        The value.
    dtype : data-type, optional
        The array's type (default numpy's choice).
    """
    import numpy as np  # lazy: the checks of scalars need no numpy

    arr = np.asarray(value, dtype=dtype)
    return arr[()] if arr.ndim == 0 else arr


@keywords
def finite_array(name: str, value, *, nonneg: bool = False, positive_: bool = False) -> np.ndarray:
    """A float array with no NaN or inf (and, where asked, no negative or zero entry).

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    nonneg : bool
        Refuse negative entries.
    positive_ : bool
        Refuse negative and zero entries.
    """
    import numpy as np  # lazy: the checks of scalars need no numpy

    arr = real_array(name, value)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, f"{name} must be finite, got {show_value(value)} containing "
                                   "NaN or inf")
    if nonneg and np.any(arr < 0):
        raise ParameterError(name, f"{name} must be >= 0, got {show_value(value)} with minimum "
                                   f"{arr.min():g}")
    if positive_ and np.any(arr <= 0):
        raise ParameterError(name, f"{name} must be > 0, got {show_value(value)} with minimum "
                                   f"{arr.min():g}")
    return arr


@keywords
def integer(name: str, value, *, minimum: int | None = None, what: str = "an integer") -> int:
    """An integer (Python ``int`` or numpy integer, never ``bool``), ``>= minimum``.

    Floats are refused even when whole (``3.0``): a count given as a float is usually a
    unit mistake. ``what`` names the kind in the message (``"a non-negative integer"``).

    Parameters
    ----------
    name : str
        The parameter's name, for the error message.
    value : object
        The value given.
    minimum : int, optional
        The smallest value allowed (default no bound).
    what : str
        The kind of integer, for the error message.

    Examples
    --------
    >>> import numpy as np
    >>> from toolkit.core.checks import integer
    >>> integer("workers", np.int64(2), minimum=1)
    2
    >>> try:
    ...     integer("workers", True, minimum=1)
    ... except ValueError as exc:
    ...     print(exc)
    workers must be an integer >= 1, got True of type bool
    """
    if isinstance(value, bool) or not (isinstance(value, int)
                                       or isinstance(value, numpy_types("integer"))):
        bound = "" if minimum is None or what != "an integer" else f" >= {minimum}"
        raise ParameterTypeError(name, f"{name} must be {what}{bound}, got {value!r} of type "
                                       f"{type(value).__name__}")
    if minimum is not None and value < minimum:
        bound = "" if what != "an integer" else f" >= {minimum}"
        raise ParameterError(name, f"{name} must be {what}{bound}, got {value!r}")
    return int(value)
