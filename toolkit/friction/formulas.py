"""Numeric friction formulas: smooth images, linearisation, describing functions.

Every closed form here comes from the sympy derivations in ``theory/`` through the
generated module :mod:`toolkit.friction.generated` (``python -m theory.codegen``);
nothing is typed a second time and sympy is never imported on this path.

Sign convention: :func:`smooth_image` and :func:`linear_gain` describe the friction
*torque* ``T`` (negative for positive rate). The describing-function classes describe the
odd element ``F(v) = Tc sgn(v)`` with ``T = -F``, which is python-control's
negative-feedback convention: with ``H`` the transfer function from the friction-torque
input to the rate the law reads, ``v = H T = -H F(v)``, so that
``control.describing_function_response(H, DitheredFriction(Tc, d0), amplitudes)`` works
as it stands.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 1 (law), eq. 10-12 (smooth image), eq. 13-14 (linear gain).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968 (relay, bias-plus-sinusoid DFs).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from toolkit.core import checks as check
from toolkit.core.roots import brentq
from toolkit.core.signature import keywords
from toolkit.friction import generated as gen
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.friction.waveforms import WAVEFORMS

#: dither shapes with a derived smooth image (theory.smooth_image.WAVEFORMS)

__all__ = ["Karnopp", "WAVEFORMS", "smooth_image", "linear_gain", "linearisation_error",
           "linear_band", "coulomb_describing_function", "dithered_describing_function",
           "describing_function_peak", "bias_describing_function", "bias_amplitude_gain",
           "dithered_bias_describing_function", "reversal_torque", "reversal_fundamental"]
# the laws beyond the paper's (toolkit.friction.laws; their analysis is
# toolkit.friction.law_analysis)
__all__ += ["Stribeck", "LuGre"]


def _waveform(waveform) -> str:
    return check.choice("waveform", waveform, WAVEFORMS)


@keywords
def check_dithered(Tc, d0, waveform) -> tuple[float, float, str]:
    """``(Tc, d0, waveform)`` of a dithered law, checked: Tc within the magnitudes the
    numerics hold (:func:`toolkit.core.checks.magnitude`), d0 > 0 a normal float with a
    finite linear gain ``Tc/d0`` (a subnormal d0 makes it infinite) and at most 1e300
    (the describing function peaks at up to ``sqrt(2) d0``, and its formulas multiply d0
    by pi: all must stay finite), a known shape.

    Parameters
    ----------
    Tc : float
        Coulomb friction torque, N m.
    d0 : float
        Dither amplitude at the law's input, rad/s.
    waveform : str
        One of :data:`WAVEFORMS`.
    """
    Tc, d0 = check.magnitude("Tc", Tc), check.positive("d0", d0)
    if d0 < 2.2250738585072014e-308 or not math.isfinite(Tc / d0):
        raise check.ParameterError(
            "d0", f"d0 = {d0!r} rad/s is too small for Tc = {Tc!r} N m: the linear gain "
                  f"Tc/d0 overflows; allowed: d0 >= Tc / 1e308 and >= 2.2e-308 rad/s")
    if d0 > 1e300:
        raise check.ParameterError(
            "d0", f"d0 = {d0!r} rad/s is too large: the amplitude where the describing "
                  f"function peaks (up to sqrt(2) d0) or pi d0 overflows; allowed: "
                  f"d0 <= 1e300 rad/s")
    return Tc, d0, _waveform(waveform)


def _out(arr):
    return check.scalar_or_array(arr, dtype=float)


@keywords
def smooth_image(v, Tc, d0, *, waveform="sine"):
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

    Examples
    --------
    >>> import numpy as np
    >>> from toolkit.friction.formulas import smooth_image
    >>> T = smooth_image(np.array([-2.0, -0.5, 0.5, 2.0]), Tc=1.0, d0=1.0)  # N m, rad/s
    >>> np.round(T, 6).tolist()      # -(2 Tc/pi) asin(v/d0) inside, -Tc sgn v beyond d0
    [1.0, 0.333333, -0.333333, -1.0]
    """
    v = check.finite_array("v", v)
    Tc, d0, wf = check_dithered(Tc, d0, waveform)
    fn = getattr(gen, f"smooth_image_{wf}")
    return _out(fn(v, Tc, d0))


