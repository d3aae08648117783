"""Smooth image of Coulomb friction under dither (paper eq. 10-12), derived by integration.

The friction law seen with a dither ``w(t)`` added to the slow rate ``v`` is
``T = -Tc sgn(v + w)`` (paper eq. 11, the zero band of eq. 1 taken as zero). Its average
over one dither period is the *smooth image* ``T_hat(v)``. Because the average of a
function of ``w`` over a period only depends on how often ``w`` takes each value, the
smooth image is the friction law averaged over the dither's amplitude distribution
(Zames and Shneydor):

    T_hat(v) = -Tc E[sgn(v + w)] = -Tc (1 - 2 P(w < -v)).

Sign convention: the functions here return the friction *torque*, negative for
``v > 0`` (friction opposes motion); the odd element of describing-function work is
``F = -T_hat``.

Every smooth image is derived from the dither waveform by sympy: the amplitude density
from the monotone branches of the waveform, then the integral of the density. The sine
is derived a second time by the time average of eq. 10-12, split at the exact phases
where the sign changes, and :func:`sine_derivations_agree` proves the two equal.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 8 (dither), eq. 10 (average over a dither period), eq. 11
   (friction with dither), eq. 12 (smooth image of the sine).
.. [2] G. Zames and N. A. Shneydor, "Dither in nonlinear systems", IEEE Trans. Automat.
   Contr. 21 (1976) 660-667; "Structural stabilization and quenching by dither in
   nonlinear systems", 22 (1977) 352-361.

Notes
-----
Eq. 12 of the paper writes the average as ``(1/Tc) int_{t0}^{t0+Tc}``; the average is
over one dither period, ``(1/t0) int_t^{t+t0}`` (a typo: ``Tc`` is the Coulomb torque).
:func:`period_average_is_phase_free` shows the average does not depend on ``t``.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from theory.symbols import Tc, d0, t, t0, theta, v, w, x

__all__ = ["PERIODIC_PIECES", "amplitude_density", "dither_waveform", "inner_branch",
           "period_average_is_phase_free", "sine_by_amplitude_distribution",
           "sine_by_time_average", "sine_derivations_agree", "smooth_image",
           "smooth_image_from_density", "square_by_time_average"]

WAVEFORMS = ("sine", "triangle", "square", "gaussian")

#: the periodic waveforms as monotone pieces ``(w(theta), theta_start, theta_end)`` over one
#: period of phase ``theta = 2 pi t / t0``; amplitude d0. The sawtooth is not one of the
#: public waveforms: it has the triangle's (uniform) amplitude distribution and so the
#: same smooth image, which :func:`amplitude_density` lets the tests prove.
PERIODIC_PIECES = {
    "sine": [(d0 * sp.sin(theta), -sp.pi / 2, sp.pi / 2),
             (d0 * sp.sin(theta), sp.pi / 2, 3 * sp.pi / 2)],
    "triangle": [(2 * d0 / sp.pi * theta, -sp.pi / 2, sp.pi / 2),
                 (2 * d0 / sp.pi * (sp.pi - theta), sp.pi / 2, 3 * sp.pi / 2)],
    "sawtooth": [(d0 * (theta / sp.pi - 1), 0, 2 * sp.pi)],
}


def dither_waveform(waveform: str) -> sp.Expr:
    """The dither value ``w(theta)`` over one period, rad/s (paper eq. 8 for the sine).

    Parameters
    ----------
    waveform : {"sine", "triangle", "sawtooth", "square"}
        Shape; the amplitude is ``d0`` and the phase ``theta = 2 pi t / t0``, rad.
    """
    if waveform == "sine":
        return d0 * sp.sin(theta)
    if waveform == "square":
        return d0 * sp.sign(sp.sin(theta))
    if waveform in PERIODIC_PIECES:
        return sp.Piecewise(*[(e, theta < b) for e, _, b in PERIODIC_PIECES[waveform][:-1]],
                            (PERIODIC_PIECES[waveform][-1][0], True))
    raise ValueError(f"waveform must be one of 'sine', 'triangle', 'sawtooth', 'square', "
                     f"got {waveform!r}")


def _inverse_on_piece(expr, lo, hi):
    """The branch ``theta(w)`` of ``w = expr(theta)`` that lies on ``[lo, hi]``."""
    mid = (lo + hi) / 2
    w_mid = expr.subs(theta, mid)
    for sol in sp.solve(sp.Eq(w, expr), theta):
        at = sol.subs(w, w_mid)
        if sp.simplify(at - mid) == 0:
            return sol
    raise RuntimeError(f"no inverse of {expr} on [{lo}, {hi}]")  # pragma: no cover


@lru_cache
def amplitude_density(waveform: str) -> sp.Expr:
    """Probability density of the dither value ``w`` on ``|w| < d0``, 1/(rad/s).

    For a periodic waveform with uniformly distributed phase, each monotone branch
    ``theta_k(w)`` contributes ``|d theta_k / dw| / (2 pi)``; the density is their sum.
    For Gaussian dither it is the normal density with standard deviation ``d0``. The
    square wave has no density (two point masses of 1/2 at ``+-d0``).

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).

    Returns
    -------
    sympy.Expr
        Density in ``w``: ``1/(pi sqrt(d0**2 - w**2))`` for the sine (arcsine law),
        ``1/(2 d0)`` for the triangle and the sawtooth.
    """
    if waveform == "gaussian":
        return sp.exp(-w**2 / (2 * d0**2)) / sp.sqrt(2 * sp.pi * d0**2)
    if waveform not in PERIODIC_PIECES:
        raise ValueError(f"waveform must be one of 'sine', 'triangle', 'sawtooth', "
                         f"'gaussian', got {waveform!r}")
    total = sp.Integer(0)
    for expr, lo, hi in PERIODIC_PIECES[waveform]:
        branch = _inverse_on_piece(expr, lo, hi)
        slope = sp.diff(branch, w)
        # sign of d theta/dw on the piece, taken at w = 0 (inside every piece's range)
        sgn = sp.sign(slope.subs(w, 0))
        total += sgn * slope / (2 * sp.pi)
    return sp.simplify(total)


def _bounded_image(inner: sp.Expr, edge: sp.Expr | None = None) -> sp.Piecewise:
    outer = -Tc * sp.sign(v)
    pieces = [(inner, sp.Abs(v) < d0)]
    if edge is not None:
        pieces.append((edge, sp.Eq(sp.Abs(v), d0)))
    pieces.append((outer, True))
    return sp.Piecewise(*pieces)


def smooth_image_from_density(density: sp.Expr, bounded: bool = True) -> sp.Expr:
    """Smooth image ``-Tc (1 - 2 P(w < -v))`` from a dither density, N m.

    Parameters
    ----------
    density : sympy.Expr
        Density of ``w``; supported on ``[-d0, d0]`` when ``bounded``, else on the line.
    bounded : bool
        Whether the dither is bounded by ``d0`` (then ``T_hat = -Tc sgn v`` for
        ``|v| >= d0``, since ``sgn(v + w) = sgn(v)`` for every value the dither takes).
    """
    lower = -d0 if bounded else -sp.oo
    total = sp.integrate(density, (w, lower, -lower))
    if sp.simplify(total - 1) != 0:
        raise ValueError(f"density integrates to {total}, not 1")
    cdf_at_minus_v = sp.integrate(density, (w, lower, -v))
    inner = sp.simplify(-Tc * (1 - 2 * cdf_at_minus_v))
    if not bounded:
        return inner
    return _bounded_image(inner)


def sine_by_amplitude_distribution() -> sp.Piecewise:
    """Smooth image of sine dither from the arcsine density (averaging theory), N m."""
    return smooth_image_from_density(amplitude_density("sine"))


@lru_cache
def sine_by_time_average() -> sp.Piecewise:
    """Smooth image of sine dither by the time average of paper eq. 10-12, N m.

    ``T_hat(v) = (1/t0) int_0^{t0} -Tc sgn(v + d0 sin(2 pi tau / t0)) d tau``, with
    ``theta = 2 pi tau / t0``. For ``|v| < d0`` the sign changes where
    ``v + d0 sin(theta) = 0`` (solved by sympy); on each piece between those phases the
    sign is constant, and its value is read at the piece's midpoint for a sample rate
    ``v = d0/3`` (it cannot change inside a piece, by construction of the pieces).
    """
    crossings = sp.solve(sp.Eq(v + d0 * sp.sin(theta), 0), theta)
    # map the crossings into [0, 2 pi) for 0 < v < d0: -asin(v/d0) -> 2 pi - asin(v/d0)
    sample = {v: d0 / 3}
    phases = []
    for c in crossings:
        c_num = c.subs(sample)
        phases.append(c + 2 * sp.pi if sp.N(c_num) < 0 else c)
    phases = sorted(phases, key=lambda c: float(sp.N(c.subs(sample).subs(d0, 1))))
    edges = [sp.Integer(0), *phases, 2 * sp.pi]
    integral = sp.Integer(0)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        mid = ((lo + hi) / 2).subs(sample)
        s = sp.sign(sp.N((v + d0 * sp.sin(theta)).subs(sample).subs(theta, mid).subs(d0, 1)))
        integral += -Tc * s * (hi - lo)
    inner = sp.simplify(integral / (2 * sp.pi))
    # the piece bounds used 0 < v < d0; the result is odd in v and the tests check v < 0
    return _bounded_image(inner)


def period_average_is_phase_free() -> sp.Expr:
    """``d/dt`` of ``int_t^{t+t0} T(tau) d tau`` for the dithered law of eq. 11 (== 0).

    Returns ``f(t + t0) - f(t)`` with ``f = -Tc sgn(v + d0 sin(2 pi t / t0))``; it
    simplifies to zero, so the eq. 10 average over ``[t, t + t0]`` is the same for every
    ``t`` and may be taken over ``[0, t0]`` (the paper's eq. 12 limits are a typo).
    """
    f = -Tc * sp.sign(v + d0 * sp.sin(2 * sp.pi * t / t0))
    return sp.expand_trig(sp.expand(f.subs(t, t + t0))) - f


def square_by_time_average() -> sp.Piecewise:
    """Smooth image of square-wave dither ``w = +-d0`` (half a period each), N m.

    ``T_hat = -Tc (sgn(v + d0) + sgn(v - d0)) / 2``: zero for ``|v| < d0`` (the two
    half periods cancel), ``-Tc sgn(v)/2`` at ``|v| = d0``, ``-Tc sgn v`` beyond. The
    dithered law is a relay with a dead zone, not a saturation: its slope at ``v = 0`` is
    zero.
    """
    avg = -Tc * (sp.sign(v + d0) + sp.sign(v - d0)) / 2
    # with v = x d0 (d0 > 0 factors out of each sign), then -1 < x < 1
    in_x = avg.subs(v, x * d0).replace(sp.sign, lambda a: sp.sign(sp.factor(a)))
    inner = sp.refine(in_x, sp.Q.lt(x, 1) & sp.Q.gt(x, -1)).subs(x, v / d0)
    edge = -Tc * sp.sign(v) / 2
    return _bounded_image(inner, edge)


@lru_cache
def smooth_image(waveform: str = "sine") -> sp.Expr:
    """Smooth image ``T_hat(v)`` of Coulomb friction under dither, N m (friction torque).

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape, amplitude ``d0`` (rad/s); for "gaussian" ``d0`` is the standard
        deviation.

    Returns
    -------
    sympy.Expr
        ``Piecewise`` over ``|v| < d0`` and ``|v| >= d0`` for the bounded waveforms:

        - sine: ``-(2 Tc/pi) asin(v/d0)`` (paper eq. 12), then ``-Tc sgn v``;
        - triangle (and sawtooth): ``-Tc v / d0``, a saturation;
        - square: ``0`` (a relay with a dead zone; ``-Tc sgn(v)/2`` at ``|v| = d0``);
        - gaussian: ``-Tc erf(v / (sqrt(2) d0))`` for every ``v``.

    References
    ----------
    Paper eq. 10-12; Zames and Shneydor (1976).

    Examples
    --------
    >>> import sympy as sp
    >>> from theory.smooth_image import smooth_image
    >>> from theory.symbols import Tc, d0, v
    >>> smooth_image("sine")
    Piecewise((-2*T_c*asin(v/d_0)/pi, d_0 > Abs(v)), (-T_c*sign(v), True))
    >>> smooth_image("sine").subs(v, d0 / 2).simplify()
    -T_c/3
    """
    if waveform == "sine":
        return sine_by_amplitude_distribution()
    if waveform == "triangle":
        return smooth_image_from_density(amplitude_density("triangle"))
    if waveform == "square":
        return square_by_time_average()
    if waveform == "gaussian":
        return sp.simplify(
            smooth_image_from_density(amplitude_density("gaussian"), bounded=False)
            .rewrite(sp.erf))
    raise ValueError(f"waveform must be one of {', '.join(map(repr, WAVEFORMS))}, "
                     f"got {waveform!r}")


@lru_cache
def inner_branch(waveform: str = "sine") -> sp.Expr:
    """The expression of :func:`smooth_image` valid for ``|v| < d0`` (all v for Gaussian).

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    """
    expr = smooth_image(waveform)
    return expr.args[0][0] if isinstance(expr, sp.Piecewise) else expr


def sine_derivations_agree() -> bool:
    """Prove the time average (eq. 10-12) and the arcsine-law average give one image."""
    a = sine_by_time_average()
    b = sine_by_amplitude_distribution()
    inner = sp.simplify(a.args[0][0] - b.args[0][0])
    outer = sp.simplify(a.args[-1][0] - b.args[-1][0])
    return inner == 0 and outer == 0
