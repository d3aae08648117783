"""The linear prediction of dithers on one axis at one tracking rate
(:class:`DitherPredictor`), its grid of predictions and constraint regions
(:class:`Evaluation`), and the axis's structural mode and the dither's delivery that
the frequency constraints use.

The method is in the Notes of :func:`toolkit.design.selection.select_dither`.
"""

from __future__ import annotations

import copy
import math
import numbers
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from toolkit.analysis.limitcycle import check_friction_resolved
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.core.threads import single_blas
from toolkit.design import held, presliding
from toolkit.design.engine import PredictionEngine
from toolkit.design.presliding import presliding_terms
from toolkit.design.settings import ASSESSMENT_WINDOW, DesignSettings, with_options
from toolkit.friction.waveforms import PERIODIC_WAVEFORMS
from toolkit.linear.averaged import LinearLoop, as_loop, coulomb_torque, exogenous_vector
from toolkit.linear.plant import plant_of

__all__ = ["Evaluation", "DitherPredictor", "structural_mode_frequency", "delivery",
           "friction_of", "MIN_FREQUENCY"]


@keywords
@dataclass(frozen=True, repr=False)
class Evaluation(_summary.Summary):
    """Predictions and constraint regions of dithers on a (frequency, amplitude) grid.

    Returned by :meth:`DitherPredictor.evaluate`; every array has the shape
    ``(frequencies.size, amplitudes.size)`` unless stated, and is read-only.

    Parameters
    ----------
    amplitudes, frequencies, cross_elevation_error, elevation_error, wheel_amplitude
        The attributes of the same names.
    slow_rate, viscous_gain, predicted, dither_leakage, harmonic_leakage, residual
        The attributes of the same names.
    transient, breakaway, band_ratio, decay, delivery, masks, feasible
        The attributes of the same names.

    Attributes
    ----------
    amplitudes : numpy.ndarray
        Commanded dither amplitudes, rad/s, shape (na,).
    frequencies : numpy.ndarray
        Dither frequencies, Hz, shape (nf,).
    cross_elevation_error : numpy.ndarray
        Predicted maximum cross-elevation error, rad (leakage, offset and the decayed
        start-up error).
    elevation_error : numpy.ndarray or None
        The same for the elevation error, rad (None without that output).
    wheel_amplitude : numpy.ndarray
        Fundamental of the wheel's dither motion, rad/s.
    slow_rate : numpy.ndarray
        Slow wheel rate of the averaged system, rad/s.
    viscous_gain : numpy.ndarray
        Slope of the smooth image at the slow rate, N m s/rad.
    predicted : numpy.ndarray of bool
        Where the prediction applies (the dither reverses the wheel).
    dither_leakage, harmonic_leakage, residual, transient : numpy.ndarray
        Parts of the cross-elevation prediction, rad (see :class:`DitherDesign`).
    breakaway : numpy.ndarray
        Torque at the wheel's reversal, N m (the breakaway constraint's value).
    band_ratio : numpy.ndarray
        Slow over dither wheel rate (the linear-band constraint's value).
    decay : numpy.ndarray
        Slowest real part of the averaged loop's poles, 1/s.
    delivery : numpy.ndarray
        Roll-off of the dither's delivery per frequency, shape (nf,).
    masks : dict of str to numpy.ndarray of bool
        Each constraint's region (``valid`` is ``predicted``).
    feasible : numpy.ndarray of bool
        Where every constraint holds.
    """

    amplitudes: np.ndarray
    frequencies: np.ndarray
    cross_elevation_error: np.ndarray
    elevation_error: np.ndarray | None
    wheel_amplitude: np.ndarray
    slow_rate: np.ndarray
    viscous_gain: np.ndarray
    predicted: np.ndarray
    dither_leakage: np.ndarray
    harmonic_leakage: np.ndarray
    residual: np.ndarray
    transient: np.ndarray
    breakaway: np.ndarray
    band_ratio: np.ndarray
    decay: np.ndarray
    delivery: np.ndarray
    masks: dict
    feasible: np.ndarray

    def _summary(self):
        feas = np.asarray(self.feasible)
        best = (float(np.min(self.cross_elevation_error[feas])) if feas.any() else None)
        return (f"Evaluation: {self.frequencies.size} x {self.amplitudes.size} (frequency x "
                f"amplitude) grid", [
                    ("amplitudes", self.amplitudes, "deg/s"),
                    ("frequencies", self.frequencies, "Hz"),
                    ("predicted points", int(np.count_nonzero(self.predicted)), ""),
                    ("feasible points", int(np.count_nonzero(feas)), ""),
                    ("least feasible max |cross-el|", best, "mdeg"),
                    ("constraints", tuple(self.masks), "")])


