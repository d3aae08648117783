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

__all__ = ["FrictionElement", "CoulombFriction", "DitheredFriction"]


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
        a = check.real_array("A", A, what="a real amplitude or array of them (rad/s)")
        if np.any(a < 0):
            raise check.ParameterError(
                "A", f"cannot evaluate describing function for A < 0: A must be >= 0 (the "
                     f"amplitude at the law's input, rad/s), got {check.show_value(A)} with "
                     f"minimum {np.nanmin(a):g}")
        with np.errstate(invalid="ignore", divide="ignore"):
            return check.scalar_or_array(self._describing_function(a), dtype=float)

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
        self.Tc = check.positive("Tc", Tc)

    def _law(self, u):
        return self.Tc * np.sign(u)

    def _describing_function(self, A):
        """``4 Tc/(pi A)``; ``inf`` at 0 (paper-independent; Gelb and Vander Velde)."""
        return gen.describing_function_coulomb(A, self.Tc)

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

    def linear_gain(self) -> float:
        """``dF_hat/du`` at 0 = ``-linear_gain(Tc, d0, waveform)``, N m per rad/s."""
        return -linear_gain(self.Tc, self.d0, waveform=self.waveform)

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


for _cls in (FrictionElement, CoulombFriction, DitheredFriction):
    _cls.__module__ = "toolkit.friction.formulas"
del _cls
