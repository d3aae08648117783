"""Describing functions of Coulomb friction, plain, with a bias, and dithered.

All describing functions here are for the odd element ``F(u) = Tc sgn(u)``, the negative
of the friction torque (``T = -F``), so that they are positive real gains in
python-control's negative-feedback convention. For an odd static law the first-harmonic
gain under ``u = A sin(theta)`` is

    N(A) = (1/(pi A)) int_0^{2 pi} F(A sin theta) sin theta d theta
         = (4/(pi A)) int_0^{pi/2} F(A sin theta) sin theta d theta.

For the dithered friction the law is the smooth image ``F_hat = -T_hat``
(:mod:`theory.smooth_image`): this is the DF of the averaged law, valid when the dither
is much faster than the limit cycle (paper section III). Every closed form is derived
step by step in sympy: integration over pieces split at the phases where the law
switches, integration by parts (boundary terms computed by sympy), recognition of the
elliptic integrands ``K``, ``D``, ``E`` (an identity of integrands that sympy checks),
and, for the Gaussian, an ansatz in Bessel functions whose coefficients sympy solves.
:func:`derivation_checks` returns every step's residual, each of which must be 0.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 11-12 (the dithered law whose DF is taken).
.. [2] A. Gelb and W. E. Vander Velde, "Multiple-Input Describing Functions and
   Nonlinear System Design", McGraw-Hill 1968: relay DF ``4 Tc/(pi A)``; the
   bias-plus-sinusoid DF; two-sinusoid (relay with sinusoidal dither) DF.
.. [3] NIST DLMF: 19.2.8 (K, E as integrals), 19.2.6 (D), 10.32.3 (I_n as an integral),
   10.29.1 (recurrence of I_n).
"""

from __future__ import annotations

from functools import lru_cache

import mpmath
import sympy as sp

from theory.smooth_image import WAVEFORMS
from theory.special import besseli_scaled, elliptic_d
from theory.symbols import A, B, Tc, d0, theta

__all__ = ["a", "phi", "c", "m", "bias_describing_function", "coulomb_describing_function",
           "derivation_checks", "describing_function_peak", "dithered_describing_function",
           "gaussian_df_decreases", "limits", "registry", "sine_textbook_form", "zero_bias_gain"]

a = sp.Symbol("a", positive=True)  #: amplitude ratio A/d0, dimensionless
phi = sp.Symbol("phi", real=True)  #: substituted phase, rad
c = sp.Symbol("c", positive=True)  #: A / (sqrt(2) sigma), dimensionless
m = sp.Symbol("m", positive=True)  #: elliptic parameter k**2


def _k(mm):
    """Integrand of K(m) (DLMF 19.2.8)."""
    return 1 / sp.sqrt(1 - mm * sp.sin(theta) ** 2)


def _e(mm, var=theta):
    """Integrand of E(m) (DLMF 19.2.8)."""
    return sp.sqrt(1 - mm * sp.sin(var) ** 2)


def _d(mm):
    """Integrand of D(m) = (K - E)/m (DLMF 19.2.6)."""
    return sp.sin(theta) ** 2 / sp.sqrt(1 - mm * sp.sin(theta) ** 2)


def _ratio(num, den):
    """``num/den`` kept as one quotient, so that generated code squares the ratio rather
    than forming ``num**2`` and ``den**2`` (which under- or overflow far from 1)."""
    return sp.Mul(num, sp.Pow(den, -1), evaluate=False)


def _stable(derived, form):
    """Return ``form`` after sympy proves it equal to the ``derived`` expression."""
    if sp.simplify(derived - form) != 0:  # pragma: no cover
        raise RuntimeError(f"{form} is not equal to {derived}")
    return form


def _sq(r):
    return sp.Pow(r, 2, evaluate=False)


def _scale_free(expr):
    """Write ``A**2/d0**2``-type arguments as squared ratios (``(A/d0)**2``), proved equal."""
    swap = {A**2 / d0**2: _sq(_ratio(A, d0)), d0**2 / A**2: _sq(_ratio(d0, A)),
            A**2 / (4 * d0**2): _sq(_ratio(A, 2 * d0))}
    return _stable(expr, expr.xreplace(swap))


def _by_parts(u, lo, hi):
    """``int_lo^hi u sin(theta) d theta = boundary + int_lo^hi remainder d theta``."""
    vv = sp.integrate(sp.sin(theta), theta)  # -cos(theta)
    boundary = sp.simplify((u * vv).subs(theta, hi) - (u * vv).subs(theta, lo))
    remainder = -vv * sp.diff(u, theta)
    return boundary, remainder