def _read_only(x):
    """A read-only copy-free view of an array (None passes)."""
    if x is None:
        return None
    view = np.asarray(x).view()
    view.flags.writeable = False
    return view


@keywords
class DitherPredictor:
    """The linear prediction of dithers on one axis at one tracking rate.

    Built once (the loop's frequency responses at the candidate frequencies and their
    odd harmonics, the start-up error, the delivery), then :meth:`evaluate` gives the
    predicted errors and every constraint's region for any amplitudes, and changes
    nothing: the same predictor serves :func:`~toolkit.design.selection.select_dither`,
    :func:`~toolkit.design.selection.design_chart` and
    :func:`toolkit.design.validation.validate`.

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        As for :func:`~toolkit.design.selection.select_dither`.
    friction : Karnopp, optional
        Friction law (N m); default the model's.
    rate : float
        Tracking rate, rad/s (keyword-only, as every parameter after ``friction``).
    settings : DesignSettings, optional
        The design's options; default ``DesignSettings()``.

    Attributes
    ----------
    settings : DesignSettings
    engine : PredictionEngine
        The loop's frequency responses at ``frequencies`` and the vectorised
        predictions.
    frequencies : numpy.ndarray
        The candidate frequencies, Hz (``settings.frequencies``, or the default grid).
    mode_frequency : float
        Highest significant structural mode, Hz (:func:`structural_mode_frequency`).
    mode_source : str
        Where it was read from.
    sample_rate : float or None
        Controller sample rate, Hz.
    rate : float or None
        Tracking rate, rad/s.
    start_error : dict of str to float
        Start-up error per pointing output, rad (see ``DesignSettings.start_error``).
    delivery : numpy.ndarray
        Delivery at each candidate frequency (:func:`delivery`).
    torque_required : float
        Torque that reverses an inertial wheel without sticking, N m.
    band : float
        Largest slow-to-dither wheel-rate ratio of the smooth image's 5 % linear band.
    inertia : float or None
        Instantaneous inertia at the friction point, kg m^2 (None when the friction does
        not act directly on the velocity).

    Examples
    --------
    >>> from toolkit.design.selection import DesignSettings, DitherPredictor
    >>> from toolkit.models.telescope import gbt
    >>> from toolkit.core.units import DEG, MDEG
    >>> p = DitherPredictor(gbt(), rate=0.3 * MDEG, settings=DesignSettings(margin=2.0))
    >>> ev = p.evaluate([0.3 * DEG, 0.8 * DEG], 30.0)  # one frequency, two amplitudes
    >>> ev.cross_elevation_error.shape, ev.feasible.tolist()
    ((1, 2), [[False, True]])
    >>> f"{ev.cross_elevation_error[0, 1] / MDEG:.2g} mdeg"
    '0.2 mdeg'

    See Also
    --------
    toolkit.design.selection.select_dither : the design made with it.
    toolkit.design.selection.design_chart : its predictions over a grid, as a chart.
    """

    @single_blas
    def __init__(self, model_or_plant, friction=None, *, rate=None,
                 settings: DesignSettings | None = None):
        settings = with_options(settings)
        loop, friction, Tc, Ts, u = _resolve(model_or_plant, friction, rate)
        self.settings = settings
        self.loop, self.friction, self.Tc, self.Ts, self.u = loop, friction, Tc, Ts, u
        self.rate = None if rate is None else float(rate)
        self.sample_rate = _sample_rate(model_or_plant, settings.sample_rate)
        self.mode_frequency, self.mode_source = structural_mode_frequency(model_or_plant)
        sr, spp = self.sample_rate, settings.samples_per_period
        #: the sampling rule: "held" (a sampled controller: the held waveform's delivery,
        #: :mod:`toolkit.design.held`), "samples" (samples per period) or None
        self.sampling_rule = None if sr is None else (
            "held" if held.uses_held_rule(model_or_plant, settings.sample_rate) else "samples")
        self._held_model = model_or_plant if self.sampling_rule == "held" else None
        self._shares = {}  # image share by (waveform, frequencies), shared by copies
        #: the sampling constraint's highest frequency, Hz (None without a sample rate)
        self.sampling_limit = None if sr is None else (
            held.held_limit(model_or_plant, max(self.f_struct, 1e-3))
            if self.sampling_rule == "held" else sr / spp)
        self.frequencies = _frequency_grid(
            settings.frequencies, max(self.f_struct, 1e-3), self.sampling_limit, self.nyquist)
        self.engine = PredictionEngine(loop, Tc=Tc, Ts=Ts, u=u, frequencies=self.frequencies,
                                       waveform=settings.waveform,
                                       quench_rule=settings.quench_rule)
        self.start_error = _start_error(self.engine, settings.start_error)
        self.delivery = delivery(loop, frequencies=self.frequencies, f_struct=self.f_struct)
        self.torque_required = self.engine.torque_required
        self.band = self.engine.band
        self.inertia = self.engine.inertia

    def with_waveform(self, waveform: str) -> DitherPredictor:
        """The same predictor for another periodic waveform (``"sine"``,
        ``"triangle"``, ``"square"``): the loop's frequency responses, the start-up error
        and the delivery do not depend on it and are shared; only the waveform's
        harmonic coefficients change.

        Parameters
        ----------
        waveform : {"sine", "triangle", "square"}
            The other waveform.
        """
        if waveform not in PERIODIC_WAVEFORMS:
            raise check.ParameterError(
                "waveform", f"waveform must be one of {', '.join(PERIODIC_WAVEFORMS)}, got "
                            f"{waveform!r}")
        new = copy.copy(self)
        new.settings = replace(self.settings, waveform=waveform)
        new.engine = self.engine.with_waveform(waveform)
        return new

    def with_friction(self, friction) -> DitherPredictor:
        """The same predictor for another friction law of the same axis (a corner of its
        friction's range, :mod:`toolkit.design.robust`): the loop's frequency responses
        and the delivery are shared; the friction levels, the start-up error and the
        quench amplitudes are the law's.

        Parameters
        ----------
        friction : Karnopp, Stribeck or LuGre
            The law (its ``Tc`` and ``Ts`` are what the prediction reads).
        """
        Tc, Ts = coulomb_torque(friction)
        new = copy.copy(self)
        new.friction, new.Tc, new.Ts = friction, Tc, Ts
        new.engine = self.engine.with_friction(Tc=Tc, Ts=Ts)
        new.start_error = _start_error(new.engine, self.settings.start_error)
        new.torque_required = new.engine.torque_required
        return new

    def __repr__(self) -> str:
        rate = ("no rate" if self.rate is None
                else f"rate {_summary.show(self.rate, unit='mdeg/s')} mdeg/s")
        return (f"DitherPredictor({self.settings.waveform}, {rate}, "
                f"{self.frequencies.size} candidate frequencies "
                f"{self.frequencies[0]:.4g}-{self.frequencies[-1]:.4g} Hz)")

    @property
    def f_struct(self) -> float:
        """The structure constraint's lowest frequency, Hz: ``min_mode_ratio`` times
        the highest significant structural mode."""
        return self.settings.min_mode_ratio * self.mode_frequency

    @property
    def nyquist(self) -> float | None:
        """Half the controller's sample rate, Hz (None without one)."""
        return None if self.sample_rate is None else self.sample_rate / 2.0

    def image_share(self, frequencies=None, *, waveform: str | None = None) -> np.ndarray:
        """The held waveform's image share at the wheel
        (:func:`toolkit.design.held.image_share`); NaN without the held rule.

        Parameters
        ----------
        frequencies : array_like, optional
            Dither frequencies, Hz; default the candidates.
        waveform : str, optional
            Default the settings' waveform.
        """
        f = self.frequencies if frequencies is None else np.atleast_1d(
            np.asarray(frequencies, dtype=float))
        waveform = self.settings.waveform if waveform is None else waveform
        if self.sampling_rule != "held":
            return np.full(f.size, np.nan)
        key = (waveform, f.tobytes())
        if key not in self._shares:
            self._shares[key] = held.image_share(self._held_model, f, waveform=waveform)
        return self._shares[key]

    def breakaway_amplitudes(self) -> np.ndarray:
        """Commanded amplitude, rad/s, whose held-wheel torque reaches the reversal
        torque, at each candidate frequency: where the candidate amplitudes start."""
        return self.torque_required / self.engine.blocked_torque_per_unit()

    def contact_ratio(self, frequencies=None) -> np.ndarray:
        """The LuGre contact's share of the held-wheel torque at each frequency (ones
        without a LuGre ``settings.law`` or with ``settings.lugre_contact`` off).

        A held Karnopp wheel takes the whole torque that the dither applies to it
        (``|H_dv / H_fv|`` per unit amplitude). A LuGre contact below breakaway is the
        spring-damper ``Z = sigma0 / (j w) + sigma1 + sigma2`` (its bristles, linearised
        about rest); against the axis's mobility at the wheel ``H_fv`` it takes the share
        ``r = |Z H_fv / (1 + Z H_fv)|`` (at most 1). On the two LuGre axes of
        docs/guide/design-accuracy.md the knee of the simulated error curve lay at r
        times the Karnopp quench amplitude at the frequency studied (r = 0.149 at 18 Hz
        on one, 0.923 at 20 Hz on the other); with ``lugre_contact=True`` the design's
        quench, breakaway bound and sliding check are scaled by it (measured there: one
        axis within the target, the other not, so it is off by default). Modelling
        assumptions: the contact linearised about rest (no sliding), the bristle
        parameters the law's (assumed: :func:`toolkit.friction.laws.lugre_gbt_like`),
        the share capped at 1.

        Parameters
        ----------
        frequencies : array_like, optional
            Hz; default the predictor's candidates.
        """
        engine = self.engine if frequencies is None else self._at(frequencies)[0]
        return _contact_ratio(engine, self.settings)

    def slowest_decay(self, k) -> np.ndarray:
        """Slowest pole (1/s) of the averaged loop for each viscous gain ``k``
        (N m s/rad) that the outputs see.

        Parameters
        ----------
        k : float or array_like
            Viscous gains, N m s/rad.
        """
        return self.engine.slowest_decay(k)

    def recorded(self) -> dict:
        """What a design made with this predictor records of its settings: the
        ``settings``, ``mode_frequency`` and ``sample_rate`` fields of
        :class:`~toolkit.design.results.DitherDesign`."""
        return {"settings": self.settings, "mode_frequency": self.mode_frequency,
                "sample_rate": self.sample_rate, "error_output": self.loop.error_output}

    def at_frequencies(self, frequencies) -> DitherPredictor:
        """The same predictor with ``frequencies`` (Hz, below the controller's Nyquist
        frequency) as its candidates: the loop's responses there are evaluated once, for
        every :meth:`evaluate` of the copy (the design's refinement at one frequency).

        Parameters
        ----------
        frequencies : array_like
            The candidate frequencies, Hz.
        """
        new = copy.copy(self)
        new.engine, new.delivery = self._at(frequencies)
        new.frequencies = new.engine.f
        return new

    @single_blas
    def evaluate(self, amplitudes, frequencies=None, *, exact_decay: bool = False,
                 feasible_only: bool = False) -> Evaluation:
        """Predictions and constraint regions on the grid ``frequencies x amplitudes``.

        Parameters
        ----------
        amplitudes : float or array_like
            Commanded dither amplitudes, rad/s, > 0.
        frequencies : float or array_like, optional
            Dither frequencies, Hz, below the controller's Nyquist frequency (sorted);
            default the predictor's candidates.
        exact_decay : bool
            The averaged loop's poles for every grid point (few amplitudes) instead of
            an interpolation through 24 gains spanning the grid.
        feasible_only : bool
            Without an error budget: the output waves only where every constraint holds,
            the errors (and their parts) NaN elsewhere; the regions are the same. What
            a search for the best feasible dither needs, at less cost. With a budget the
            errors are needed everywhere and the whole grid is computed.

        Returns
        -------
        Evaluation

        See Also
        --------
        at_frequencies : the predictor at other candidate frequencies.
        """
        amps = check.finite_array("amplitudes", amplitudes, positive_=True).ravel()
        engine, deliv = self._at(frequencies)
        return self._grid(engine, deliv, amps, exact_decay, feasible_only)

    def _at(self, frequencies):
        """The engine and delivery at ``frequencies`` (None: the candidates')."""
        if frequencies is None:
            return self.engine, self.delivery
        f = _frequency_grid(np.atleast_1d(frequencies), None, None, self.nyquist)
        engine = PredictionEngine(self.loop, Tc=self.Tc, Ts=self.Ts, u=self.u, frequencies=f,
                                  waveform=self.settings.waveform,
                                  quench_rule=self.settings.quench_rule)
        return engine, delivery(self.loop, frequencies=f, f_struct=self.f_struct)

    def _grid(self, engine, deliv, amps, exact_decay, feasible_only) -> Evaluation:
        """:meth:`evaluate` with the engine and delivery of :meth:`_at`."""
        s = self.settings
        f = engine.f[:, None]
        # the wheel's balance, then every constraint but the budget, then the waves
        out = engine.balance(amps)
        shape = out["a"].shape
        share = _contact_ratio(engine, s)[:, None]  # ones but for a LuGre contact
        masks = {
            "valid": out["valid"],
            "breakaway": out["breakaway"] >= s.margin * engine.breakaway_bounds()[:, None] * share,
            "quench": amps[None, :] >= s.quench_margin * (
                engine.quench_amplitudes()[:, None] * share),
            "linear_band": out["band_ratio"] <= self.band,
            "structure": np.broadcast_to(f >= self.f_struct, shape),
        }
        if exact_decay:
            kk = out["k"]
            decay_rate = np.where(kk != 0, engine.slowest_decay(kk.ravel()).reshape(kk.shape),
                                  np.inf)
        else:
            decay_rate = engine.decay_on_grid(out["k"])
        masks["settling"] = decay_rate < 0.0
        masks["delivery"] = np.broadcast_to(deliv[:, None] >= s.min_delivery, shape)
        if s.max_amplitude is not None:
            masks["drive"] = np.broadcast_to(amps[None, :] <= s.max_amplitude, shape)
        if self.sampling_rule == "held":
            masks["sampling"] = np.broadcast_to(
                self.image_share(engine.f, waveform=engine.waveform)[:, None]
                <= held.MAX_IMAGE_SHARE, shape)
        elif self.sample_rate is not None:
            masks["sampling"] = np.broadcast_to(
                self.sample_rate / f >= s.samples_per_period, shape)
        where = None
        if feasible_only and s.budget is None:
            where = np.ones(shape, dtype=bool)
            for m in masks.values():
                where &= m
        engine.waves(out, amps, where)
        start = self.start_error
        with np.errstate(over="ignore"):
            decay = np.exp(np.minimum(decay_rate, 0.0) * s.transient_time)
        # the start-up remainder in the window: the stuck start's error decayed with
        # the slowest pole ("breakaway"), or the averaged loop's own start from rest
        trans = {name: start[name] * decay for name in engine.outs[1:]}
        if s.transient_model == "averaged":
            t0, t1 = s.transient_time, s.transient_time + ASSESSMENT_WINDOW
            if exact_decay:
                kk = out["k"]
                pk = np.full(kk.shape + (len(engine.outs) - 1,), np.nan)
                nz = kk != 0
                if np.any(nz):
                    pk[nz] = engine.start_transient(kk[nz], t0=t0, t1=t1)
            else:
                pk = engine.transient_on_grid(out["k"], t0=t0, t1=t1)
            for j, name in enumerate(engine.outs[1:]):
                # no slow loop (the wheel does not reverse): the stuck start's error
                # or a slow loop that does not settle (inf): the stuck start's error
                trans[name] = np.where(np.isfinite(pk[..., j]), pk[..., j], trans[name])
        terms = presliding_terms(engine, s, Ts=self.Ts, start=start)  # a LuGre contact's
        if terms is not None:
            decay_rate, _ = presliding.apply(terms, out=out, masks=masks, trans=trans,
                                             decay_rate=decay_rate, amps=amps, settings=s)
        errors = {name: out[name] + trans[name] for name in engine.outs[1:]}
        if s.budget is not None:
            b = errors["cross_elevation_error"] <= s.budget
            if "elevation_error" in errors:
                b &= errors["elevation_error"] <= s.budget
            masks["budget"] = b
        feas = np.ones(shape, dtype=bool)
        for m in masks.values():
            feas &= m
        ro = _read_only
        return Evaluation(
            amplitudes=ro(amps), frequencies=ro(engine.f),
            cross_elevation_error=ro(errors["cross_elevation_error"]),
            elevation_error=ro(errors.get("elevation_error")),
            wheel_amplitude=ro(out["a"]), slow_rate=ro(out["v_s"]),
            viscous_gain=ro(out["k"]), predicted=ro(out["valid"]),
            dither_leakage=ro(out["dither_leakage"]),
            harmonic_leakage=ro(out["harmonic_leakage"]), residual=ro(out["residual"]),
            transient=ro(trans[engine.outs[1]]),  # of the error output
            breakaway=ro(out["breakaway"]), band_ratio=ro(out["band_ratio"]),
            decay=ro(decay_rate), delivery=ro(deliv),
            masks=MappingProxyType({k: ro(v) for k, v in masks.items()}),
            feasible=ro(feas))


