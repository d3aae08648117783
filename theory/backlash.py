"""Describing function of friction-dominated backlash (a gear's play between two shafts).

The element reads a position ``x`` (rad) and gives the driven side's position ``y``: ``y``
stays where it is while ``|x - y| <= b/2`` and follows ``x -+ b/2`` once the play is
taken up (``b`` is the whole play, rad). Under ``x = A sin(theta)`` with ``A > b/2`` one
period, from the top ``theta = pi/2``, has four pieces (``beta = asin(1 - b/A)``):

- ``pi/2 <= theta <= pi - beta``: held at ``A - b/2`` (the play is crossed downwards);
- ``pi - beta <= theta <= 3 pi/2``: following, ``y = x + b/2``;
- ``3 pi/2 <= theta <= 2 pi - beta``: held at ``-A + b/2``;
- ``2 pi - beta <= theta <= 5 pi/2``: following, ``y = x - b/2``.

The first-harmonic gain ``N = (a1 + j b1)/A`` with ``a1 = (1/pi) int y sin``,
``b1 = (1/pi) int y cos`` over the period is integrated piecewise by sympy with
``beta`` a symbol, then ``sin beta = 1 - b/A`` and ``cos beta = sqrt(1 - (1 - b/A)**2)``
(``beta`` in ``(-pi/2, pi/2)`` for ``0 < b < 2 A``) are substituted. The result is
proved equal to the textbook form (Gelb and Vander Velde 1968; python-control's
``friction_backlash_nonlinearity``, FBS2e)

    Re N = (1 + f(1 - b/A))/2,   f(u) = (2/pi)(asin u + u sqrt(1 - u**2)),
    Im N = -(2 b/A - (b/A)**2)/pi,

and ``N = 0`` for ``A <= b/2`` (the play is never taken up: ``y`` stays constant).
:func:`derivation_checks` returns every step's residual, each of which must be 0.

References
----------
.. [1] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968, backlash.
.. [2] K. J. Astrom and R. M. Murray, "Feedback Systems", 2nd ed., 2021, section 10.4
   (the describing function python-control implements).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from theory.symbols import A, theta

__all__ = ["b", "beta", "backlash_describing_function", "derivation_checks",
           "textbook_form", "registry"]

#: the whole play of the gear (twice the half-width of the dead zone), rad
b = sp.Symbol("b", positive=True)
#: the phase at which the play is taken up, measured from the input's zero crossing, rad
beta = sp.Symbol("beta", real=True)


def _pieces():
    """The four pieces of one period: ``(output, start, end)``."""
    x = A * sp.sin(theta)
    return [(A - b / 2, sp.pi / 2, sp.pi - beta),
            (x + b / 2, sp.pi - beta, 3 * sp.pi / 2),
            (-A + b / 2, 3 * sp.pi / 2, 2 * sp.pi - beta),
            (x - b / 2, 2 * sp.pi - beta, 5 * sp.pi / 2)]


def _in_beta():
    """``(a1, b1)`` as expressions of ``beta`` (before ``sin beta`` is substituted)."""
    a1 = sum(sp.integrate(y * sp.sin(theta), (theta, p, q)) for y, p, q in _pieces()) / sp.pi
    b1 = sum(sp.integrate(y * sp.cos(theta), (theta, p, q)) for y, p, q in _pieces()) / sp.pi
    return sp.expand_trig(sp.simplify(a1)), sp.expand_trig(sp.simplify(b1))


def _substituted():
    """``(Re N, Im N)`` with ``sin beta``, ``cos beta`` and ``beta`` in terms of ``b/A``."""
    a1, b1 = _in_beta()
    s = 1 - b / A
    rep = {sp.sin(beta): s, sp.cos(beta): sp.sqrt(1 - s**2)}
    re = sp.simplify(a1.subs(rep).subs(beta, sp.asin(s)) / A)
    im = sp.simplify(b1.subs(rep).subs(beta, sp.asin(s)) / A)
    return re, im


def textbook_form() -> tuple[sp.Expr, sp.Expr]:
    """``(Re N, Im N)`` for ``A > b/2`` as python-control writes them (see the module)."""
    u = 1 - b / A
    f = 2 / sp.pi * (sp.asin(u) + u * sp.sqrt(1 - u**2))
    return (1 + f) / 2, -(2 * b / A - (b / A) ** 2) / sp.pi


@lru_cache
def backlash_describing_function() -> tuple[sp.Piecewise, sp.Piecewise]:
    """``(Re N, Im N)`` of backlash of play ``b`` under ``A sin``, dimensionless.

    Zero for ``A <= b/2``; the textbook form above (proved equal to the piecewise
    integration by :func:`derivation_checks`).

    Returns
    -------
    tuple of sympy.Piecewise
        The real and imaginary parts.
    """
    re, im = textbook_form()
    return (sp.Piecewise((sp.Integer(0), A <= b / 2), (re, True)),
            sp.Piecewise((sp.Integer(0), A <= b / 2), (im, True)))


def derivation_checks() -> dict[str, sp.Expr]:
    """Residuals of the derivation's steps (each must simplify to 0).

    The continuity of the output at the piece boundaries, the identity
    ``sin beta = 1 - b/A`` at the phase where the play is taken up, and the integrated
    gain against the textbook form.
    """
    pieces = _pieces()
    out = {}
    s = 1 - b / A
    at_beta = {sp.sin(beta): s}
    for k, ((y0, _, q0), (y1, p1, _)) in enumerate(zip(pieces, pieces[1:] + pieces[:1],
                                                       strict=True)):
        jump = sp.expand_trig(y0.subs(theta, q0) - y1.subs(theta, p1 if k < 3 else p1 - 2 * sp.pi))
        out[f"output continuous at the end of piece {k + 1}"] = sp.simplify(jump.subs(at_beta))
    re, im = _substituted()
    tre, tim = textbook_form()
    # beta in (-pi/2, pi/2): sqrt(1 - s**2) > 0 for 0 < b < 2 A, written with b = 2 A r
    r = sp.Symbol("r", positive=True)
    to_r = {b: 2 * A * r}
    out["real part equals the textbook form"] = sp.simplify((re - tre).subs(to_r))
    out["imaginary part equals the textbook form"] = sp.simplify((im - tim).subs(to_r))
    out["real part vanishes as A falls to b/2"] = sp.limit(tre, A, b / 2, "+")
    out["imaginary part vanishes as A falls to b/2"] = sp.simplify(tim.subs(A, b / 2))
    return out


def registry():
    """Generated functions of this module for :mod:`theory.codegen`."""
    re, im = backlash_describing_function()
    return [("describing_function_backlash_real", (A, b), re,
             "Re N of backlash of play b, dimensionless: "
             "theory.backlash.backlash_describing_function()[0]."),
            ("describing_function_backlash_imag", (A, b), im,
             "Im N of backlash of play b, dimensionless: "
             "theory.backlash.backlash_describing_function()[1].")]
