"""A dither that does not slide a LuGre contact: the presliding prediction.

A LuGre contact (:class:`toolkit.friction.laws.LuGre`) whose bristles deflect by less
than their breakaway deflection ``Ts / sigma0`` in a dither period does not slide: the
wheel rocks on the bristles. Two things then replace the Karnopp law's held or sliding
wheel of :class:`toolkit.design.engine.PredictionEngine`:

- **the dither's own response** is linear: the contact, linearised about rest, is the
  spring-damper ``Z = sigma0 / (j w) + sigma1 + sigma2`` at the wheel, so the wheel's
  rate is ``V = H_dv c_k d0 / (1 + H_fv Z)`` and each output's
  ``Y = (H_dy - H_fy Z H_dv / (1 + H_fv Z)) c_k d0`` at every harmonic ``k`` of the
  waveform (the peak taken as the sum of the harmonics' magnitudes, exact for a sine);
- **the slow loop** sees the contact's smooth image under the dither. Averaged over a
  dither period the bristle state obeys ``z' = v_s - sigma0 <|v|> z / g`` (``g`` the
  Stribeck curve, ``Ts`` at the small rates met here; ``<|v|> = 2 |V| / pi`` for a
  wheel rate dominated by the dither), so the slow friction is a Maxwell element: the
  bristle spring ``sigma0`` (with its damping ``sigma1``) in series with a damper of
  ``pi Ts / (2 |V|)``. The averaged loop with that element in place of the friction is
  unstable for small dithers (the damper holds the wheel and the servo's integrators
  wind against the spring: a slow cycle of about 0.1 Hz) and stable above an amplitude,
  the **presliding quench**. Above it the start-up remainder is the largest value over
  the window of that loop's step response from rest to the tracking rate
  (``transient_model="averaged"``, the default), or the stuck start's error times
  ``exp(sigma t)`` (``"breakaway"``), ``sigma`` its slowest pole.

A dither that slides the contact (the Karnopp wheel breaks away) keeps the Karnopp
prediction of its own response; its wheel amplitude for the slow loop is the balance
with the contact's describing function (the bristle cycle of
:mod:`toolkit.design.lugre_cycle`; the Karnopp balance overestimated it by 27-33 % on the
GBT-like model with a 1 um contact). Everywhere the smooth image is that of the bristle
cycle at the dither's frequency: the spring ``phi sigma0`` in series with the damper
``phi sigma0 / rate``, ``rate = sigma0 <|v| / g(v)>`` and ``phi`` from 1 (the dither
does not slide the contact: the element above) to ``4 / pi^2`` (it slides it far).

Measured on the two LuGre axes of docs/guide/design-accuracy.md (simulated sweeps):
the linear response matched the simulated error above the knee within 10 % on the 15-m
axis (48.0 against 45.3 udeg at 0.0178 deg/s and 14.4 Hz), the remainder within 20 %
(at 18 Hz and 0.0108 deg/s, 11 + 26 udeg against 34.3 simulated); with the bristle
cycle the predicted quench is 1.06 and 1.19 times where the simulated slow cycle stops
growing (benchmarks/bench_design_family.py). Modelling assumptions: the contact
linearised about rest for the dither's response (no sliding, checked by the
``presliding`` constraint: ``|V| <= 2 pi f Ts / sigma0``), the bristle cycle about zero
slow rate (at the tracking rate's operating point its damper is 10 % weaker at the
70-m axis's quench, not modelled), the law's curve scaled to the predictor's ``Ts``,
the averaged loop continuous (its slow poles, about 0.1 Hz, lie far below any
controller's sampling), the bristle parameters the law's (assumed:
:func:`toolkit.friction.laws.lugre_gbt_like`).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core.signature import keywords
from toolkit.design.lugre_cycle import balance_wheel, cycle_tables, mean_relaxation, scaled_law

__all__ = ["PreslidingTerms", "presliding_terms", "maxwell_decay"]

#: wheel dither amplitudes (rad/s) of the tabulated slowest pole, per decade from
#: 1e-7 to 1 rad/s; interpolated linearly in log amplitude
_GRID = np.geomspace(1e-7, 1.0, 57)
#: shares ``phi`` of the bristle spring in the smooth image
#: (:mod:`toolkit.design.lugre_cycle`: from 1, a dither that does not slide the contact,
#: to 4 / pi^2 times Tc / Ts and below, one that slides it far), interpolated linearly
_PHI = np.linspace(0.3, 1.05, 16)


def _law_of(settings):
    """The settings' LuGre law, or None."""
    law = getattr(settings, "law", None)
    return law if law is not None and hasattr(law, "sigma0") else None


