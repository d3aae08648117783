"""The wheel's hold at the dither's reversals, and the quench amplitude it gives.

The breakaway rule of :meth:`toolkit.design.engine.PredictionEngine.quench_amplitudes`
asks that the wheel reverse without being held at all, judged from the inertial torque
of a one-harmonic wheel motion. Where the dither frequency lies below the wheel's own
resonance on its mounting (a stiff truck and gear at a low dither frequency: on the
34-m, 100 Hz axis of docs/guide/design-accuracy.md the wheel's mobility at 9 Hz is 0.044
times that of the free wheel inertia, and the held wheel's dither torque 18 times the
breakaway torque), the mounting reverses the wheel every half period whatever the
friction does, and the wheel is held at each reversal only for the short time its
mounting takes to load it up to Ts. The stick-slip is gone long before that hold
vanishes: the simulated wheel there was held for 4.8 % of the run at 0.77 times the
breakaway rule's quench, with the error the quenched prediction's to 0.3 %.

The **dwell rule** predicts that hold, to first order in its length:

1. the wheel's periodic motion without a hold, the friction a square wave of ``Tc``
   that switches where the wheel rate crosses zero (:data:`NH` odd harmonics of it and
   the asymptote of the rest through
   the loop's mobility ``H_fv``, the dither through ``H_dv``, half-wave symmetric): the
   switching phase is where the dither's part of the rate cancels the friction's part
   (the friction's part at its own switch does not depend on the phase);
2. the applied torque at that reversal, ``|T_a| = |C_v A x + C_v B_d u| / (C_v B_f)``
   (the torque the friction must balance to hold the wheel; the loop's state x there
   from the same harmonics) and, with the wheel held (``x' = P (A x + B u)``,
   ``P = I - B_f C_v / (C_v B_f)``), its rate of rise;
3. where ``|T_a| < Ts`` the wheel is held until the rising torque reaches Ts:
   ``hold = (Ts - |T_a|) / |dT_a/dt|`` at each of the two reversals of a period, the
   held fraction ``2 f hold`` (1 where the torque does not rise, or the dither cannot
   reverse the wheel against the friction's own response).

The **quench amplitude** is the smallest commanded amplitude whose predicted held
fraction is at most :data:`QUENCH_DWELL`, the threshold at which the accuracy study
counts a simulated dither as quenching (the stuck fraction of the window, 5 %). Against
the reference simulator (the fine sweeps of that study): the held fraction was within
0.021 (absolute) of the simulated stuck fraction wherever that is below 0.1 on six
Karnopp axes (for example 0.073 and 0.010 against 0.070 and 0.009 on the 64-m axis at
24.66 Hz), 1.2 to 1.4 times it on the 34-m axis (0.067 against 0.048 at 0.09 deg/s);
the quench amplitude within the sweep's resolution (4 %) on six Karnopp axes, 13 %
high on the 34-m one and 16.5 % low on the three Stribeck axes (whose friction stays
near Ts while the wheel leaves each reversal slowly, which a Coulomb square wave does
not see).

Assumptions: a continuous-time loop (a sampled controller keeps the breakaway rule),
the friction acting directly on the wheel rate (``C_v B_f > 0``), a slow tracking rate
left out (it makes the two reversals of a period unequal; at the design's amplitudes the
slow rate is below 1 % of the wheel's dither amplitude), and the hold's effect on the
motion after it left out (first order).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core.signature import keywords

__all__ = ["NH", "QUENCH_DWELL", "held_fractions", "dwell_quench", "first_crossing"]

#: odd harmonics of the friction's square wave carried exactly in the reversal's state,
#: the rest by their high-frequency asymptote (the first Markov parameter): with 16 the
#: quench amplitudes of the accuracy study's Karnopp and Stribeck axes are those of 256
#: within 1.5e-4 (8: 1.2e-3)
NH = 16

#: Held fraction of the dither period at or below which the dither counts as quenching
#: the stick-slip: the accuracy study's simulated threshold (the stuck fraction of the
#: assessment window, benchmarks/bench_design_family.py ``STICK_LIMIT``)
QUENCH_DWELL = 0.05

#: phase samples per dither period for the switching phase of a non-sine dither
_PHASES = 512


class _Reversal:
    """The loop's responses the held fraction needs at each frequency (built once)."""

    def __init__(self, engine):
        loop = engine.loop
        A, B, C = loop.A, loop.B, loop.C
        i_d, i_f = loop.inp("dither"), loop.i_f
        Bd, Bf, Cv = B[:, i_d], B[:, i_f], C[loop.o_v]
        cb = float(Cv @ Bf)
        P = np.eye(loop.n) - np.outer(Bf, Cv) / cb
        # rows: the wheel rate, the applied torque and its rate of rise with the wheel held
        rows = np.vstack([Cv, Cv @ A / cb, Cv @ A @ P @ A / cb])
        self.g = float(Cv @ Bd) / cb                 # T_a's direct part per unit dither
        self.gd = float(Cv @ A @ P @ Bd) / cb       # dT_a/dt's part per unit dither
        zero = np.zeros((3, B.shape[1]))

        def response(i, ww):  # the rows' responses to input i, on the loop's own reduction
            return loop.freqresp(ww, [i], [0, 1, 2], C=rows, D=zero)[:, :, 0]

        w = 2.0 * math.pi * engine.f
        H = np.arange(1, 2 * NH, 2)
        Gf = response(i_f, (w[:, None] * H[None, :]).ravel()).reshape(w.size, H.size, 3)
        # the friction -Tc sgn(sin(theta + phi)) at its switch theta + phi = pi: each
        # harmonic -Tc 4 / (pi k) e^{j k pi} = Tc 4 / (pi k), whatever phi
        self.fric = (Gf * (4.0 / (math.pi * H))[None, :, None]).imag.sum(axis=1)  # per Tc
        # the harmonics above: each row's response is m1 / (j k w) + m2 / (j k w)^2 + ...
        # (m the Markov parameters, rows @ A^i @ B_f); the second term is real, so the
        # imaginary parts sum to -(4 m1 / (pi w)) sum_{odd k > K} 1 / k^2 to O(1 / K^3)
        m1 = rows @ Bf
        tail = math.pi ** 2 / 8.0 - float(np.sum(1.0 / H.astype(float) ** 2))
        self.fric -= (4.0 / math.pi) * tail * m1[None, :] / w[:, None]
        self.kd = np.flatnonzero(np.abs(engine.coef) > 1e-12 * np.abs(engine.coef).max())
        Hd = (2 * np.arange(engine.coef.size) + 1)[self.kd]  # the engine's odd harmonics
        Gd = response(i_d, (w[:, None] * Hd[None, :]).ravel()).reshape(w.size, Hd.size, 3)
        self.Gd = Gd * engine.coef[self.kd][None, :, None]  # per unit commanded amplitude
        self.cd = engine.coef[self.kd]
        self.Hd = Hd
        self.w = w