# --------------------------------------------------------------------------- relay
@lru_cache
def coulomb_describing_function() -> sp.Expr:
    """``N(A) = 4 Tc/(pi A)`` for ``F = Tc sgn`` (relay), 1/(rad/s) times N m.

    From the full-period definition: ``sgn(A sin theta)`` is +1 on ``(0, pi)`` and -1 on
    ``(pi, 2 pi)``.
    """
    first = sp.integrate(Tc * sp.sin(theta), (theta, 0, sp.pi))
    second = sp.integrate(-Tc * sp.sin(theta), (theta, sp.pi, 2 * sp.pi))
    return sp.simplify((first + second) / (sp.pi * A))


def _pieces_of_sign(expr, lo, hi, sample):
    """Split ``[lo, hi]`` at the zeros of ``expr(theta)`` (sympy solve) and give each piece
    its constant sign, read at the piece's midpoint for the numeric ``sample``."""
    zeros = [z for z in sp.solve(sp.Eq(expr, 0), theta)]
    zeros = sorted(zeros, key=lambda z: float(sp.N(z.subs(sample))))
    edges = [lo, *zeros, hi]
    out = []
    for p, q in zip(edges[:-1], edges[1:], strict=True):
        mid = sp.N(((p + q) / 2).subs(sample))
        out.append((p, q, sp.sign(sp.N(expr.subs(sample).subs(theta, mid)))))
    return out


@lru_cache
def bias_describing_function() -> tuple[sp.Piecewise, sp.Piecewise]:
    """Gains ``(N_A, N_B)`` of ``F = Tc sgn`` for the input ``B + A sin(theta)``.

    ``N_A = (1/(pi A)) int F sin``, ``N_B = (1/(2 pi B)) int F`` over a period: the
    first-harmonic gain and the gain for the bias (the tracking rate). For ``|B| < A``
    the law switches where ``B + A sin(theta) = 0``:

        N_A = (4 Tc/(pi A)) sqrt(1 - (B/A)**2),   N_B = (2 Tc/(pi B)) asin(B/A);

    for ``|B| >= A`` it never switches: ``N_A = 0``, ``N_B = Tc/|B|``. At ``B = 0``
    ``N_B`` takes its limit ``2 Tc/(pi A)`` (a separate branch, so the generated code
    has no 0/0).
    """
    law = B + A * sp.sin(theta)
    pieces = _pieces_of_sign(law, -sp.pi / 2, 3 * sp.pi / 2, {B: sp.Rational(1, 3), A: 1})
    n_a = sum(s * sp.integrate(Tc * sp.sin(theta), (theta, p, q)) for p, q, s in pieces)
    n_b = sum(s * Tc * (q - p) for p, q, s in pieces)
    n_a_in = _stable(n_a / (sp.pi * A),
                     4 * Tc / (sp.pi * A) * sp.sqrt(1 - _sq(_ratio(B, A))))
    n_b_in = sp.simplify(n_b / (2 * sp.pi * B))
    # |B| >= A: sgn(B + A sin) = sgn(B) except at one phase
    n_a_out = sp.simplify(sp.sign(B) * sp.integrate(Tc * sp.sin(theta), (theta, 0, 2 * sp.pi))
                          / (sp.pi * A))
    n_b_out = sp.simplify(sp.sign(B) * Tc * 2 * sp.pi / (2 * sp.pi * B))
    n_b_zero = sp.limit(n_b_in, B, 0)
    n_a_zero = sp.simplify(n_a_in.subs(B, 0))
    N_A = sp.Piecewise((n_a_zero, sp.Eq(B, 0)), (n_a_in, sp.Abs(B) < A), (n_a_out, True))
    N_B = sp.Piecewise((n_b_zero, sp.Eq(B, 0)), (n_b_in, sp.Abs(B) < A), (n_b_out, True))
    return N_A, N_B


