"""Brent's method for a bracketed root of a scalar function, without scipy.optimize.

``scipy.optimize`` takes a third of a second to import (it loads its linear-programming
and global optimisers with it), more than the command line's whole design at the GBT
model's size; the predictors only need the bracketed root finder. This is the same
algorithm as ``scipy.optimize.brentq`` (the C routine ``brentq.c``: inverse quadratic
interpolation or secant steps, kept when short enough, bisection otherwise, and a step
of at least the tolerance), with the same tolerance rule and the same arithmetic, so it
returns the same roots (``tests/core/test_roots.py`` compares both).

References
----------
.. [1] R. P. Brent, "Algorithms for Minimization without Derivatives", Prentice-Hall
   1973, ch. 4.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core.signature import keywords

__all__ = ["brentq"]

_EPS = float(np.finfo(float).eps)


@keywords
def brentq(f, a: float, b: float, *, xtol: float = 2e-12, rtol: float = 4 * _EPS,
           maxiter: int = 100) -> float:
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` differ in sign.

    Parameters
    ----------
    f : callable
        Scalar function of a float.
    a, b : float
        The bracket.
    xtol, rtol : float
        The root is returned once the bracket is below ``xtol + rtol |x|`` (xtol > 0,
        rtol >= 4 eps, as scipy requires).
    maxiter : int
        Iterations before giving up.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If ``f(a)`` and ``f(b)`` have the same sign, a tolerance is out of range, or
        ``f`` gives NaN.
    RuntimeError
        If the root is not bracketed to the tolerance within ``maxiter`` iterations.
    """
    if not xtol > 0:
        raise ValueError(f"xtol must be > 0, got {xtol!r}")
    if not rtol >= 4 * _EPS:
        raise ValueError(f"rtol must be >= 4 eps ({4 * _EPS:g}), got {rtol!r}")

    def value(x):
        fx = float(f(x))
        if math.isnan(fx):
            raise ValueError(f"the function value at x={x:g} is NaN; the root finder "
                             f"cannot continue")
        return fx

    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = value(xpre), value(xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and (
                math.copysign(1.0, fpre) != math.copysign(1.0, fcur)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # good short step
                spre, scur = scur, stry
            else:  # bisect
                spre = scur = sbis
        else:  # bisect
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = value(xcur)
    raise RuntimeError(f"the root was not bracketed to the tolerance in {maxiter} "
                       f"iterations (last x={xcur!r})")