@keywords
def held_fractions(engine, amps) -> np.ndarray:
    """Predicted fraction of each dither period that the wheel is held at its reversals,
    on the grid ``engine.f x amps`` (the module docstring's dwell rule).

    Parameters
    ----------
    engine : toolkit.design.engine.PredictionEngine
        The engine (continuous loop, friction acting on the wheel rate).
    amps : array_like
        Commanded dither amplitudes, rad/s.

    Returns
    -------
    numpy.ndarray
        Shape ``(frequencies, amplitudes)``, in [0, 1].
    """
    rv = engine.loop.memo.get(("dwell_reversal", tuple(engine.f.tolist()), engine.waveform))
    if rv is None:
        rv = _Reversal(engine)
        engine.loop.memo[("dwell_reversal", tuple(engine.f.tolist()), engine.waveform)] = rv
    d0 = np.asarray(amps, dtype=float)[None, :]
    Tc, Ts = engine.Tc, engine.Ts
    vf, taf, tdf = (Tc * rv.fric[:, j][:, None] for j in range(3))
    theta = np.linspace(0.0, 2.0 * math.pi, _PHASES, endpoint=False)
    E = np.exp(1j * rv.Hd[:, None] * theta[None, :])                # (K, P)
    wave = np.einsum("fkr,kp->frp", rv.Gd, E).imag                  # (F, 3, P) per unit d0
    u = (rv.cd[:, None] * E).imag.sum(axis=0)                       # the dither, per unit
    du = (1j * rv.Hd[:, None] * rv.cd[:, None] * E).imag.sum(axis=0)
    out = np.ones((engine.f.size, d0.size))
    for r in range(engine.f.size):
        v, ta, td = wave[r, 0], wave[r, 1] + rv.g * u, (
            wave[r, 2] + rv.gd * u + rv.g * rv.w[r] * du)
        # the descending branch of the dither's rate, from its maximum to its minimum
        i0 = int(np.argmax(v))
        order = (i0 + np.arange(_PHASES)) % _PHASES
        stop = int(np.argmin(v[order]))
        order = order[:stop + 1]
        vv = v[order][::-1]                                         # increasing
        level = -vf[r] / d0[0]                                      # rate per unit d0
        inside = (level > vv[0]) & (level < vv[-1])
        idx = np.arange(order.size)[::-1].astype(float)
        pos = np.interp(level, vv, idx)                             # fractional index
        lo = np.floor(pos).astype(int)
        frac = pos - lo
        hi = np.minimum(lo + 1, order.size - 1)
        i_lo, i_hi = order[lo], order[hi]
        # the applied torque through the reversal and its rise with the wheel held
        push = -(d0[0] * (ta[i_lo] * (1.0 - frac) + ta[i_hi] * frac) + taf[r])
        rise = -(d0[0] * (td[i_lo] * (1.0 - frac) + td[i_hi] * frac) + tdf[r])
        with np.errstate(divide="ignore", invalid="ignore"):
            held = np.where(push >= Ts, 0.0,
                            np.where(rise > 0.0, 2.0 * engine.f[r] * (Ts - push) / rise, 1.0))
        out[r] = np.where(inside, np.clip(held, 0.0, 1.0), 1.0)
    return out