# --------------------------------------------------------------------------- dithered
@lru_cache
def _sine_steps():
    """The steps of the sine-dither DF, each with the residual that must vanish."""
    mm = a**2
    u = sp.asin(a * sp.sin(theta))  # (pi/(2 Tc)) F_hat(A sin theta), inside the band
    # A < d0: the band covers the whole quarter wave
    b_in, r_in = _by_parts(u, 0, sp.pi / 2)
    recog_in = sp.simplify(sp.trigsimp(r_in - a * (_k(mm) - _d(mm))))
    inner_integral = b_in + a * (sp.elliptic_k(mm) - elliptic_d(mm))
    # A > d0: the band ends at theta1 = asin(1/a); beyond it F_hat = Tc
    theta1 = sp.asin(1 / a)
    b_out, r_out = _by_parts(u, 0, theta1)
    outside = sp.integrate(Tc * sp.sin(theta), (theta, theta1, sp.pi / 2))
    cancel = sp.simplify(2 * Tc / sp.pi * b_out + outside)
    # substitution sin(theta) = sin(phi)/a maps [0, theta1] onto [0, pi/2]
    th_of_phi = sp.asin(sp.sin(phi) / a)
    integrand = r_out.subs(theta, th_of_phi) * sp.diff(th_of_phi, phi)
    integrand = integrand.subs(sp.sqrt(1 - sp.sin(phi) ** 2), sp.cos(phi))  # phi in [0, pi/2]
    recog_out = sp.simplify(integrand - _e(1 / a**2, phi))
    limits = (sp.simplify(th_of_phi.subs(phi, 0)), sp.simplify(th_of_phi.subs(phi, sp.pi / 2)
                                                                 - theta1))
    outer_integral = sp.elliptic_e(1 / a**2)
    # N = (4/(pi A)) [ (2 Tc/pi) (boundary + int remainder) + saturated part ]
    inner = (4 / (sp.pi * A) * (2 * Tc / sp.pi) * inner_integral).subs(a, A / d0)
    outer = (4 / (sp.pi * A) * ((2 * Tc / sp.pi) * (b_out + outer_integral) + outside)
             ).subs(a, A / d0)
    residuals = {"inner boundary term": b_in, "inner integrand is a(K - D)": recog_in,
                 "outer boundary cancels the saturated part": cancel,
                 "outer integrand is E(1/a^2)": recog_out,
                 "substitution maps 0 to 0": limits[0], "and pi/2 to theta1": limits[1]}
    return sp.simplify(inner), sp.simplify(outer), residuals


@lru_cache
def _gaussian_steps():
    """Gaussian-dither DF: ``N = (4 Tc/(pi A)) J(c)``, ``J(c) = int erf(c sin) sin``."""
    z = c**2 / 2
    s = sp.sin(theta)
    dj_integrand = sp.diff(sp.erf(c * s) * s, c)  # J'(c) under the integral sign
    # half-angle form: (2/sqrt(pi)) e^{-z} e^{z cos 2theta} (1 - cos 2theta)/2
    half = 2 / sp.sqrt(sp.pi) * sp.exp(-z) * sp.exp(z * sp.cos(2 * theta)) \
        * (1 - sp.cos(2 * theta)) / 2
    recog = sp.simplify((dj_integrand - half).subs(sp.cos(2 * theta), 1 - 2 * s**2))
    # psi = 2 theta, and I_n(z) = (1/pi) int_0^pi e^{z cos psi} cos(n psi) d psi (DLMF
    # 10.32.3): int_0^{pi/2} e^{z cos 2theta}(1 - cos 2theta)/2 = (pi/4)(I0 - I1)
    dj = 2 / sp.sqrt(sp.pi) * sp.exp(-z) * sp.pi / 4 * (sp.besseli(0, z) - sp.besseli(1, z))
    al, be = sp.symbols("alpha beta")
    ansatz = c * sp.exp(-z) * (al * sp.besseli(0, z) + be * sp.besseli(1, z))
    lhs = sp.diff(ansatz, c) - dj
    lhs = lhs.subs(sp.besseli(2, z), sp.besseli(0, z) - 2 * sp.besseli(1, z) / z)  # 10.29.1
    lhs = sp.expand(lhs * sp.exp(z))
    i0, i1 = sp.symbols("I0 I1")
    poly = sp.Poly(lhs.subs({sp.besseli(0, z): i0, sp.besseli(1, z): i1}), i0, i1, c)
    coeffs = sp.solve(poly.coeffs(), [al, be], dict=True)
    if len(coeffs) != 1:  # pragma: no cover
        raise RuntimeError("the Bessel ansatz has no unique solution")
    jc = ansatz.subs(coeffs[0])
    at_zero = jc.subs(c, 0)  # J(0) = 0 fixes the constant of integration
    jc_scaled = c * (coeffs[0][al] * besseli_scaled(0, z) + coeffs[0][be] * besseli_scaled(1, z))
    n = sp.simplify((4 * Tc / (sp.pi * A) * jc_scaled).subs(c, A / (sp.sqrt(2) * d0)))
    residuals = {"J' integrand in half-angle form": recog, "J(0)": at_zero,
                 "scaled Bessel form": sp.simplify((jc_scaled - jc).rewrite(sp.besseli))}
    return n, residuals