def _contact_ratio(engine: PredictionEngine, settings: DesignSettings) -> np.ndarray:
    """:meth:`DitherPredictor.contact_ratio` of ``engine``'s frequencies."""
    law = settings.law
    if not settings.lugre_contact or law is None or not hasattr(law, "sigma0"):
        return np.ones(engine.f.size)
    w = 2.0 * math.pi * engine.f
    z = law.sigma0 / (1j * w) + law.sigma1 + law.sigma2
    zh = z * engine.h_fv
    return np.minimum(np.abs(zh / (1.0 + zh)), 1.0)


@keywords
def structural_mode_frequency(model_or_plant, *, significance: float = 0.05
                              ) -> tuple[float, str]:
    """Highest significant structural mode, Hz, and where it was read from.

    A model with a ``params`` mapping holding ``mode_frequency`` (the GBT model) gives
    its highest listed structural mode. For a bare plant, the lightly damped poles
    (damping ratio < 0.2) of the friction-free loop are ranked by their peak contribution
    to the pointing outputs from the friction torque (modal residue / ``|Re pole|``), and
    the highest frequency whose contribution is at least ``significance`` times the
    largest counts.

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        The axis (a model, or a plant following the plant convention).
    significance : float
        Smallest peak contribution of a mode, relative to the largest, that counts (bare
        plants only).

    Returns
    -------
    frequency : float
        The mode's frequency, Hz (0 when the loop has no lightly damped pole).
    source : str
        Where it was read from, in words.

    See Also
    --------
    DitherPredictor : its structure constraint, ``f0 >= min_mode_ratio`` x this mode.
    """
    params = getattr(model_or_plant, "params", None)
    if params is not None and "mode_frequency" in params:
        val = params["mode_frequency"]
        val = getattr(val, "value", val)
        f = float(np.max(np.atleast_1d(val)))
        return f, "the model's structural modes (params['mode_frequency'])"
    loop = as_loop(model_or_plant)
    lam, V = np.linalg.eig(loop.A)
    outs = [loop.outputs.index(o) for o in ("cross_elevation_error", "elevation_error")
            if o in loop.outputs] or [loop.o_v]
    W = np.linalg.solve(V, loop.B[:, [loop.i_f]])[:, 0]
    zeta = -lam.real / np.maximum(np.abs(lam), 1e-300)
    peak = (np.abs(loop.C[outs] @ V).max(axis=0) * np.abs(W)
            / np.maximum(np.abs(lam.real), 1e-300))
    sel = (lam.imag > 0) & (zeta < 0.2)
    if not np.any(sel):
        return 0.0, "no lightly damped pole in the loop"
    top = peak[sel].max()
    keep = sel & (peak >= significance * top)
    return float(np.abs(lam[keep]).max() / (2 * math.pi)), (
        "lightly damped loop poles seen by the pointing outputs")