@keywords
def linear_gain(Tc, d0, *, waveform="sine") -> float:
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

    Examples
    --------
    >>> import math
    >>> from toolkit.friction.formulas import linear_gain
    >>> g = linear_gain(Tc=5642.0, d0=0.01)      # N m, rad/s at the wheel
    >>> round(g), round(-2 * 5642.0 / (math.pi * 0.01))   # eq. 13: -2 Tc/(pi d0), N m s/rad
    (-359181, -359181)
    >>> linear_gain(1.0, 1.0, waveform="square")          # the dead-zone relay is flat at zero
    0.0
    """
    Tc, d0, wf = check_dithered(Tc, d0, waveform)
    fn = getattr(gen, f"linear_gain_{wf}")
    return float(fn(Tc, d0))


@keywords
def linearisation_error(x, *, waveform="sine"):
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


@keywords
def linear_band(*, tol=0.05, waveform="sine") -> float:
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
    refined by Brent's method (``toolkit.core.roots.brentq``) to 1e-14. For the sine the error
    is not
    monotone beyond ``x = 1`` (it falls back to 0 at ``x = pi/2``), hence "first".
    """
    tol = check.in_range("tol", tol, 0.0, 1.0, lo_open=True, hi_open=True)
    return _linear_band(tol, _waveform(waveform))


@functools.lru_cache(maxsize=64)
def _linear_band(tol: float, waveform: str) -> float:
    """:func:`linear_band` of checked arguments, computed once per pair (the design asks
    for the same 5 % band of every predictor it makes)."""
    fn = getattr(gen, f"linearisation_error_{waveform}")
    err = fn(_BAND_GRID)
    idx = int(np.argmax(err >= tol))
    if err[idx] < tol:  # pragma: no cover - every waveform reaches tol < 1 on (0, 4]
        raise ValueError(f"the linearisation error stays below tol={tol!r} up to v/d0 = 4")
    if idx == 0:  # pragma: no cover
        return float(_BAND_GRID[0])
    lo, hi = float(_BAND_GRID[idx - 1]), float(_BAND_GRID[idx])
    return float(brentq(lambda s: float(fn(np.float64(s))) - tol, lo, hi, xtol=1e-14,
                        rtol=4 * np.finfo(float).eps))


# ------------------------------------------------------------------- describing functions
@keywords
def coulomb_describing_function(A, Tc):
    """Describing function of the relay ``F(u) = Tc sgn(u)``: ``4 Tc/(pi A)``.

    Parameters
    ----------
    A : float or array_like
        Amplitude of the sinusoid at the law's input, rad/s, >= 0.
    Tc : float
        Coulomb friction torque, N m, > 0.

    Returns
    -------
    float or numpy.ndarray
        Gain, N m per rad/s; ``inf`` at ``A = 0`` (the relay has infinite small-signal
        gain).

    References
    ----------
    Gelb and Vander Velde (1968); derivation in
    :func:`theory.describing.coulomb_describing_function`.
    """
    A = check.finite_array("A", A, nonneg=True)
    Tc = check.magnitude("Tc", Tc)
    return _out(gen.describing_function_coulomb(A, Tc))


