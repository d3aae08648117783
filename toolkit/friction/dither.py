"""Dither signals: the high-frequency signal added at the friction law's input.

A :class:`Dither` is a vectorised function of time that
:func:`toolkit.simulation.simulator.simulate`
accepts as an exogenous input. The paper uses a 30 Hz sine added to the azimuth rate
command (eq. 8); triangle, square and Gaussian random dither are offered because their
smooth images differ (Zames and Shneydor), which the design module exploits.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 8 (harmonic dither d(t) = d0 sin(2 pi t / t0)).
.. [2] G. Zames and N. A. Shneydor, "Dither in nonlinear systems", IEEE Trans. Automatic
   Control 21(5), 1976: the averaged law depends on the dither's amplitude distribution.
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.waveforms import WAVEFORMS

__all__ = ["Dither"]


@keywords
class Dither:
    """A periodic or random dither signal d(t), switched on at t = 0.

    Parameters
    ----------
    amplitude : float
        Peak value for ``sine``, ``triangle`` and ``square``; the standard deviation for
        ``gaussian``. In the unit of the input it is added to (for the paper's GBT case, an
        azimuth rate command in rad/s: 0.18 deg/s = 3.14e-3 rad/s). >= 0.
    frequency : float
        Hz, > 0. For the periodic waveforms, the fundamental frequency (the paper's
        1 / t0, 30 Hz). For ``gaussian``, the rate at which new independent samples are
        drawn: each sample is held for ``1 / frequency`` seconds.
    waveform : {"sine", "triangle", "square", "gaussian"}
        Shape of the signal, see Notes.
    ramp : float
        Duration of the ramp-in envelope, s, >= 0 (0: switched on abruptly at t = 0).
    seed : int or None
        Seed of the Gaussian sample sequence. ``None`` draws a fresh seed once, at
        construction, and keeps it (attribute ``seed``), so one ``Dither`` object always
        returns the same signal. Ignored by the periodic waveforms.
    phase : float
        Phase at t = 0, rad, finite. For ``gaussian`` it shifts the sample clock by
        ``phase / (2 pi)`` of a hold interval.

    Notes
    -----
    With ``s = frac(f t + phase / (2 pi))`` the fraction of the current period:

    - ``sine``: ``A sin(2 pi f t + phase)`` (paper eq. 8 with ``d0 = A``, ``t0 = 1/f``);
    - ``triangle``: ``A * (4 s)`` for s < 1/4, ``A * (2 - 4 s)`` for 1/4 <= s < 3/4,
      ``A * (4 s - 4)`` above: the triangle with the sine's zeros, peaks and sign;
    - ``square``: ``+A`` for s < 1/2, ``-A`` otherwise (the sign of the sine, with the
      value at the sine's zeros taken from the half period that starts there);
    - ``gaussian``: a zero-order-held white sequence. Sample ``k = floor(f t +
      phase / (2 pi))`` is ``A z_k`` with ``z_k`` standard normal from
      ``numpy.random.default_rng(seed)``, drawn in order, so the value at a time does
      not depend on which other times are asked for. At every instant the value is
      exactly normal with standard deviation ``A`` (what the smooth image uses); its
      power spectrum is ``A^2 / f * sinc^2(F / f)`` (first null at ``F = f``), so the
      hold rate must be well above the loop dynamics, as for a periodic dither.

    The envelope is a raised cosine, ``0.5 (1 - cos(pi t / ramp))`` for ``0 <= t <
    ramp`` and 1 after: it starts and ends with zero slope, which excites lightly damped
    structural modes less than a linear ramp would. For ``t < 0`` the dither is 0.

    ``period`` is ``1 / frequency`` (for ``gaussian``, the hold interval); the simulator
    asks for at least 8 steps per period.

    Examples
    --------
    >>> from toolkit.friction.dither import Dither
    >>> d = Dither(2.0, 10.0)                    # 2 (rad/s) sine at 10 Hz, no ramp
    >>> [round(float(x), 12) for x in d([0.0, 0.025, 0.05, -1.0])]   # zero before t = 0
    [0.0, 2.0, 0.0, 0.0]
    """

    def __init__(self, amplitude: float, frequency: float, waveform: str = "sine",
                 ramp: float = 0.0, seed: int | None = None, phase: float = 0.0):
        self.amplitude = check.nonnegative("amplitude", amplitude)
        self.frequency = check.magnitude("frequency", frequency, unit="Hz")
        self.waveform = check.choice("waveform", waveform, WAVEFORMS)
        self.ramp = check.nonnegative("ramp", ramp)
        self.phase = check.real_scalar("phase", phase)
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (2**63))
        self.seed = check.integer("seed", seed, minimum=0, what="a non-negative integer or None")
        self._normals = np.empty(0)

    @property
    def period(self) -> float:
        """Period of the waveform (hold interval for ``gaussian``), s."""
        return 1.0 / self.frequency

    def __repr__(self) -> str:
        extra = f", seed={self.seed}" if self.waveform == "gaussian" else ""
        return (f"Dither(amplitude={self.amplitude!r}, frequency={self.frequency!r}, "
                f"waveform={self.waveform!r}, ramp={self.ramp!r}, phase={self.phase!r}{extra})")

    def envelope(self, t) -> np.ndarray:
        """Ramp-in envelope in [0, 1] at times ``t`` (s): raised cosine over ``ramp``.

        Parameters
        ----------
        t : float or array_like
            Times, s.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        env = (t >= 0.0).astype(float)
        if self.ramp > 0.0:
            rising = (t >= 0.0) & (t < self.ramp)
            env[rising] = 0.5 * (1.0 - np.cos(np.pi * (t[rising] / self.ramp)))
        return env

    def gaussian_samples(self, kmax: int) -> np.ndarray:
        """The standard normal samples of a gaussian dither, one per hold interval.

        The same samples (the generator seeded by ``seed``) for every call: the first
        ``kmax + 1`` are the values of hold intervals 0 to ``kmax``; the array returned
        may be longer.

        Parameters
        ----------
        kmax : int
            The last hold interval needed.
        """
        if kmax >= self._normals.size:
            n = max(kmax + 1, 2 * self._normals.size, 1024)
            self._normals = np.random.default_rng(self.seed).standard_normal(n)
        return self._normals

    def __call__(self, t) -> np.ndarray:
        """Dither value at times ``t`` (s), vectorised; returns an array shaped like t."""
        t_arr = check.finite_array("t", t)
        shape = t_arr.shape
        t_arr = t_arr.reshape(-1)
        cycles = self.frequency * t_arr + self.phase / (2.0 * math.pi)
        if self.waveform == "sine":
            wave = np.sin(2.0 * math.pi * self.frequency * t_arr + self.phase)
        elif self.waveform == "gaussian":
            k = np.floor(cycles).astype(np.int64)
            k = np.maximum(k, 0)  # t < 0 is masked by the envelope below
            z = self.gaussian_samples(int(k.max()) if k.size else 0)
            wave = z[k]
        else:
            s = cycles - np.floor(cycles)
            if self.waveform == "square":
                wave = np.where(s < 0.5, 1.0, -1.0)
            else:
                wave = np.where(s < 0.25, 4.0 * s, np.where(s < 0.75, 2.0 - 4.0 * s, 4.0 * s - 4.0))
        out = (self.amplitude * wave * self.envelope(t_arr)).reshape(shape)
        return out[()] if out.ndim == 0 else out