def _matrix(loop, law, rate: float, phi: float) -> np.ndarray:
    """The averaged loop with the contact's smooth image (states ``[x, z]``, the loop's
    and the bristles' averaged deflection): ``z' = phi v - rate z``, the slow friction
    ``sigma0 z + sigma1 z' + sigma2 v``."""
    A = loop.A
    n = A.shape[0]
    Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A - (law.sigma1 * phi + law.sigma2) * np.outer(Bf, Cv)
    M[:n, n] = -Bf * (law.sigma0 - law.sigma1 * rate)
    M[n, :n] = phi * Cv
    M[n, n] = -rate
    return M


_RATES: dict = {}


def _rates(law, Ts: float) -> np.ndarray:
    """The bristles' mean relaxation rate (1/s) at every tabulated wheel amplitude."""
    key = (float(law.sigma0), float(law.Tc / law.Ts), float(law.vs), float(law.delta),
           float(Ts))
    if key not in _RATES:
        _RATES[key] = law.sigma0 * mean_relaxation(scaled_law(law, Ts), _GRID)
    return _RATES[key]


def _matrices(loop, law, Ts: float) -> np.ndarray:
    """:func:`_matrix` at every tabulated wheel amplitude and spring share, stacked
    ``(amplitudes, shares, n + 1, n + 1)``."""
    A = loop.A
    n = A.shape[0]
    Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
    rates = _rates(law, Ts)[:, None]
    phi = _PHI[None, :]
    M = np.zeros((_GRID.size, _PHI.size, n + 1, n + 1))
    M[..., :n, :n] = A - (law.sigma1 * phi[..., None, None] + law.sigma2) * np.outer(Bf, Cv)
    M[..., :n, n] = -Bf * (law.sigma0 - law.sigma1 * rates[..., None])
    M[..., n, :n] = phi[..., None] * Cv
    M[..., n, n] = -rates
    return M


def _cell(wheel, phi):
    """Indices and weights of the table cells of ``(wheel, phi)``."""
    lg = np.log(_GRID)
    x = np.clip(np.log(np.maximum(np.asarray(wheel, dtype=float), _GRID[0])), lg[0], lg[-1])
    y = np.clip(np.asarray(phi, dtype=float), _PHI[0], _PHI[-1])
    i = np.clip(np.searchsorted(lg, x) - 1, 0, lg.size - 2)
    j = np.clip(np.searchsorted(_PHI, y) - 1, 0, _PHI.size - 2)
    return i, j, (x - lg[i]) / (lg[i + 1] - lg[i]), (y - _PHI[j]) / (_PHI[j + 1] - _PHI[j])


def _interp(table, cell):
    i, j, tx, ty = cell
    return ((1 - tx) * (1 - ty) * table[i, j] + tx * (1 - ty) * table[i + 1, j]
            + (1 - tx) * ty * table[i, j + 1] + tx * ty * table[i + 1, j + 1])


def _tables(loop, law, Ts: float, u, idx, t0: float, t1: float):
    """Slowest pole (1/s) and each output's start-up remainder over ``t0-t1`` (rad; inf
    where a pole the outputs see is not stable) at every tabulated wheel amplitude and
    spring share."""
    key = ("maxwell", float(law.sigma0), float(law.sigma1), float(law.sigma2), float(Ts),
           float(law.Tc / law.Ts), float(law.vs), float(law.delta),
           tuple(np.asarray(u, dtype=float).tolist()), tuple(idx), float(t0), float(t1))
    memo = loop.memo.setdefault("presliding", {})
    if key in memo:
        return memo[key]
    bu = np.append(loop.B @ np.asarray(u, dtype=float), 0.0)
    Cw = np.hstack([loop.C[list(idx)], np.zeros((len(idx), 1))])
    t = np.linspace(t0, t1, 101)
    lam, V = np.linalg.eig(_matrices(loop, law, Ts))  # every table point at once
    sig = lam.real.max(axis=-1)
    CV = Cw @ V  # (..., outputs, modes)
    w = np.linalg.solve(V, np.broadcast_to(bu, V.shape[:-1])[..., None])[..., 0]
    seen = np.abs(CV).max(axis=-2) > 1e-9 * max(np.abs(Cw).max(), 1e-300)
    unstable = np.any(seen & (lam.real >= 0.0), axis=-1)
    stable = lam.real < 0.0
    coef = np.where(stable, w / np.where(stable, lam, 1.0), 0.0)[..., None, :] * CV
    with np.errstate(under="ignore", over="ignore", invalid="ignore"):
        ex = np.exp(np.where(stable, lam, 0.0)[..., :, None] * t)  # (..., modes, times)
    y = np.abs((coef @ ex).real).max(axis=-1)  # (..., outputs)
    rem = np.where(unstable[..., None], np.inf, y)
    memo[key] = (sig, rem)
    return memo[key]