@keywords
def dithered_describing_function(A, Tc, d0, *, waveform="sine"):
    """Describing function of the dithered friction (the smooth image as a static law).

    The odd element is ``F_hat = -smooth_image``; its first-harmonic gain under a slow
    sinusoid ``A sin(theta)`` is ``N(A) = (4/(pi A)) int_0^{pi/2} F_hat(A sin) sin``.

    Parameters
    ----------
    A : float or array_like
        Amplitude of the slow sinusoid (the limit cycle) at the law's input, rad/s, >= 0.
    Tc : float
        Coulomb friction torque, N m, > 0.
    d0 : float
        Dither amplitude at the law's input (sigma for "gaussian"), rad/s, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape.

    Returns
    -------
    float or numpy.ndarray
        ``N(A)``, N m per rad/s, real and >= 0:

        - sine: ``(8 Tc/(pi^2 d0)) (K(m) - D(m))``, ``m = (A/d0)^2``, for ``A < d0``;
          ``(8 Tc/(pi^2 A)) E(d0^2/A^2)`` for ``A >= d0`` (complete elliptic integrals,
          parameter convention ``m = k^2``; ``D = (K - E)/m``);
        - triangle: ``Tc/d0`` for ``A <= d0``, else
          ``(2 Tc/(pi d0)) (asin(d0/A) + (d0/A) sqrt(1 - (d0/A)^2))``;
        - square: ``0`` for ``A <= d0``, else ``(4 Tc/(pi A)) sqrt(1 - (d0/A)^2)``;
        - gaussian: ``sqrt(2/pi) (Tc/d0) e^{-z} (I0(z) + I1(z))``, ``z = A^2/(4 d0^2)``.

        ``A -> 0`` gives minus the linear gain of eq. 13 (``2 Tc/(pi d0)`` for the sine),
        ``A >> d0`` the relay's ``4 Tc/(pi A)``.

    References
    ----------
    Paper eq. 11-13; Gelb and Vander Velde (1968), two-sinusoid DF of the relay;
    derivation in :func:`theory.describing.dithered_describing_function`.

    Notes
    -----
    This is the DF of the *averaged* law: it assumes the dither is much faster than the
    slow sinusoid, so that the friction sees the smooth image (paper section III). The
    sine branch ``A < d0`` is evaluated through Carlson's ``R_D`` (``D(m) =
    R_D(0, 1-m, 1)/3``) because the textbook ``E - (1-m) K`` cancels near ``A = 0``.

    Examples
    --------
    >>> from toolkit.friction.formulas import dithered_describing_function
    >>> N = dithered_describing_function([1e-6, 1.0, 10.0], Tc=1.0, d0=1.0)
    >>> [round(float(n), 6) for n in N]   # 2 Tc/(pi d0), 8 Tc/(pi^2 d0), then falling
    [0.63662, 0.810569, 0.127005]
    """
    A = check.finite_array("A", A, nonneg=True)
    Tc, d0, wf = check_dithered(Tc, d0, waveform)
    fn = getattr(gen, f"describing_function_{wf}")
    return _out(fn(A, Tc, d0))


@keywords
def describing_function_peak(Tc, d0, *, waveform="sine") -> tuple[float, float]:
    """Largest value of :func:`dithered_describing_function` over all amplitudes.

    A dither quenches every describing-function limit cycle of a loop whose friction
    sees ``H(j w)`` when ``N_peak |H(j w180)| < 1``. The peak is the small-signal slope
    of eq. 13 only for triangle and Gaussian dither.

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
    A_peak, N_peak : float
        Amplitude (rad/s) where the DF peaks, and the peak (N m per rad/s):
        sine ``1.100221 d0``, ``0.854998 Tc/d0`` (where ``K(m) = 2 E(m)``,
        ``m = (d0/A)^2 = 0.826115``; 1.343 times ``2 Tc/(pi d0)``); triangle
        ``0``, ``Tc/d0``; square ``sqrt(2) d0``, ``2 Tc/(pi d0)``; gaussian ``0``,
        ``sqrt(2/pi) Tc/d0``.

    References
    ----------
    Derivation in :func:`theory.describing.describing_function_peak`.
    """
    Tc, d0, wf = check_dithered(Tc, d0, waveform)
    a_peak = getattr(gen, f"describing_function_peak_amplitude_{wf}")(Tc, d0)
    n_peak = getattr(gen, f"describing_function_peak_{wf}")(Tc, d0)
    return float(a_peak), float(n_peak)


