"""The engine of the dither design's linear prediction: the loop's frequency responses
at the candidate dither frequencies and their odd harmonics, evaluated once, and the
predictions vectorised over a grid of amplitudes (:class:`PredictionEngine`).

:class:`toolkit.design.predictor.DitherPredictor` wraps it with the design's settings
and constraints; the method is in the Notes of
:func:`toolkit.design.selection.select_dither`.
"""

from __future__ import annotations

import copy
import functools
import math
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import scipy.linalg as sla

from toolkit.analysis.orbit import binary_power, carried_rows, doubling_powers
from toolkit.core.signature import keywords
from toolkit.design.dwell import dwell_quench, first_crossing
from toolkit.friction import (
    bias_amplitude_gain,
    bias_describing_function,
    linear_band,
    linear_gain,
    reversal_fundamental,
    reversal_torque,
)
from toolkit.friction.dither import Dither
from toolkit.linear.averaged import LinearLoop
from toolkit.linear.eigen import eigenvectors
from toolkit.linear.rankone import RankOneLoops

__all__ = ["HARMONICS", "N_PHASE", "PredictionEngine", "waveform_coefficients",
           "bracketed_roots"]

#: odd harmonics of the dither frequency carried in the leakage prediction
HARMONICS = np.arange(1, 16, 2)
#: phase samples per dither period for the maximum of the periodic error
N_PHASE = 128


@keywords
def waveform_coefficients(waveform: str) -> np.ndarray:
    """Complex Fourier coefficients (sine reference) of a unit dither, odd harmonics.

    Computed from the ``toolkit.friction.dither.Dither`` signal itself by FFT of one period, so
    that the waveform definitions have one source; once per waveform (a copy each call).

    Parameters
    ----------
    waveform : {"sine", "triangle", "square"}
        The periodic dither waveform.

    Returns
    -------
    numpy.ndarray of complex
        ``c_k`` for the harmonics :data:`HARMONICS`: the unit dither is
        ``sum Im(c_k e^{j k theta})``.

    See Also
    --------
    PredictionEngine : uses them for the dither's harmonics.
    """
    return _coefficients_of(waveform).copy()


@functools.lru_cache(maxsize=8)
def _coefficients_of(waveform: str) -> np.ndarray:
    m = 4096
    t = np.arange(m) / m
    x = Dither(1.0, 1.0, waveform)(t)
    X = np.fft.rfft(x) / m
    # signal = sum Im(c_k e^{j k theta}) -> c_k = 2j X_k
    return 2j * X[HARMONICS]


@functools.lru_cache(maxsize=1)
def _phase_table() -> np.ndarray:
    """``[sin k theta; cos k theta]`` for the odd harmonics k and N_PHASE phases over one
    period, shape (2 K, N_PHASE): ``Im(Y e^{j k theta}) = [Re Y, Im Y] @ table``."""
    theta = np.linspace(0.0, 2.0 * math.pi, N_PHASE, endpoint=False)
    E = np.exp(1j * HARMONICS[:, None] * theta[None, :])  # (K, P)
    table = np.concatenate([E.imag, E.real])
    table.flags.writeable = False
    return table


