"""Special functions that keep the generated numerics stable.

Two closed forms of this package lose all their digits when written with the textbook
functions and evaluated in floating point:

* the describing function of the sine-dithered friction for ``A < d0`` contains
  ``E(m) - (1 - m) K(m)``, a difference of two numbers near ``pi/2`` whose value is
  ``~ pi m / 4``: at ``A/d0 = 1e-4`` half the digits are gone, at ``A = 0`` it is 0/0;
* the describing function of the Gaussian-dithered friction contains ``exp(-z) I_n(z)``,
  which overflows to ``inf * 0`` for ``z > 700``.

The functions below name the stable combinations, so that sympy can prove them equal to
the textbook forms (``.rewrite``) and the code generator can map them to the matching
scipy.special routines (Carlson's symmetric integral ``elliprd`` and the exponentially
scaled Bessel functions ``i0e``, ``i1e``).

References
----------
.. [1] B. C. Carlson, "Numerical computation of real or complex elliptic integrals",
   Numerical Algorithms 10 (1995) 13-26: ``K(m) = R_F(0, 1-m, 1)``,
   ``D(m) = (K(m) - E(m))/m = R_D(0, 1-m, 1)/3``.
.. [2] NIST DLMF 19.2.6 (the integral D(m)), 19.25.1 (Carlson forms), 10.25.2 (I_n).
"""

from __future__ import annotations

import mpmath
import sympy as sp


class elliptic_d(sp.Function):  # noqa: N801  (sympy's lower-case naming of special functions)
    r"""Complete elliptic integral ``D(m) = (K(m) - E(m)) / m`` (parameter ``m = k**2``).

    ``D(m) = \int_0^{pi/2} sin(t)**2 / sqrt(1 - m sin(t)**2) dt``; ``D(0) = pi/4``, and it
    has no cancellation near ``m = 0``. Generated code evaluates it as
    ``scipy.special.elliprd(0, 1 - m, 1) / 3``.

    Parameters
    ----------
    m : sympy.Expr
        The parameter ``m = k**2``.
    """

    nargs = 1

    @classmethod
    def eval(cls, m):
        """The value at ``m = 0``, ``pi/4``; otherwise left unevaluated.

        Parameters
        ----------
        m : sympy.Expr
            The parameter ``m``.
        """
        if m.is_zero:
            return sp.pi / 4
        return None

    def _eval_rewrite_as_elliptic_k(self, m, **kwargs):
        return (sp.elliptic_k(m) - sp.elliptic_e(m)) / m

    _eval_rewrite_as_elliptic_e = _eval_rewrite_as_elliptic_k

    def fdiff(self, argindex=1):
        m = self.args[0]
        return sp.diff(self.rewrite(sp.elliptic_k), m)

    def _eval_evalf(self, prec):
        m = self.args[0].evalf(prec)
        if not m.is_number:
            return None
        with mpmath.workprec(prec):
            value = mpmath.elliprd(0, 1 - m._to_mpmath(prec), 1) / 3
        return sp.Float(value, precision=prec)


class besseli_scaled(sp.Function):  # noqa: N801
    r"""Exponentially scaled modified Bessel function ``exp(-z) I_n(z)`` for real ``z >= 0``.

    Generated code evaluates it as ``scipy.special.i0e(z)`` (n = 0), ``i1e(z)`` (n = 1) or
    ``ive(n, z)``.

    Parameters
    ----------
    n : sympy.Expr
        The order.
    z : sympy.Expr
        The argument, real, >= 0.
    """

    nargs = 2

    @classmethod
    def eval(cls, n, z):
        """The value at ``z = 0``, ``I_n(0)``; otherwise left unevaluated.

        Parameters
        ----------
        n : sympy.Expr
            The order.
        z : sympy.Expr
            The argument, >= 0.
        """
        if z.is_zero:
            return sp.besseli(n, 0)
        return None

    def _eval_rewrite_as_besseli(self, n, z, **kwargs):
        return sp.exp(-z) * sp.besseli(n, z)

    _eval_rewrite_as_exp = _eval_rewrite_as_besseli

    def fdiff(self, argindex=2):
        if argindex != 2:
            raise sp.ArgumentIndexError(self, argindex)
        n, z = self.args
        return sp.diff(self.rewrite(sp.besseli), z)

    def _eval_evalf(self, prec):
        n, z = (a.evalf(prec) for a in self.args)
        if not (n.is_number and z.is_number):
            return None
        with mpmath.workprec(prec):
            zz = z._to_mpmath(prec)
            value = mpmath.exp(-zz) * mpmath.besseli(n._to_mpmath(prec), zz)
        return sp.Float(value, precision=prec)
