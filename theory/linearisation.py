"""Linearised smooth image (paper eq. 13-14) and how far the straight line holds.

The smooth image is replaced near ``v = 0`` by its tangent ``T_lin = g v`` with
``g = dT_hat/dv`` at 0 (paper eq. 13: ``g = -2 Tc/(pi d0)`` for sine dither). The
relative error of that line::

    e(x) = |T_lin - T_hat| / |T_hat|,   x = v / d0 >= 0 (e is even in x),

says where it can be trusted. The paper says "good for v < 0.5 d0"; for the sine
``e(1/2) = 1 - 3/pi = 4.5 %`` exactly, and the 5 % and 10 % points are returned by
:func:`linear_band` (solved to 30 digits with mpmath).

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 13 (gain), eq. 14 (``k_o = -2 Tc k_r/(pi d0)``), Fig. 7.

Notes
-----
Eq. 14 writes ``v = k_r r``: the slow wheel rate is proportional to the commanded rate,
so ``T_hat ~ g k_r r = k_o r``. For square-wave dither the smooth image is identically
zero on ``|v| < d0`` and ``g = 0``: the "linearisation" is exact there (error 0; the
0/0 of the formula is taken as 0) and 100 % wrong beyond, so its band is ``x = 1`` for
every tolerance below 1. For triangle dither the image is a saturation, exact up to
``x = 1``; beyond it ``e = x - 1``, so the band is ``1 + tol``.
"""

from __future__ import annotations

from functools import lru_cache

import mpmath
import sympy as sp

from theory.smooth_image import WAVEFORMS, inner_branch, smooth_image
from theory.symbols import Tc, d0, tol, v, xp


def _check(waveform):
    if waveform not in WAVEFORMS:
        raise ValueError(f"waveform must be one of {', '.join(map(repr, WAVEFORMS))}, "
                         f"got {waveform!r}")


@lru_cache
def linear_gain(waveform: str = "sine") -> sp.Expr:
    """``dT_hat/dv`` at ``v = 0`` (paper eq. 13), N m per rad/s; negative (or zero).

    sine ``-2 Tc/(pi d0)``; triangle ``-Tc/d0``; square ``0``; gaussian
    ``-sqrt(2/pi) Tc/d0`` (``d0`` = sigma).

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).

    Examples
    --------
    >>> from theory.linearisation import linear_gain
    >>> linear_gain("sine")
    -2*T_c/(pi*d_0)
    """
    _check(waveform)
    return sp.simplify(sp.diff(inner_branch(waveform), v).subs(v, 0))


def averaging_gain(waveform: str = "sine") -> sp.Expr:
    """``k_o`` of paper eq. 14 (N m per rad/s of command): ``k_o = g k_r``.

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    """
    k_r = sp.Symbol("k_r", positive=True)
    return linear_gain(waveform) * k_r


@lru_cache
def relative_error(waveform: str = "sine") -> sp.Expr:
    """Relative error ``e(x)`` of the linearisation for ``x = |v|/d0 > 0``, dimensionless.

    Returns a ``Piecewise`` in :data:`theory.symbols.xp` (inner branch ``x < 1``, the
    edge ``x = 1`` where the image has a separate value there, outer branch beyond); one
    expression for Gaussian dither.

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    """
    _check(waveform)
    g = linear_gain(waveform)
    lin = g * xp * d0

    def err(image_value):
        if image_value == 0 and g == 0:
            return sp.Integer(0)  # image and tangent both vanish: the line is exact
        return sp.simplify(sp.Abs((lin - image_value) / image_value))

    image = smooth_image(waveform)
    if not isinstance(image, sp.Piecewise):
        return err(image.subs(v, xp * d0))
    pieces = [(err(image.args[0][0].subs(v, xp * d0)), xp < 1)]
    if len(image.args) == 3:  # a separate value at |v| = d0 (square wave)
        pieces.append((err(image.args[1][0].subs(v, d0)), sp.Eq(xp, 1)))
    pieces.append((err(image.args[-1][0].subs(v, xp * d0)), True))
    return sp.Piecewise(*pieces)


def band_equation(waveform: str = "sine") -> sp.Eq:
    """``e(x) = tol`` on the inner branch (all ``x`` for Gaussian dither).

    This is the equation :func:`linear_band` solves.

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    """
    err = relative_error(waveform)
    inner = err.args[0][0] if isinstance(err, sp.Piecewise) else err
    return sp.Eq(inner, tol)


def linear_band(waveform: str = "sine", tolerance=0.05, digits: int = 30):
    """The ``x = v/d0`` at which the linearisation's relative error reaches ``tolerance``.

    Solved with mpmath to ``digits`` digits for sine and Gaussian dither (where ``e``
    rises monotonically on the inner branch; for the sine ``tolerance`` must lie below
    ``e(1) = 1 - 2/pi``); exact for the triangle (``1 + tol``) and the square (``1``).

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    tolerance : float
        The relative error at the band's edge.
    digits : int
        Significant digits of the numerical solution (sine and Gaussian).

    Returns
    -------
    sympy.Float or sympy.Expr
    """
    _check(waveform)
    tolerance = sp.nsimplify(tolerance)
    if waveform == "square":
        return sp.Integer(1)
    if waveform == "triangle":
        return 1 + tolerance
    if not 0 < tolerance < 1:
        raise ValueError(f"tolerance must lie in (0, 1), got {tolerance!r}")
    if waveform == "sine" and tolerance >= 1 - 2 / sp.pi:
        raise ValueError(f"tolerance must be below e(1) = 1 - 2/pi = 0.3634 for the sine's "
                         f"inner branch, got {tolerance!r}")
    eq = band_equation(waveform).subs(tol, tolerance)
    lam = sp.lambdify(xp, eq.lhs - eq.rhs, modules="mpmath")
    with mpmath.workdps(digits + 10):
        lo, hi = mpmath.mpf("1e-6"), mpmath.mpf(1) if waveform == "sine" else mpmath.mpf(10)
        root = mpmath.findroot(lam, (lo, hi), solver="anderson")
    return sp.Float(root, digits)


def tangent_error_at_half() -> sp.Expr:
    """Exact relative error of the sine's tangent at ``v = d0/2``: ``1 - 3/pi``."""
    err = relative_error("sine")
    return sp.simplify(err.args[0][0].subs(xp, sp.Rational(1, 2)))


__all__ = ["Tc", "linear_gain", "averaging_gain", "relative_error", "band_equation",
           "linear_band", "tangent_error_at_half"]
