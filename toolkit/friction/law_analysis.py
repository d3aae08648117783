"""Analysis of the Stribeck and LuGre laws: describing functions and smooth images.

For the Stribeck law (:class:`toolkit.friction.laws.Stribeck`, odd element
``F(u) = Tc sgn(u) + (Ts - Tc) e(u) + sigma2 u`` with the Stribeck excess
``e(u) = exp(-(|u|/vs)^delta) sgn(u)``, friction torque ``T = -F``):

- :func:`stribeck_describing_function`: the sinusoidal-input DF, closed form for
  delta = 2 (:func:`theory.stribeck.excess_describing_function`, Dawson's integral);
- :func:`stribeck_smooth_image`: the period average of the friction torque under a
  dither (sine, triangle, square, Gaussian): the Coulomb image of
  :func:`toolkit.friction.formulas.smooth_image`, plus the excess averaged over the dither's
  amplitude distribution (closed forms from :func:`theory.stribeck.excess_smooth_image`
  for triangle, square and Gaussian with delta = 2; vectorised composite Gauss-Legendre
  quadrature otherwise, split at the jump of ``e`` and graded towards it), minus
  ``sigma2 v``;
- :func:`stribeck_dithered_describing_function`: the DF of that smooth image as a static
  law (the slow limit cycle under a fast dither), and the python-control nonlinearities
  :class:`StribeckFriction` and :class:`DitheredStribeckFriction`;
- :func:`stribeck_bias_describing_function`: the bias-plus-sinusoid DF, which
  :func:`toolkit.analysis.limitcycle.predict_limit_cycle` uses with ``method="df"`` when given a
  Stribeck or LuGre law (through :class:`StribeckLevel`).

For LuGre (:class:`toolkit.friction.laws.LuGre`):

- :func:`lugre_presliding_describing_function`: the DF at small amplitude, a spring
  ``sigma0`` with dampers ``sigma1 + sigma2``
  (:func:`theory.stribeck.lugre_presliding_describing_function`): a dither in this regime
  deflects the contact and does not slide it;
- :func:`lugre_sliding_amplitude`: the velocity amplitude ``omega Ts / sigma0`` at which
  a sinusoid's deflection amplitude ``A / omega`` reaches the breakaway deflection
  ``Ts / sigma0``: well below it the contact is a spring, well above it slides;
- :func:`lugre_describing_function`: the complex DF computed from the bristle equation
  under an imposed ``v = A sin(omega t)``, which checks both limits.

The closed forms are derived in :mod:`theory.stribeck` and printed as numpy code into
:mod:`toolkit.friction.generated` (``python -m theory.codegen``; a test checks the file
is what the derivations print), so that no sympy runs here.

References
----------
.. [1] C. Canudas de Wit, H. Olsson, K. J. Astrom and P. Lischinsky, IEEE TAC 40(3),
   1995, eq. (1)-(5).
.. [2] G. Zames and N. A. Shneydor, IEEE TAC 21 (1976) 660-667 (smooth image as the
   average over the dither's amplitude distribution).
.. [3] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction import generated as gen
from toolkit.friction.elements import FrictionElement
from toolkit.friction.formulas import (
    WAVEFORMS,
    bias_describing_function,
    dithered_describing_function,
    smooth_image,
)
from toolkit.friction.laws import LuGre, Stribeck

__all__ = ["stribeck_describing_function", "stribeck_smooth_image",
           "stribeck_dithered_describing_function", "StribeckFriction",
           "DitheredStribeckFriction", "lugre_presliding_describing_function",
           "lugre_sliding_amplitude", "lugre_describing_function", "excess_image",
           "stribeck_bias_describing_function", "StribeckLevel"]

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(24)


def _law(law, name="law") -> Stribeck:
    if isinstance(law, LuGre):
        return law.stribeck
    if not isinstance(law, Stribeck):
        raise check.ParameterTypeError(
            name, f"{name} must be a toolkit.friction.laws.Stribeck or LuGre law, got "
                  f"{type(law).__name__}")
    return law


def _excess(u, vs, delta):
    return np.exp(-((np.abs(u) / vs) ** delta)) * np.sign(u)


def _composite(lo, hi, brk):
    """Nodes and weights of a composite 24-point Gauss-Legendre rule on [lo, hi] with
    breakpoints ``brk`` (shape (..., k), clipped): returns (..., m) arrays."""
    pts = np.concatenate([np.broadcast_to(lo, brk.shape[:-1])[..., None],
                          np.clip(brk, lo, hi),
                          np.broadcast_to(hi, brk.shape[:-1])[..., None]], axis=-1)
    pts = np.sort(pts, axis=-1)
    a, b = pts[..., :-1, None], pts[..., 1:, None]
    x = 0.5 * (a + b) + 0.5 * (b - a) * _GL_NODES
    wts = 0.5 * (b - a) * _GL_WEIGHTS
    shape = x.shape[:-2] + (-1,)
    return x.reshape(shape), wts.reshape(shape)


@keywords
def excess_image(v, vs, d0, *, waveform="sine", delta=2.0):
    """``E[e(v + w)]`` over the dither's amplitude distribution, dimensionless.

    Closed form (:func:`theory.stribeck.excess_smooth_image`) for triangle, square and
    Gaussian dither with delta = 2; otherwise composite Gauss-Legendre quadrature over
    the dither phase (sine), value (triangle) or standard score (Gaussian, truncated at
    8 sigma), split where ``v + w = 0`` (the jump of e) and graded towards it in steps of
    ``vs / d0`` (relative error below 1e-9 against the closed forms, and against
    adaptive quadrature for the sine, tests/friction/test_law_analysis.py).

    Parameters
    ----------
    v : float or array_like
        Slow rate at the law's input, rad/s.
    vs : float
        Stribeck speed, rad/s, > 0.
    d0 : float
        Dither amplitude (standard deviation for "gaussian") at the law's input, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}
    delta : float
        Stribeck exponent, > 0.
    """
    v = check.finite_array("v", v)
    vs = check.positive("vs", vs)
    d0 = check.positive("d0", d0)
    delta = check.positive("delta", delta)
    wf = check.choice("waveform", waveform, WAVEFORMS)
    if wf == "square":
        return check.scalar_or_array(0.5 * (_excess(v + d0, vs, delta)
                                            + _excess(v - d0, vs, delta)))
    if delta == 2.0 and wf != "sine":
        image = getattr(gen, f"stribeck_excess_image_{wf}")
        return check.scalar_or_array(np.asarray(image(v, d0, vs), dtype=float))
    vv = np.atleast_1d(v).astype(float)
    r = vs / d0
    steps = np.array([-16.0, -4.0, -1.0, -0.25, 0.25, 1.0, 4.0, 16.0]) * r
    if wf == "sine":
        s0 = np.arcsin(np.clip(-vv / d0, -1.0, 1.0))
        lo, hi = -math.pi / 2, math.pi / 2
        brk = np.concatenate([s0[:, None], s0[:, None] + steps], axis=1)
        s, wt = _composite(lo, hi, brk)
        val = (_excess(vv[:, None] + d0 * np.sin(s), vs, delta) * wt).sum(axis=1) / math.pi
    else:
        s0 = -vv / d0
        lo, hi = (-1.0, 1.0) if wf == "triangle" else (-8.0, 8.0)
        brk = np.concatenate([s0[:, None], s0[:, None] + steps, np.array([[-2.0, 2.0]])
                              .repeat(vv.size, 0)], axis=1)
        s, wt = _composite(lo, hi, brk)
        dens = 0.5 if wf == "triangle" else np.exp(-0.5 * s**2) / math.sqrt(2 * math.pi)
        val = (_excess(vv[:, None] + d0 * s, vs, delta) * dens * wt).sum(axis=1)
    return check.scalar_or_array(val.reshape(np.shape(v)))


@keywords
def stribeck_describing_function(A, law):
    """Sinusoidal-input describing function of the Stribeck law (odd element F = -T).

    ``N(A) = 4 Tc / (pi A) + (Ts - Tc) N_e(A) + sigma2`` with, for delta = 2,
    ``N_e(A) = 4 vs D(A / vs) / (pi A^2)`` (Dawson's integral D; derived in
    :func:`theory.stribeck.excess_describing_function`), by quadrature otherwise.

    Parameters
    ----------
    A : float or array_like
        Velocity amplitude at the law's input, rad/s, > 0.
    law : Stribeck or LuGre
        The friction law (a LuGre law stands for its steady-state characteristic, the
        Stribeck law).

    Returns
    -------
    float or ndarray
        N m per rad/s. ``A -> 0``: ``4 Ts / (pi A)`` (the relay at the stiction level);
        ``A >> vs``: ``4 Tc / (pi A) + sigma2``.
    """
    law = _law(law)
    A = check.finite_array("A", A, positive_=True)
    if law.delta == 2.0:
        Ne = np.asarray(gen.stribeck_excess_describing_function(A, law.vs), dtype=float)
    else:
        a = np.atleast_1d(A).ravel()
        # e(A sin) varies over theta ~ vs / A near 0: breakpoints graded there
        brk = np.minimum(np.outer(law.vs / a, [0.25, 1.0, 4.0, 16.0, 64.0]), math.pi / 2)
        th, wt = _composite(0.0, math.pi / 2, brk)
        Ne = (4 / (math.pi * a) * (_excess(a[:, None] * np.sin(th), law.vs, law.delta)
                                   * np.sin(th) * wt).sum(axis=-1)).reshape(np.shape(A))
    return check.scalar_or_array(4 * law.Tc / (math.pi * A) + (law.Ts - law.Tc) * Ne + law.sigma2)


@keywords
def stribeck_smooth_image(v, law, d0, *, waveform="sine"):
    """Smooth image of the Stribeck law under dither: the period-averaged friction torque.

    ``T_hat(v) = smooth_image(v, Tc, d0) - (Ts - Tc) E[e(v + w)] - sigma2 v``
    (:func:`toolkit.friction.formulas.smooth_image` for the Coulomb part, :func:`excess_image`
    for the Stribeck excess). Assumes, like the paper's eq. 11-12, that the law reads
    ``v + w`` and slides all the time (the zero band of the stick test is taken as zero).

    Parameters
    ----------
    v : float or array_like
        Slow rate, rad/s.
    law : Stribeck or LuGre
        The friction law (a LuGre law stands for its steady-state characteristic, the
        Stribeck law).
    d0 : float
        Dither amplitude at the law's input (sigma for "gaussian"), rad/s, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}

    Returns
    -------
    float or ndarray
        N m, negative for v > 0. With Ts = Tc it is the paper's image (eq. 12 for the
        sine); the Stribeck drop makes the slope at v = 0 steeper (more damping) when
        vs is small against d0 and can make it positive nowhere: the image is odd and
        increasing in ``|T|`` with ``|v|``.
    """
    law = _law(law)
    v = check.finite_array("v", v)
    d0 = check.positive("d0", d0)
    coul = smooth_image(v, law.Tc, d0, waveform=waveform)
    ex = excess_image(v, law.vs, d0, waveform=waveform, delta=law.delta)
    return check.scalar_or_array(coul - (law.Ts - law.Tc) * ex - law.sigma2 * v)


def _image_df(A, law, d0, waveform):
    """(4/(pi A)) int_0^{pi/2} E[e(A sin + w)] sin: the excess part of the dithered DF."""
    A = np.atleast_1d(A).astype(float)
    kink = np.arcsin(np.clip(d0 / A, 0.0, 1.0))
    brk = np.stack([kink, 0.5 * kink, np.minimum(kink * 1.5, math.pi / 2)], axis=1)
    th, wt = _composite(0.0, math.pi / 2, brk)  # (nA, m)
    img = excess_image((A[:, None] * np.sin(th)).ravel(), law.vs, d0, waveform=waveform,
                       delta=law.delta)
    img = np.asarray(img).reshape(th.shape)
    return 4 / (math.pi * A) * (img * np.sin(th) * wt).sum(axis=1)


@keywords
def stribeck_dithered_describing_function(A, law, d0, *, waveform="sine"):
    """Describing function of the dithered Stribeck law (its smooth image as a static law).

    ``N(A) = dithered_describing_function(A, Tc, d0) + (Ts - Tc) N_e(A) + sigma2``, the
    excess part by quadrature of the excess image over the slow sinusoid's phase.

    Parameters
    ----------
    A : float or array_like
        Amplitude of the slow sinusoid, rad/s, > 0.
    law : Stribeck or LuGre
        The friction law (a LuGre law stands for its steady-state characteristic, the
        Stribeck law).
    d0 : float
        Dither amplitude at the law's input (sigma for "gaussian"), rad/s, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}

    Returns
    -------
    float or ndarray
        N m per rad/s, real. As the dither's: it assumes the dither much faster than
        the slow sinusoid.
    """
    law = _law(law)
    A = check.finite_array("A", A, positive_=True)
    d0 = check.positive("d0", d0)
    shape = np.shape(A)
    coul = dithered_describing_function(A, law.Tc, d0, waveform=waveform)
    ex = _image_df(np.ravel(A), law, d0, waveform).reshape(shape)
    return check.scalar_or_array(coul + (law.Ts - law.Tc) * ex + law.sigma2)


@keywords
class StribeckFriction(FrictionElement):
    """The Stribeck law as an odd static element ``F(u)`` for python-control's DF tools.

    Follows the conventions of :class:`toolkit.friction.formulas.FrictionElement`
    (vectorised, NaN in gives NaN out, python-control's error for a negative amplitude).

    Parameters
    ----------
    law : Stribeck or LuGre
        The friction law (a LuGre law stands for its steady-state characteristic,
        the Stribeck law: a static element has no bristle state).
    """

    def __init__(self, law):
        super().__init__()
        self.law = _law(law)
        self.Tc = self.law.Tc

    def _law(self, u):
        law = self.law
        au = np.abs(u)
        g = law.Tc + (law.Ts - law.Tc) * np.exp(-((au / law.vs) ** law.delta))
        return np.sign(u) * g + law.sigma2 * u

    def _describing_function(self, A):
        out = np.full(A.shape, np.nan)
        ok = np.isfinite(A) & (A > 0)
        if ok.any():
            out[ok] = stribeck_describing_function(A[ok], self.law)
        return np.where(A == 0, np.inf, out)  # the relay at the stiction level

    def __repr__(self):
        return f"StribeckFriction({self.law!r})"


@keywords
class DitheredStribeckFriction(FrictionElement):
    """The dithered Stribeck law (its smooth image) as an odd static element.

    Follows the conventions of :class:`toolkit.friction.formulas.FrictionElement`. At
    ``A = 0`` the describing function is the image's slope at zero, evaluated at
    ``A = 1e-9 d0`` (its relative change from ``A = 0`` is of order ``(A/d0)^2``, below
    the rounding of a double).

    Parameters
    ----------
    law : Stribeck or LuGre
        The friction law (a LuGre law stands for its steady-state characteristic,
        the Stribeck law: a static element has no bristle state).
    d0 : float
        Dither amplitude at the law's input (sigma for "gaussian"), rad/s, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform.
    """

    def __init__(self, law, d0, *, waveform="sine"):
        super().__init__()
        self.law = _law(law)
        self.Tc = self.law.Tc
        self.d0 = check.positive("d0", d0)
        self.waveform = check.choice("waveform", waveform, WAVEFORMS)

    def _law(self, u):
        out = np.full(np.shape(u), np.nan)
        ok = np.isfinite(u)
        if np.any(ok):
            out[ok] = -np.asarray(stribeck_smooth_image(np.asarray(u)[ok], self.law, self.d0,
                                                        waveform=self.waveform))
        return out[()] if out.ndim == 0 else out

    def _describing_function(self, A):
        out = np.full(A.shape, np.nan)
        ok = np.isfinite(A)
        if ok.any():
            a = np.maximum(A[ok], 1e-9 * self.d0)
            out[ok] = stribeck_dithered_describing_function(a, self.law, self.d0,
                                                            waveform=self.waveform)
        return out

    def _gain_scale(self):
        return self.Tc / self.d0

    def __repr__(self):
        return f"DitheredStribeckFriction({self.law!r}, d0={self.d0!r}, {self.waveform!r})"


@keywords
def lugre_presliding_describing_function(omega, law):
    """Small-amplitude describing function of the LuGre law: a spring and a damper.

    ``N(omega) = sigma1 + sigma2 + sigma0 / (j omega)`` (complex, N m per rad/s), from
    the law linearised at rest
    (:func:`theory.stribeck.lugre_presliding_describing_function`): the friction force
    responds to the deflection like a spring of stiffness sigma0. Valid for velocity amplitudes well
    below :func:`lugre_sliding_amplitude`.

    Parameters
    ----------
    omega : float or array_like
        Angular frequency, rad/s, > 0.
    law : LuGre
        The friction law.
    """
    if not isinstance(law, LuGre):
        raise check.ParameterTypeError(
            "law", f"law must be a toolkit.friction.laws.LuGre law, got {type(law).__name__}")
    w = check.finite_array("omega", omega, positive_=True)
    args = (w, law.sigma0, law.sigma1, law.sigma2)
    return check.scalar_or_array(gen.lugre_presliding_describing_function_real(*args)
                                 + 1j * gen.lugre_presliding_describing_function_imag(*args),
                                 dtype=complex)


@keywords
def lugre_sliding_amplitude(law, frequency) -> float:
    """Velocity amplitude at the contact above which a sinusoid slides the LuGre contact.

    ``A_slide = 2 pi f Ts / sigma0`` (rad/s or m/s): the amplitude whose deflection
    ``A / omega`` equals the breakaway deflection ``Ts / sigma0``. Well below it the
    bristle term ``sigma0 |v| z / g(v)`` is negligible and the contact is the spring of
    :func:`lugre_presliding_describing_function`; well above it the contact slides over
    most of the cycle and the DF approaches that of the Stribeck law
    (tests/friction/test_law_analysis.py measures both).

    Parameters
    ----------
    law : LuGre
        The friction law.
    frequency : float
        Hz, > 0.
    """
    if not isinstance(law, LuGre):
        raise check.ParameterTypeError(
            "law", f"law must be a toolkit.friction.laws.LuGre law, got {type(law).__name__}")
    f = check.positive("frequency", frequency)
    return 2 * math.pi * f * law.Ts / law.sigma0


@keywords
def lugre_describing_function(A, omega, law, *, periods: int = 6, steps: int = 4000):
    """Complex describing function of the LuGre law from its bristle equation.

    The velocity ``v = A sin(omega t)`` is imposed; the bristle equation is stepped with
    the exponential update of the simulator (:mod:`toolkit.simulation.simulate_laws`) at
    ``steps`` steps per period, vectorised over the amplitudes, for ``periods`` periods
    from z = 0; the first harmonic of the friction force over the last period divided
    by that of the velocity is N (so that ``F_1 = N V_1``).

    Parameters
    ----------
    A : float or array_like
        Velocity amplitudes, > 0.
    omega : float
        Angular frequency, rad/s, > 0.
    law : LuGre
        The friction law.
    periods, steps : int
        Periods simulated (>= 2) and steps per period (>= 200).

    Returns
    -------
    complex or ndarray of complex
        N m per rad/s (or N per m/s). Small A: ``sigma1 + sigma2 + sigma0 / (j omega)``;
        large A: nearly real, the Stribeck law's DF.
    """
    if not isinstance(law, LuGre):
        raise check.ParameterTypeError(
            "law", f"law must be a toolkit.friction.laws.LuGre law, got {type(law).__name__}")
    A = check.finite_array("A", A, positive_=True)
    w = check.positive("omega", omega)
    periods = check.integer("periods", periods, minimum=2)
    steps = check.integer("steps", steps, minimum=200)
    shape = np.shape(A)
    a = np.ravel(A)
    h = 2 * math.pi / w / steps
    n = periods * steps
    # the velocity, the curve and the exponential update do not depend on z: they are
    # computed for a block of steps at once (one call of law.curve per block instead of
    # one per step; the same elementwise operations, so the same numbers), and only the
    # recursion in z is stepped; the block holds at most 2^16 values per array
    block = max(1, min(n, 2**16 // max(a.size, 1)))
    z = np.zeros_like(a)
    F1 = np.zeros(a.shape, dtype=complex)
    for k0 in range(0, n, block):
        # the velocity held over each step at its midpoint value
        tms = [(k + 0.5) * h for k in range(k0, min(k0 + block, n))]
        vks = np.array([math.sin(w * tm) for tm in tms])[:, None] * a
        gs = law.curve(vks)
        rates = law.sigma0 * np.abs(vks) / gs
        es = np.exp(-rates * h)
        zsss = np.sign(vks) * gs / law.sigma0
        slides = rates * h > 1e-12
        for j, tm in enumerate(tms):
            vk, zss = vks[j], zsss[j]
            zn = np.where(slides[j], zss + (z - zss) * es[j], z + vk * h)
            if k0 + j >= (periods - 1) * steps:
                F = law.sigma0 * 0.5 * (z + zn) + law.sigma1 * (zn - z) / h + law.sigma2 * vk
                F1 += F * np.exp(-1j * w * tm) * h
            z = zn
    T = 2 * math.pi / w
    # v = A sin = Im(A e^{j w t}): its first harmonic coefficient is -j A
    N = (2 / T) * F1 / (-1j * a)
    return check.scalar_or_array(N.reshape(shape))


@keywords
def stribeck_bias_describing_function(A, B, law):
    """Bias-plus-sinusoid describing function of the Stribeck law, for ``B + A sin``.

    ``N_A = (1/(pi A)) int_0^{2 pi} F(B + A sin t) sin t dt`` and
    ``N_B = (1/(2 pi B)) int_0^{2 pi} F(B + A sin t) dt`` (mean force = N_B B): the
    Coulomb part from :func:`toolkit.friction.formulas.bias_describing_function` (closed form),
    the viscous part ``sigma2`` in both, the Stribeck excess by composite Gauss-Legendre
    quadrature split where ``B + A sin t = 0`` and graded there in steps of ``vs / A``.
    At ``B = 0``, ``N_B`` is the limit, computed at ``|B| = 1e-9 A``.

    Parameters
    ----------
    A : float or array_like
        Sinusoid amplitude, rad/s, > 0.
    B : float or array_like
        Bias (mean rate), rad/s; broadcast with A.
    law : Stribeck or LuGre
        The friction law (a LuGre law stands for its steady-state characteristic, the
        Stribeck law).

    Returns
    -------
    N_A, N_B : float or ndarray
        N m per rad/s.
    """
    law = _law(law)
    A = check.finite_array("A", A, positive_=True)
    B = check.finite_array("B", B)
    A, B = np.broadcast_arrays(A, B)
    shape = A.shape
    a, b = A.ravel().astype(float), B.ravel().astype(float)
    bq = np.where(np.abs(b) < 1e-9 * a, np.where(b < 0, -1e-9, 1e-9) * a, b)
    t1 = np.arcsin(np.clip(-bq / a, -1.0, 1.0))
    t1 = np.where(t1 < 0, t1 + 2 * math.pi, t1)
    t2 = np.mod(math.pi - t1, 2 * math.pi)
    steps = np.array([-16.0, -4.0, -1.0, -0.25, 0.25, 1.0, 4.0, 16.0])
    scale = (law.vs / a)[:, None]
    brk = np.concatenate([t1[:, None], t2[:, None], t1[:, None] + steps * scale,
                          t2[:, None] + steps * scale], axis=1)
    th, wt = _composite(0.0, 2 * math.pi, np.mod(brk, 2 * math.pi))
    ex = _excess(bq[:, None] + a[:, None] * np.sin(th), law.vs, law.delta)
    NA_e = (ex * np.sin(th) * wt).sum(axis=1) / (math.pi * a)
    NB_e = (ex * wt).sum(axis=1) / (2 * math.pi * bq)
    NA_c, NB_c = bias_describing_function(a, bq, law.Tc)
    NA = np.asarray(NA_c) + (law.Ts - law.Tc) * NA_e + law.sigma2
    NB = np.asarray(NB_c) + (law.Ts - law.Tc) * NB_e + law.sigma2
    return check.scalar_or_array(NA.reshape(shape)), check.scalar_or_array(NB.reshape(shape))


class StribeckLevel(float):
    """The Coulomb level Tc of a Stribeck law, carrying the law.

    The describing-function limit-cycle method
    (:func:`toolkit.analysis.limitcycle.predict_limit_cycle` with ``method="df"``) works
    with the Coulomb level as a number (scales, the sliding equilibrium); given this
    instead, its bias-plus-sinusoid DF is the Stribeck law's
    (:func:`stribeck_bias_describing_function`).

    Parameters
    ----------
    law : Stribeck or LuGre
        The friction law (a LuGre law stands for its steady-state characteristic,
        the Stribeck law).
    """

    def __new__(cls, law):
        law = _law(law)
        obj = super().__new__(cls, law.Tc)
        obj.law = law
        return obj

    def bias_df(self, A, B):
        return stribeck_bias_describing_function(A, B, self.law)