@keywords
class PredictionEngine:
    """Frequency responses evaluated once, predictions vectorised over a grid.

    Parameters
    ----------
    loop : LinearLoop
        The friction-free loop (:func:`toolkit.linear.averaged.as_loop`).
    Tc, Ts : float
        Coulomb and static friction torque, N m.
    u : numpy.ndarray
        The constant exogenous inputs (the tracking rate), in ``loop.inputs`` order.
    frequencies : numpy.ndarray
        Dither frequencies, Hz.
    waveform : {"sine", "triangle", "square"}
        The dither waveform.
    quench_rule : {"breakaway", "dwell"}
        How :meth:`quench_amplitudes` judges the quench (default "breakaway").

    See Also
    --------
    toolkit.design.predictor.DitherPredictor : the design's public predictor on top of it.
    """

    def __init__(self, loop: LinearLoop, *, Tc: float, Ts: float, u: np.ndarray,
                 frequencies: np.ndarray, waveform: str, quench_rule: str = "breakaway"):
        self.loop, self.Tc, self.Ts, self.u = loop, Tc, Ts, u
        #: how :meth:`quench_amplitudes` judges the quench: "breakaway" or "dwell"
        #: (:mod:`toolkit.design.dwell`)
        self.quench_rule = quench_rule
        self.f = np.asarray(frequencies, dtype=float)
        self.waveform = waveform
        self.coef = waveform_coefficients(waveform)
        # the error output first (toolkit.linear.averaged.LinearLoop.pointing_outputs)
        outs = ["velocity"] + loop.pointing_outputs()
        self.outs = outs
        w = 2.0 * math.pi * self.f[:, None] * HARMONICS[None, :]
        H = loop.freqresp(w.ravel(), ["dither", "friction"], outs)
        self.H = H.reshape(self.f.size, HARMONICS.size, len(outs), 2)
        # steady responses: to the exogenous inputs and per unit friction torque
        self.y_exo = loop.steady_outputs(u)[[loop.out(o) for o in outs]]
        e_f = np.zeros(len(loop.inputs))
        e_f[loop.i_f] = 1.0
        self.y_f = loop.steady_outputs(e_f)[[loop.out(o) for o in outs]]
        self.band = float(linear_band(tol=0.05, waveform="sine"))
        #: a N(a, 0) of the relay Tc sgn (N m), from the library's describing function
        self.relay = float(bias_describing_function(1.0, 0.0, Tc)[0])
        #: odd harmonics (sine reference) of the friction torque -Tc sgn(sin theta)
        self.friction_harmonics = -Tc * waveform_coefficients("square")
        cb = float(loop.C[loop.o_v] @ loop.B[:, loop.i_f])
        #: instantaneous inertia at the friction point, 1 / (C_v B_f), kg m^2 (or None
        #: when the friction does not act directly on the velocity)
        self.inertia = 1.0 / cb if cb > 0 else None
        #: torque on an inertial wheel needed to reverse it without sticking, N m
        #: (theory.breakaway: sqrt(Ts^2 + (pi Tc/2)^2))
        self.torque_required = reversal_torque(Tc, Ts)
        #: the fundamental of the inertial torque at reversal needed for the same, N m:
        #: in the DF model of an inertial wheel (omega J a)^2 = A_T^2 - relay^2, so both
        #: bounds agree
        self.reversal_required = reversal_fundamental(Tc, Ts)

    def with_waveform(self, waveform: str) -> PredictionEngine:
        """A copy for another waveform: the responses shared, its coefficients new.

        Parameters
        ----------
        waveform : {"sine", "triangle", "square"}
            The other waveform.
        """
        new = copy.copy(self)
        new.waveform = waveform
        new.coef = waveform_coefficients(waveform)
        return new

    def with_friction(self, *, Tc: float, Ts: float) -> PredictionEngine:
        """A copy for other Coulomb and static friction levels: the loop's responses
        shared (they are those of the friction-free loop), what the levels set new.

        Parameters
        ----------
        Tc, Ts : float
            Coulomb and static friction torque, N m.
        """
        new = copy.copy(self)
        new.Tc, new.Ts = float(Tc), float(Ts)
        new.relay = float(bias_describing_function(1.0, 0.0, new.Tc)[0])
        new.friction_harmonics = -new.Tc * waveform_coefficients("square")
        new.torque_required = reversal_torque(new.Tc, new.Ts)
        new.reversal_required = reversal_fundamental(new.Tc, new.Ts)
        return new

    def quench_amplitudes(self) -> np.ndarray:
        """Predicted quench amplitude at each frequency, rad/s: with the "breakaway"
        rule the smallest commanded amplitude whose predicted wheel motion reverses
        every cycle without sticking (the breakaway bound, :attr:`torque_required`,
        without margin); with the "dwell" rule the smallest whose wheel is held at its
        reversals for at most :data:`toolkit.design.dwell.QUENCH_DWELL` of the period
        (:func:`toolkit.design.dwell.dwell_quench`; the breakaway rule for a sampled
        controller or a friction not acting directly on the wheel rate). Searched on
        400 log-spaced amplitudes from 0.2 to 50 times the held-wheel breakaway
        amplitude and interpolated in log amplitude at the crossing (to 0.1 %); inf
        where none does. Computed once per loop, frequencies, waveform and rule (kept in
        ``loop.memo``).
        """
        dwell = (self.quench_rule == "dwell" and self.loop.sampled is None
                 and self.inertia is not None)
        key = ("quench_amplitudes", tuple(self.f.tolist()), self.Tc, self.Ts,
               tuple(np.asarray(self.u).tolist()), self.waveform, dwell)
        memo = self.loop.memo  # shared by the predictors of this loop, as the decays
        if key not in memo:
            d_break = self.torque_required / self.blocked_torque_per_unit()
            amps = np.geomspace(0.2 * d_break.min(), 50.0 * d_break.max(), 400)
            if dwell:
                memo[key] = dwell_quench(self, amps)
                return memo[key].copy()
            out = self.balance(amps)
            value = np.where(out["valid"], out["breakaway"], 0.0)
            q = first_crossing(value >= self.torque_required, value, self.torque_required,
                               amps, rising=True)
            memo[key] = q
        return memo[key].copy()

    def breakaway_bounds(self) -> np.ndarray:
        """The torque at the wheel's reversal (the ``breakaway`` value of :meth:`balance`)
        that the breakaway constraint asks for at margin 1, per frequency, N m: with the
        "breakaway" rule :attr:`torque_required`; with the "dwell" rule the value at the
        predicted quench amplitude there (the no-hold bound is not what quenches;
        :attr:`torque_required` where nothing quenches)."""
        out = np.full(self.f.size, self.torque_required)
        if self.quench_rule != "dwell":
            return out
        q = self.quench_amplitudes()
        key = ("breakaway_bounds", tuple(self.f.tolist()), tuple(q.tolist()), self.Tc,
               self.Ts, tuple(np.asarray(self.u).tolist()), self.waveform)
        memo = self.loop.memo
        if key not in memo:
            ok = np.isfinite(q)
            if ok.any():
                b = self.balance(q[ok])["breakaway"]  # (frequencies, quenches): diagonal
                out[ok] = np.diagonal(b[ok])
            memo[key] = out
        return memo[key].copy()

    # -- the start: error left by sticking -----------------------------------------------
    def first_breakaway_error(self, outputs, horizon: float = 120.0, step: float = 0.01):
        """Error on ``outputs`` when the wheel, held from rest, first breaks away.

        From rest, tracking at the given inputs, with the wheel held (``v = 0``, the
        friction balancing the applied torque, the continuous form of eq. 6-7) until the
        applied torque reaches Ts. Returns ``(time s, dict of |output| at breakaway)``;
        ``(inf, zeros)`` when it never breaks away within ``horizon`` or the friction
        does not act directly on the velocity (``C_v B_f = 0``).

        Parameters
        ----------
        outputs : sequence of str
            The outputs whose error is returned.
        horizon : float
            The longest time searched, s.
        step : float
            The step of the search, s.
        """
        loop = self.loop
        Bf = loop.B[:, loop.i_f]
        Cv = loop.C[loop.o_v]
        cb = float(Cv @ Bf)
        idx = [loop.out(o) for o in outputs]
        if cb == 0.0:
            return math.inf, {o: 0.0 for o in outputs}
        # held wheel: T = -(Cv A x + Cv B u) / cb; applied torque Td = -T
        # P = I - Bf Cv / cb, applied as the rank-one update it is: O(n^2), not a product
        bu = loop.B @ self.u
        As = loop.A - np.outer(Bf, (Cv @ loop.A) / cb)
        bs = bu - Bf * (float(Cv @ bu) / cb)
        n = loop.n
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = As * step
        M[:n, n] = bs * step
        E = sla.expm(M)  # one step of the augmented state [x, 1]
        row = np.append(Cv @ loop.A / cb, float(Cv @ (loop.B @ self.u)) / cb)
        # the applied torque at the next K steps from the augmented state, as one matrix
        # (rows @ E^(k+1), k < K), and E^(2^j) for whole numbers of steps below K
        K = _BREAKAWAY_CHUNK
        powers = doubling_powers(E, K=K)
        R = carried_rows(row[None, :], powers=powers, K=K).reshape(K, n + 1)
        EK = None  # E^K, made when a first chunk passes without the breakaway
        xa = np.append(np.zeros(n), 1.0)
        steps = int(horizon / step)
        for i0 in range(0, steps, K):
            hit = np.flatnonzero(np.abs(R @ xa)[:min(K, steps - i0)] >= self.Ts)
            if hit.size:
                j = int(hit[0])
                prev = binary_power(powers, xa=xa, k=j)
                x = E @ prev
                xb = (prev + (x - prev) * 0.5)[:n]  # within one 10 ms step of the breakaway
                y = loop.C[idx] @ xb + loop.D[idx] @ self.u
                return (i0 + j + 0.5) * step, {o: float(abs(v))
                                               for o, v in zip(outputs, y, strict=True)}
            if EK is None:
                EK = powers[-1] @ powers[-1]
            xa = EK @ xa
        return math.inf, {o: 0.0 for o in outputs}

    # -- the averaged slow loop ---------------------------------------------------------
    def slowest_decay(self, k) -> np.ndarray:
        """Largest real part (1/s) among the poles of the averaged loop ``T = k v`` that
        the velocity or pointing outputs see, for each gain in ``k`` (N m s/rad); for a
        sampled controller, the largest ``log |z| / Ts`` among the sampled loop's poles
        ``z`` (:func:`toolkit.models.servo_response.sampled_decay`).

        Parameters
        ----------
        k : float or array_like
            Gains of the closed loop ``T = k v``, N m s/rad.
        """
        loop = self.loop
        k = np.atleast_1d(np.asarray(k, dtype=float))
        Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
        memo = loop.memo.setdefault("slowest_decay", {})  # per gain, shared by predictors
        todo = [ki for ki in dict.fromkeys(k.tolist()) if ki not in memo]
        sampled = getattr(loop.sampled, "slowest_decay", None)
        if todo and sampled is not None:
            # a sampled controller: the poles of the loop at its sampling instants, with
            # the hold and the delay, as log|z| / Ts (toolkit.models.servo_response)
            names = [loop.outputs[i] for i in loop.watched_outputs()]
            memo.update({ki: float(sampled(ki, names)) for ki in todo})
            todo = []
        if todo and self._all_seen():
            family = self._rank_one()

            def decay(ki):
                mu = family.poles(ki)  # O(n^2) from one eigendecomposition, else dense
                if mu is not None:
                    return mu.real.max()
                return np.linalg.eigvals(loop.A + ki * np.outer(Bf, Cv)).real.max()
        elif todo:
            Cw = loop.C[loop.watched_outputs()]
            norms = np.maximum(np.linalg.norm(Cw, axis=1), 1e-300)

            def decay(ki):
                lam, V = np.linalg.eig(loop.A + ki * np.outer(Bf, Cv))
                V = V / np.linalg.norm(V, axis=0)
                seen = (np.abs(Cw @ V) / norms[:, None]).max(axis=0) > 1e-9
                return lam.real[seen].max() if np.any(seen) else -np.inf
        if todo:
            memo.update(zip(todo, _map_eigen(decay, todo, loop.n), strict=True))
        return np.array([memo[ki] for ki in k.tolist()], dtype=float)

    def _rank_one(self) -> RankOneLoops:
        """The closed loops ``A + k B_f C_v`` from one eigendecomposition of the open
        loop (:class:`toolkit.linear.rankone.RankOneLoops`), kept in ``loop.memo``."""
        loop = self.loop
        if "rank_one" not in loop.memo:
            # small loops keep one dense problem per gain: fast there, the numbers those
            # of the dense path, and no compiled kernel to load
            A = loop.A if loop.n >= _RANK_ONE_FROM else np.zeros((0, 0))
            loop.memo["rank_one"] = RankOneLoops(A, loop.B[:, loop.i_f][:A.shape[0]],
                                                 loop.C[loop.o_v][:A.shape[0]])
        return loop.memo["rank_one"]

    def _all_seen(self) -> bool:
        """Whether the watched outputs see every mode of the open loop clearly
        (``|C_w v| > 1e-6 |C_w|`` for every unit eigenvector v, a thousand times the
        threshold of :meth:`slowest_decay`).

        Closing ``T = k v`` is an output injection (the velocity is watched), which
        leaves the unobservable modes as they are; when there are none, and no mode is
        near the threshold, every closed-loop pole counts and one eigenvalue computation
        per gain, without eigenvectors, gives the answer. Otherwise each closed loop's
        eigenvectors are classified. Computed once per loop (kept in ``loop.memo``).
        """
        loop = self.loop
        if "all_seen" not in loop.memo:
            Cw = loop.C[loop.watched_outputs()]
            norms = np.maximum(np.linalg.norm(Cw, axis=1), 1e-300)
            lam, V = eigenvectors(loop.A)  # shared with the closed loops' family
            V = V / np.linalg.norm(V, axis=0)
            loop.memo["all_seen"] = bool(
                ((np.abs(Cw @ V) / norms[:, None]).max(axis=0) > 1e-6).all())
        return loop.memo["all_seen"]

    def start_transient(self, k, *, t0: float, t1: float) -> np.ndarray:
        """Largest ``|y(t)|`` over ``t0 <= t <= t1`` (s) of each pointing output's
        start-up transient in the averaged loop ``T = k v``, for each gain in ``k``
        (N m s/rad); shape ``(k.size, outputs)``, rad.

        The run starts at rest on the commanded trajectory (all states zero) with the
        dither on at full amplitude, as the paper's: the wheel moves from the first
        cycle, the smooth image acts on the slow motion as the viscous gain k, and the
        slow motion is the averaged loop's step response to the tracking inputs,
        ``y(t) = y_ss + sum_i (C v_i)(w_i B u) e^{lambda_i t} / lambda_i`` (modes of
        ``A + k B_f C_v``, balanced first); the transient is that sum. Modes the
        outputs do not see (a marginal rigid-body angle) contribute nothing. A slow
        loop with a pole at or right of the imaginary axis gives inf. For a sampled
        controller (the tracking rate its only input): the same transient of the
        averaged loop at its sampling instants, hold and delay included
        (:func:`toolkit.models.servo_response.sampled_start_transient`).

        Parameters
        ----------
        k : float or array_like
            Gains of the closed loop ``T = k v``, N m s/rad.
        t0, t1 : float
            The assessment window, s from the start.
        """
        loop = self.loop
        k = np.atleast_1d(np.asarray(k, dtype=float))
        Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
        idx = [loop.out(o) for o in self.outs[1:]]
        key = ("start_transient", float(t0), float(t1), tuple(np.asarray(self.u).tolist()),
               tuple(idx))
        memo = loop.memo.setdefault(key, {})
        t = np.linspace(t0, t1, 101)
        bu = loop.B @ self.u
        Cw = loop.C[idx]
        family = self._rank_one()
        sampled = self._sampled_transient(idx, t0, t1)

        def peak(ki):
            if sampled is not None:
                return sampled(ki)
            mu = family.poles(ki) if family.usable else None
            if mu is not None:
                y = _modal_transient(family, ki, mu, lambda: loop.A + ki * np.outer(Bf, Cv),
                                     Cw, bu, t)
                if y is not None:
                    return y
            Ab, (sc, _) = sla.matrix_balance(loop.A + ki * np.outer(Bf, Cv), permute=False,
                                             separate=True)
            lam, V = np.linalg.eig(Ab)
            if lam.real.max() >= 0.0:
                seen = np.abs((Cw * sc[None, :]) @ V).max(axis=0) > 1e-9 * max(
                    np.abs(Cw * sc[None, :]).max(), 1e-300)
                if np.any(lam.real[seen] >= 0.0):
                    return np.full(len(idx), np.inf)
            w = np.linalg.solve(V, bu / sc)  # modal coordinates of B u
            r = ((Cw * sc[None, :]) @ V) * w[None, :]  # (outputs, modes)
            stable = lam.real < 0.0
            r, lam_s = r[:, stable], lam[stable]
            y = (r / lam_s[None, :]) @ np.exp(lam_s[:, None] * t[None, :])
            return np.abs(y.real).max(axis=1)

        todo = [ki for ki in dict.fromkeys(k.tolist()) if ki not in memo]
        memo.update(zip(todo, _map_eigen(peak, todo, loop.n), strict=True))
        return np.array([memo[ki] for ki in k.tolist()], dtype=float).reshape(
            k.size, len(idx))

    def _sampled_transient(self, idx, t0, t1):
        """For a sampled controller whose only exogenous input is the tracking rate: the
        start-up transient of the sampled averaged loop at a gain
        (:func:`toolkit.models.servo_response.sampled_start_transient`), else None."""
        loop = self.loop
        fn = getattr(loop.sampled, "start_transient", None)
        if fn is None or "rate" not in loop.inputs:
            return None
        u = np.asarray(self.u, dtype=float)
        j = loop.inputs.index("rate")
        if np.any(np.delete(u, j) != 0.0):
            return None
        names = [loop.outputs[i] for i in idx]
        return lambda ki: fn(ki, rate=float(u[j]), outputs=names, t0=t0, t1=t1)

    def transient_on_grid(self, k: np.ndarray, *, t0: float, t1: float) -> np.ndarray:
        """:meth:`start_transient` on a whole grid of gains (shape ``k.shape +
        (outputs,)``), through 48 gains spanning it (log-spaced, linear interpolation of
        the logarithms); NaN where ``k`` is 0 (no slow loop).

        Parameters
        ----------
        k : ndarray
            Gains of the closed loop ``T = k v`` on the grid, N m s/rad.
        t0, t1 : float
            The assessment window, s from the start.
        """
        nout = len(self.outs) - 1
        kk = np.abs(k[k != 0])
        out = np.full(k.shape + (nout,), np.nan)
        if kk.size == 0:
            return out
        ref = np.geomspace(kk.min(), kk.max(), 48) if kk.max() > kk.min() else kk[:1]
        pk = self.start_transient(-ref, t0=t0, t1=t1)
        x = np.log(np.where(k != 0, np.abs(k), kk.min()))
        with np.errstate(divide="ignore"):
            lp = np.log(np.maximum(pk, 1e-300))
        for j in range(nout):
            v = np.exp(np.interp(x, np.log(ref), lp[:, j])) if ref.size > 1 else np.full(
                k.shape, pk[0, j])
            out[..., j] = np.where(k != 0, v, np.nan)
        return out

    def decay_on_grid(self, k: np.ndarray) -> np.ndarray:
        """``slowest_decay`` on a whole grid, through 24 gains spanning it (log-spaced,
        linear interpolation in log ``|k|``).

        Parameters
        ----------
        k : ndarray
            Gains of the closed loop ``T = k v`` on the grid, N m s/rad (0: no
            slow loop, infinite decay).
        """
        kk = np.abs(k[k != 0])
        if kk.size == 0:
            return np.full(k.shape, -np.inf)
        ref = np.geomspace(kk.min(), kk.max(), 24) if kk.max() > kk.min() else kk[:1]
        sig = self.slowest_decay(-ref)
        out = np.interp(np.log(np.where(k != 0, np.abs(k), kk.min())), np.log(ref), sig)
        return np.where(k != 0, out, np.inf)

    # -- building blocks ---------------------------------------------------------------
    @property
    def h_dv(self):
        return self.H[:, 0, 0, 0]

    @property
    def h_fv(self):
        return self.H[:, 0, 0, 1]

    def blocked_torque_per_unit(self) -> np.ndarray:
        """``|H_dv / H_fv| |c_1|``: fundamental applied torque at the held wheel per d0."""
        return np.abs(self.h_dv / self.h_fv) * abs(self.coef[0])

    def balance(self, d0) -> dict:
        """Predictions on the grid ``frequencies x d0`` (arrays of shape (nf, na)), first
        part: the wheel's amplitude balance and slow loop (``a``, ``v_s``, ``k``,
        ``valid``), the breakaway torque and the band ratio, all the constraints need;
        with the friction's fundamental ``T1`` and the wheel's phase ``phi`` that
        :meth:`waves` builds the outputs from.

        Parameters
        ----------
        d0 : array_like
            Commanded dither amplitudes, rad/s.
        """
        Tc = self.Tc
        d0 = np.asarray(d0, dtype=float)[None, :]
        h_dv = self.h_dv[:, None]
        h_fv = self.h_fv[:, None]
        drive = abs(self.coef[0]) * d0
        target = np.abs(h_dv) * drive
        iv = 0
        k_unit = float(linear_gain(Tc, 1.0, waveform="sine"))
        v_s = np.full(target.shape, self.y_exo[iv])
        a = np.zeros(target.shape)
        k = np.zeros(target.shape)
        for _ in range(20):
            b = np.abs(v_s)
            a = _wheel_amplitudes(np.broadcast_to(h_fv, target.shape), target, b, Tc,
                                  self.relay)
            # the smooth image is Tc phi(v / d0), so its slope scales as 1 / d0
            k = np.where(a > 0, k_unit / np.where(a > 0, a, 1.0), 0.0)
            v_new = self.y_exo[iv] / (1.0 - k * self.y_f[iv])
            done = np.all(np.abs(v_new - v_s) <= 1e-12 * np.maximum(np.abs(v_new), 1e-300))
            v_s = v_new
            if done:
                break
        valid = a > np.abs(v_s)
        N = bias_amplitude_gain(np.where(valid, a, 1.0), np.abs(v_s), Tc)
        c1 = self.coef[0]
        V1 = h_dv * c1 * d0 / (1.0 + h_fv * N)
        T1 = -N * V1
        phi = np.angle(V1)
        out = {"a": a, "v_s": v_s, "k": k, "valid": valid}
        if self.inertia is not None:
            # torque at the velocity reversal, from the fundamentals: the applied torque
            # is T_a = J v' - T, with phasor (j w J + N) V, whose value where the wheel's
            # oscillation crosses zero is w J a
            w = 2.0 * math.pi * self.f[:, None]
            out["breakaway"] = w * self.inertia * a * self.torque_required / (
                self.reversal_required)
        else:
            out["breakaway"] = self.blocked_torque_per_unit()[:, None] * d0
        out["band_ratio"] = np.where(valid, np.abs(v_s) / np.where(a > 0, a, 1.0), np.inf)
        out["T1"], out["phi"] = T1, phi
        return out

    def waves(self, out, d0, where=None) -> None:
        """Each output's peak over a dither period, the cross-elevation leakages and
        the slow residual, into ``out`` (from :meth:`balance` at the same ``d0``): at
        every grid point, or at the points of the boolean grid ``where`` (NaN
        elsewhere).

        Parameters
        ----------
        out : dict
            The predictions of :meth:`balance` at the same ``d0``, completed in
            place.
        d0 : array_like
            Commanded dither amplitudes, rad/s.
        where : ndarray of bool, optional
            The grid points computed (default all).
        """
        k, v_s, T1, phi = out["k"], out["v_s"], out["T1"], out["phi"]
        shape = k.shape
        K = HARMONICS.size
        c1 = self.coef[0]
        d0 = np.broadcast_to(np.asarray(d0, dtype=float)[None, :], shape)
        if where is not None:  # the wanted points as one flat axis of a (1, m) grid
            rows, cols = np.nonzero(where)
            pick = (rows, cols)

            def sel(x):
                return np.broadcast_to(x, shape)[pick][None, :]

            k_, v_, d0_, T1_, phi_ = sel(k), sel(v_s), sel(d0), sel(T1), sel(phi)
            Hsel = self.H[rows][None, ...]  # (1, m, K, outputs, 2)
        else:
            k_, v_, d0_, T1_, phi_ = k, v_s, d0, T1, phi
            Hsel = self.H[:, None, ...]  # (nf, 1, K, outputs, 2)
        # the friction's and the dither's harmonics, shared by every output
        Tk = self.friction_harmonics[1:] * np.exp(1j * HARMONICS[1:] * phi_[..., None])
        Dk = self.coef[1:] * d0_[..., None]
        W = _phase_table()
        res = {}
        for j, name in enumerate(self.outs[1:], start=1):
            Hd = Hsel[..., j, 0]  # (nf, 1, K) or (1, m, K)
            Hf = Hsel[..., j, 1]
            Y = np.empty(k_.shape + (K,), dtype=complex)
            Y[..., 0] = Hd[..., 0] * c1 * d0_ + Hf[..., 0] * T1_
            Y[..., 1:] = Hf[..., 1:] * Tk + Hd[..., 1:] * Dk
            dc = self.y_exo[j] + self.y_f[j] * k_ * v_
            # Im(Y e^{j k theta}) as one real 2-D product (BLAS, not a batch loop):
            # [Re Y, Im Y] @ [sin k theta; cos k theta]
            flat = np.concatenate([Y.real.reshape(-1, K), Y.imag.reshape(-1, K)], axis=1)
            wave = (flat @ W).reshape(k_.shape + (N_PHASE,)) + dc[..., None]
            res[name] = np.abs(wave).max(axis=-1)
            if name == self.outs[1]:  # the parts of the error output
                res["dither_leakage"] = np.abs(Y[..., 0])
                hk = np.r_[1:K, K + 1:2 * K]  # the harmonics above the fundamental
                harm = (flat[:, hk] @ W[hk]).reshape(k_.shape + (N_PHASE,))
                res["harmonic_leakage"] = np.abs(harm).max(axis=-1)
                res["residual"] = np.abs(dc)
        for name, v in res.items():
            if where is None:
                out[name] = v
            else:
                full = np.full(shape, np.nan)
                full[pick] = v[0]
                out[name] = full