@keywords
def delivery(loop: LinearLoop, *, frequencies, f_struct: float, points: int = 400
             ) -> np.ndarray:
    """Roll-off of the dither's delivery to the wheel, per candidate frequency.

    ``|H_dv(j w0)| / max |H_dv(j w)|`` for ``w`` from ``2 pi f_struct`` up to ``w0``
    (1 at and below ``f_struct``), on a fine log grid.

    Parameters
    ----------
    loop : LinearLoop
        The friction-free loop (:func:`toolkit.linear.averaged.as_loop`).
    frequencies : array_like
        Candidate dither frequencies, Hz.
    f_struct : float
        The structure constraint's lowest frequency, Hz.
    points : int
        Points of the fine log grid from ``f_struct`` to the highest candidate.

    Returns
    -------
    numpy.ndarray
        The delivery at each of ``frequencies``, in [0, 1].

    Notes
    -----
    Computed once per loop, frequencies, ``f_struct`` and ``points`` (kept in
    ``loop.memo``; each call returns its own copy): the design asks for the same
    roll-off again and again (every friction case of a robust design at the chosen
    frequency, each refinement there), and the friction-free loop's responses it reads
    depend on nothing else. Below 32 states the scan is a dense solve at each of its
    400-odd frequencies, which the loop does not keep.

    See Also
    --------
    DitherPredictor : its delivery constraint, ``delivery >= min_delivery``.
    """
    f = np.asarray(frequencies, dtype=float)
    memo = loop.memo.setdefault("delivery", {})
    key = (f.shape, f.tobytes(), float(f_struct), int(points))
    if key not in memo:
        memo[key] = _delivery(loop, f, f_struct, points)
    return memo[key].copy()


