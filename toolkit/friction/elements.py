"""The describing-function classes of :mod:`toolkit.friction.formulas` (imported from there).

They subclass python-control's ``DescribingFunctionNonlinearity``, so this module
imports python-control; :mod:`toolkit.friction.formulas` imports it on first use of one of the
classes, and the classes report ``toolkit.friction.formulas`` as their module.
"""

from __future__ import annotations

import control as ct
import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction import generated as gen
from toolkit.friction.formulas import (
    check_dithered,
    describing_function_peak,
    dithered_bias_describing_function,
    linear_gain,
)

__all__ = ["FrictionElement", "CoulombFriction", "DitheredFriction", "RelayHysteresis",
           "DeadZoneRelay", "Backlash", "ZERO_GAIN"]

#: the gain that stands for an exact zero of a describing function, relative to the
#: element's gain scale (``Tc / d0``, ``b / d``): ``2**-30``, about 9.3e-10.
#: python-control's ``describing_function_response`` draws ``-1/N`` and would meet
#: ``-1/0`` (NaN, which its intersection test lets through as (nan, nan)
#: intersections); ``-1/N`` of this gain is finite, about 1.1e9 times the element's
#: scale along the negative real axis (the direction in which ``-1/N`` leaves for
#: infinity as ``N`` falls to zero), and far enough from the rest of the locus that the
#: rounding of python-control's segment test (about 1e-16 of the segment's length)
#: cannot make a crossing of a finite Nyquist curve. A loop would have to have a gain of
#: about 1e9 at the crossing to tell it from zero.
ZERO_GAIN = 2.0**-30