@keywords
def bias_describing_function(A, B, Tc):
    """Bias-plus-sinusoid describing function of ``F(u) = Tc sgn(u)``, u = B + A sin.

    Parameters
    ----------
    A : float or array_like
        Amplitude of the sinusoid, rad/s, >= 0.
    B : float or array_like
        Bias at the law's input (the tracking rate), rad/s, any sign.
    Tc : float
        Coulomb friction torque, N m, > 0.

    Returns
    -------
    N_A, N_B : float or numpy.ndarray
        Gains (N m per rad/s) of the fundamental and of the bias, broadcast over A and
        B: for ``|B| < A``, ``N_A = (4 Tc/(pi A)) sqrt(1 - (B/A)^2)`` and
        ``N_B = (2 Tc/(pi B)) asin(B/A)`` (its limit ``2 Tc/(pi A)`` at ``B = 0``); for
        ``|B| >= A`` the law never switches, ``N_A = 0`` and ``N_B = Tc/|B|``. At
        ``A = B = 0`` both are ``inf``.

    References
    ----------
    Gelb and Vander Velde (1968), bias-plus-sinusoid DF of the ideal relay; derivation
    in :func:`theory.describing.bias_describing_function`.
    """
    A = check.finite_array("A", A, nonneg=True)
    B = check.finite_array("B", B)
    Tc = check.magnitude("Tc", Tc)
    A, B = np.broadcast_arrays(A, B)
    n_a = gen.bias_describing_function_amplitude(A, B, Tc)
    n_b = gen.bias_describing_function_bias(A, B, Tc)
    # a bias so small (a subnormal B) that asin(B/A) B-scaled underflows to 0: its
    # value is the formula's own limit at B = 0 (relative error below 1e-150)
    tiny = (np.abs(B) < 1e-150 * A) & (B != 0)
    if np.any(tiny):
        n_b = np.where(tiny, gen.bias_describing_function_bias(A, np.zeros_like(B), Tc), n_b)
    return _out(n_a), _out(n_b)


@keywords
def bias_amplitude_gain(A, B, Tc):
    """The fundamental's gain ``N_A`` of :func:`bias_describing_function`, unchecked.

    The same generated formula without that function's input checks and its bias gain
    ``N_B``, for inner loops that evaluate it on whole grids with arguments that are
    finite by construction (the design's wheel-amplitude balance).

    Parameters
    ----------
    A : float or array_like
        Amplitude of the sinusoid, rad/s, >= 0 (an amplitude of 0 gives 0).
    B : float or array_like
        Bias at the law's input, rad/s, any sign.
    Tc : float
        Coulomb friction torque, N m, > 0.

    Returns
    -------
    numpy.ndarray
        ``N_A`` (N m per rad/s), broadcast over A and B: ``(4 Tc/(pi A)) sqrt(1 -
        (B/A)^2)`` for ``|B| < A``, 0 where the law never switches (``|B| >= A``).

    Examples
    --------
    >>> from toolkit.friction.formulas import bias_amplitude_gain, bias_describing_function
    >>> n_a, n_b = bias_describing_function(2.0, 1.0, 3.0)
    >>> float(bias_amplitude_gain(2.0, 1.0, 3.0)) == float(n_a)
    True
    """
    a = np.asarray(A, dtype=float)
    b = np.abs(np.asarray(B, dtype=float))
    n_a = gen.bias_describing_function_amplitude(
        *np.broadcast_arrays(np.maximum(a, 1e-300), b), Tc)
    return np.where(a > b, n_a, 0.0)


_GL_S, _GL_W = np.polynomial.legendre.leggauss(48)
_GL_S, _GL_W = 0.5 * (_GL_S + 1.0), 0.5 * _GL_W  # on (0, 1)
#: law values u where the dithered law is not smooth (in units of d0), per waveform; the
#: Gaussian's levels only cut its steep middle into well-resolved pieces
_KINKS = {"sine": (-1.0, 1.0), "triangle": (-1.0, 1.0), "square": (-1.0, 1.0),
          "gaussian": (-6.0, -3.0, 0.0, 3.0, 6.0)}