def _delivery(loop: LinearLoop, f: np.ndarray, f_struct: float, points: int) -> np.ndarray:
    """:func:`delivery` computed (``f`` the candidates as a float array, Hz)."""
    lo = max(f_struct, 1e-3)
    top = max(f.max(), lo)
    fine = np.unique(np.concatenate([np.geomspace(lo, top, points), f[f >= lo]]))
    h = np.abs(loop.freqresp(2 * math.pi * fine, ["dither"], ["velocity"])[:, 0, 0])
    run = np.maximum.accumulate(h)
    ref = np.interp(f, fine, run, left=h[0], right=run[-1])
    # the candidates above f_struct are points of the fine grid: their responses are
    # the scan's (no solve of their own); at and below it the delivery is 1
    at = dict(zip(fine.tolist(), h.tolist(), strict=True))
    h0 = np.array([at.get(x, 1.0) for x in f.tolist()])
    return np.where(f <= lo, 1.0, h0 / np.maximum(ref, 1e-300))


def _sample_rate(model_or_plant, sample_rate):
    if sample_rate is not None:
        return check.positive("sample_rate", sample_rate)
    sr = getattr(model_or_plant, "sample_rate", None)
    return None if sr is None else check.positive("sample_rate", sr)


@keywords
def friction_of(model_or_plant, friction=None):
    """The friction law a design of ``model_or_plant`` uses: ``friction``, or the
    model's (None for a bare plant without one).

    The friction is the one positional argument after the system; a number or a
    :class:`~toolkit.design.settings.DesignSettings` there is a call that meant
    ``rate=`` or ``settings=``, refused with a
    :class:`~toolkit.errors.ParameterTypeError` that says to pass it by name.

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        The axis.
    friction : Karnopp, Stribeck or LuGre, optional
        The friction law given by the caller.

    Returns
    -------
    law or None

    See Also
    --------
    DitherPredictor, toolkit.design.selection.select_dither
    """
    if isinstance(friction, numbers.Real | np.ndarray) and not isinstance(friction, bool):
        raise check.ParameterTypeError(
            "friction", f"friction (the argument after the model) must be a friction law, "
                        f"got the number {friction!r}; a tracking rate is passed by name: "
                        f"rate={friction!r}")
    if isinstance(friction, DesignSettings):
        raise check.ParameterTypeError(
            "friction", "friction (the argument after the model) must be a friction law, "
                        "got a DesignSettings; pass it by name: settings=...")
    return getattr(model_or_plant, "friction", None) if friction is None else friction