@keywords
class FrictionElement(ct.DescribingFunctionNonlinearity):
    """A static odd friction element ``F(u)`` (friction torque ``-F``), python-control style.

    The base of the toolkit's describing-function classes. It follows the conventions
    of python-control's own nonlinearities (``control.descfcn``), so that a subclass
    may stand wherever one of those does:

    - ``__call__`` is vectorised: a scalar gives a float, an array an array of the same
      shape; NaN gives NaN (as ``numpy.clip`` does in python-control's saturation);
    - ``describing_function(A)`` is vectorised too, raises ``ValueError`` ("cannot
      evaluate describing function for A < 0") for a negative amplitude, and gives NaN
      for a NaN amplitude (python-control's refinement may probe one), never an
      exception from deep inside numpy;
    - :meth:`numeric_describing_function` is the first-harmonic projection that
      ``control.describing_function(F, A, try_method=False)`` computes, with one call of
      the vectorised law per amplitude instead of one per phase.

    Subclasses define ``_law(u)`` and ``_describing_function(A)`` on float arrays
    (parameters checked once, in ``__init__``).
    """

    def _law(self, u):  # pragma: no cover - abstract
        raise NotImplementedError

    def _describing_function(self, A):  # pragma: no cover - abstract
        raise NotImplementedError

    def __call__(self, u):
        """The static law ``F(u)``, N m, at rates ``u`` (rad/s): float or array like ``u``."""
        x = check.real_array("u", u, what="a real number or array of them (a rate, rad/s)")
        with np.errstate(invalid="ignore"):
            y = self._law(x)
        return float(y) if y.ndim == 0 else y

    def _isstatic(self):
        return True

    def describing_function(self, A):
        """First-harmonic gain ``N(A)`` (N m per rad/s) at amplitudes ``A`` (rad/s).

        Vectorised; NaN where ``A`` is NaN. Raises ``ValueError`` for ``A < 0``.

        Parameters
        ----------
        A : float or array_like
            Amplitudes of the velocity at the law's input, rad/s, >= 0.
        """
        # + 0.0: an amplitude of -0.0 is 0 (its describing function +inf, not -inf)
        a = check.real_array("A", A, what="a real amplitude or array of them (rad/s)") + 0.0
        if np.any(a < 0):
            raise check.ParameterError(
                "A", f"cannot evaluate describing function for A < 0: A must be >= 0 (the "
                     f"amplitude at the law's input, rad/s), got {check.show_value(A)} with "
                     f"minimum {np.nanmin(a):g}")
        # an amplitude near the largest double overflows on the way to a gain that
        # underflows: the exact zero below stands for it
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            N = np.asarray(self._describing_function(a))
        zero = N == 0
        if np.any(zero):  # an exact zero: see ZERO_GAIN
            N = np.where(zero, self._zero_gain(), N)
        return check.scalar_or_array(N, dtype=complex if np.iscomplexobj(N) else float)

    def _zero_gain(self):
        """What stands for an exact zero of the describing function (:data:`ZERO_GAIN`
        times the element's gain scale, in the direction ``-1/N`` leaves in)."""
        return ZERO_GAIN * self._gain_scale()

    def _gain_scale(self):  # pragma: no cover - only elements whose DF vanishes
        raise NotImplementedError

    def numeric_describing_function(self, A, num_points=10000):
        """First harmonic of ``F(A sin theta)`` by the rectangle rule, vectorised.

        The computation of ``control.describing_function(F, A, num_points,
        try_method=False)``: ``N = (1/(pi A)) sum F(A sin theta_k) (sin theta_k + j cos
        theta_k) dtheta`` over ``num_points`` phases ``theta_k = 2 pi k / num_points``,
        with the law evaluated once per amplitude on all phases.

        Parameters
        ----------
        A : float or array_like
            Amplitudes (rad/s), > 0.
        num_points : int
            Phases per period, >= 4. The rule is spectrally accurate for a smooth law;
            for a discontinuous one (the relay) its error is O(1/num_points).

        Returns
        -------
        complex or numpy.ndarray of complex
            ``N(A)``, N m per rad/s, shaped like ``A``.
        """
        a = check.finite_array("A", A, positive_=True)
        num_points = check.integer("num_points", num_points, minimum=4)
        theta, dtheta = np.linspace(0.0, 2 * np.pi, int(num_points), endpoint=False,
                                    retstep=True)
        sc = np.stack([np.sin(theta), np.cos(theta)], axis=1)
        flat = a.ravel()
        out = np.empty(flat.size, dtype=complex)
        chunk = max(1, 2**20 // int(num_points))
        for k in range(0, flat.size, chunk):
            aa = flat[k:k + chunk, None]
            proj = self._law(aa * sc[:, 0]) @ sc * (dtheta / np.pi) / aa
            out[k:k + chunk] = proj[:, 0] + 1j * proj[:, 1]
        return check.scalar_or_array(out.reshape(a.shape))


@keywords
class CoulombFriction(FrictionElement):
    """Coulomb friction as the odd element ``F(u) = Tc sgn(u)`` (friction torque = -F).

    For python-control's describing-function analysis
    (``control.describing_function_response(H, CoulombFriction(Tc), amplitudes)``),
    where the nonlinearity sits in negative feedback around ``H``; see
    :class:`FrictionElement` for the conventions it follows.

    Parameters
    ----------
    Tc : float
        Coulomb friction torque, N m, > 0.
    """

    def __init__(self, Tc):
        super().__init__()
        self.Tc = check.magnitude("Tc", Tc)

    def _law(self, u):
        return self.Tc * np.sign(u)

    def _describing_function(self, A):
        """``4 Tc/(pi A)``; ``inf`` at 0 (paper-independent; Gelb and Vander Velde)."""
        return gen.describing_function_coulomb(A, self.Tc)

    def _gain_scale(self):
        """Never reached for an amplitude within the magnitudes of a rate: ``4 Tc/(pi A)``
        is exactly 0 only where ``A / Tc`` exceeds about 1e308, and no gain can stand for
        it (the relay has no scale of its own), so that amplitude is refused."""
        raise check.ParameterError(
            "A", f"A: the describing function 4 Tc/(pi A) of Tc = {self.Tc:g} N m "
                 f"underflows to 0 at this amplitude; allowed: amplitudes within the "
                 f"magnitudes the numerics hold (A <= 1e+30 rad/s)")

    def __repr__(self):
        return f"CoulombFriction(Tc={self.Tc!r})"


@keywords
class DitheredFriction(FrictionElement):
    """Dithered Coulomb friction: the odd element ``F_hat = -smooth_image``.

    Parameters
    ----------
    Tc : float
        Coulomb friction torque, N m, > 0.
    d0 : float
        Dither amplitude at the friction law's input (sigma for "gaussian"), rad/s, > 0.
    waveform : {"sine", "triangle", "square", "gaussian"}
        Dither shape.

    Notes
    -----
    ``__call__`` is the averaged (smooth-image) law, not the raw relay; the class
    describes the friction as a slow loop sees it when the dither is fast (paper
    section III). The analytic ``describing_function`` is
    :func:`dithered_describing_function`. Conventions: :class:`FrictionElement`.
    """

    def __init__(self, Tc, d0, *, waveform="sine"):
        super().__init__()
        self.Tc, self.d0, self.waveform = check_dithered(Tc, d0, waveform)
        self._image = getattr(gen, f"smooth_image_{self.waveform}")
        self._df = getattr(gen, f"describing_function_{self.waveform}")

    def _law(self, u):
        return -self._image(u, self.Tc, self.d0)

    def _describing_function(self, A):
        return self._df(A, self.Tc, self.d0)

    def _gain_scale(self):
        return self.Tc / self.d0

    def linear_gain(self) -> float:
        """``dF_hat/du`` at 0 = ``-linear_gain(Tc, d0, waveform)``, N m per rad/s."""
        return -linear_gain(self.Tc, self.d0, waveform=self.waveform) + 0.0  # never -0.0

    def peak(self) -> tuple[float, float]:
        """``(A_peak, N_peak)`` of the DF; see :func:`describing_function_peak`."""
        return describing_function_peak(self.Tc, self.d0, waveform=self.waveform)

    def bias_describing_function(self, A, B):
        """``(N_A, N_B)`` under ``B + A sin`` (quadrature); see
        :func:`dithered_bias_describing_function`.

        Parameters
        ----------
        A : float or array_like
            Amplitude of the slow sinusoid, rad/s.
        B : float or array_like
            Bias (mean rate), rad/s; broadcast with A.
        """
        return dithered_bias_describing_function(A, B, self.Tc, self.d0, waveform=self.waveform)

    def __repr__(self):
        return f"DitheredFriction(Tc={self.Tc!r}, d0={self.d0!r}, waveform={self.waveform!r})"


@keywords
class RelayHysteresis(FrictionElement):
    """A relay with hysteresis, as python-control's ``relay_hysteresis_nonlinearity(b, c)``.

    The output is ``b`` once the input has risen above ``c`` and ``-b`` once it has
    fallen below ``-c``; in between it keeps its branch (the lower one, ``-b``, at first,
    as python-control's). In the toolkit's loops it stands where the friction does:
    the plant's ``friction`` input receives ``-F(v)`` (negative feedback), and
    :func:`toolkit.analysis.limitcycle.predict_limit_cycle` (``method="exact"``) finds its
    switching orbit exactly (Tsypkin, Hamel: the relay switches at ``v = -c`` and
    ``v = +c``).

    Parameters
    ----------
    b : float
        Output amplitude (N m, or the unit of the loop's input), > 0.
    c : float
        Hysteresis half-width (rad/s, or the unit of the input it reads), > 0.

    Notes
    -----
    Describing function: ``N(A) = (4 b / (pi A)) (sqrt(1 - (c/A)^2) - j c/A)`` for
    ``A >= c``, python-control's expression (FBS2e, example 10.12); ``-1/N`` is the
    horizontal half-line ``-(pi / 4b) (sqrt(A^2 - c^2) + j c)``, which ends at
    ``-j pi c / (4 b)`` for ``A = c``. For ``A < c`` the relay never switches (its
    output's first harmonic is zero, :meth:`first_harmonic`), and there is no locus:
    python-control's class gives NaN, which its intersection search turns into (nan,
    nan) intersections. Here ``describing_function`` holds ``N(A) = N(c)`` for
    ``A < c``: ``-1/N`` stays at the end of the locus, the polyline that
    ``describing_function_response`` draws is the true locus, and no intersection is
    found below ``c`` (no cycle exists there). Not static (``_isstatic()`` is False), as
    python-control's.
    """

    def __init__(self, b, c):
        super().__init__()
        self.b = check.magnitude("b", b)
        self.c = check.magnitude("c", c)
        self.branch = -1

    def _isstatic(self):
        return False

    def _gain_scale(self):
        return self.b / self.c

    def _law(self, u):
        """The relay along the inputs ``u`` in order (its branch carried from one to the
        next and kept)."""
        flat = np.asarray(u, dtype=float).ravel()
        out = np.empty(flat.size)
        br = self.branch
        for k, x in enumerate(flat):
            if x > self.c:
                br = 1
            elif x < -self.c:
                br = -1
            out[k] = br * self.b if x == x else np.nan
        self.branch = br
        return out.reshape(np.shape(u))

    def first_harmonic(self, A):
        """The first-harmonic gain of the relay's output under ``A sin``: the describing
        function for ``A >= c``, exactly 0 below (the relay does not switch).

        Parameters
        ----------
        A : float or array_like
            Amplitudes, rad/s, >= 0.
        """
        a = check.finite_array("A", A, nonneg=True)
        return check.scalar_or_array(np.where(a < self.c, 0j, self._hysteresis_df(a)),
                                     dtype=complex)

    def _hysteresis_df(self, A):
        with np.errstate(invalid="ignore", divide="ignore"):
            r = self.c / A
            return (4 * self.b / (np.pi * A)) * (np.sqrt(np.maximum(1 - r * r, 0.0)) - 1j * r)

    def _describing_function(self, A):
        return self._hysteresis_df(np.where(A < self.c, self.c, A))

    def numeric_describing_function(self, A, num_points=10000):
        """First harmonic of the relay's output over one period of ``A sin theta`` from
        ``theta = 0``, on the branch the sinusoid settles to (the rectangle rule of
        ``control.describing_function``).

        Parameters
        ----------
        A : float or array_like
            Amplitudes (rad/s), > 0.
        num_points : int
            Phases per period, >= 4.

        Returns
        -------
        complex or numpy.ndarray of complex
            ``N(A)``, shaped like ``A``.
        """
        a = check.finite_array("A", A, positive_=True)
        num_points = check.integer("num_points", num_points, minimum=4)
        theta, dtheta = np.linspace(0.0, 2 * np.pi, int(num_points), endpoint=False,
                                    retstep=True)
        out = np.empty(a.size, dtype=complex)
        for k, aa in enumerate(a.ravel()):
            x = aa * np.sin(theta)
            # a sinusoid that reaches -c first leaves the relay on its lower branch at
            # theta = 0 (python-control runs one period first for the same reason)
            y = np.empty_like(x)
            br = -1
            for i, xi in enumerate(x):
                if xi > self.c:
                    br = 1
                elif xi < -self.c:
                    br = -1
                y[i] = br * self.b
            proj = (y @ np.stack([np.sin(theta), np.cos(theta)], axis=1)) * dtheta / (
                np.pi * aa)
            out[k] = proj[0] + 1j * proj[1]
        return check.scalar_or_array(out.reshape(a.shape))

    def __repr__(self):
        return f"RelayHysteresis(b={self.b!r}, c={self.c!r})"


@keywords
class DeadZoneRelay(FrictionElement):
    """A relay with a dead zone: ``F(u) = b sgn(u)`` for ``|u| > d``, 0 within.

    Parameters
    ----------
    b : float
        Output amplitude (N m), > 0.
    d : float
        Dead-zone half-width (rad/s), > 0.

    Notes
    -----
    Describing function ``N(A) = (4 b / (pi A)) sqrt(1 - (d/A)^2)`` for ``A > d``, zero
    for ``A <= d`` (Gelb and Vander Velde 1968), the zero given as :data:`ZERO_GAIN`
    ``b/d`` (real, the direction in which ``-1/N`` leaves along the negative real axis).
    The square-dithered Coulomb law (:class:`DitheredFriction` with ``waveform="square"``)
    is this element with ``b = Tc``, ``d = d0``. The exact limit-cycle method does not
    treat it (it has a third, zero-output phase).
    """

    def __init__(self, b, d):
        super().__init__()
        self.b = check.magnitude("b", b)
        self.d = check.magnitude("d", d)

    def _law(self, u):
        return np.where(np.abs(u) > self.d, self.b * np.sign(u), np.where(u == u, 0.0, np.nan))

    def _describing_function(self, A):
        with np.errstate(invalid="ignore", divide="ignore"):
            r = self.d / A
            N = (4 * self.b / (np.pi * A)) * np.sqrt(np.maximum(1 - r * r, 0.0))
        return np.where(A <= self.d, 0.0, N)

    def _gain_scale(self):
        return self.b / self.d

    def __repr__(self):
        return f"DeadZoneRelay(b={self.b!r}, d={self.d!r})"


@keywords
class Backlash(FrictionElement):
    """Friction-dominated backlash of play ``b``, as python-control's
    ``friction_backlash_nonlinearity(b)``.

    The element reads the driving side's position ``x`` (rad) and gives the driven
    side's ``y``: ``y`` stays while ``|x - y| <= b/2`` (the teeth are apart: the gear
    transmits no torque) and follows ``x - b/2`` or ``x + b/2`` once the play is taken
    up. ``y`` starts at 0 (python-control's ``center``) and is carried from one call to
    the next. Modelling assumption: the driven side does not move on its own while the
    teeth are apart (friction-dominated load, no inertia); the loop of a load with
    inertia behind a gear with backlash is :mod:`toolkit.analysis.backlash`.

    Parameters
    ----------
    b : float
        The whole play of the gear (twice the dead zone's half-width), rad, > 0.

    Notes
    -----
    Describing function (:mod:`theory.backlash`, generated):
    ``Re N = (1 + f(1 - b/A))/2`` with ``f(u) = (2/pi)(asin u + u sqrt(1 - u^2))`` and
    ``Im N = -(2 b/A - (b/A)^2)/pi`` for ``A > b/2``; the output does not move for
    ``A <= b/2``, where ``N`` is exactly 0 (:meth:`first_harmonic`) and
    ``describing_function`` gives :data:`ZERO_GAIN` (dimensionless; the direction in
    which ``-1/N`` leaves along the negative real axis as ``A`` falls to ``b/2``).
    Not static (``_isstatic()`` is False), as python-control's.
    """

    def __init__(self, b):
        super().__init__()
        self.b = check.magnitude("b", b, unit="rad")
        self.center = 0.0

    def _isstatic(self):
        return False

    def __call__(self, x):
        """The driven side's position ``y`` (rad) after the inputs ``x`` (rad) in order:
        float or array like ``x``.

        Parameters
        ----------
        x : float or array_like
            Positions of the driving side, rad.
        """
        u = check.real_array("x", x, what="a real number or array of them (a position, rad)")
        y = self._law(u)
        return float(y) if y.ndim == 0 else y

    def _law(self, u):
        """Backlash along the inputs ``u`` in order (the center carried and kept)."""
        flat = np.asarray(u, dtype=float).ravel()
        out = np.empty(flat.size)
        half = self.b / 2
        c = self.center
        for k, x in enumerate(flat):
            if x - c > half:
                c = x - half
            elif x - c < -half:
                c = x + half
            out[k] = c if x == x else np.nan
        self.center = c
        return out.reshape(np.shape(u))

    def _describing_function(self, A):
        return (gen.describing_function_backlash_real(A, self.b)
                + 1j * gen.describing_function_backlash_imag(A, self.b))

    def _gain_scale(self):
        return 1.0

    def first_harmonic(self, A):
        """The first-harmonic gain of the output under ``A sin``: the describing function
        for ``A > b/2``, exactly 0 for ``A <= b/2`` (the play is never taken up).

        Parameters
        ----------
        A : float or array_like
            Amplitudes, rad, >= 0.
        """
        a = check.finite_array("A", A, nonneg=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            N = self._describing_function(a)
        return check.scalar_or_array(np.asarray(N, dtype=complex), dtype=complex)

    def numeric_describing_function(self, A, num_points=10000):
        """First harmonic of the output over one period of ``A sin theta`` from
        ``theta = 0``, after one period that settles the play (the rectangle rule of
        ``control.describing_function``, which also runs a period first).

        Parameters
        ----------
        A : float or array_like
            Amplitudes (rad), > 0.
        num_points : int
            Phases per period, >= 4.

        Returns
        -------
        complex or numpy.ndarray of complex
            ``N(A)``, shaped like ``A``.
        """
        a = check.finite_array("A", A, positive_=True)
        num_points = check.integer("num_points", num_points, minimum=4)
        theta, dtheta = np.linspace(0.0, 2 * np.pi, int(num_points), endpoint=False,
                                    retstep=True)
        sc = np.stack([np.sin(theta), np.cos(theta)], axis=1)
        out = np.empty(a.size, dtype=complex)
        saved = self.center
        for k, aa in enumerate(a.ravel()):
            self.center = 0.0
            x = aa * np.sin(theta)
            self._law(x)  # one period settles the play
            proj = (self._law(x) @ sc) * dtheta / (np.pi * aa)
            out[k] = proj[0] + 1j * proj[1]
        self.center = saved
        return check.scalar_or_array(out.reshape(a.shape))

    def __repr__(self):
        return f"Backlash(b={self.b!r})"


for _cls in (FrictionElement, CoulombFriction, DitheredFriction, RelayHysteresis,
             DeadZoneRelay, Backlash):
    _cls.__module__ = "toolkit.friction.formulas"
del _cls