@lru_cache
def dithered_describing_function(waveform: str = "sine") -> sp.Expr:
    """DF ``N(A)`` of the dithered friction ``F_hat`` (odd element), 1/(rad/s) * N m.

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape, amplitude ``d0`` (``d0`` = sigma for "gaussian").

    Returns
    -------
    sympy.Expr
        - sine: ``(8 Tc/(pi**2 d0)) (K(m) - D(m))``, ``m = (A/d0)**2``, for ``A < d0``
          (equal to ``(8 Tc d0/(pi**2 A**2)) (E(m) - (1 - m) K(m))``), and
          ``(8 Tc/(pi**2 A)) E(d0**2/A**2)`` for ``A >= d0``; limits ``2 Tc/(pi d0)``
          (A -> 0) and ``4 Tc/(pi A)`` (d0 -> 0);
        - triangle (a saturation): ``Tc/d0`` for ``A <= d0``, else
          ``(2 Tc/(pi d0)) (asin(d0/A) + (d0/A) sqrt(1 - (d0/A)**2))``;
        - square (a relay with dead zone): ``0`` for ``A <= d0``, else
          ``(4 Tc/(pi A)) sqrt(1 - (d0/A)**2)``;
        - gaussian: ``sqrt(2/pi) (Tc/d0) e^{-z} (I0(z) + I1(z))``, ``z = A**2/(4 d0**2)``.
    """
    if waveform == "sine":
        inner, outer, _ = _sine_steps()
        return sp.Piecewise((_scale_free(inner), A < d0), (_scale_free(outer), True))
    if waveform == "gaussian":
        return _scale_free(_gaussian_steps()[0])
    theta1 = sp.asin(d0 / A)
    if waveform == "triangle":
        inner = 4 / (sp.pi * A) * sp.integrate(Tc * A * sp.sin(theta) ** 2 / d0,
                                               (theta, 0, sp.pi / 2))
        outer = 4 / (sp.pi * A) * (
            sp.integrate(Tc * A * sp.sin(theta) ** 2 / d0, (theta, 0, theta1))
            + sp.integrate(Tc * sp.sin(theta), (theta, theta1, sp.pi / 2)))
        r = _ratio(d0, A)
        outer = _stable(outer, 2 * Tc / (sp.pi * d0) * (sp.asin(r) + r * sp.sqrt(1 - _sq(r))))
        return sp.Piecewise((sp.simplify(inner), A <= d0), (outer, True))
    if waveform == "square":
        outer = 4 / (sp.pi * A) * sp.integrate(Tc * sp.sin(theta), (theta, theta1, sp.pi / 2))
        outer = _stable(outer, 4 * Tc / (sp.pi * A) * sp.sqrt(1 - _sq(_ratio(d0, A))))
        return sp.Piecewise((sp.Integer(0), A <= d0), (outer, True))
    raise ValueError(f"waveform must be one of {', '.join(map(repr, WAVEFORMS))}, "
                     f"got {waveform!r}")