@keywords
def maxwell_decay(loop, law, *, Ts: float, wheel, phi=1.0) -> np.ndarray:
    """Largest real part (1/s) of the averaged loop's poles with the contact's smooth
    image (the Maxwell element of the module docstring) at each wheel dither amplitude.

    Parameters
    ----------
    loop : toolkit.linear.averaged.LinearLoop
        The friction-free loop (its continuous matrices).
    law : toolkit.friction.laws.LuGre
        The contact (``sigma0``, ``sigma1``, ``sigma2`` and its Stribeck curve).
    Ts : float
        Static friction, N m (the law's curve scaled to it).
    wheel : array_like
        Wheel dither amplitudes ``|V|``, rad/s, > 0.
    phi : float or array_like
        The smooth image's share of the bristle spring at each (1 where the dither does
        not slide the contact; :func:`toolkit.design.lugre_cycle.cycle_tables`).
    """
    wheel = np.asarray(wheel, dtype=float)
    memo = loop.memo.setdefault("maxwell_decay", {})
    key = (float(law.sigma0), float(law.sigma1), float(law.sigma2), float(Ts),
           float(law.Tc / law.Ts), float(law.vs), float(law.delta))
    if key not in memo:
        memo[key] = np.linalg.eigvals(_matrices(loop, law, Ts)).real.max(axis=-1)
    return _interp(memo[key], _cell(wheel, np.broadcast_to(phi, wheel.shape)))


