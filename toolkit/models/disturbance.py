"""Wind torques on the azimuth axis beyond the first-order one: Davenport's gust
spectrum at a mean wind speed, and a user's measured disturbance series.

Davenport's spectrum [1]_ of the longitudinal gust velocity ``u`` at 10 m above
ground, for a mean wind speed ``U`` (m/s) over terrain of surface drag coefficient
``kappa`` (0.005 for open country)::

    f S_u(f) / (kappa U^2) = 4 x^2 / (1 + x^2)^(4/3),   x = 1200 f / U   (f in Hz)

(one-sided; its integral, the gusts' variance, is ``6 kappa U^2``). The drag torque on
the azimuth axis ``T = rho Cd A arm (U + u)^2 / 2`` is linearised about the mean wind:
the gusts give ``T' = rho Cd A arm U u``, of spectrum ``(rho Cd A arm U)^2 S_u(f)``, with
``rho`` = 1.225 kg/m^3 (sea level, 15 C), ``A`` the area the wind loads (the dish's
aperture), ``Cd`` its drag coefficient and ``arm`` the azimuth torque per unit drag
force. The mean torque, a constant load that the loops' integrators hold, is left
out. A series of the gust torque is drawn by spectral synthesis: independent Gaussian
cosine and sine amplitudes of variance ``S(f_k) df`` at the harmonics ``f_k = k / T_run``
of the run's length, seeded (the series repeats with the run's period; gusts slower
than the run are not in it).

A measured series is a CSV file with a header naming the two columns with their units,
``time [s], torque [kN m]`` (units in brackets or parentheses; any time and torque
unit), then one row per sample, times increasing; the torque is about the azimuth axis
and is interpolated linearly to the simulation's steps. A run longer than the series is
refused.

References
----------
.. [1] A. G. Davenport, "The spectrum of horizontal gustiness near the ground in high
   winds", Q. J. Royal Meteorological Society 87 (372), 194-211, 1961.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords

__all__ = ["AIR_DENSITY", "DAVENPORT_LENGTH", "davenport_velocity_psd", "gust_torque_psd",
           "gust_psd_of",
           "spectral_samples", "read_series", "series_on_steps", "MAX_SERIES_BYTES"]

#: air density of the drag torque, kg/m^3 (ISA sea level, 15 C)
AIR_DENSITY = 1.225
#: Davenport's length scale, m
DAVENPORT_LENGTH = 1200.0
#: the largest disturbance file read, bytes
MAX_SERIES_BYTES = 256 * 2**20

_HEADER = re.compile(r"^\s*([^\[\(]*?)\s*[\[\(]\s*([^\]\)]+?)\s*[\]\)]\s*$")


@keywords
def davenport_velocity_psd(f, *, speed: float, kappa: float = 0.005) -> np.ndarray:
    """Davenport's one-sided spectrum of the gust velocity, (m/s)^2/Hz, at ``f`` (Hz).

    Parameters
    ----------
    f : array_like
        Frequencies, Hz, > 0.
    speed : float
        Mean wind speed at 10 m, m/s.
    kappa : float
        Surface drag coefficient of the terrain.
    """
    f = np.asarray(f, float)
    x = DAVENPORT_LENGTH * f / speed
    return 4.0 * kappa * speed**2 * x**2 / (f * (1.0 + x**2) ** (4.0 / 3.0))


@keywords
def gust_torque_psd(f, *, speed: float, area: float, drag: float, arm: float,
                    kappa: float = 0.005) -> np.ndarray:
    """One-sided spectrum of the gust torque about the azimuth axis, (N m)^2/Hz.

    Parameters
    ----------
    f : array_like
        Frequencies, Hz, > 0.
    speed, area, drag, arm : float
        Mean wind speed (m/s), loaded area (m^2), drag coefficient and moment arm (m).
    kappa : float
        Surface drag coefficient of the terrain.
    """
    gain = AIR_DENSITY * drag * area * arm * speed
    return gain**2 * davenport_velocity_psd(f, speed=speed, kappa=kappa)


@keywords
def gust_psd_of(v):
    """The gust torque spectrum of an axis's parameters, as a function of f (Hz).

    Parameters
    ----------
    v : Mapping
        Parameter values by name (``wind_speed``, ``wind_area``,
        ``wind_drag_coefficient``, ``wind_arm``, ``wind_surface_drag``), SI.
    """
    def psd(f):
        return gust_torque_psd(f, speed=v["wind_speed"], area=v["wind_area"],
                               drag=v["wind_drag_coefficient"], arm=v["wind_arm"],
                               kappa=v["wind_surface_drag"])

    return psd


@keywords
def spectral_samples(n: int, *, dt: float, psd, seed) -> np.ndarray:
    """``n`` samples, ``dt`` apart, of a stationary Gaussian process of one-sided
    spectrum ``psd(f)`` (spectral synthesis at the harmonics of ``n dt``; no mean).

    Parameters
    ----------
    n : int
        Samples (>= 2).
    dt : float
        Step, s.
    psd : callable
        The one-sided spectrum, a vectorised function of f (Hz).
    seed : int or numpy.random.SeedSequence
        Seed of the amplitudes.

    Returns
    -------
    numpy.ndarray
    """
    N = int(n) + (int(n) % 2)
    df = 1.0 / (N * dt)
    f = np.arange(1, N // 2) * df  # no mean, no Nyquist term
    rng = np.random.default_rng(seed)
    a, b = rng.standard_normal(f.size), rng.standard_normal(f.size)
    amp = np.sqrt(psd(f) * df)
    Z = np.zeros(N // 2 + 1, complex)
    Z[1:N // 2] = 0.5 * N * amp * (a - 1j * b)
    return np.fft.irfft(Z, n=N)[:n]


def _unit_factor(key: str, unit: str, si_unit: str) -> float:
    from toolkit.models.axisfile import quantity_in_si

    return quantity_in_si(key, 1.0, unit, si_unit)


@functools.lru_cache(maxsize=8)
def _read(path: str, mtime: float, key: str) -> tuple[np.ndarray, np.ndarray]:
    p = Path(path)
    size = p.stat().st_size
    if size > MAX_SERIES_BYTES:
        raise check.ParameterError(key, f"{key}: {path} has {size} bytes, more than the "
                                        f"limit of {MAX_SERIES_BYTES} bytes")
    with open(p, encoding="utf-8", errors="replace") as fh:
        head = fh.readline()
    cols = [c.strip() for c in head.split(",")]
    if len(cols) != 2:
        raise check.ParameterError(key, f"{key}: {path}: the header must name two columns "
                                        f"with their units, e.g. 'time [s], torque [N m]'; "
                                        f"got {head.strip()!r}")
    units = []
    for c in cols:
        m = _HEADER.match(c)
        if not m:
            raise check.ParameterError(key, f"{key}: {path}: column {c!r} has no unit; write "
                                            f"it as 'time [s]' and 'torque [N m]'")
        units.append(m.group(2))
    ft = _unit_factor(f"{key} (time column)", units[0], "s")
    fT = _unit_factor(f"{key} (torque column)", units[1], "N m")
    try:
        data = np.loadtxt(p, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise check.ParameterError(key, f"{key}: {path}: not two columns of numbers "
                                        f"({exc})") from None
    if data.shape[1] != 2 or data.shape[0] < 2 or not np.all(np.isfinite(data)):
        raise check.ParameterError(key, f"{key}: {path}: needs at least two rows of two "
                                        f"finite numbers")
    t, T = data[:, 0] * ft, data[:, 1] * fT
    if not np.all(np.diff(t) > 0):
        raise check.ParameterError(key, f"{key}: {path}: the times must increase")
    return t, T


@keywords
def read_series(path, *, key: str = "wind_series") -> tuple[np.ndarray, np.ndarray]:
    """A disturbance series file (module docstring): times (s) and torques (N m).

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    key : str
        The parameter that names it, for messages.

    Returns
    -------
    t, torque : numpy.ndarray
        SI.

    Raises
    ------
    ParameterError
        Naming ``key``: a missing file, a header without units, a unit of the wrong
        dimension, rows that are not numbers, times that do not increase.
    """
    p = Path(path)
    if not p.is_file():
        raise check.ParameterError(key, f"{key}: no such file {str(path)!r}")
    t, T = _read(str(p.resolve()), p.stat().st_mtime, key)
    return t.copy(), T.copy()


@keywords
def series_on_steps(path, n: int, *, dt: float, key: str = "wind_series") -> np.ndarray:
    """A series interpolated linearly to the steps ``0, dt, ..., (n - 1) dt``.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file.
    n : int
        Steps.
    dt : float
        Step, s.
    key : str
        The parameter that names it, for messages.

    Returns
    -------
    numpy.ndarray
        The torque at each step, N m.

    Raises
    ------
    ParameterError
        The run reaches beyond the series' last time (or starts before its first).
    """
    t, T = read_series(path, key=key)
    end = (n - 1) * dt
    if t[0] > 0.0 or t[-1] < end - 1e-9 * max(1.0, end):
        raise check.ParameterError(
            key, f"{key}: the series covers {t[0]:g} to {t[-1]:g} s; the run needs 0 to "
                 f"{end:g} s (shorten the run or extend the series)")
    return np.interp(np.arange(n) * dt, t, T)