@lru_cache
def describing_function_peak(waveform: str = "sine", digits: int = 30):
    """Largest value of the dithered DF over all amplitudes, and where it occurs.

    A dither quenches every describing-function limit cycle of a loop ``H`` when the
    peak of ``N(A)`` is below ``1/|H(j w180)|``; the peak is not always the small-signal
    slope of eq. 13.

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    digits : int
        Significant digits of the sine's peak, solved numerically.

    Returns
    -------
    (A_peak, N_peak) : tuple of sympy.Expr
        - sine: ``N = (8 Tc/(pi^2 d0)) sqrt(m) E(m)`` on ``A >= d0`` with
          ``m = d0^2/A^2``; ``d/dm = (2 E - K)/(2 sqrt m)`` vanishes where
          ``K(m) = 2 E(m)``, solved to ``digits`` digits: ``m* = 0.826115``,
          ``A_peak = 1.100221 d0``, ``N_peak = 0.854998 Tc/d0`` (1.343 times the
          slope ``2 Tc/(pi d0)``). On ``A < d0`` the DF rises (``K - D`` is the integral of
          ``cos^2/sqrt(1 - m sin^2)``, increasing in ``m``).
        - triangle: ``(0, Tc/d0)`` (constant up to ``d0``, falling beyond);
        - square: ``(sqrt(2) d0, 2 Tc/(pi d0))`` (stationary point solved by sympy);
        - gaussian: ``(0, sqrt(2/pi) Tc/d0)``: ``d/dz [e^-z (I0 + I1)] = -e^-z I1/z < 0``.
    """
    n = dithered_describing_function(waveform)
    if waveform == "sine":
        mm = sp.Symbol("m", positive=True)
        outer = n.args[-1][0]
        form = 8 * Tc / (sp.pi**2 * d0) * sp.sqrt(mm) * sp.elliptic_e(mm)
        if sp.simplify(outer.subs(A, d0 / sp.sqrt(mm)) - form) != 0:  # pragma: no cover
            raise RuntimeError("outer branch is not (8 Tc/(pi^2 d0)) sqrt(m) E(m)")
        slope = sp.simplify(sp.diff(form, mm) * 2 * sp.sqrt(mm) * sp.pi**2 * d0 / (8 * Tc))
        f = sp.lambdify(mm, slope, modules="mpmath")
        with mpmath.workdps(digits + 10):
            root = mpmath.findroot(f, mpmath.mpf("0.8"))
        m_star = sp.Float(mpmath.re(root), digits + 5)
        a_peak = d0 / sp.sqrt(m_star)
        n_peak = form.subs(mm, m_star)
        return sp.N(a_peak, digits), sp.N(n_peak, digits)
    if waveform == "triangle":
        return sp.Integer(0), n.args[0][0]
    if waveform == "square":
        outer = n.args[-1][0]
        crit = [r for r in sp.solve(sp.diff(outer, A), A) if r.is_positive]
        if len(crit) != 1:  # pragma: no cover
            raise RuntimeError("no unique stationary point of the square-wave DF")
        return crit[0], sp.simplify(outer.subs(A, crit[0]))
    if waveform == "gaussian":
        return sp.Integer(0), sp.limit(n, A, 0, "+")
    raise ValueError(f"waveform must be one of {', '.join(map(repr, WAVEFORMS))}, "
                     f"got {waveform!r}")


def gaussian_df_decreases() -> sp.Expr:
    """``d/dz [e^-z (I0 + I1)(z)] + e^-z I1(z)/z`` (== 0), with DLMF 10.29.1."""
    z = sp.Symbol("z", positive=True)
    deriv = sp.diff(sp.exp(-z) * (sp.besseli(0, z) + sp.besseli(1, z)), z)
    deriv = deriv.subs(sp.besseli(2, z), sp.besseli(0, z) - 2 * sp.besseli(1, z) / z)
    return sp.simplify(deriv + sp.exp(-z) * sp.besseli(1, z) / z)


def _law_slope(waveform):
    """``F_hat'(u)`` inside the band, from the derived smooth image (``F_hat = -T_hat``)."""
    from theory.smooth_image import inner_branch
    from theory.symbols import v

    return sp.diff(-inner_branch(waveform), v), v


@lru_cache
def _mean_slope_steps():
    """Sine dither: ``(2/pi) int_0^{pi/2} F_hat'(A sin theta) d theta`` in K, with checks."""
    slope, v = _law_slope("sine")
    integrand = slope.subs(v, a * d0 * sp.sin(theta))  # A = a d0
    recog_in = sp.simplify(integrand - 2 * Tc / (sp.pi * d0) * _k(a**2))
    inner = 2 / sp.pi * 2 * Tc / (sp.pi * d0) * sp.elliptic_k(a**2)
    # A > d0: the slope is zero beyond theta1 = asin(1/a); sin(theta) = sin(phi)/a
    th_of_phi = sp.asin(sp.sin(phi) / a)
    moved = integrand.subs(theta, th_of_phi) * sp.diff(th_of_phi, phi)
    moved = moved.subs(sp.sqrt(1 - sp.sin(phi) ** 2), sp.cos(phi))  # phi in [0, pi/2]
    recog_out = sp.simplify(moved - 2 * Tc / (sp.pi * d0 * a) / _e(1 / a**2, phi))
    outer = 2 / sp.pi * 2 * Tc / (sp.pi * d0 * a) * sp.elliptic_k(1 / a**2)
    residuals = {"inner slope integrand is K(a^2)'s": recog_in,
                 "outer slope integrand is K(1/a^2)'s": recog_out}
    return (sp.simplify(inner.subs(a, A / d0)), sp.simplify(outer.subs(a, A / d0)), residuals)


