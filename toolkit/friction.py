"""Numeric friction formulas: smooth images, linearisation, describing functions.

Every closed form here comes from the sympy derivations in ``theory/`` through the
generated module :mod:`toolkit._generated_friction` (``python -m theory.codegen``);
nothing is typed a second time and sympy is never imported on this path.

Sign convention: :func:`smooth_image` and :func:`linear_gain` describe the friction
*torque* ``T`` (negative for positive rate). The describing-function classes describe the
odd element ``F(v) = Tc sgn(v)`` with ``T = -F``, which is python-control's
negative-feedback convention, so that
``control.describing_function_response(H, DitheredFriction(Tc, d0), amplitudes)`` works
for a plant ``H`` from the friction torque input to the rate, with the sign flipped.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 1 (law), eq. 10-12 (smooth image), eq. 13-14 (linear gain).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968 (relay, bias-plus-sinusoid DFs).
"""

from __future__ import annotations

import numpy as np

from toolkit import _generated_friction as gen
from toolkit import _validate as check
from toolkit.karnopp import Karnopp

WAVEFORMS = ("sine", "triangle", "square", "gaussian")

__all__ = ["Karnopp", "WAVEFORMS", "smooth_image", "linear_gain", "linearisation_error",
           "linear_band"]


def _waveform(waveform) -> str:
    return check.choice("waveform", waveform, WAVEFORMS)


def _out(arr):
    arr = np.asarray(arr, dtype=float)
    return arr[()] if arr.ndim == 0 else arr


def smooth_image(v, Tc, d0, waveform="sine"):
    """Smooth image of Coulomb friction under dither: the period-averaged friction torque.

    Parameters
    ----------
    v : float or array_like
        Slow rate at the friction law's input (wheel rate), rad/s.
    Tc : float
        Coulomb friction torque, N m, > 0.
    d0 : float
        Dither amplitude at the friction law's input, rad/s, > 0; for "gaussian" the
        standard deviation.
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape. A sawtooth has the triangle's uniform amplitude distribution and so
        the triangle's image.

    Returns
    -------
    float or numpy.ndarray
        Friction torque ``T_hat(v)``, N m (negative for ``v > 0``):

        - sine: ``-(2 Tc/pi) arcsin(v/d0)`` for ``|v| < d0`` (paper eq. 12);
        - triangle: ``-Tc v/d0`` (a saturation);
        - square: ``0`` for ``|v| < d0`` (a relay with a dead zone), ``-Tc sgn(v)/2`` at
          ``|v| = d0``;
        - gaussian: ``-Tc erf(v/(sqrt(2) d0))`` for all ``v``;

        and ``-Tc sgn(v)`` for ``|v| >= d0`` for the bounded waveforms.

    References
    ----------
    Paper eq. 10-12 (average over one dither period); derivation in
    :func:`theory.smooth_image.smooth_image`.

    Notes
    -----
    Eq. 12 of the paper averages over ``(1/Tc) int_{t0}^{t0+Tc}``, a typo for one dither
    period ``(1/t0) int_t^{t+t0}``. The zero band ``vc`` of eq. 1 is taken as zero
    (eq. 11). The image assumes the dither reaches the friction law with amplitude
    ``d0``; the paper equates this with the commanded rate dither.
    """
    v = check.finite_array("v", v)
    Tc = check.positive("Tc", Tc)
    d0 = check.positive("d0", d0)
    fn = getattr(gen, f"smooth_image_{_waveform(waveform)}")
    return _out(fn(v, Tc, d0))


def linear_gain(Tc, d0, waveform="sine") -> float:
    """Slope ``dT_hat/dv`` of the smooth image at ``v = 0`` (paper eq. 13), N m s/rad.

    Parameters
    ----------
    Tc : float
        Coulomb friction torque, N m, > 0.
    d0 : float
        Dither amplitude (sigma for "gaussian"), rad/s, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape.

    Returns
    -------
    float
        ``-2 Tc/(pi d0)`` (sine, paper eq. 13), ``-Tc/d0`` (triangle), ``0`` (square),
        ``-sqrt(2/pi) Tc/d0`` (gaussian). Negative: the dithered friction acts as viscous
        damping of this coefficient. Eq. 14's ``k_o`` is this times ``k_r``.
    """
    Tc = check.positive("Tc", Tc)
    d0 = check.positive("d0", d0)
    fn = getattr(gen, f"linear_gain_{_waveform(waveform)}")
    return float(fn(Tc, d0))


def linearisation_error(x, waveform="sine"):
    """Relative error ``|T_lin - T_hat|/|T_hat|`` of the tangent at ``x = |v|/d0``.

    Parameters
    ----------
    x : float or array_like
        Normalised rate ``|v|/d0``, > 0 (the error is even in ``v``).
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape.

    Returns
    -------
    float or numpy.ndarray
        Dimensionless error; ``1 - x/arcsin(x)`` for the sine inside the band. Where both
        the image and the tangent vanish (square wave, ``x < 1``) the error is 0.
    """
    x = check.finite_array("x", x, positive_=True)
    fn = getattr(gen, f"linearisation_error_{_waveform(waveform)}")
    return _out(fn(x))


_BAND_GRID = np.linspace(0.0, 4.0, 4001)[1:]


def linear_band(tol=0.05, waveform="sine") -> float:
    """The ``v/d0`` at which the linearisation's relative error first reaches ``tol``.

    Parameters
    ----------
    tol : float
        Tolerated relative error of the tangent (paper eq. 13-14), in (0, 1).
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape.

    Returns
    -------
    float
        ``x* = sup {x : e(y) < tol for all 0 < y < x}``, dimensionless. Sine: 0.5243 at
        5 %, 0.7080 at 10 % (the paper's "good for v < 0.5 d0" is the 4.5 % point,
        ``e(1/2) = 1 - 3/pi``); Gaussian (in units of sigma): 0.5465 at 5 %, 0.7714 at
        10 %; triangle: ``1 + tol`` (exact inside the saturation); square: 1 for every
        tol (the image is 0 and so is its tangent inside the dead zone; beyond it the
        error is 100 %).

    Notes
    -----
    The first grid point (step 1e-3 on ``(0, 4]``) where the error reaches ``tol`` is
    refined by bisection (scipy ``brentq``) to 1e-14. For the sine the error is not
    monotone beyond ``x = 1`` (it falls back to 0 at ``x = pi/2``), hence "first".
    """
    tol = check.in_range("tol", tol, 0.0, 1.0, lo_open=True, hi_open=True)
    waveform = _waveform(waveform)
    fn = getattr(gen, f"linearisation_error_{waveform}")
    err = fn(_BAND_GRID)
    idx = int(np.argmax(err >= tol))
    if err[idx] < tol:  # pragma: no cover - every waveform reaches tol < 1 on (0, 4]
        raise ValueError(f"the linearisation error stays below tol={tol!r} up to v/d0 = 4")
    if idx == 0:  # pragma: no cover
        return float(_BAND_GRID[0])
    from scipy.optimize import brentq

    lo, hi = float(_BAND_GRID[idx - 1]), float(_BAND_GRID[idx])
    return float(brentq(lambda s: float(fn(np.float64(s))) - tol, lo, hi, xtol=1e-14,
                        rtol=4 * np.finfo(float).eps))