def _resolve(model_or_plant, friction, rate):
    loop = as_loop(model_or_plant, name="model_or_plant")
    friction = friction_of(model_or_plant, friction)
    if friction is None:
        raise check.ParameterError(
            "friction", "friction must be given (a Karnopp law) for a bare plant")
    Tc, Ts = coulomb_torque(friction)
    if "dither" not in loop.inputs:
        raise check.ParameterError(
            "model_or_plant", f"model_or_plant must have an input named 'dither', got inputs "
                              f"{list(loop.inputs)}")
    if loop.error_output is None:
        raise check.ParameterError(
            "model_or_plant", f"model_or_plant must have an output named 'cross_elevation_error' "
                              f"or 'elevation_error' (rad), got outputs {list(loop.outputs)}")
    if rate is None and "rate" in loop.inputs:
        raise check.ParameterError("rate", "rate must be given (tracking rate, rad/s, > 0)")
    u = exogenous_vector(loop, rate=rate)
    if rate is not None:
        _check_rate_resolves_friction(model_or_plant, friction, rate)
    return loop, friction, Tc, Ts, u


def _check_rate_resolves_friction(model_or_plant, friction, rate) -> None:
    """The limit-cycle predictor's rule: a rate whose drive of the loop swamps the
    friction in rounding (about 1e6 times any slew rate) is refused, naming ``rate``."""
    plant = plant_of(model_or_plant)
    try:
        check_friction_resolved(plant, friction, inputs={"rate": rate})
    except check.ParameterError as exc:
        if exc.parameter == "inputs['rate']":
            raise check.ParameterError("rate", str(exc).replace("inputs['rate']", "rate")) \
                from None
        # a plant outside the exact method's convention: the design's own checks decide


