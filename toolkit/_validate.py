"""Checks of user input at the public boundary.

Every check raises ``ValueError`` (or ``TypeError``) whose message names the parameter,
the value received and what is allowed, so that nothing downstream sees NaN or an
out-of-range number.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


def _show(value) -> str:
    arr = np.asarray(value)
    if arr.ndim == 0:
        return repr(value)
    return f"array of shape {arr.shape}"


def real_scalar(name: str, value) -> float:
    """Return ``value`` as a finite float, or raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a real number, got {value!r} of type "
                        f"{type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def positive(name: str, value) -> float:
    """A finite number > 0."""
    x = real_scalar(name, value)
    if x <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return x


def nonnegative(name: str, value) -> float:
    """A finite number >= 0."""
    x = real_scalar(name, value)
    if x < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return x


def in_range(name: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False) -> float:
    """A finite number in the interval [lo, hi] (ends open where asked)."""
    x = real_scalar(name, value)
    bad_lo = x <= lo if lo_open else x < lo
    bad_hi = x >= hi if hi_open else x > hi
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(f"{name} must lie in {left}{lo:g}, {hi:g}{right}, got {value!r}")
    return x


def choice(name: str, value, allowed: Iterable[str]) -> str:
    """One of a fixed set of strings."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return value


def finite_array(name: str, value, *, nonneg: bool = False, positive_: bool = False) -> np.ndarray:
    """A float array with no NaN or inf (and, where asked, no negative or zero entry)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number or array of them, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {_show(value)} containing NaN or inf")
    if nonneg and np.any(arr < 0):
        raise ValueError(f"{name} must be >= 0, got {_show(value)} with minimum {arr.min():g}")
    if positive_ and np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0, got {_show(value)} with minimum {arr.min():g}")
    return arr