@keywords
def dwell_quench(engine, amps, *, limit: float = QUENCH_DWELL) -> np.ndarray:
    """Smallest amplitude of ``amps`` (ascending, rad/s) at each frequency whose held
    fraction is at most ``limit``, interpolated in log amplitude at the crossing; inf
    where none is.

    Parameters
    ----------
    engine : toolkit.design.engine.PredictionEngine
        The engine.
    amps : numpy.ndarray
        Ascending commanded amplitudes searched, rad/s.
    limit : float
        The held fraction that counts as quenched.

    Returns
    -------
    numpy.ndarray
        Per frequency, rad/s.
    """
    held = held_fractions(engine, amps)
    return first_crossing(held <= limit, held, limit, amps, rising=False)


@keywords
def first_crossing(ok, values, level, amps, *, rising):
    """Per row, the smallest amplitude of the geometric grid ``amps`` from which a
    criterion holds, interpolated in log amplitude between the grid's neighbours.

    Parameters
    ----------
    ok : numpy.ndarray of bool
        Rows x amplitudes: where the criterion holds; the first True of a row is taken.
    values : numpy.ndarray
        The criterion's value at the same points, compared with ``level``.
    level : float
        The value at which the criterion starts to hold.
    amps : numpy.ndarray
        The amplitudes, increasing geometrically.
    rising : bool
        Whether the criterion holds above ``level`` (``values`` rising through it) or
        below it; a pair of neighbours that does not cross it gives the upper one.

    Returns
    -------
    numpy.ndarray
        Per row; ``amps[0]`` where it holds already there, inf where it never does.
    """
    q = np.full(ok.shape[0], np.inf)
    first = np.argmax(ok, axis=1)
    for r in np.flatnonzero(ok.any(axis=1)):
        i = int(first[r])
        if i == 0:
            q[r] = amps[0]
            continue
        lo, hi = values[r, i - 1], values[r, i]
        t = (level - lo) / (hi - lo) if (hi > lo if rising else lo > hi) else 1.0
        q[r] = amps[i - 1] * (amps[i] / amps[i - 1]) ** t
    return q