@keywords
def dithered_bias_describing_function(A, B, Tc, d0, *, waveform="sine"):
    """Bias-plus-sinusoid describing function of the dithered law, by quadrature.

    The input of the smooth-image law ``F_hat = -smooth_image`` is ``B + A sin(theta)``
    (a slow limit cycle of amplitude ``A`` about the tracking rate ``B``, with a fast
    dither of amplitude ``d0`` on top); ``N_A = (1/(pi A)) int F_hat sin``,
    ``N_B = (1/(2 pi B)) int F_hat`` over one period.

    Parameters
    ----------
    A : float or array_like
        Amplitude of the slow sinusoid, rad/s, > 0.
    B : float or array_like
        Bias (tracking rate) at the law's input, rad/s.
    Tc : float
        Coulomb friction torque, N m, > 0.
    d0 : float
        Dither amplitude (sigma for "gaussian"), rad/s, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape.

    Returns
    -------
    N_A, N_B : float or numpy.ndarray
        Gains, N m per rad/s, broadcast over ``A`` and ``B``.

    Notes
    -----
    This is numerical quadrature, not a closed form: the period is cut where
    ``B + A sin(theta)`` crosses the law's kinks (``+-d0``; for the Gaussian
    ``0, +-3 d0, +-6 d0``) and at the turning points, and each piece gets 48
    Gauss-Legendre nodes after the map ``theta = lo + (hi - lo)(1 - cos(pi s))/2``,
    which removes the square-root behaviour of the sine's image at ``+-d0``. The tests
    find it within 1e-12 of adaptive quadrature, and equal to the closed forms where
    they exist: ``B = 0`` gives :func:`dithered_describing_function` for ``N_A`` and
    :func:`theory.describing.zero_bias_gain` (closed form, used at ``B = 0``) for
    ``N_B``; ``d0 -> 0`` gives :func:`bias_describing_function`.
    """
    A = check.finite_array("A", A, positive_=True)
    B = check.finite_array("B", B)
    Tc, d0, wf = check_dithered(Tc, d0, waveform)
    A, B = np.broadcast_arrays(A, B)
    shape = A.shape
    a, b = A.ravel(), B.ravel()
    image = getattr(gen, f"smooth_image_{wf}")
    n_a = np.empty(a.size)
    n_b = np.empty(a.size)
    chunk = 4096
    for k in range(0, a.size, chunk):
        aa, bb = a[k:k + chunk, None], b[k:k + chunk, None]
        edges = [np.full(aa.shape, -np.pi / 2), np.full(aa.shape, np.pi / 2),
                 np.full(aa.shape, 1.5 * np.pi)]
        for level in _KINKS[wf]:
            sn = (level * d0 - bb) / aa
            inside = np.abs(sn) < 1.0
            rise = np.arcsin(np.where(inside, sn, 0.0))
            edges.append(np.where(inside, rise, 1.5 * np.pi))
            edges.append(np.where(inside, np.pi - rise, 1.5 * np.pi))
        e = np.sort(np.concatenate(edges, axis=1), axis=1)
        lo, hi = e[:, :-1, None], e[:, 1:, None]
        th = lo + (hi - lo) * 0.5 * (1.0 - np.cos(np.pi * _GL_S))
        dth = (hi - lo) * (0.5 * np.pi) * np.sin(np.pi * _GL_S) * _GL_W
        f = -image(bb[:, :, None] + aa[:, :, None] * np.sin(th), Tc, d0)
        n_a[k:k + chunk] = np.sum(f * np.sin(th) * dth, axis=(1, 2)) / (np.pi * aa[:, 0])
        with np.errstate(invalid="ignore", divide="ignore"):
            n_b[k:k + chunk] = np.sum(f * dth, axis=(1, 2)) / (2 * np.pi * bb[:, 0])
    zero = b == 0
    if np.any(zero):
        n_b[zero] = getattr(gen, f"zero_bias_gain_{wf}")(a[zero], Tc, d0)
    return _out(n_a.reshape(shape)), _out(n_b.reshape(shape))