@keywords
class PreslidingTerms:
    """The presliding prediction at an engine's frequencies (module docstring).

    Parameters
    ----------
    engine : toolkit.design.engine.PredictionEngine
        The responses (its frequencies, harmonics and waveform).
    law : toolkit.friction.laws.LuGre
        The contact.
    Ts : float
        Static friction, N m.

    Attributes
    ----------
    wheel : numpy.ndarray
        Wheel dither amplitude per unit commanded amplitude, per frequency (1).
    outputs : dict of str to numpy.ndarray
        Each pointing output's peak per unit commanded amplitude, per frequency (rad per
        rad/s).
    sliding : numpy.ndarray
        The wheel amplitude that slides the contact, ``2 pi f Ts / sigma0``, rad/s.
    quench : numpy.ndarray
        The presliding quench: the smallest commanded amplitude (rad/s) whose averaged
        loop is stable, per frequency (inf where none below the sliding amplitude).
    """

    def __init__(self, engine, law, *, Ts: float):
        self.engine, self.law, self.Ts = engine, law, float(Ts)
        self.start = {}  # the stuck start's error per output, rad (set by the predictor)
        H = engine.H  # (nf, K, outputs, 2): inputs dither, friction
        w = 2.0 * math.pi * engine.f[:, None] * np.asarray(_harmonics(engine))[None, :]
        z = law.sigma0 / (1j * w) + law.sigma1 + law.sigma2
        c = np.abs(engine.coef)[None, :]
        h_dv, h_fv = H[:, :, 0, 0], H[:, :, 0, 1]
        v = h_dv / (1.0 + h_fv * z)
        self.wheel = np.sum(np.abs(v) * c, axis=1)
        self.outputs = {name: np.sum(np.abs(H[:, :, j, 0] - H[:, :, j, 1] * z * v) * c, axis=1)
                        for j, name in enumerate(engine.outs) if j > 0}
        self.sliding = 2.0 * math.pi * engine.f * self.Ts / law.sigma0
        self.quench = self._quench()

    def phi(self, wheel) -> np.ndarray:
        """The smooth image's share of the bristle spring at wheel dither amplitudes
        ``wheel`` (rad/s, shape ``(frequencies, ...)``), from the bristle cycle at each
        frequency (:func:`toolkit.design.lugre_cycle.cycle_tables`).

        Parameters
        ----------
        wheel : array_like
            Wheel dither amplitudes, rad/s, one row per frequency.
        """
        wheel = np.asarray(wheel, dtype=float)
        w = 2.0 * math.pi * self.engine.f.reshape((-1,) + (1,) * (wheel.ndim - 1))
        return cycle_tables(scaled_law(self.law, self.Ts), np.maximum(wheel, 1e-300),
                            omega=w)[2]

    def sliding_wheel(self, amplitudes) -> np.ndarray:
        """Wheel dither amplitude (rad/s) on the grid frequencies x ``amplitudes``
        (commanded, rad/s) from the balance with the contact's describing function
        (:func:`toolkit.design.lugre_cycle.balance_wheel`): the presliding spring's
        below the sliding amplitude, the bristle cycle's above.

        Parameters
        ----------
        amplitudes : array_like
            Commanded amplitudes, rad/s.
        """
        eng = self.engine
        w = 2.0 * math.pi * eng.f[:, None]
        N = cycle_tables(scaled_law(self.law, self.Ts), _GRID[None, :], omega=w)[0]
        gain = np.stack([eng.h_dv * abs(eng.coef[0]), eng.h_fv], axis=1)
        return balance_wheel(gain, N, grid=_GRID, d0=np.asarray(amplitudes, dtype=float))

    def decay(self, amplitudes) -> np.ndarray:
        """The averaged loop's slowest pole (1/s) on the grid frequencies x amplitudes.

        Parameters
        ----------
        amplitudes : array_like
            Commanded amplitudes, rad/s.
        """
        wheel = self.wheel[:, None] * np.asarray(amplitudes, dtype=float)[None, :]
        return maxwell_decay(self.engine.loop, self.law, Ts=self.Ts, wheel=wheel,
                             phi=self.phi(wheel))

    def remainder(self, wheel, *, phi, t0: float, t1: float) -> dict:
        """Each pointing output's start-up remainder over ``t0-t1`` (s), rad: the
        largest ``|y(t)|`` there of the averaged loop's step response from rest to the
        tracking inputs, with the contact's smooth image at the wheel dither amplitudes
        ``wheel`` (rad/s, any shape) and spring shares ``phi``; inf where that loop is
        not stable.

        Parameters
        ----------
        wheel : array_like
            Wheel dither amplitudes, rad/s.
        phi : array_like
            The smooth image's share of the bristle spring at each (:meth:`phi`).
        t0, t1 : float
            The window, s from the start.
        """
        eng = self.engine
        idx = [eng.loop.out(o) for o in eng.outs[1:]]
        _, rem = _tables(eng.loop, self.law, self.Ts, eng.u, idx, t0, t1)
        wheel = np.asarray(wheel, dtype=float)
        cell = _cell(wheel, np.broadcast_to(phi, wheel.shape))
        i, j = cell[0], cell[1]
        out = {}
        for k, name in enumerate(eng.outs[1:]):
            r = rem[:, :, k]
            finite = (np.isfinite(r[i, j]) & np.isfinite(r[i + 1, j])
                      & np.isfinite(r[i, j + 1]) & np.isfinite(r[i + 1, j + 1]))
            with np.errstate(divide="ignore"):
                lr = np.log(np.where(np.isfinite(r), np.maximum(r, 1e-300), 1.0))
            out[name] = np.where(finite, np.exp(_interp(lr, cell)), np.inf)
        return out

    def _quench(self) -> np.ndarray:
        nf = self.engine.f.size
        grid = np.broadcast_to(_GRID, (nf, _GRID.size))
        sig = maxwell_decay(self.engine.loop, self.law, Ts=self.Ts, wheel=grid,
                            phi=self.phi(grid))
        out = np.full(nf, np.inf)
        lg = np.log(_GRID)
        for r in range(nf):
            bad = np.flatnonzero(sig[r] >= 0.0)
            if bad.size == 0:
                v_q = _GRID[0]
            elif bad[-1] == _GRID.size - 1:
                continue
            else:
                i = bad[-1]
                s0, s1 = sig[r, i], sig[r, i + 1]
                v_q = math.exp(lg[i] + s0 / (s0 - s1) * (lg[i + 1] - lg[i]))
            if v_q <= self.sliding[r]:  # the zero crossing, linear in log amplitude
                out[r] = v_q / max(float(self.wheel[r]), 1e-300)
        return out