def _modal_transient(family, k, mu, closed, Cw, bu, t):
    """:meth:`PredictionEngine.start_transient`'s peak of one gain from the closed loop's
    roots ``mu`` (:class:`toolkit.linear.rankone.RankOneLoops`), or None when the dense
    problem must decide: a root within 1e-9 of the spectral radius of the imaginary axis
    (its side is rounding), or an unstable one whose share in the outputs is near the
    1e-9 threshold of the dense test (between 1e-12 and 1e-6). ``closed()`` gives the
    closed loop's matrix, built only when an unstable root needs its balancing."""
    radius = max(np.abs(mu).max(), 1e-300)
    if np.any(np.abs(mu.real) <= 1e-9 * radius):
        return None
    unstable = np.flatnonzero(mu.real >= 0.0)
    if unstable.size:
        # the dense test's share of each unstable mode, in the balanced coordinates
        _, (sc, _) = sla.matrix_balance(closed(), permute=False, separate=True)
        Cs = Cw * sc[None, :]
        share = np.abs(Cs @ family.vectors(k, mu, unstable, scale=sc)).max(axis=0) / max(
            np.abs(Cs).max(), 1e-300)
        if np.any(share > 1e-6):
            return np.full(Cw.shape[0], np.inf)  # an unstable mode the outputs see
        if np.any(share > 1e-12):
            return None
    cv, wx = family.modes(k, mu, Cw, bu)
    # a conjugate pair of roots has conjugate factors (toolkit.linear.rankone): its two
    # terms are twice the real part of the first's, one exponential per pair
    _, follower = family.pairs_at(mu)
    keep = (mu.real < 0.0) & ~follower
    twice = np.where(np.roll(follower, -1)[keep], 2.0, 1.0)
    r, lam_s = (cv * wx[None, :])[:, keep] * twice[None, :], mu[keep]
    y = (r / lam_s[None, :]) @ np.exp(lam_s[:, None] * t[None, :])
    return np.abs(y.real).max(axis=1)


