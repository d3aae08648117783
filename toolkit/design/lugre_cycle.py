"""A LuGre contact's bristle cycle under a dither of finite frequency.

A wheel rate ``v = V cos(w t)`` drives the bristle equation of
:class:`toolkit.friction.laws.LuGre`, ``z' = v - a(v) z`` with ``a(v) = sigma0 |v| /
g(v)``, which is linear in ``z`` for the given ``v``: its periodic solution is exact to
the time step of a piecewise-constant ``a`` (:data:`STEPS` per period, the exponential
integrator). From it:

- the **describing function** ``N(V, w)``: the fundamental of the friction force
  ``F = sigma0 z + sigma1 z' + sigma2 v`` over ``V``. At small ``V`` (the bristle
  deflection ``V / w`` far below ``Ts / sigma0``) it is the presliding spring-damper
  ``sigma0 / (j w) + sigma1 + sigma2``; at large ``V`` a relay with the Stribeck curve's
  levels. The wheel's amplitude of a sliding dither is the balance
  ``V = |H_dv c1 d0 / (1 + H_fv N(V, w))|`` (:func:`balance_wheel`);
- the **smooth image** seen by a slow wheel rate ``dv`` added to the dither: the
  linearised bristle equation ``dz' = b(t) dv - a(t) dz``, ``b = 1 - z_d da/dv``, is a
  scalar linear periodic equation, whose slow part relaxes at exactly the mean
  ``rate = <a>`` (its Floquet exponent) towards ``phi dv / rate``, ``phi = rate <dz> /
  dv`` of its periodic solution. The slow friction is then the bristle spring
  ``sigma0 phi`` in series with a damper ``sigma0 phi / rate``. When the dither does not
  slide the contact (``rho = sigma0 V / (w Ts)`` well below 1) ``phi`` is 1 and ``rate
  = 2 sigma0 V / (pi Ts)``: the damper ``pi Ts / (2 V)``. When it slides it far
  (``rho`` >> 1) the bristles follow the dither's reversals and ``phi`` tends to
  ``4 / pi^2``: the damper ``2 Tc / (pi V)`` of the Karnopp law's smooth image. The
  bristle filters the dither: between the two, ``phi`` depends on the contact's
  stiffness through ``rho`` (0.96 at ``rho = 0.38``, 0.78 at 1, 0.48 at 3).

Measured against the simulator (GBT-like model, 1 um contact, 94 Hz): the balance's
wheel amplitude is 3.37e-3 and 5.48e-3 rad/s at 0.699 and 0.988 deg/s where the
simulated wheel rate's fundamental is 3.48e-3 and 5.48e-3 rad/s (the Karnopp wheel
balance: 4.64e-3 and 6.94e-3). Modelling assumptions: the wheel rate a sine at the
dither frequency (its mean absolute value was 1.01-1.02 times the sine's in those runs
and on the family's 70-m LuGre axis), the slow rate far below the dither frequency and
linearised about zero (about the tracking rate's operating point the damper is 10 %
weaker at the 70-m axis's quench, with the dither amplitude balanced again: not
modelled), the law's curve scaled to the predictor's static friction ``Ts`` (its
``Tc / Ts`` kept).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from toolkit.core.signature import keywords

__all__ = ["STEPS", "scaled_law", "cycle_tables", "mean_relaxation", "balance_wheel"]

#: time steps per dither period of the bristle cycle
STEPS = 1024


@keywords
def scaled_law(law, Ts: float):
    """``law`` with its Stribeck curve scaled to the static friction ``Ts`` (N m).

    Parameters
    ----------
    law : toolkit.friction.laws.LuGre
        The contact.
    Ts : float
        The static friction wanted, N m (``Tc / Ts`` kept).
    """
    if Ts == law.Ts:
        return law
    return dataclasses.replace(law, Tc=law.Tc * Ts / law.Ts, Ts=float(Ts))


def _periodic(E, F, forcing, dt_total):
    """Periodic solution of ``x_{n+1} = E_n x_n + F_n forcing_n`` (first axis the
    steps) and its value at the start of every step."""
    c = forcing * F
    x = np.zeros(E.shape[1:])
    for n in range(E.shape[0]):
        x = x * E[n] + c[n]
    xs = np.empty(E.shape)
    x = x / (1.0 - np.exp(-dt_total))
    for n in range(E.shape[0]):
        xs[n] = x
        x = x * E[n] + c[n]
    return xs


def _cycle(law, V, w):
    """``zeta1`` (the fundamental of ``sigma0 z / Ts``, phasor of ``cos``) and ``phi``
    of the bristle cycle at wheel amplitudes ``V`` and angular frequencies ``w`` (flat
    arrays)."""
    V, w = V[None, :], w[None, :]
    tau = ((np.arange(STEPS) + 0.5) * (2.0 * math.pi / STEPS))[:, None]
    v = V * np.cos(tau)
    h = 2.0 * math.pi / (w * STEPS)
    av = np.abs(v)
    x = (av / law.vs) ** law.delta
    ex = np.where(x < 50.0, np.exp(-np.minimum(x, 50.0)), 0.0)  # no subnormals
    g = law.Tc + (law.Ts - law.Tc) * ex
    dg = -(law.Ts - law.Tc) * ex * law.delta * x / np.where(av > 0, av, 1.0)
    a = law.sigma0 * av / g
    da = law.sigma0 * np.sign(v) * (1.0 / g - av * dg / g ** 2)  # d a / d v
    ah = a * h
    E = np.where(ah < 50.0, np.exp(-np.minimum(ah, 50.0)), 0.0)
    F = np.where(ah > 1e-12, -np.expm1(-ah) / np.where(a > 0, a, 1.0), h)
    total = ah.sum(axis=0)
    z = _periodic(E, F, v, total)
    zm = z + 0.5 * (v - a * z) * h  # the deflection at mid-step
    zeta1 = 2.0 * np.mean(zm * np.exp(-1j * tau), axis=0) * law.sigma0 / law.Ts
    b = 1.0 - zm * da
    dz = _periodic(E, F, b, total)
    # mean of the linearised deflection over each step, exact for frozen coefficients
    ratio = b / np.where(a > 0, a, 1.0)
    mean = np.where(ah > 1e-12, (dz - ratio) * F + ratio * h, dz * h + b * h * h / 2.0)
    mean = mean.sum(axis=0) / (2.0 * math.pi / w[0])
    return zeta1, mean * a.mean(axis=0)


#: the table's sliding ratios rho = sigma0 V / (w Ts) and wheel amplitudes over the
#: Stribeck speed; outside them the cycle is the presliding spring (below), a relay
#: (above) or the curve's flat ends
_RHO = np.geomspace(1e-2, 1e3, 41)
_SPEED = np.geomspace(3e-2, 30.0, 13)
_TABLES: dict = {}


def _unit_tables(ratio: float, delta: float):
    """``log |zeta1| - log rho``, the phase of ``zeta1`` and ``phi`` on ``_RHO x
    _SPEED`` for a unit contact with ``Tc / Ts = ratio`` (computed once per process)."""
    key = (float(ratio), float(delta))
    if key not in _TABLES:
        from toolkit.friction.laws import LuGre

        unit = LuGre(sigma0=1.0, sigma1=0.0, sigma2=0.0, Tc=ratio, Ts=1.0, vs=1.0,
                     delta=delta)
        rr, uu = np.meshgrid(_RHO, _SPEED, indexing="ij")
        zeta1, phi = _cycle(unit, uu.ravel(), (uu / rr).ravel())
        zeta1 = zeta1.reshape(rr.shape)
        _TABLES[key] = (np.log(np.abs(zeta1)) - np.log(rr), np.unwrap(np.angle(zeta1), axis=0),
                        phi.reshape(rr.shape))
    return _TABLES[key]


def _bilinear(table, x, y, xs, ys):
    """``table`` on the grid ``xs x ys`` at the points ``(x, y)``, linear in both (the
    ends held)."""
    x = np.clip(x, xs[0], xs[-1])
    y = np.clip(y, ys[0], ys[-1])
    i = np.clip(np.searchsorted(xs, x) - 1, 0, xs.size - 2)
    j = np.clip(np.searchsorted(ys, y) - 1, 0, ys.size - 2)
    tx = (x - xs[i]) / (xs[i + 1] - xs[i])
    ty = (y - ys[j]) / (ys[j + 1] - ys[j])
    return ((1 - tx) * (1 - ty) * table[i, j] + tx * (1 - ty) * table[i + 1, j]
            + (1 - tx) * ty * table[i, j + 1] + tx * ty * table[i + 1, j + 1])


@keywords
def cycle_tables(law, wheel, *, omega):
    """The describing function, relaxation rate and ``phi`` (module docstring) of the
    bristle cycle at every wheel amplitude and angular frequency.

    From a table of the unit contact's cycle (``rho`` from 0.01 to 1000, the wheel
    amplitude from 0.03 to 30 Stribeck speeds, computed once per ``Tc / Ts``), linear
    in the logarithms; below ``rho = 0.01`` the presliding spring itself.

    Parameters
    ----------
    law : toolkit.friction.laws.LuGre
        The contact.
    wheel : numpy.ndarray
        Wheel rate amplitudes ``V``, rad/s, > 0.
    omega : numpy.ndarray
        Dither angular frequencies, rad/s, > 0 (broadcast against ``wheel``).

    Returns
    -------
    N : numpy.ndarray of complex
        The friction force's fundamental over ``V`` (N m s/rad), phasor of ``V cos``.
    rate : numpy.ndarray
        Mean relaxation rate ``<a>``, 1/s.
    phi : numpy.ndarray
        Share of the bristle spring the slow wheel rate sees (1).
    """
    V, w = np.broadcast_arrays(np.asarray(wheel, dtype=float),
                               np.asarray(omega, dtype=float))
    mag, ang, phi_t = _unit_tables(law.Tc / law.Ts, law.delta)
    rho = law.sigma0 * V / (w * law.Ts)
    x, y = np.log(np.maximum(rho, 1e-300)), np.log(V / law.vs)
    xs, ys = np.log(_RHO), np.log(_SPEED)
    low = rho < _RHO[0]
    zeta1 = np.where(low, -1j * rho, rho * np.exp(_bilinear(mag, x, y, xs, ys)
                                                  + 1j * _bilinear(ang, x, y, xs, ys)))
    phi = np.where(low, 1.0, _bilinear(phi_t, x, y, xs, ys))
    with np.errstate(divide="ignore", invalid="ignore"):
        N = (law.Ts * zeta1 / V) * (1.0 + 1j * w * law.sigma1 / law.sigma0) + law.sigma2
    rate = law.sigma0 * mean_relaxation(law, V)
    return N, rate, phi


@keywords
def mean_relaxation(law, wheel) -> np.ndarray:
    """``<|v| / g(v)>`` over a period of ``v = V cos`` (rad/s per N m) at each wheel
    amplitude ``V`` (rad/s): the bristle's mean relaxation rate over ``sigma0``.

    Parameters
    ----------
    law : toolkit.friction.laws.LuGre
        The contact.
    wheel : array_like
        Wheel rate amplitudes, rad/s.
    """
    V = np.asarray(wheel, dtype=float)
    c = np.abs(np.cos((np.arange(256) + 0.5) * (math.pi / 256)))
    av = V[..., None] * c
    x = (av / law.vs) ** law.delta
    g = law.Tc + (law.Ts - law.Tc) * np.where(x < 50.0, np.exp(-np.minimum(x, 50.0)), 0.0)
    return np.mean(av / g, axis=-1)


@keywords
def balance_wheel(gain, N, *, grid, d0):
    """Wheel amplitudes (rad/s) of the describing-function balance
    ``V = |gain d0 / (1 + h N(V))|`` at every commanded amplitude ``d0``.

    Parameters
    ----------
    gain : numpy.ndarray of complex
        ``H_dv c1`` per frequency (1), and ``h = H_fv`` as ``gain[..., 1]``: shape
        ``(nf, 2)``.
    N : numpy.ndarray of complex
        The describing function on ``grid``, shape ``(nf, grid.size)``.
    grid : numpy.ndarray
        Wheel amplitudes of the table, rad/s (increasing).
    d0 : numpy.ndarray
        Commanded amplitudes, rad/s, shape ``(nf, na)`` or ``(na,)``.
    """
    G = np.abs(gain[:, :1] / (1.0 + gain[:, 1:] * N))  # wheel per unit command
    need = grid[None, :] / np.maximum(G, 1e-300)  # the command that gives each wheel
    need = np.maximum.accumulate(need, axis=1)  # non-decreasing: the first root from rest
    d0 = np.broadcast_to(np.asarray(d0, dtype=float), (G.shape[0],) + np.shape(d0)[-1:])
    lg = np.log(grid)
    out = np.empty(d0.shape)
    for i in range(G.shape[0]):
        out[i] = np.exp(np.interp(np.log(np.maximum(d0[i], 1e-300)), np.log(need[i]), lg))
    return out