def _harmonics(engine):
    from toolkit.design.engine import HARMONICS

    return HARMONICS


@keywords
def presliding_terms(engine, settings, *, Ts: float, start=None) -> PreslidingTerms | None:
    """The presliding prediction of ``engine`` for the settings' LuGre law, or None
    (no LuGre ``settings.law``, or ``settings.lugre_presliding`` off).

    Parameters
    ----------
    engine : toolkit.design.engine.PredictionEngine
        The responses.
    settings : toolkit.design.settings.DesignSettings
        Its ``law`` and ``lugre_presliding``.
    Ts : float
        Static friction, N m (the predictor's).
    start : dict of str to float, optional
        The stuck start's error per output, rad (the predictor's ``start_error``: the
        remainder of ``transient_model="breakaway"``).
    """
    law = _law_of(settings)
    if law is None or not getattr(settings, "lugre_presliding", False):
        return None
    terms = PreslidingTerms(engine, law, Ts=Ts)
    terms.start = dict(start or {})
    return terms


@keywords
def apply(terms: PreslidingTerms, *, out: dict, masks: dict, trans: dict, decay_rate,
          amps, settings):
    """Put the LuGre contact's prediction into a grid's predictions (in place); returns
    the decay rates and the presliding region.

    Where the Karnopp wheel balance has the wheel reverse and break away (``valid`` and
    ``breakaway``), the dither slides the contact: the dither's response is the Karnopp
    one, the slow loop the contact's smooth image at that wheel amplitude. Elsewhere,
    where the contact's spring-damper keeps the wheel's amplitude below the sliding one,
    the dither does not slide it: both are the presliding ones (module docstring). At
    the remaining points neither holds and the ``quench`` region excludes them. The
    start-up remainder is the smooth image loop's step response from rest
    (``transient_model="averaged"``) or the stuck start's error decayed with its
    slowest pole.

    Parameters
    ----------
    terms : PreslidingTerms
        At the grid's frequencies.
    out, masks, trans : dict
        The grid's predictions (:meth:`toolkit.design.engine.PredictionEngine.balance`
        and ``waves``), constraint regions and start-up remainders, by name.
    decay_rate : numpy.ndarray
        The Karnopp averaged loop's slowest pole on the grid, 1/s.
    amps : numpy.ndarray
        The grid's commanded amplitudes, rad/s.
    settings : toolkit.design.settings.DesignSettings
        ``transient_model`` and ``transient_time``.
    """
    from toolkit.design.settings import ASSESSMENT_WINDOW

    slides = masks["valid"] & masks["breakaway"]
    lin = terms.wheel[:, None] * amps[None, :]
    pre = ~slides & (lin <= terms.sliding[:, None])
    # a sliding dither's wheel amplitude from the contact's describing function (the
    # bristle cycle; the Karnopp balance's ``a`` overestimates it where the bristles'
    # compliance matters), its slow loop with the bristle cycle's smooth image
    wheel = np.where(pre, lin, np.where(slides, terms.sliding_wheel(amps), lin))
    phi = terms.phi(wheel)
    loop = terms.engine.loop
    sig = maxwell_decay(loop, terms.law, Ts=terms.Ts, wheel=wheel, phi=phi)
    stable = sig < 0.0
    for name in ("valid", "breakaway", "linear_band"):
        masks[name] = np.where(pre, True, masks[name])
    # a sliding dither needs both slow loops settled: the waves were computed where the
    # Karnopp regions hold, so no region may grow there
    masks["settling"] = np.where(pre, stable, masks["settling"] & (stable | ~slides))
    masks["quench"] = np.where(pre, stable & (amps[None, :] >= terms.quench[:, None]),
                               masks["quench"] & slides)
    t0 = settings.transient_time
    if settings.transient_model == "averaged":
        rem = terms.remainder(wheel, phi=phi, t0=t0, t1=t0 + ASSESSMENT_WINDOW)
    else:  # the stuck start's error (the predictor's, on the terms) decayed
        with np.errstate(over="ignore"):
            decay = np.exp(np.minimum(sig, 0.0) * t0)
        rem = {name: np.where(stable, float(terms.start.get(name, 0.0)) * decay, np.inf)
               for name in terms.outputs}
    for name, per in terms.outputs.items():
        fast = per[:, None] * amps[None, :]
        trans[name] = np.where(pre | slides, rem[name], trans[name])
        out[name] = np.where(pre, fast, out[name])
        if name == "cross_elevation_error":
            out["dither_leakage"] = np.where(pre, fast, out["dither_leakage"])
            out["harmonic_leakage"] = np.where(pre, 0.0, out["harmonic_leakage"])
            out["residual"] = np.where(pre, 0.0, out["residual"])
    out["a"] = np.where(pre, lin, out["a"])
    out["k"] = np.where(pre, 0.0, out["k"])
    out["valid"] = np.where(pre, True, out["valid"])
    return np.where(pre | slides, sig, decay_rate), pre