#: lowest dither frequency a design accepts, Hz: a period of 11.6 days, far below any
#: servo dynamics (assumed); lower ones make the loop's responses at the dither
#: frequency round to their DC values (zero for a loop with integral action), 0 / 0
MIN_FREQUENCY = 1e-6


def _frequency_grid(frequencies, f_lo, f_hi, nyquist):
    if frequencies is not None:
        f = check.finite_array("frequencies", frequencies, positive_=True).ravel()
        if f.size == 0:
            raise check.ParameterError("frequencies", "frequencies must not be empty")
        if np.any(f < MIN_FREQUENCY):
            raise check.ParameterError(
                "frequencies", f"frequency {f.min():g} Hz is below {MIN_FREQUENCY:g} Hz "
                               f"(a period of {1 / MIN_FREQUENCY / 86400:.3g} days), where "
                               f"no dither acts; allowed: >= {MIN_FREQUENCY:g} Hz")
        if nyquist is not None and np.any(f >= nyquist):
            raise check.ParameterError(
                "frequency", f"frequency {f.max():g} Hz is at or above the controller's "
                             f"Nyquist frequency {nyquist:g} Hz; allowed: below it")
        return np.unique(f)
    hi = f_hi if f_hi is not None else 10.0 * f_lo
    if hi <= f_lo:
        hi = 2.0 * f_lo
    return np.geomspace(f_lo, hi, 25)


def _start_error(pred: PredictionEngine, given) -> dict:
    """Start-up error per pointing output, rad: the first breakaway from rest, or
    scaled so that its cross-elevation part is the ``given`` value."""
    first = pred.first_breakaway_error(pred.outs[1:])[1]
    if given is None:
        return first
    ref = first.get(pred.outs[1], 0.0)  # the error output
    if ref > 0.0:
        return {k: v * given / ref for k, v in first.items()}
    return {k: given for k in first}