#: states from which the closed loops of all gains are solved from one eigendecomposition
#: (toolkit.linear.rankone) instead of a dense eigenvalue problem per gain
_RANK_ONE_FROM = 32

#: steps of the held wheel tested at once for the breakaway (one matrix-vector product)
_BREAKAWAY_CHUNK = 256

#: states from which the eigenvalue problems of several gains run on two threads (LAPACK
#: releases the interpreter; below this the threads cost more than they save)
_THREADED_EIGEN_FROM = 64


def _map_eigen(fn, gains, n):
    """``[fn(k) for k in gains]``, on two threads for large models (``n`` states)."""
    if n < _THREADED_EIGEN_FROM or len(gains) < 2 or (os.cpu_count() or 1) < 2:
        return [fn(ki) for ki in gains]
    with ThreadPoolExecutor(2) as pool:
        return list(pool.map(fn, gains))


def _wheel_amplitudes(h_fv, target, b, Tc, relay):
    """Vectorised root of ``a |1 + H_fv N(a, b)| = target`` with ``a > b`` (0 if none).

    Writing ``a N(a, b) = relay * s(a)`` with ``s`` in [0, 1] (1 without bias), the
    balance is ``|a + H_fv relay s| = target``: for fixed s a quadratic in a. Iterate on
    s from s = 1; where that does not settle, bisect ``g(a) = a |1 + H N| - target``
    (increasing for a passive wheel) on ``[b, target + |H| relay + b]``.
    """
    a = np.zeros(target.shape)
    ok = target > b
    hf, tg, bb = h_fv[ok], target[ok], b[ok]
    s = np.ones(tg.shape)
    x = np.zeros(tg.shape)
    conv = np.zeros(tg.shape, dtype=bool)
    active = np.ones(tg.shape, dtype=bool)
    for _ in range(30):
        ia = np.nonzero(active)[0]
        if ia.size == 0:
            break
        z = hf[ia] * relay * s[ia]
        disc = tg[ia] ** 2 - z.imag ** 2
        x_new = -z.real + np.sqrt(np.maximum(disc, 0.0))
        good = (disc >= 0) & (x_new > bb[ia])
        ig = ia[good]
        done = np.abs(x_new[good] - x[ig]) <= 1e-13 * np.abs(x_new[good])
        x[ia] = x_new
        s[ig] = x_new[good] * bias_amplitude_gain(x_new[good], bb[ig], Tc) / relay
        conv[ig[done]] = True
        active[ig[done]] = False
        active[ia[~good]] = False  # no fixed point from s = 1: bisect below
    bad = ~conv
    if np.any(bad):
        hb, tb, bbad = hf[bad], tg[bad], bb[bad]
        x[bad] = bracketed_roots(
            lambda m, i: m * np.abs(1.0 + hb[i] * bias_amplitude_gain(m, bbad[i], Tc)) - tb[i],
            bbad, tb + np.abs(hb) * relay + bbad)
    a[ok] = x
    return a


