"""Stribeck friction and LuGre pre-sliding: describing functions and smooth images.

The Stribeck law's odd element (friction torque ``T = -F``) is::

    F(u) = g(u) sgn(u) + sigma2 u,   g(u) = Tc + (Ts - Tc) exp(-(|u| / vs)^2)
         = Tc sgn(u) + (Ts - Tc) e(u) + sigma2 u,   e(u) = exp(-u^2 / vs^2) sgn(u)

(Canudas de Wit et al., IEEE TAC 40(3) 1995, eq. 4-5, exponent delta = 2). Its Coulomb
and viscous parts have the describing functions and smooth images of
:mod:`theory.describing` and :mod:`theory.smooth_image` (the viscous part is linear:
gain sigma2, image sigma2 v); this module derives those of the *Stribeck excess*
``e(u)`` by sympy, where sympy finds them:

- :func:`excess_describing_function`: first-harmonic gain of ``e`` under ``A sin``,
  ``(4 / (pi A)) int_0^{pi/2} e(A sin t) sin t dt = (4 vs / (pi A^2)) D(A / vs)`` with
  Dawson's integral ``D(x) = exp(-x^2) int_0^x exp(s^2) ds`` (sympy returns the
  equivalent ``sqrt(pi)/2 exp(-x^2) erfi(x)``, which overflows in floating point);
- :func:`excess_smooth_image`: ``E[e(v + w)]`` over the amplitude distribution of the
  dither ``w``, for the triangle (uniform), the square (two points) and the Gaussian;
  the sine's (arcsine distribution) has no elementary closed form and is left to
  vectorised quadrature in :func:`toolkit.friction.law_analysis.excess_image`;
- :func:`lugre_presliding_describing_function`: the LuGre law linearised about rest
  (``z' = v``, the term ``sigma0 |v| z / g`` is of second order), whose describing
  function is a spring and a damper, ``sigma1 + sigma2 + sigma0 / (j omega)``.

References
----------
.. [1] C. Canudas de Wit, H. Olsson, K. J. Astrom and P. Lischinsky, IEEE TAC 40(3),
   1995, eq. (1)-(5).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968 (describing function of a static odd
   nonlinearity).
.. [3] NIST DLMF 7.2.5 (Dawson's integral), 7.5.1 (erfi).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from theory.symbols import A, d0, theta, v

__all__ = ["vs", "u", "omega", "sigma0", "sigma1", "sigma2", "excess",
           "excess_describing_function", "excess_describing_function_raw", "excess_smooth_image",
           "lugre_presliding_describing_function", "dawsn", "registry"]

#: Stribeck speed, rad/s (in the rate coordinate of the law)
vs = sp.Symbol("v_s", positive=True)
#: integration variable, rad/s
u = sp.Symbol("u", real=True)
#: angular frequency of the sinusoid at the law's input, rad/s
omega = sp.Symbol("omega", positive=True)
#: LuGre bristle stiffness, damping and viscous coefficient
sigma0, sigma1, sigma2 = sp.symbols("sigma_0 sigma_1 sigma_2", positive=True)

EXCESS_WAVEFORMS = ("triangle", "square", "gaussian")


class dawsn(sp.Function):  # noqa: N801  (sympy's naming of special functions)
    """Dawson's integral ``D(x) = exp(-x^2) int_0^x exp(s^2) ds`` (scipy.special.dawsn).

    Parameters
    ----------
    *args : sympy.Expr
        The one argument ``x``.
    """

    nargs = 1

    def fdiff(self, argindex=1):
        x = self.args[0]
        return 1 - 2 * x * dawsn(x)

    def _eval_rewrite_as_erfi(self, x, **kwargs):
        return sp.sqrt(sp.pi) / 2 * sp.exp(-x**2) * sp.erfi(x)

    def _eval_evalf(self, prec):
        # numerically through its erfi form (exact in sympy's arbitrary precision)
        if self.args[0].is_number:
            return self.rewrite(sp.erfi)._eval_evalf(prec)
        return None


def excess(w_expr):
    """The Stribeck excess ``e(u) = exp(-u^2/vs^2) sgn(u)`` at ``u = w_expr``.

    Parameters
    ----------
    w_expr : sympy.Expr
        The argument ``u``, a velocity in the unit of ``vs``.
    """
    return sp.exp(-w_expr**2 / vs**2) * sp.sign(w_expr)


@cache
def excess_describing_function() -> sp.Expr:
    """First-harmonic gain of ``e(u)`` under ``A sin(theta)``, in Dawson form.

    Derived: ``(4/(pi A)) int_0^{pi/2} exp(-A^2 sin^2/vs^2) sin dtheta`` with
    ``c = cos(theta)`` is ``(4/(pi A)) exp(-A^2/vs^2) int_0^1 exp(A^2 c^2/vs^2) dc``,
    which sympy integrates to an erfi; rewritten with Dawson's integral.
    """
    c = sp.Symbol("c", positive=True)
    inner = sp.integrate(sp.exp(A**2 * c**2 / vs**2), (c, 0, 1))
    raw = sp.simplify(4 / (sp.pi * A) * sp.exp(-A**2 / vs**2) * inner)
    # sqrt(pi)/2 exp(-x^2) erfi(x) = D(x), x = A / vs
    x = A / vs
    dform = 4 * vs / (sp.pi * A**2) * dawsn(x)
    if sp.simplify(raw - dform.rewrite(sp.erfi)) != 0:
        raise ArithmeticError("Dawson form of the Stribeck describing function disagrees")
    return dform


def excess_describing_function_raw() -> sp.Expr:
    """The defining integral of :func:`excess_describing_function` (unevaluated)."""
    return 4 / (sp.pi * A) * sp.Integral(excess(A * sp.sin(theta)) * sp.sin(theta),
                                         (theta, 0, sp.pi / 2))


@cache
def excess_smooth_image(waveform: str) -> sp.Expr:
    """``E[e(v + w)]`` over the dither's amplitude distribution (``d0``: amplitude, or
    standard deviation for "gaussian"); the friction torque's part is
    ``-(Ts - Tc)`` times this.

    - triangle: w uniform on ``[-d0, d0]``: ``(P(v + d0) - P(v - d0)) / (2 d0)`` with the
      antiderivative ``P(u) = sqrt(pi) vs erf(|u| / vs) / 2`` of ``e`` (sympy);
    - square: ``(e(v + d0) + e(v - d0)) / 2``;
    - gaussian: ``G(v) - G(-v)``, ``G(v) = int_0^oo exp(-u^2/vs^2) N(u; v, d0^2) du``
      (sympy).

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    """
    if waveform == "triangle":
        up = sp.Symbol("u", positive=True)
        P = sp.integrate(sp.exp(-u**2 / vs**2), (u, 0, up))  # for u > 0; P is even
        def Pe(arg):
            return P.subs(up, sp.Abs(arg))
        return sp.simplify((Pe(v + d0) - Pe(v - d0)) / (2 * d0))
    if waveform == "square":
        return (excess(v + d0) + excess(v - d0)) / 2
    if waveform == "gaussian":
        uu = sp.Symbol("u", real=True)
        dens = sp.exp(-(uu - v)**2 / (2 * d0**2)) / (sp.sqrt(2 * sp.pi) * d0)
        G = sp.integrate(sp.exp(-uu**2 / vs**2) * dens, (uu, 0, sp.oo))
        return sp.simplify(G - G.subs(v, -v))
    raise ValueError(f"waveform must be one of {EXCESS_WAVEFORMS!r} (the sine has no closed "
                     f"form), got {waveform!r}")


@cache
def lugre_presliding_describing_function() -> sp.Expr:
    """Complex describing function of the LuGre law at rest: ``F / V`` for ``v = V e^{j w t}``.

    Linearised about ``v = 0, z = 0`` ([1]_ eq. 1-3): ``z' = v`` and
    ``F = sigma0 z + sigma1 z' + sigma2 v``; with ``z = V e^{j w t} / (j w)``:
    ``N = sigma0 / (j w) + sigma1 + sigma2`` (a spring sigma0 in parallel with the
    dampers): the friction acts as a stiffness, not as a slipping contact.
    """
    s = sp.I * omega
    z_over_v = 1 / s  # z' = v
    return sp.simplify(sigma0 * z_over_v + sigma1 * s * z_over_v + sigma2)


def registry():
    """Generated functions of this module for :mod:`theory.codegen`: the excess's
    describing function (exponent 2), its smooth images with a closed form, and the
    real and imaginary parts of the LuGre pre-sliding describing function (the
    generated module's functions are real)."""
    out = [("stribeck_excess_describing_function", (A, vs), excess_describing_function(),
            "DF of the Stribeck excess exp(-u^2/vs^2) sgn(u), per rad/s: "
            "theory.stribeck.excess_describing_function().")]
    for wf in EXCESS_WAVEFORMS:
        out.append((f"stribeck_excess_image_{wf}", (v, d0, vs), excess_smooth_image(wf),
                    f"E[e(v + w)] of the Stribeck excess under the {wf} dither: "
                    f"theory.stribeck.excess_smooth_image({wf!r})."))
    n = lugre_presliding_describing_function()
    args = (omega, sigma0, sigma1, sigma2)
    out.append(("lugre_presliding_describing_function_real", args, sp.re(n),
                "Real part of the LuGre pre-sliding DF, sigma1 + sigma2, N m s/rad: "
                "theory.stribeck.lugre_presliding_describing_function()."))
    out.append(("lugre_presliding_describing_function_imag", args, sp.im(n),
                "Imaginary part of the LuGre pre-sliding DF, -sigma0/omega, N m s/rad: "
                "theory.stribeck.lugre_presliding_describing_function()."))
    return out