@keywords
def constraints(pred, *, one, row: int, col: int, cons: list, quench) -> list:
    """A chosen dither's constraints with a LuGre contact: where the dither does not
    slide it, the Karnopp wheel's ``breakaway``, ``linear_band``, ``quench`` and
    ``settling`` replaced by the ``presliding`` bound, the presliding quench and the
    settling of the contact's smooth image; where it slides it, ``settling`` that of
    the smooth image at the wheel's amplitude (``cons`` unchanged without the
    presliding prediction).

    Parameters
    ----------
    pred : toolkit.design.predictor.DitherPredictor
        The predictor the dither was chosen with.
    one : toolkit.design.predictor.Evaluation
        The prediction at the chosen dither.
    row, col : int
        The chosen point in ``one``.
    cons : list of toolkit.design.results.Constraint
        The constraints of the Karnopp prediction.
    quench : float or None
        The design's (presliding) quench amplitude, rad/s.
    """
    from toolkit.design.results import Constraint

    f0 = float(one.frequencies[row])
    eng = pred.at_frequencies([f0]).engine
    terms = presliding_terms(eng, pred.settings, Ts=pred.Ts)
    if terms is None:
        return cons
    d0 = float(one.amplitudes[col])
    wheel = float(terms.wheel[0]) * d0
    slide = float(terms.sliding[0])
    if wheel > slide or float(one.viscous_gain[row, col]) != 0.0:
        # a dither that slides the contact: its slow loop is the smooth image's
        a = float(terms.sliding_wheel([d0])[0, 0])
        sig = float(maxwell_decay(eng.loop, terms.law, Ts=terms.Ts, wheel=[a],
                                  phi=terms.phi([a]))[0])
        return [c if c.name != "settling" else Constraint(
            "settling", sig, 0.0, "<", bool(sig < 0.0),
            f"slowest pole of the averaged loop with the LuGre contact's smooth image at "
            f"the wheel dither amplitude {a:.4g} rad/s (the bristle spring in series "
            f"with a damper pi Ts / (2 |V|)), real part in 1/s", "1/s") for c in cons]
    sig = float(terms.decay([d0])[0, 0])
    q = math.inf if quench is None else quench
    new = [c for c in cons if c.name not in ("breakaway", "linear_band", "settling",
                                                "quench")]
    new[:0] = [
        Constraint("presliding", wheel, slide, "<=", True,
                   f"wheel dither amplitude of the contact's spring-damper (rad/s) against "
                   f"2 pi f Ts / sigma0 at {f0:.4g} Hz, where the bristles' deflection "
                   f"reaches the breakaway deflection: the dither does not slide the LuGre "
                   f"contact", "rad/s"),
        Constraint("quench", d0, q, ">=", bool(d0 >= q * (1 - 1e-12)),
                   f"commanded amplitude (rad/s) against the presliding quench at {f0:.4g}"
                   f" Hz, the smallest whose averaged loop with the contact's smooth image "
                   f"(the bristle spring in series with a damper pi Ts / (2 |V|)) is "
                   f"stable", "rad/s"),
        Constraint("settling", sig, 0.0, "<", bool(sig < 0.0),
                   f"slowest pole of the averaged loop with the contact's smooth image, "
                   f"real part in 1/s; the stuck start's error decays with it from "
                   f"{pred.settings.transient_time:g} s on", "1/s")]
    return new