@lru_cache
def _gaussian_mean_slope_steps():
    slope, v = _law_slope("gaussian")
    integrand = slope.subs(v, A * sp.sin(theta))
    z = A**2 / (4 * d0**2)
    # half-angle: e^{-A^2 sin^2/(2 d0^2)} = e^{-z} e^{z cos 2 theta}; DLMF 10.32.3 then gives
    # (2/pi) int_0^{pi/2} e^{z cos 2theta} d theta = I0(z)
    half = sp.sqrt(2 / sp.pi) * Tc / d0 * sp.exp(-z) * sp.exp(z * sp.cos(2 * theta))
    recog = sp.simplify((integrand - half).subs(sp.cos(2 * theta), 1 - 2 * sp.sin(theta) ** 2))
    return sp.sqrt(2 / sp.pi) * Tc / d0 * besseli_scaled(0, z), {"half-angle form": recog}


@lru_cache
def zero_bias_gain(waveform: str = "sine") -> sp.Expr:
    """Bias gain ``N_B(A, B -> 0)`` of the dithered law: its mean slope under the sinusoid.

    ``N_B(A, 0) = (1/(2 pi)) int_0^{2 pi} F_hat'(A sin theta) d theta``, N m per rad/s:

    - sine: ``(4 Tc/(pi^2 d0)) K(A^2/d0^2)`` for ``A < d0``,
      ``(4 Tc/(pi^2 A)) K(d0^2/A^2)`` for ``A >= d0`` (infinite at ``A = d0``);
    - triangle: ``Tc/d0`` for ``A <= d0``, ``(2 Tc/(pi d0)) asin(d0/A)`` beyond;
    - square: ``0`` for ``A < d0``, ``2 Tc/(pi sqrt(A^2 - d0^2))`` for ``A >= d0`` (the
      derivative in ``B`` of the mean, as the law has jumps);
    - gaussian: ``sqrt(2/pi) (Tc/d0) e^-z I0(z)``, ``z = A^2/(4 d0^2)``.

    ``A -> 0`` gives the eq. 13 slope; ``d0 -> 0`` gives the relay's ``2 Tc/(pi A)``.

    Parameters
    ----------
    waveform : {"sine", "triangle", "square", "gaussian"}
        The dither's waveform (for ``"gaussian"``, ``d0`` is the standard
        deviation).
    """
    if waveform == "sine":
        inner, outer, _ = _mean_slope_steps()
        return sp.Piecewise((_scale_free(inner), A < d0), (_scale_free(outer), True))
    if waveform == "triangle":
        slope, _v = _law_slope("triangle")
        inner = 2 / sp.pi * sp.integrate(slope, (theta, 0, sp.pi / 2))
        outer = 2 / sp.pi * sp.integrate(slope, (theta, 0, sp.asin(d0 / A)))
        return sp.Piecewise((sp.simplify(inner), A <= d0), (sp.simplify(outer), True))
    if waveform == "square":
        # mean of F_hat(B + A sin) for small |B| and A > d0 is
        # (Tc/(2 pi)) (|{u > d0}| - |{u < -d0}|), with |{sin > s}| = pi - 2 asin(s)
        s_ = sp.Symbol("s", real=True)
        length = sp.integrate(1, (theta, sp.asin(s_), sp.pi - sp.asin(s_)))
        mean = Tc / (2 * sp.pi) * (length.subs(s_, (d0 - B) / A)
                                   - length.subs(s_, (d0 + B) / A))
        outer = _stable(sp.diff(mean, B).subs(B, 0),
                        2 * Tc / (sp.pi * A) / sp.sqrt(1 - _sq(_ratio(d0, A))))
        return sp.Piecewise((sp.Integer(0), A < d0), (outer, True))
    if waveform == "gaussian":
        return _scale_free(_gaussian_mean_slope_steps()[0])
    raise ValueError(f"waveform must be one of {', '.join(map(repr, WAVEFORMS))}, "
                     f"got {waveform!r}")