@keywords
def bracketed_roots(g, lo, hi, *, rtol: float = 4e-16, maxiter: int = 200) -> np.ndarray:
    """Vectorised roots of an increasing ``g`` with ``g(lo) < 0 <= g(hi)``, elementwise.

    The Illinois variant of false position (the retained end's value halved when the same
    end is kept twice, so that both ends close in superlinearly); an element is done once
    its bracket is below ``rtol`` of its upper end (bisection's 50 halvings of the same
    bracket give about the same width) or ``g`` is exactly 0.

    Parameters
    ----------
    g : callable
        ``g(x, i)`` evaluates the function at the points ``x`` of the elements ``i`` (an
        index array).
    lo, hi : array_like
        The brackets' lower and upper ends, one per element.
    rtol : float
        Relative width of a bracket at which its element is done.
    maxiter : int
        Most iterations.

    Returns
    -------
    numpy.ndarray
        The midpoints of the final brackets.
    """
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    idx = np.arange(lo.size)
    glo, ghi = g(lo, idx), g(hi, idx)
    side = np.zeros(lo.size, dtype=np.int8)  # the end replaced last: -1 lo, +1 hi
    active = np.flatnonzero((hi - lo > rtol * np.abs(hi)) & (ghi != 0.0))
    hi[ghi == 0.0] = lo[ghi == 0.0] = hi[ghi == 0.0]
    for _ in range(maxiter):
        if active.size == 0:
            break
        L, H, GL, GH = lo[active], hi[active], glo[active], ghi[active]
        x = H - GH * (H - L) / (GH - GL)
        mid = 0.5 * (L + H)
        x = np.where((x > L) & (x < H), x, mid)  # outside the open bracket: bisect
        gx = g(x, active)
        up = gx >= 0.0  # the root lies at or below x: x replaces the upper end
        ia, ib = active[up], active[~up]
        hi[ia], ghi[ia] = x[up], gx[up]
        glo[ia] = np.where(side[ia] == 1, 0.5 * glo[ia], glo[ia])
        lo[ib], glo[ib] = x[~up], gx[~up]
        ghi[ib] = np.where(side[ib] == -1, 0.5 * ghi[ib], ghi[ib])
        side[ia], side[ib] = 1, -1
        exact = gx == 0.0
        lo[active[exact]] = hi[active[exact]]
        active = active[(hi[active] - lo[active] > rtol * np.abs(hi[active])) & ~exact]
    return 0.5 * (lo + hi)