# ------------------------------------------------------------ reversal without sticking
def _coulomb_and_stiction(Tc, Ts) -> tuple[float, float]:
    Tc = check.magnitude("Tc", Tc)
    Ts = check.magnitude("Ts", Ts)
    if Ts < Tc:
        raise check.ParameterError(
            "Ts", f"Ts must be >= Tc (paper eq. 3, Ts = a Tc with a >= 1), got "
                  f"Ts={Ts!r} < Tc={Tc!r}")
    return Tc, Ts


@keywords
def reversal_torque(Tc, Ts) -> float:
    """Smallest sinusoidal applied torque that reverses an inertial wheel without sticking.

    An inertia driven by ``A_T sin(omega t + phi)`` against Coulomb friction ``Tc`` and
    stiction ``Ts`` (paper eq. 1) moves continuously, reversing every half period without
    being held, if and only if ``A_T > sqrt(Ts^2 + (pi Tc/2)^2)``.

    Parameters
    ----------
    Tc : float
        Coulomb friction torque, N m, > 0.
    Ts : float
        Stiction torque, N m, >= Tc.

    Returns
    -------
    float
        The bound on the amplitude ``A_T``, N m, whatever the inertia and frequency.

    References
    ----------
    Paper eq. 1a-1b, eq. 8, section III ("If the amplitude of the driving torque T_d
    exceeds the friction torque, the telescope is moving continuously"); derivation in
    :func:`theory.breakaway.reversal_torque`.

    Notes
    -----
    On the non-stop orbit the half-period impulse balance puts a reversal at the phase
    ``cos phi = pi Tc / (2 A_T)``, where the applied torque is
    ``sqrt(A_T^2 - (pi Tc/2)^2)``; it must exceed ``Ts`` there. Assumes a pure inertia (no
    stiffness or damping besides the friction), one sinusoid and no slow bias; the paper's
    condition in words is the weaker ``A_T > Ts``.

    Examples
    --------
    >>> from toolkit.friction.formulas import reversal_torque
    >>> round(reversal_torque(Tc=1.0, Ts=1.25), 6)   # sqrt(Ts^2 + (pi Tc / 2)^2), N m
    2.007461
    """
    Tc, Ts = _coulomb_and_stiction(Tc, Ts)
    return float(gen.reversal_torque(Tc, Ts))


@keywords
def reversal_fundamental(Tc, Ts) -> float:
    """The bound of :func:`reversal_torque` on the inertial torque's fundamental, N m.

    In the describing-function model of the inertia (wheel rate ``a sin``, the relay's
    fundamental ``4 Tc/pi`` in phase with it) the amplitudes satisfy
    ``(omega J a)^2 = A_T^2 - (4 Tc/pi)^2``, so ``A_T > reversal_torque(Tc, Ts)`` is
    ``omega J a > sqrt(Ts^2 + (pi Tc/2)^2 - (4 Tc/pi)^2)``.

    Parameters
    ----------
    Tc : float
        Coulomb friction torque, N m, > 0.
    Ts : float
        Stiction torque, N m, >= Tc.

    Returns
    -------
    float
        The bound on ``omega J a``, N m (J the inertia in kg m^2, omega rad/s, a the
        wheel-rate fundamental in rad/s).

    References
    ----------
    Paper eq. 8, section III; Gelb and Vander Velde (1968), relay DF; derivation in
    :func:`theory.breakaway.reversal_fundamental`.

    Notes
    -----
    Exact only within the describing-function model: on the exact orbit the rate's
    fundamental is not quite in phase with the friction's square wave. Used with the
    describing function's own ``a``, it gives back exactly the bound on ``A_T``.
    """
    Tc, Ts = _coulomb_and_stiction(Tc, Ts)
    return float(gen.reversal_fundamental(Tc, Ts))