def sine_textbook_form() -> sp.Expr:
    """The ``A < d0`` branch in textbook form ``(8 Tc d0/(pi^2 A^2))(E - (1-m)K)``.

    Algebraically equal to the generated ``K - D`` form (``elliptic_d`` rewritten), but
    it cancels catastrophically in floating point near ``A = 0``.
    """
    mm = (A / d0) ** 2
    return 8 * Tc * d0 / (sp.pi**2 * A**2) * (sp.elliptic_e(mm) - (1 - mm) * sp.elliptic_k(mm))


def derivation_checks() -> dict[str, sp.Expr]:
    """Residuals of every derivation step (each must simplify to 0)."""
    out = {f"sine: {k}": v for k, v in _sine_steps()[2].items()}
    out.update({f"gaussian: {k}": v for k, v in _gaussian_steps()[1].items()})
    out.update({f"sine N_B(A, 0): {k}": v for k, v in _mean_slope_steps()[2].items()})
    out.update({f"gaussian N_B(A, 0): {k}": v
                for k, v in _gaussian_mean_slope_steps()[1].items()})
    inner = dithered_describing_function("sine").args[0][0]
    out["sine: K - D form equals textbook form"] = sp.simplify(
        inner.rewrite(sp.elliptic_k) - sine_textbook_form())
    return out


def limits() -> dict[str, tuple[sp.Expr, sp.Expr]]:
    """The limits of the dithered DFs, as ``(computed, expected)`` pairs.

    ``A -> 0``: the slope of ``F_hat`` at 0 (minus the linear gain of eq. 13);
    ``d0 -> 0``: the relay, ``4 Tc/(pi A)``.
    """
    from theory.linearisation import linear_gain

    out = {}
    relay = coulomb_describing_function()
    for wf in WAVEFORMS:
        n = dithered_describing_function(wf)
        small = n.args[0][0] if isinstance(n, sp.Piecewise) else n
        large = n.args[-1][0] if isinstance(n, sp.Piecewise) else n
        out[f"{wf}: A -> 0"] = (sp.limit(small, A, 0, "+"), -linear_gain(wf))
        if wf == "gaussian":
            # e^{-z} I_n(z) ~ 1/sqrt(2 pi z) as z -> oo, for every n (DLMF 10.40.1; sympy's
            # limit does not reach it, the tests check it numerically with mpmath)
            big = large.replace(besseli_scaled, lambda n_, z_: 1 / sp.sqrt(2 * sp.pi * z_))
            out[f"{wf}: d0 -> 0"] = (sp.limit(sp.simplify(big), d0, 0, "+"), relay)
        else:
            out[f"{wf}: d0 -> 0"] = (sp.limit(large, d0, 0, "+"), relay)
    return out


def registry():
    """Generated functions of this module for :mod:`theory.codegen`."""
    N_A, N_B = bias_describing_function()
    out = [("describing_function_coulomb", (A, Tc), coulomb_describing_function(),
            "DF of F = Tc sgn, 4 Tc/(pi A): theory.describing.coulomb_describing_function()."),
           ("bias_describing_function_amplitude", (A, B, Tc), N_A,
            "N_A of Tc sgn(B + A sin): theory.describing.bias_describing_function()[0]."),
           ("bias_describing_function_bias", (A, B, Tc), N_B,
            "N_B of Tc sgn(B + A sin): theory.describing.bias_describing_function()[1].")]
    for wf in WAVEFORMS:
        out.append((f"describing_function_{wf}", (A, Tc, d0), dithered_describing_function(wf),
                    f"DF of the {wf}-dithered law: "
                    f"theory.describing.dithered_describing_function({wf!r})."))
    for wf in WAVEFORMS:
        out.append((f"zero_bias_gain_{wf}", (A, Tc, d0), zero_bias_gain(wf),
                    f"N_B(A, B -> 0) of the {wf}-dithered law, N m s/rad: "
                    f"theory.describing.zero_bias_gain({wf!r})."))
    for wf in WAVEFORMS:
        a_peak, n_peak = describing_function_peak(wf)
        out.append((f"describing_function_peak_amplitude_{wf}", (Tc, d0), a_peak,
                    f"Amplitude of the DF's peak, rad/s: describing_function_peak({wf!r})[0]."))
        out.append((f"describing_function_peak_{wf}", (Tc, d0), n_peak,
                    f"Peak of the DF, N m s/rad: describing_function_peak({wf!r})[1]."))
    return out
