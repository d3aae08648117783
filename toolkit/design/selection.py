"""Choose a dither (amplitude, frequency, waveform) from linear analysis, without a sweep.

The paper chose its 0.18 deg/s, 30 Hz dither by sweeping nonlinear simulations (its Fig.
8). This module predicts the same choice from the linear loop: the wheel's dither motion
by harmonic balance with the friction's describing function (:mod:`toolkit.linear.averaged`),
the slow motion from the averaged system of eq. 15, and the pointing error that the
dither leaves behind: the dither's own leakage through the loop plus the friction's
harmonics at the dither frequency. The amplitude and frequency minimise the predicted
maximum cross-elevation error subject to the constraints of continuous motion, the
smooth image's linear band, the structure, the drives and the controller's sampling.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 8 (dither), eq. 12-15 (smooth image, averaged system), section
   IV (choice of 30 Hz above the structure, and of 0.18 deg/s by the Fig. 8 sweep).
.. [2] J. P. Den Hartog, "Forced vibrations with combined Coulomb and viscous
   friction", Trans. ASME 53 (1931) 107-115: steady non-stop motion of a mass under a
   harmonic force and dry friction.
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.threads import single_blas
from toolkit.core.units import counted
from toolkit.friction.waveforms import PERIODIC_WAVEFORMS
from toolkit.linear.averaged import (
    WAVEFORMS,
    LinearLoop,
    as_loop,
    averaged_system,
    coulomb_torque,
    exogenous_vector,
)
from toolkit.simulation.protocol import PAPER_RUN

#: odd harmonics of the dither frequency carried in the leakage prediction
HARMONICS = np.arange(1, 16, 2)
#: phase samples per dither period for the maximum of the periodic error
N_PHASE = 128


#: Default design margin: the factor on the breakaway bound that a chosen dither must
#: meet (``DesignSettings.margin``, ``dither select --margin``). The bound
#: ``sqrt(Ts^2 + (pi Tc/2)^2)`` comes from a one-harmonic (describing-function) wheel
#: motion, an approximation; 1.5 keeps the choice a clear step inside it. Assumed, not
#: calibrated.
MARGIN = 1.5


@dataclass(frozen=True)
class DesignSettings:
    """Every option of the dither design, each with its default, checked when made.

    :func:`select_dither`, :func:`design_chart`, :class:`DitherPredictor` and
    :func:`toolkit.design.validation.validate` (through ``DitherDesign.settings``) read them from
    here; ``select_dither(..., margin=2.0)`` is ``select_dither(...,
    settings=DesignSettings(margin=2.0))``. A bad field raises
    :class:`~toolkit.errors.ParameterError` naming it (``.parameter`` is the field's
    name). Derive a variant with :func:`dataclasses.replace`.

    Parameters
    ----------
    waveform : {"sine", "triangle", "square"}
        Dither waveform (``"gaussian"`` only with ``choose_waveform``).
    frequencies : array_like, optional
        Candidate frequencies, Hz, > 0 (stored as a tuple). Default: 25 log-spaced from
        ``min_mode_ratio`` times the highest structural mode to ``sample_rate /
        samples_per_period``.
    amplitudes : array_like, optional
        Candidate commanded amplitudes, rad/s, > 0 (stored as a tuple). Default: a log
        grid from half the smallest breakaway amplitude to 30 times the largest, refined
        at the chosen frequency.
    budget : float, optional
        Pointing budget, rad, > 0: the predicted maximum cross-elevation and elevation
        errors must not exceed it.
    min_mode_ratio : float
        Dither frequency over the highest significant structural mode, >= 1 (default 3,
        assumed; the paper: 30 Hz against "no significant dynamics above 10 Hz").
    samples_per_period : float
        Controller samples per dither period, >= 2 (default 10, assumed).
    sample_rate : float, optional
        Controller sample rate, Hz, > 0; default the model's ``sample_rate``; without one
        the sampling constraints are not applied.
    choose_waveform : bool
        Compare sine, triangle, square and a held Gaussian sequence and pick the
        smallest predicted error; ties within 1 % go to the sine.
    min_delivery : float
        Smallest allowed delivery ``|H_dv(j w0)| / max |H_dv(j w)|``, in [0, 1e6], the
        maximum taken over ``w`` from the structural limit (``min_mode_ratio`` x the
        highest mode) up to ``w0``: how far the rate loop and drives have rolled off at
        the dither frequency compared with the lowest admissible frequencies (assumed
        default 0.1, i.e. -20 dB; the model has no drive torque or rate limit to do
        better).
    transient_time : float
        Time from the dither reaching full amplitude to the start of the assessment
        window, s, >= 0 (default 30, assumed: the paper's run,
        :data:`toolkit.simulation.protocol.PAPER_RUN`, switches the dither on at t = 0 and its
        window
        starts at 35 s; the 5 s less is a margin on the start-up remainder. With 35 s one
        GBT variant, ``gbt(mu=0.002)``, gets an amplitude whose simulated error is 1.505 x
        the sweep's minimum, at the default simulator step: docs/guide/gbt-dithered.md).
    start_error : float, optional
        Cross-elevation error (rad, >= 0) the dither has to remove when it comes on.
        Default: the error at the first breakaway from rest, from linear analysis (on the
        GBT model it equals the stick-slip cycle's peak-to-peak). Where the undithered
        stick-slip cycle grows well beyond the first breakaway, pass its amplitude (for
        example from :func:`toolkit.analysis.limitcycle.predict_limit_cycle`).
    check_need : bool
        Also decide whether a dither is needed at all (:func:`dither_needed`, the exact
        stick-slip analysis without dither; about 0.1 s on the GBT model).
    margin : float
        Design margin, >= 1: the factor on the breakaway bound that the chosen dither
        must meet (default :data:`MARGIN`, 1.5, assumed), so that the choice stays off
        that constraint's edge.
    law : Karnopp, Stribeck or LuGre, optional
        Design for this friction law where it changes the answer
        (:func:`toolkit.design.law_validation.design_for_law`): with a LuGre law the dither
        must also slide the contact (a ``"lugre_sliding"`` constraint: wheel amplitude
        at least 3 times ``2 pi f Ts / sigma0``), and the amplitude is raised when it
        does not. The linear analysis itself uses the Tc and Ts of the friction law.

    Examples
    --------
    >>> from toolkit.design.selection import DesignSettings
    >>> DesignSettings(margin=2.0).samples_per_period
    10.0
    >>> DesignSettings(min_mode_ratio=0.5)
    Traceback (most recent call last):
    ...
    toolkit.errors.ParameterError: min_mode_ratio must be >= 1, got 0.5
    """

    waveform: str = "sine"
    frequencies: tuple | None = None
    amplitudes: tuple | None = None
    budget: float | None = None
    min_mode_ratio: float = 3.0
    samples_per_period: float = 10.0
    sample_rate: float | None = None
    choose_waveform: bool = False
    min_delivery: float = 0.1
    transient_time: float = 30.0
    start_error: float | None = None
    check_need: bool = True
    margin: float = MARGIN
    law: object = None

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        for name in ("choose_waveform", "check_need"):
            if not isinstance(getattr(self, name), bool):
                raise check.ParameterTypeError(
                    name, f"{name} must be True or False, got {getattr(self, name)!r}")
        check.choice("waveform", self.waveform,
                     WAVEFORMS if self.choose_waveform else PERIODIC_WAVEFORMS)
        for name in ("frequencies", "amplitudes"):
            if getattr(self, name) is not None:
                arr = check.finite_array(name, getattr(self, name), positive_=True).ravel()
                if arr.size == 0:
                    raise check.ParameterError(name, f"{name} must not be empty")
                put(name, tuple(float(x) for x in arr))
        mmr = check.real_scalar("min_mode_ratio", self.min_mode_ratio)
        if mmr < 1.0:
            raise check.ParameterError(
                "min_mode_ratio", f"min_mode_ratio must be >= 1, got {self.min_mode_ratio!r}")
        put("min_mode_ratio", mmr)
        spp = check.real_scalar("samples_per_period", self.samples_per_period)
        if spp < 2.0:
            raise check.ParameterError(
                "samples_per_period",
                f"samples_per_period must be >= 2, got {self.samples_per_period!r}")
        put("samples_per_period", spp)
        margin = check.real_scalar("margin", self.margin)
        if margin < 1.0:
            raise check.ParameterError(
                "margin", f"margin must be >= 1 (a factor on the breakaway bound), got "
                          f"{self.margin!r}")
        put("margin", margin)
        put("min_delivery", check.in_range("min_delivery", self.min_delivery, 0.0, 1e6))
        put("transient_time", check.nonnegative("transient_time", self.transient_time))
        for name in ("budget", "sample_rate"):
            if getattr(self, name) is not None:
                put(name, check.positive(name, getattr(self, name)))
        if self.start_error is not None:
            put("start_error", check.nonnegative("start_error", self.start_error))


def _settings_of(settings, options: dict) -> DesignSettings:
    """``settings`` (default :class:`DesignSettings`) with the keyword ``options`` set."""
    if settings is None:
        return DesignSettings(**options)
    if not isinstance(settings, DesignSettings):
        raise check.ParameterTypeError(
            "settings", f"settings must be a DesignSettings, got {type(settings).__name__}")
    return replace(settings, **options) if options else settings


@dataclass(frozen=True, repr=False)
class Constraint(_summary.Summary):
    """One bound on the dither choice, evaluated at the chosen point.

    Attributes
    ----------
    name : str
        Short identifier (``"breakaway"``, ``"linear_band"``, ...).
    value : float
        The quantity, in the unit stated in ``explanation``.
    bound : float
        Its limit.
    kind : str
        ``">="`` or ``"<="``: ``value kind bound`` is required.
    satisfied : bool
    explanation : str
        What it is, why it matters, and the unit.
    unit : str
        Unit of ``value`` and ``bound`` (``"1"`` for a ratio).
    """

    name: str
    value: float
    bound: float
    kind: str
    satisfied: bool
    explanation: str
    unit: str = ""

    def in_display_units(self) -> tuple[float, float, str]:
        """``(value, bound, unit)`` in the unit an engineer reads: angles in mdeg, rates
        in mdeg/s, the rest in their SI unit (``"1"`` for a ratio)."""
        unit = _summary.display_unit(self.unit or "1")
        f = _summary.factor(unit)
        return self.value / f, self.bound / f, unit

    def _summary(self):
        unit = _summary.display_unit(self.unit or "1")
        return (f"Constraint {self.name}: {'met' if self.satisfied else 'NOT met'}",
                [("value", self.value, unit), ("bound", self.bound, unit),
                 ("required", f"value {self.kind} bound", ""),
                 ("explanation", self.explanation, "")])


@dataclass(frozen=True)
class Relaxation:
    """An option that relaxes a constraint of an infeasible design.

    Attributes
    ----------
    keyword : str
        Keyword of :func:`select_dither`.
    flag : str or None
        Option of ``dither select`` (None when only the API offers it).
    advice : str
        What to set it to, with the number and its unit.
    """

    keyword: str
    flag: str | None
    advice: str


@dataclass(frozen=True, repr=False)
class Conflict(_summary.Summary):
    """One constraint that, with the others, leaves no feasible dither.

    Attributes
    ----------
    constraint : str
        Name of the constraint (as in ``Constraint.name``).
    kind : str
        ``">="`` (the constraint needs at least ``limit``) or ``"<="`` (it allows at
        most ``limit``).
    limit : float
        The limit, in ``unit``.
    unit : str
        Unit of ``limit`` (SI: ``"Hz"``, ``"N m"``, ``"rad"``, ``"rad/s"``, ``"1"``).
    text : str
        The statement in words with its numbers in readable units, for example
        ``"structure needs >= 22.5 Hz (3 x the highest structural mode, 7.5 Hz)"``.
    relax : tuple of Relaxation
        The options that relax it.
    """

    constraint: str
    kind: str
    limit: float
    unit: str
    text: str
    relax: tuple = ()

    def _summary(self):
        rows = [("limit", self.limit, _summary.display_unit(self.unit or "1")),
                ("statement", self.text, "")]
        rows += [(f"relax with {r.flag or r.keyword + '= (API only)'}", r.advice, "")
                 for r in self.relax]
        limit = "a minimum" if self.kind == ">=" else "a maximum"
        return f"Conflict {self.constraint}: the limit is {limit}", rows

    def to_dict(self) -> dict:
        return {"constraint": self.constraint, "kind": self.kind, "limit": float(self.limit),
                "unit": self.unit, "text": self.text,
                "relax": [{"keyword": r.keyword, "flag": r.flag, "advice": r.advice}
                          for r in self.relax]}


@dataclass(frozen=True, repr=False)
class WaveformVerdict(_summary.Summary):
    """How one waveform fares at its own best amplitude (``choose_waveform=True``).

    ``amplitude`` in rad/s (peak; standard deviation for gaussian), ``frequency`` in Hz
    (the hold rate for gaussian), ``predicted_cross_elevation_error`` in rad,
    ``fundamental_ratio`` the fundamental per unit peak of a periodic waveform.
    """

    waveform: str
    feasible: bool
    amplitude: float | None
    predicted_cross_elevation_error: float | None
    fundamental_ratio: float | None
    explanation: str
    frequency: float | None = None

    def _summary(self):
        return (f"WaveformVerdict {self.waveform}: "
                f"{'feasible' if self.feasible else 'infeasible'}",
                [("amplitude", self.amplitude, "deg/s"), ("frequency", self.frequency, "Hz"),
                 ("predicted max |cross-elev.|", self.predicted_cross_elevation_error, "mdeg"),
                 ("fundamental per unit peak", self.fundamental_ratio, "1"),
                 ("explanation", self.explanation, "")])


@dataclass(frozen=True, repr=False)
class DitherDesign(_summary.Summary):
    """A chosen dither and the reasoning behind it, as data.

    Attributes
    ----------
    feasible : bool
        False when no amplitude and frequency meets every constraint; the numbers are
        then None and ``reason`` says why.
    reason : str
    amplitude : float or None
        Commanded dither amplitude at the plant's ``dither`` input, rad/s (peak; the
        standard deviation for gaussian).
    frequency : float or None
        Dither frequency, Hz.
    waveform : str
    rate : float or None
        Tracking rate the design is for, rad/s.
    predicted_cross_elevation_error, predicted_elevation_error : float or None
        Predicted maximum absolute errors in steady tracking, rad.
    wheel_amplitude : float or None
        Dither amplitude of the wheel rate (fundamental), rad/s.
    dither_leakage, harmonic_leakage, residual, transient : float or None
        Parts of the cross-elevation prediction, rad: the amplitude of the dither's own
        response (fundamental through the loop with the friction's fundamental), the
        maximum of the friction harmonics' response, the steady offset of the averaged
        system, and what is left of the start-up error after ``transient_time``.
    constraints : tuple of Constraint
    waveforms : tuple of WaveformVerdict
        The comparison made when ``choose_waveform=True``, else empty.
    averaged : AveragedSystem or None
        The averaged system at the chosen point.
    settings : DesignSettings
        The options the design was made with.
    needed : bool or None
        Whether the axis needs a dither at all: False when, without dither, steady
        sliding attracts from rest at this rate (the exact stick-slip analysis of
        :func:`toolkit.analysis.limitcycle.predict_limit_cycle`); True when it stick-slips
        (periodically or not) or stays stuck; None when that analysis cannot decide or
        was not asked for (``check_need=False``). The design is computed either way.
    undithered : str
        The verdict of that analysis, in words.
    conflicts : tuple of Conflict
        For an infeasible design, the constraints that conflict, each with its limit in
        units and the options that relax it; empty for a feasible one.
    binding : tuple of str
        For a feasible design, the constraints within 2 % of their bound at the chosen
        point (empty when the minimum of the predicted error lies inside the feasible
        region); ``reason`` also names the nearest constraint then.
    mode_frequency : float or None
        Highest significant structural mode the structure constraint used, Hz.
    sample_rate : float or None
        Controller sample rate the sampling constraint used, Hz (None: not applied).
    """

    feasible: bool
    reason: str
    amplitude: float | None
    frequency: float | None
    waveform: str
    rate: float | None
    predicted_cross_elevation_error: float | None
    predicted_elevation_error: float | None
    wheel_amplitude: float | None
    dither_leakage: float | None
    harmonic_leakage: float | None
    residual: float | None
    transient: float | None = None
    constraints: tuple = ()
    waveforms: tuple = ()
    averaged: object = field(default=None, repr=False)
    settings: DesignSettings = field(default_factory=DesignSettings, repr=False)
    needed: bool | None = None
    undithered: str = ""
    conflicts: tuple = ()
    binding: tuple = ()
    mode_frequency: float | None = None
    sample_rate: float | None = None

    @property
    def verdict(self) -> str:
        """``"feasible"`` or ``"infeasible"``: the design's decided verdict."""
        return "feasible" if self.feasible else "infeasible"

    def _summary(self):
        rate = _summary.show(self.rate, "mdeg/s")
        title = f"DitherDesign: {self.verdict} {self.waveform} dither at {rate} mdeg/s"
        if not self.feasible:
            return title, [("reason", self.reason, ""), ("needs a dither", self.needed, "")] + [
                (f"conflict {c.constraint}", c.text, "") for c in self.conflicts]
        failed = tuple(c.name for c in self.constraints if not c.satisfied)
        return title, [
            ("amplitude", self.amplitude, "deg/s"), ("frequency", self.frequency, "Hz"),
            ("predicted max |cross-el|", self.predicted_cross_elevation_error, "mdeg"),
            ("predicted max |elevation|", self.predicted_elevation_error, "mdeg"),
            ("wheel amplitude", self.wheel_amplitude, "deg/s"),
            ("needs a dither", self.needed, ""),
            ("constraints met", f"{len(self.constraints) - len(failed)} of "
                                f"{len(self.constraints)}", ""),
            ("binding", self.binding or None, ""), ("reason", self.reason, "")]

    def dither(self, ramp: float = PAPER_RUN.ramp):
        """The chosen dither as a ``toolkit.friction.dither.Dither`` with a ramp-in of ``ramp`` s
        (default the paper's protocol's, :data:`toolkit.simulation.protocol.PAPER_RUN`: switched on
        at t = 0)."""
        if not self.feasible:
            raise ValueError(f"design is not feasible ({self.reason}); there is no dither")
        from toolkit.friction.dither import Dither
        return Dither(self.amplitude, self.frequency, self.waveform, ramp=ramp)

    def to_dict(self) -> dict:
        """Plain data (numbers in SI, strings, lists) for JSON output."""
        keys = ("feasible", "reason", "amplitude", "frequency", "waveform", "rate",
                "predicted_cross_elevation_error", "predicted_elevation_error",
                "wheel_amplitude", "dither_leakage", "harmonic_leakage", "residual",
                "transient", "needed", "undithered")
        out = {k: (None if getattr(self, k) is None else
                   getattr(self, k) if isinstance(getattr(self, k), bool | str)
                   else float(getattr(self, k))) for k in keys}
        out["constraints"] = [
            {"name": c.name, "value": float(c.value), "bound": float(c.bound),
             "kind": c.kind, "satisfied": bool(c.satisfied), "explanation": c.explanation,
             "unit": c.unit}
            for c in self.constraints]
        out["verdict"] = self.verdict
        out["conflicts"] = [c.to_dict() for c in self.conflicts]
        out["binding"] = list(self.binding)
        out["margin"] = self.settings.margin
        out["waveforms"] = [
            {"waveform": v.waveform, "feasible": bool(v.feasible),
             "amplitude": None if v.amplitude is None else float(v.amplitude),
             "frequency": None if v.frequency is None else float(v.frequency),
             "predicted_cross_elevation_error": (
                 None if v.predicted_cross_elevation_error is None
                 else float(v.predicted_cross_elevation_error)),
             "explanation": v.explanation} for v in self.waveforms]
        return out

    def table(self) -> str:
        """The constraints as a plain-text table with a unit column (angles in mdeg);
        for an infeasible design, the conflicting constraints and what relaxes them."""
        if not self.feasible:
            rows = ["conflicting constraints:"]
            for c in self.conflicts:
                rows.append(f"  {c.text}")
                for r in c.relax:
                    how = f"{r.flag} / {r.keyword}=" if r.flag else f"{r.keyword}= (API only)"
                    rows.append(f"    relax with {how}: {r.advice}")
            return "\n".join(rows)
        rows = [f"{'constraint':<14} {'value':>11} {'':>2} {'bound':>11}  {'unit':<9} ok"]
        for c in self.constraints:
            value, bound, unit = c.in_display_units()
            rows.append(f"{c.name:<14} {value:>11.4g} {c.kind:>2} {bound:>11.4g}  "
                        f"{unit:<9} {'yes' if c.satisfied else 'NO'}")
        return "\n".join(rows)


# ---------------------------------------------------------------------------------------
# the vectorised predictor
# ---------------------------------------------------------------------------------------
def _waveform_coefficients(waveform: str) -> np.ndarray:
    """Complex Fourier coefficients (sine reference) of a unit dither, odd harmonics.

    Computed from the ``toolkit.friction.dither.Dither`` signal itself by FFT of one period, so
    that the waveform definitions have one source; once per waveform (a copy each call).
    """
    return _coefficients_of(waveform).copy()


@functools.lru_cache(maxsize=8)
def _coefficients_of(waveform: str) -> np.ndarray:
    from toolkit.friction.dither import Dither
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


class _Predictor:
    """Frequency responses evaluated once, predictions vectorised over a grid."""

    def __init__(self, loop: LinearLoop, Tc: float, Ts: float, u: np.ndarray,
                 frequencies: np.ndarray, waveform: str):
        self.loop, self.Tc, self.Ts, self.u = loop, Tc, Ts, u
        self.f = np.asarray(frequencies, dtype=float)
        self.waveform = waveform
        self.coef = _waveform_coefficients(waveform)
        outs = ["velocity"] + [o for o in ("cross_elevation_error", "elevation_error")
                               if o in loop.outputs]
        self.outs = outs
        w = 2.0 * math.pi * self.f[:, None] * HARMONICS[None, :]
        H = loop.freqresp(w.ravel(), ["dither", "friction"], outs)
        self.H = H.reshape(self.f.size, HARMONICS.size, len(outs), 2)
        # steady responses: to the exogenous inputs and per unit friction torque
        self.y_exo = loop.steady_outputs(u)[[loop.out(o) for o in outs]]
        e_f = np.zeros(len(loop.inputs))
        e_f[loop.i_f] = 1.0
        self.y_f = loop.steady_outputs(e_f)[[loop.out(o) for o in outs]]
        from toolkit.friction import linear_band
        self.band = float(linear_band(0.05, "sine"))
        from toolkit.friction import bias_describing_function
        #: a N(a, 0) of the relay Tc sgn (N m), from the library's describing function
        self.relay = float(bias_describing_function(1.0, 0.0, Tc)[0])
        #: odd harmonics (sine reference) of the friction torque -Tc sgn(sin theta)
        self.friction_harmonics = -Tc * _waveform_coefficients("square")
        cb = float(loop.C[loop.o_v] @ loop.B[:, loop.i_f])
        #: instantaneous inertia at the friction point, 1 / (C_v B_f), kg m^2 (or None
        #: when the friction does not act directly on the velocity)
        self.inertia = 1.0 / cb if cb > 0 else None
        from toolkit.friction import reversal_fundamental, reversal_torque
        #: torque on an inertial wheel needed to reverse it without sticking, N m
        #: (theory.breakaway: sqrt(Ts^2 + (pi Tc/2)^2))
        self.torque_required = reversal_torque(Tc, Ts)
        #: the fundamental of the inertial torque at reversal needed for the same, N m:
        #: in the DF model of an inertial wheel (omega J a)^2 = A_T^2 - relay^2, so both
        #: bounds agree
        self.reversal_required = reversal_fundamental(Tc, Ts)

    def with_waveform(self, waveform: str) -> _Predictor:
        """A copy for another waveform: the responses shared, its coefficients new."""
        import copy

        new = copy.copy(self)
        new.waveform = waveform
        new.coef = _waveform_coefficients(waveform)
        return new

    # -- the start: error left by sticking -----------------------------------------------
    def first_breakaway_error(self, outputs, horizon: float = 120.0, step: float = 0.01):
        """Error on ``outputs`` when the wheel, held from rest, first breaks away.

        From rest, tracking at the given inputs, with the wheel held (``v = 0``, the
        friction balancing the applied torque, the continuous form of eq. 6-7) until the
        applied torque reaches Ts. Returns ``(time s, dict of |output| at breakaway)``;
        ``(inf, zeros)`` when it never breaks away within ``horizon`` or the friction
        does not act directly on the velocity (``C_v B_f = 0``).
        """
        import scipy.linalg as sla
        loop = self.loop
        Bf = loop.B[:, loop.i_f]
        Cv = loop.C[loop.o_v]
        cb = float(Cv @ Bf)
        idx = [loop.out(o) for o in outputs]
        if cb == 0.0:
            return math.inf, {o: 0.0 for o in outputs}
        # held wheel: T = -(Cv A x + Cv B u) / cb; applied torque Td = -T
        P = np.eye(loop.n) - np.outer(Bf, Cv) / cb
        As = P @ loop.A
        bs = P @ (loop.B @ self.u)
        n = loop.n
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = As * step
        M[:n, n] = bs * step
        from toolkit.analysis.orbit import _binary_power, _carried_rows, _doubling_powers
        E = sla.expm(M)  # one step of the augmented state [x, 1]
        row = np.append(Cv @ loop.A / cb, float(Cv @ (loop.B @ self.u)) / cb)
        # the applied torque at the next K steps from the augmented state, as one matrix
        # (rows @ E^(k+1), k < K), and E^(2^j) for whole numbers of steps below K
        K = _BREAKAWAY_CHUNK
        powers = _doubling_powers(E, K)
        R = _carried_rows(row[None, :], powers, K).reshape(K, n + 1)
        EK = powers[-1] @ powers[-1]
        xa = np.append(np.zeros(n), 1.0)
        steps = int(horizon / step)
        for i0 in range(0, steps, K):
            hit = np.flatnonzero(np.abs(R @ xa)[:min(K, steps - i0)] >= self.Ts)
            if hit.size:
                j = int(hit[0])
                prev = _binary_power(powers, xa, j)
                x = E @ prev
                xb = (prev + (x - prev) * 0.5)[:n]  # within one 10 ms step of the breakaway
                y = loop.C[idx] @ xb + loop.D[idx] @ self.u
                return (i0 + j + 0.5) * step, {o: float(abs(v))
                                               for o, v in zip(outputs, y, strict=True)}
            xa = EK @ xa
        return math.inf, {o: 0.0 for o in outputs}

    # -- the averaged slow loop ---------------------------------------------------------
    def slowest_decay(self, k) -> np.ndarray:
        """Largest real part (1/s) among the poles of the averaged loop ``T = k v`` that
        the velocity or pointing outputs see, for each gain in ``k`` (N m s/rad)."""
        loop = self.loop
        k = np.atleast_1d(np.asarray(k, dtype=float))
        Bf, Cv = loop.B[:, loop.i_f], loop.C[loop.o_v]
        memo = loop.memo.setdefault("slowest_decay", {})  # per gain, shared by predictors
        todo = [ki for ki in dict.fromkeys(k.tolist()) if ki not in memo]
        if todo and self._all_seen():
            def decay(ki):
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
            lam, V = np.linalg.eig(loop.A)
            V = V / np.linalg.norm(V, axis=0)
            loop.memo["all_seen"] = bool(
                ((np.abs(Cw @ V) / norms[:, None]).max(axis=0) > 1e-6).all())
        return loop.memo["all_seen"]

    def decay_on_grid(self, k: np.ndarray) -> np.ndarray:
        """``slowest_decay`` on a whole grid, through 24 gains spanning it (log-spaced,
        linear interpolation in log |k|)."""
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
        """|H_dv / H_fv| |c_1|: fundamental applied torque at the held wheel per d0."""
        return np.abs(self.h_dv / self.h_fv) * abs(self.coef[0])

    def balance(self, d0) -> dict:
        """Predictions on the grid ``frequencies x d0`` (arrays of shape (nf, na)), first
        part: the wheel's amplitude balance and slow loop (``a``, ``v_s``, ``k``,
        ``valid``), the breakaway torque and the band ratio, all the constraints need;
        with the friction's fundamental ``T1`` and the wheel's phase ``phi`` that
        :meth:`waves` builds the outputs from."""
        from toolkit.friction import bias_amplitude_gain, linear_gain
        Tc = self.Tc
        d0 = np.asarray(d0, dtype=float)[None, :]
        h_dv = self.h_dv[:, None]
        h_fv = self.h_fv[:, None]
        drive = abs(self.coef[0]) * d0
        target = np.abs(h_dv) * drive
        iv = 0
        k_unit = float(linear_gain(Tc, 1.0, "sine"))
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
        elsewhere)."""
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
            if name == "cross_elevation_error":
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


#: steps of the held wheel tested at once for the breakaway (one matrix-vector product)
_BREAKAWAY_CHUNK = 256

#: states from which the eigenvalue problems of several gains run on two threads (LAPACK
#: releases the interpreter; below this the threads cost more than they save)
_THREADED_EIGEN_FROM = 64


def _map_eigen(fn, gains, n):
    """``[fn(k) for k in gains]``, on two threads for large models (``n`` states)."""
    if n < _THREADED_EIGEN_FROM or len(gains) < 2 or (os.cpu_count() or 1) < 2:
        return [fn(ki) for ki in gains]
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(2) as pool:
        return list(pool.map(fn, gains))


def _wheel_amplitudes(h_fv, target, b, Tc, relay):
    """Vectorised root of ``a |1 + H_fv N(a, b)| = target`` with ``a > b`` (0 if none).

    Writing ``a N(a, b) = relay * s(a)`` with ``s`` in [0, 1] (1 without bias), the
    balance is ``|a + H_fv relay s| = target``: for fixed s a quadratic in a. Iterate on
    s from s = 1; where that does not settle, bisect ``g(a) = a |1 + H N| - target``
    (increasing for a passive wheel) on ``[b, target + |H| relay + b]``.
    """
    from toolkit.friction import bias_amplitude_gain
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
        x[bad] = _bracketed_roots(
            lambda m, i: m * np.abs(1.0 + hb[i] * bias_amplitude_gain(m, bbad[i], Tc)) - tb[i],
            bbad, tb + np.abs(hb) * relay + bbad)
    a[ok] = x
    return a


def _bracketed_roots(g, lo, hi, rtol: float = 4e-16, maxiter: int = 200):
    """Vectorised roots of an increasing ``g`` with ``g(lo) < 0 <= g(hi)``, elementwise.

    ``g(x, i)`` evaluates the function at the points ``x`` of the elements ``i`` (an index
    array). The Illinois variant of false position (the retained end's value halved when
    the same end is kept twice, so that both ends close in superlinearly); an element is
    done once its bracket is below ``rtol`` of its upper end (bisection's 50 halvings of
    the same bracket give about the same width) or ``g`` is exactly 0. Returns the
    midpoints of the final brackets.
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


@dataclass(frozen=True, repr=False)
class Evaluation(_summary.Summary):
    """Predictions and constraint regions of dithers on a (frequency, amplitude) grid.

    Returned by :meth:`DitherPredictor.evaluate`; every array has the shape
    ``(frequencies.size, amplitudes.size)`` unless stated, and is read-only.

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


class DitherPredictor:
    """The linear prediction of dithers on one axis at one tracking rate.

    Built once (the loop's frequency responses at the candidate frequencies and their
    odd harmonics, the start-up error, the delivery), then :meth:`evaluate` gives the
    predicted errors and every constraint's region for any amplitudes, and changes
    nothing: the same predictor serves :func:`select_dither`, :func:`design_chart` and
    :func:`toolkit.design.validation.validate`.

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        As for :func:`select_dither`.
    settings : DesignSettings, optional
        The design's options; default ``DesignSettings()``.
    friction : Karnopp, optional
        Friction law (N m); default the model's.
    rate : float
        Tracking rate, rad/s.

    Attributes
    ----------
    settings : DesignSettings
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
    >>> p = DitherPredictor(gbt(), DesignSettings(margin=2.0), rate=0.3 * MDEG)
    >>> ev = p.evaluate([0.1 * DEG, 0.3 * DEG], 30.0)  # one frequency, two amplitudes
    >>> ev.cross_elevation_error.shape, ev.feasible.tolist()
    ((1, 2), [[False, True]])
    >>> f"{ev.cross_elevation_error[0, 1] / MDEG:.2g} mdeg"
    '0.0013 mdeg'
    """

    @single_blas
    def __init__(self, model_or_plant, settings: DesignSettings | None = None, *,
                 friction=None, rate=None):
        settings = _settings_of(settings, {})
        loop, friction, Tc, Ts, u = _resolve(model_or_plant, friction, rate)
        self.settings = settings
        self.loop, self.friction, self.Tc, self.Ts, self.u = loop, friction, Tc, Ts, u
        self.rate = None if rate is None else float(rate)
        self.sample_rate = _sample_rate(model_or_plant, settings.sample_rate)
        self.mode_frequency, self.mode_source = structural_mode_frequency(model_or_plant)
        sr, spp = self.sample_rate, settings.samples_per_period
        self.frequencies = _frequency_grid(
            settings.frequencies, max(self.f_struct, 1e-3), None if sr is None else sr / spp,
            self.nyquist)
        self._engine = _Predictor(loop, Tc, Ts, u, self.frequencies, settings.waveform)
        self.start_error = _start_error(self._engine, settings.start_error)
        self.delivery = delivery(loop, self.frequencies, self.f_struct)
        self.torque_required = self._engine.torque_required
        self.band = self._engine.band
        self.inertia = self._engine.inertia

    def with_waveform(self, waveform: str) -> DitherPredictor:
        """The same predictor for another periodic waveform (``"sine"``,
        ``"triangle"``, ``"square"``): the loop's frequency responses, the start-up error
        and the delivery do not depend on it and are shared; only the waveform's
        harmonic coefficients change."""
        import copy

        if waveform not in PERIODIC_WAVEFORMS:
            raise check.ParameterError(
                "waveform", f"waveform must be one of {', '.join(PERIODIC_WAVEFORMS)}, got "
                            f"{waveform!r}")
        new = copy.copy(self)
        new.settings = replace(self.settings, waveform=waveform)
        new._engine = self._engine.with_waveform(waveform)
        return new

    def __repr__(self) -> str:
        rate = ("no rate" if self.rate is None
                else f"rate {_summary.show(self.rate, 'mdeg/s')} mdeg/s")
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

    def breakaway_amplitudes(self) -> np.ndarray:
        """Commanded amplitude, rad/s, whose held-wheel torque reaches the reversal
        torque, at each candidate frequency: where the candidate amplitudes start."""
        return self.torque_required / self._engine.blocked_torque_per_unit()

    def slowest_decay(self, k) -> np.ndarray:
        """Slowest pole (1/s) of the averaged loop for each viscous gain ``k``
        (N m s/rad) that the outputs see."""
        return self._engine.slowest_decay(k)

    @single_blas
    def evaluate(self, amplitudes, frequencies=None, *, exact_decay: bool = False
                 ) -> Evaluation:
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

        Returns
        -------
        Evaluation
        """
        amps = check.finite_array("amplitudes", amplitudes, positive_=True).ravel()
        return self._grid(*self._at(frequencies), amps, exact_decay)

    def _at(self, frequencies):
        """The frequency responses and delivery at ``frequencies`` (None: the
        candidates'), for :meth:`_grid`."""
        if frequencies is None:
            return self._engine, self.delivery
        f = _frequency_grid(np.atleast_1d(frequencies), None, None, self.nyquist)
        return (_Predictor(self.loop, self.Tc, self.Ts, self.u, f, self.settings.waveform),
                delivery(self.loop, f, self.f_struct))

    def _grid(self, engine, deliv, amps, exact_decay, feasible_only=False) -> Evaluation:
        """:meth:`evaluate` with the responses of :meth:`_at` (reused by the design's
        refinement at one frequency).

        ``feasible_only`` (without an error budget): the output waves only where every
        constraint holds, the errors NaN elsewhere (the design's search needs no more).
        """
        s = self.settings
        f = engine.f[:, None]
        # the wheel's balance, then every constraint but the budget, then the waves
        out = engine.balance(amps)
        shape = out["a"].shape
        masks = {
            "valid": out["valid"],
            "breakaway": out["breakaway"] >= s.margin * self.torque_required,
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
        if self.sample_rate is not None:
            masks["sampling"] = np.broadcast_to(
                self.sample_rate / f >= s.samples_per_period, shape)
        where = None
        if feasible_only and s.budget is None:
            where = np.ones(shape, dtype=bool)
            for m in masks.values():
                where &= m
        engine.waves(out, amps, where)
        with np.errstate(over="ignore"):
            decay = np.exp(np.minimum(decay_rate, 0.0) * s.transient_time)
        start = self.start_error
        errors = {name: out[name] + start[name] * decay for name in engine.outs[1:]}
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
            transient=ro(start.get("cross_elevation_error", 0.0) * decay),
            breakaway=ro(out["breakaway"]), band_ratio=ro(out["band_ratio"]),
            decay=ro(decay_rate), delivery=ro(deliv),
            masks=MappingProxyType({k: ro(v) for k, v in masks.items()}),
            feasible=ro(feas))


# ---------------------------------------------------------------------------------------
# structural modes and sampling
# ---------------------------------------------------------------------------------------
def structural_mode_frequency(model_or_plant, significance: float = 0.05) -> tuple[float, str]:
    """Highest significant structural mode, Hz, and where it was read from.

    A model with a ``params`` mapping holding ``mode_frequency`` (the GBT model) gives
    its highest listed structural mode. For a bare plant, the lightly damped poles
    (damping ratio < 0.2) of the friction-free loop are ranked by their peak contribution
    to the pointing outputs from the friction torque (modal residue / ``|Re pole|``), and
    the highest frequency whose contribution is at least ``significance`` times the
    largest counts.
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


def delivery(loop: LinearLoop, frequencies, f_struct: float, points: int = 400) -> np.ndarray:
    """Roll-off of the dither's delivery to the wheel, per candidate frequency.

    ``|H_dv(j w0)| / max |H_dv(j w)|`` for ``w`` from ``2 pi f_struct`` up to ``w0``
    (1 at and below ``f_struct``), on a fine log grid.
    """
    f = np.asarray(frequencies, dtype=float)
    lo = max(f_struct, 1e-3)
    top = max(f.max(), lo)
    fine = np.unique(np.concatenate([np.geomspace(lo, top, points), f[f >= lo]]))
    h = np.abs(loop.freqresp(2 * math.pi * fine, ["dither"], ["velocity"])[:, 0, 0])
    run = np.maximum.accumulate(h)
    ref = np.interp(f, fine, run, left=h[0], right=run[-1])
    h0 = np.abs(loop.freqresp(2 * math.pi * f, ["dither"], ["velocity"])[:, 0, 0])
    return np.where(f <= lo, 1.0, h0 / np.maximum(ref, 1e-300))


def _sample_rate(model_or_plant, sample_rate):
    if sample_rate is not None:
        return check.positive("sample_rate", sample_rate)
    sr = getattr(model_or_plant, "sample_rate", None)
    return None if sr is None else check.positive("sample_rate", sr)


# ---------------------------------------------------------------------------------------
# select_dither
# ---------------------------------------------------------------------------------------
def _resolve(model_or_plant, friction, rate):
    loop = as_loop(model_or_plant, "model_or_plant")
    if friction is None:
        friction = getattr(model_or_plant, "friction", None)
        if friction is None:
            raise check.ParameterError(
                "friction", "friction must be given (a Karnopp law) for a bare plant")
    Tc, Ts = coulomb_torque(friction)
    if "dither" not in loop.inputs:
        raise check.ParameterError(
            "model_or_plant", f"model_or_plant must have an input named 'dither', got inputs "
                              f"{list(loop.inputs)}")
    if "cross_elevation_error" not in loop.outputs:
        raise check.ParameterError(
            "model_or_plant", f"model_or_plant must have an output named 'cross_elevation_error' "
                              f"(rad), got outputs {list(loop.outputs)}")
    if rate is None and "rate" in loop.inputs:
        raise check.ParameterError("rate", "rate must be given (tracking rate, rad/s, > 0)")
    u = exogenous_vector(loop, rate)
    if rate is not None:
        _check_rate_resolves_friction(model_or_plant, friction, rate)
    return loop, friction, Tc, Ts, u


def _check_rate_resolves_friction(model_or_plant, friction, rate) -> None:
    """The limit-cycle predictor's rule: a rate whose drive of the loop swamps the
    friction in rounding (about 1e6 times any slew rate) is refused, naming ``rate``."""
    from toolkit.analysis.limitcycle import check_friction_resolved
    from toolkit.linear.plant import plant_of

    plant = plant_of(model_or_plant)
    try:
        check_friction_resolved(plant, friction, {"rate": rate})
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


@single_blas
def select_dither(model_or_plant, friction=None, rate=None, *,
                  settings: DesignSettings | None = None, **options) -> DitherDesign:
    """Choose dither amplitude and frequency from linear analysis (no simulation).

    Parameters
    ----------
    model_or_plant : TelescopeModel or control.StateSpace
        A model (``.plant``, ``.friction``, ``.sample_rate``, ``.params``) or a plant
        following the plant convention (docs/conventions.md) with an exogenous input
        ``dither`` (rad/s, added to the rate command) and the outputs
        ``cross_elevation_error`` and, if present, ``elevation_error`` (rad).
    friction : Karnopp, optional
        Friction law (N m); default the model's.
    rate : float
        Tracking rate at the input ``rate``, rad/s, > 0.
    settings : DesignSettings, optional
        The design's options (waveform, candidate frequencies and amplitudes, budget,
        margins, sampling, ``check_need``, ``law``); default ``DesignSettings()``.
    **options
        Fields of :class:`DesignSettings` by keyword (``margin=2.0``,
        ``waveform="square"``, ...), set on ``settings``. With
        ``choose_waveform=True`` the sine, triangle, square and held Gaussian designs
        are compared (see :func:`_gaussian_design`), the comparison in
        ``DitherDesign.waveforms``; with ``check_need`` the answer of
        :func:`dither_needed` is in ``DitherDesign.needed`` and ``undithered`` (the
        design is returned either way); with ``law`` a LuGre law adds the
        ``"lugre_sliding"`` constraint.

    Returns
    -------
    DitherDesign

    Notes
    -----
    For each candidate (amplitude d0, frequency f0), with friction removed, the loop's
    responses H at the odd harmonics of f0 from the ``dither`` and ``friction`` inputs to
    velocity and pointing are evaluated once (one batched complex solve).

    1. *Wheel motion*: the wheel-rate fundamental ``a`` solves
       ``a |1 + H_fv N(a, v_s)| = |H_dv| |c_1| d0`` (``c_1`` the waveform's fundamental
       per unit amplitude, N the bias-plus-sinusoid DF of the Coulomb relay, v_s the slow
       wheel rate of the averaged system); see :func:`toolkit.linear.averaged.averaged_system`.
    2. *Continuous motion*: the wheel must reverse every dither cycle without sticking.
       For a wheel that acts as an inertia at f0, driven by an applied torque of
       amplitude A_T against Coulomb friction Tc, the periodic non-stop motion reverses
       at a phase where the applied torque is ``sqrt(A_T^2 - (pi Tc / 2)^2)`` (half-period
       balance of the impulse, after Den Hartog, 1931); it must exceed Ts there, so
       ``A_T >= sqrt(Ts^2 + (pi Tc / 2)^2)`` (constraint ``breakaway``;
       :func:`toolkit.friction.reversal_torque`, derived in :mod:`theory.breakaway`).
       For a general loop the applied torque ``T_a = J v' - T`` (J = 1/(C_v B_f), the
       continuous form of eq. 7) has the fundamental ``(j w0 J + N) V``, worth
       ``w0 J a`` where the wheel's oscillation crosses zero; for an inertia the
       describing-function balance gives ``(w0 J a)^2 = A_T^2 - (4 Tc/pi)^2``, so the
       constraint compares ``w0 J a`` scaled by ``reversal_torque / reversal_fundamental``
       (:func:`toolkit.friction.reversal_fundamental`,
       ``sqrt(Ts^2 + (pi Tc/2)^2 - (4 Tc/pi)^2)``). With the describing function's ``a``
       this is exactly the bound on ``A_T`` for the inertia, and it also counts the
       damping of the rate loop and drives, which the held-wheel torque
       ``|H_dv / H_fv| d0`` does not. And the slow wheel rate must stay in the smooth
       image's 5 % linear band, ``v_s / a <= linear_band(0.05)`` (``linear_band``).
    3. *Leakage*: the pointing error is synthesised over one period from the dither's
       harmonics through ``H_d->y``, the friction's fundamental ``-N V_1`` and its odd
       harmonics ``-(4 Tc / (pi k)) e^{j k phi}`` (a square wave in phase with the wheel
       motion) through ``H_f->y`` at ``k f0``, plus the steady output of the averaged
       system at the tracking rate; the prediction is the maximum of its magnitude.
    4. *Settling*: the smooth image acts on the slow motion as a viscous gain
       ``k = linear_gain(Tc, a)`` (eq. 13), large when the wheel amplitude is small. The
       averaged loop (eq. 15) must be stable (constraint ``settling``), and the error a
       stick-slip start leaves, estimated as the error when the wheel, held from rest,
       first breaks away (continuous eq. 6-7), decays with its slowest pole seen by the
       outputs over ``transient_time``; that remainder is added to the prediction. A
       dither too weak for this leaves a slow, poorly damped (or growing) error, the
       left branch of the paper's Fig. 8.
    5. *Frequency*: ``f0 >= min_mode_ratio`` times the highest significant structural
       mode (:func:`structural_mode_frequency`), a delivery (roll-off)
       ``|H_dv(j w0)| / max |H_dv| >= min_delivery``, and
       ``sample_rate / f0 >= samples_per_period``; a candidate at or above the Nyquist
       frequency is a ValueError.

    Among the candidates that meet every constraint, the one with the smallest predicted
    maximum cross-elevation error is chosen (with a budget, the budget is one more
    constraint); predictions within 1 % of the best are ties, broken towards the
    smallest amplitude, then the lowest frequency. The predicted error has the shape of
    the paper's Fig. 8: the start-up transient falls steeply with the amplitude (a
    larger wheel amplitude, a smaller viscous gain, a faster slow loop) and the leakage
    grows with it, so the optimum is interior. Assumptions: a single-harmonic wheel
    motion for the switching of the friction, a slow rate treated as a constant bias,
    the odd harmonics of an unbiased square wave for the friction torque, and a
    continuous-time loop (the reference simulator's friction switches are quantised to
    its step; see :func:`toolkit.design.validation.validate`).

    Raises
    ------
    ValueError
        Unstable linear loop, rate <= 0, a candidate frequency at or above the Nyquist
        frequency (naming ``frequency``), a plant not following the convention, or an
        unknown waveform.

    Examples
    --------
    >>> from toolkit.design.selection import select_dither
    >>> from toolkit.models.telescope import gbt
    >>> from toolkit.core.units import DEG, MDEG
    >>> d = select_dither(gbt(), rate=0.3 * MDEG)
    >>> d.feasible, d.waveform, f"{d.amplitude / DEG:.3f} deg/s at {d.frequency:.1f} Hz"
    (True, 'sine', '0.283 deg/s at 30.7 Hz')
    >>> [c.name for c in d.constraints]
    ['breakaway', 'linear_band', 'structure', 'settling', 'delivery', 'sampling']
    """
    from toolkit.analysis.limitcycle import shared_loops

    settings = _settings_of(settings, options)
    with shared_loops():  # the rate check and the no-dither check split the plant once
        design = _select_dither(model_or_plant, friction, rate, settings)
        if settings.law is not None:  # a law that changes the answer (law_validation)
            from toolkit.design.law_validation import design_for_law

            design = design_for_law(design, settings.law, lambda amps: _select_dither(
                model_or_plant, friction, rate, replace(settings, amplitudes=amps)))
        if not settings.check_need:
            return design
        needed, verdict = dither_needed(model_or_plant, friction, rate)
    return replace(design, needed=needed, undithered=verdict)


@single_blas
def dither_needed(model_or_plant, friction=None, rate=None) -> tuple[bool | None, str]:
    """Whether the axis, tracking at ``rate`` without dither, needs one at all.

    Runs the exact stick-slip analysis (:func:`toolkit.analysis.limitcycle.predict_limit_cycle`,
    from rest, the paper's start) with every exogenous input but ``rate`` at zero.

    Returns
    -------
    needed : bool or None
        False when steady sliding attracts; True when the axis stick-slips (a stable
        cycle, or irregular stick-slip with no stable cycle of few events) or stays
        stuck; None when the analysis cannot decide (for example a plant without a
        ``rate`` input, or an orbit that is not found).
    verdict : str
        The analysis's verdict in words.

    Notes
    -----
    Sliding and stick-slip can coexist below the onset (docs/paper.md, pitfalls): the
    answer is for the start at rest. A plant whose own limit-cycle analysis rejects it
    gives ``None`` with the reason, never an exception, so that the design still comes
    back.
    """
    from toolkit.analysis.limitcycle import predict_limit_cycle
    from toolkit.linear.plant import plant_of
    plant = plant_of(model_or_plant)
    if friction is None:
        friction = getattr(model_or_plant, "friction", None)
    try:
        inputs = {"rate": rate} if rate is not None else None
        # the verdict only: the orbit is not sampled (its samples give the
        # peak-to-peak figures, which are not used here)
        lc = predict_limit_cycle(plant, friction, inputs=inputs, samples=None)
    except ValueError as exc:
        return None, f"not decided: {exc}"
    if lc.motion == "sliding":
        return False, f"no dither needed: {lc.reason}"
    if lc.motion in ("cycle", "irregular", "stuck"):
        what = {"cycle": "stick-slip limit cycle", "irregular": "irregular stick-slip",
                "stuck": "the axis stays stuck"}[lc.motion]
        detail = f": {lc.reason}" if lc.reason else ""
        return True, f"dither needed: {what} without it{detail}"
    return None, f"not decided: {lc.reason}"


def _select_dither(model_or_plant, friction, rate, settings: DesignSettings) -> DitherDesign:
    """The linear-analysis design behind :func:`select_dither`."""
    if not settings.choose_waveform:
        return _design_one(DitherPredictor(model_or_plant, settings, friction=friction,
                                           rate=rate))
    designs, verdicts, predictors = {}, [], {}
    for wf in WAVEFORMS:
        if wf == "gaussian":
            sine = designs.get("sine")
            scale = sine.amplitude if sine is not None and sine.feasible else 1e-3
            d = _gaussian_design(predictors["sine"], scale)
            designs[wf] = d
            verdicts.append(WaveformVerdict(
                "gaussian", d.feasible, d.amplitude, d.predicted_cross_elevation_error, None,
                (f"held Gaussian sequence (standard deviation {d.amplitude:.3g} rad/s, "
                 f"new sample at {d.frequency:.3g} Hz): predicted max cross-elevation error "
                 f"{d.predicted_cross_elevation_error:.3g} rad (Rice peak of a Gaussian "
                 f"error); its spectrum A^2/f sinc^2(F/f) reaches 0 Hz, so part of it "
                 f"passes the loop to the pointing" if d.feasible else d.reason),
                d.frequency))
            continue
        first = next(iter(predictors.values()), None)  # the responses built once
        predictors[wf] = (DitherPredictor(model_or_plant, replace(settings, waveform=wf),
                                          friction=friction, rate=rate)
                          if first is None else first.with_waveform(wf))
        d = _design_one(predictors[wf])
        designs[wf] = d
        coef = abs(_waveform_coefficients(wf)[0])
        verdicts.append(WaveformVerdict(
            wf, d.feasible, d.amplitude, d.predicted_cross_elevation_error, coef,
            (f"fundamental {coef:.3f} of the peak; predicted max cross-elevation error "
             f"{d.predicted_cross_elevation_error:.3g} rad at {d.amplitude:.3g} rad/s, "
             f"{d.frequency:.3g} Hz" if d.feasible else d.reason), d.frequency))
    ok = [d for d in designs.values() if d.feasible]
    if not ok:
        return replace(designs["sine"], waveforms=tuple(verdicts))
    best = min(ok, key=lambda d: d.predicted_cross_elevation_error)
    sine = designs["sine"]
    if sine.feasible and sine.predicted_cross_elevation_error <= (
            best.predicted_cross_elevation_error * TIE):
        best = sine
        why = ("sine: the periodic waveforms tie within 1 % in predicted error (only the "
               "fundamental breaks the wheel free and the wheel's inertia and the structure "
               "filter the harmonics), so the sine wins by having no harmonics to leak and "
               "by the simplest smooth image; the Gaussian sequence leaks its low-frequency "
               "content")
    else:
        why = (f"{best.waveform}: smallest predicted maximum cross-elevation error")
    e_best = best.predicted_cross_elevation_error
    ratios = ", ".join(
        f"{v.waveform} {v.predicted_cross_elevation_error / e_best:.4g}x "
        f"at peak {v.amplitude / best.amplitude:.3g}x"
        for v in verdicts if v.feasible and v.waveform != best.waveform)
    if ratios:
        why += f" (relative error and amplitude: {ratios})"
    return replace(best, waveforms=tuple(verdicts), reason=best.reason + ". Waveform: " + why)


def _gaussian_design(predictor: DitherPredictor, scale: float) -> DitherDesign:
    """Best held Gaussian dither by linear (equivalent-gain) analysis.

    The held sequence of standard deviation A and hold rate f has the two-sided power
    spectrum ``S(F) = A^2 / f sinc^2(F / f)`` (toolkit.friction.dither). Passed through the loop it
    stays Gaussian, and for a Gaussian wheel rate the friction's equivalent gain
    (Bussgang) equals the slope of its Gaussian smooth image, ``N = -linear_gain(Tc,
    sigma_w, "gaussian")``. The wheel's standard deviation solves
    ``sigma_w^2 = int |H_dv / (1 + H_fv N(sigma_w))|^2 S dF``; the pointing error is
    Gaussian with ``sigma_y^2 = int |H_dy - H_fy N H_dv / (1 + H_fv N)|^2 S dF``, and its
    expected maximum over the 5 s window is ``sigma_y sqrt(2 ln(nu T))`` (Rice, with
    ``nu`` twice the rms bandwidth). Added: the decayed start-up error, as for the
    periodic waveforms. The search covers every third candidate hold rate and 40
    standard deviations from 0.05 to 20 times ``scale`` (rad/s). Assumed: the friction's
    distortion beyond its equivalent gain
    is neglected, the slow rate is small against sigma_w (checked by the linear band),
    and breakaway at reversals, which a random dither does not have, is not checked.
    ``predictor`` is that of a periodic design on the same axis and settings (its
    frequency responses are not used, its start-up error and averaged loop are).
    """
    from toolkit.friction import linear_band, linear_gain
    loop, Tc = predictor.loop, predictor.Tc
    outs = ["velocity"] + [o for o in ("cross_elevation_error", "elevation_error")
                           if o in loop.outputs]
    freqs = predictor.frequencies[::3]
    n_unit = -float(linear_gain(Tc, 1.0, "gaussian"))  # N = n_unit / sigma_w
    pred = predictor._engine
    start = predictor.start_error
    band = float(linear_band(0.05, "gaussian"))
    v_s = abs(float(pred.y_exo[0]))
    window = 5.0
    best = None
    for f_h in freqs:
        F = np.concatenate([np.geomspace(1e-3, 0.999 * f_h, 200),
                            np.linspace(f_h, 20.0 * f_h, 400)])
        H = loop.freqresp(2 * math.pi * F, ["dither", "friction"], outs)
        # spectrum per unit variance; np.sinc(x) is sin(pi x) / (pi x)
        S1 = np.sinc(F / f_h) ** 2 / f_h
        w2 = 2.0 * S1  # two-sided density folded onto F >= 0
        hdv, hfv = H[:, 0, 0], H[:, 0, 1]
        amps = scale * np.geomspace(0.05, 20.0, 40)
        # wheel: sigma_w^2 = A^2 int |H_dv / (1 + H_fv N)|^2 w2 dF, N = n_unit / sigma_w;
        # with sigma_w = A x, x solves x^2 = int |H_dv / (1 + H_fv n_unit / (A x))|^2 w2
        # dF, whose right side / x^2 falls with x: bisection in log x, for all A at once
        x_free = math.sqrt(np.trapezoid(np.abs(hdv) ** 2 * w2, F))

        def excess(x, amps=amps, hdv=hdv, hfv=hfv, w2=w2, F=F):
            N = n_unit / (amps * x)[:, None]
            return np.trapezoid(np.abs(hdv / (1 + hfv * N)) ** 2 * w2, F, axis=1) / x ** 2

        lo = np.full(amps.size, 1e-9 * x_free)
        hi = np.full(amps.size, x_free)
        moves = excess(lo) > 1.0
        for _ in range(40):  # 40 halvings of a 1e9 range in log: 1e-11 relative
            mid = np.sqrt(lo * hi)
            up = excess(mid) > 1.0
            lo = np.where(up, mid, lo)
            hi = np.where(up, hi, mid)
        sig_all = amps * np.sqrt(lo * hi)
        for A, sig_w, ok in zip(amps, sig_all, moves, strict=True):
            if not ok or v_s / sig_w > band:
                continue  # the wheel does not move, or the slow rate leaves the band
            N = n_unit / sig_w
            decay = float(pred.slowest_decay([-N])[0])
            if decay >= 0.0:
                continue
            res = {}
            for j, name in enumerate(outs[1:], start=1):
                Y = H[:, j, 0] - H[:, j, 1] * N * hdv / (1 + hfv * N)
                p_y = np.abs(Y) ** 2 * w2 * A ** 2
                var = np.trapezoid(p_y, F)
                bw = math.sqrt(np.trapezoid(F ** 2 * p_y, F) / max(var, 1e-300))
                crest = math.sqrt(2.0 * math.log(max(2.0 * bw * window, math.e)))
                res[name] = (math.sqrt(var) * crest
                             + start[name] * math.exp(
                                 decay * predictor.settings.transient_time))
            xel = res["cross_elevation_error"]
            if best is None or xel < best[0]:
                best = (xel, float(A), float(f_h), float(sig_w), res)
    if best is None:
        return DitherDesign(
            feasible=False, reason="no Gaussian dither on the grid moves the wheel with a "
            "stable averaged loop inside the linear band", amplitude=None, frequency=None,
            waveform="gaussian", rate=predictor.rate, predicted_cross_elevation_error=None,
            predicted_elevation_error=None, wheel_amplitude=None, dither_leakage=None,
            harmonic_leakage=None, residual=None, **_record(predictor))
    xel, A, f_h, sig_w, res = best
    return DitherDesign(
        feasible=True, reason="equivalent-gain prediction of a held Gaussian dither",
        amplitude=float(A), frequency=float(f_h), waveform="gaussian", rate=predictor.rate,
        predicted_cross_elevation_error=float(xel),
        predicted_elevation_error=res.get("elevation_error"), wheel_amplitude=sig_w,
        dither_leakage=None, harmonic_leakage=None, residual=None, **_record(predictor))


def _design_one(predictor: DitherPredictor) -> DitherDesign:
    """The best periodic dither of ``predictor``'s waveform over its candidates."""
    waveform, freqs = predictor.settings.waveform, predictor.frequencies
    d_break = predictor.breakaway_amplitudes()
    if predictor.settings.amplitudes is not None:
        amps = np.unique(predictor.settings.amplitudes)
        refine = False
    else:
        amps = np.geomspace(0.5 * d_break.min(), 30.0 * d_break.max(), 120)
        refine = True
    # the output waves only where every constraint holds: the search needs no more
    grid = predictor._grid(*predictor._at(None), amps, False, feasible_only=True)
    feas = grid.feasible
    if not np.any(feas):
        return _infeasible(predictor, grid)
    score = np.where(feas, grid.cross_elevation_error, np.inf)
    i_f, i_a = _pick(score, amps)
    f0 = float(freqs[i_f])
    d0 = float(amps[i_a])
    bounds = _neighbour_bounds(grid.masks, i_f, i_a)
    if refine:
        # fine search at the chosen frequency between the neighbouring grid amplitudes
        lo = amps[max(i_a - 1, 0)]
        hi = amps[min(i_a + 1, amps.size - 1)]
        fine = np.geomspace(lo, hi, 101)
        at_f0 = predictor._at([f0])  # one frequency's responses for both evaluations
        g1 = predictor._grid(*at_f0, fine, False, feasible_only=True)
        s1 = np.where(g1.feasible, g1.cross_elevation_error, np.inf)
        if np.isfinite(s1.min()):
            d0 = float(fine[_pick(s1, fine)[1]])
        one, row = predictor._grid(*at_f0, np.array([d0]), False), 0
    else:
        one, row = predictor.evaluate([d0]), i_f
    cons = _constraints(predictor, one, row, 0)
    from types import SimpleNamespace
    av = None
    if waveform == "sine":
        av = averaged_system(predictor.loop, predictor.friction, SimpleNamespace(
            amplitude=d0, frequency=f0, waveform="sine"), rate=predictor.rate)
    xel = float(one.cross_elevation_error[row, 0])
    el = None if one.elevation_error is None else float(one.elevation_error[row, 0])
    binding = [c.name for c in cons if c.satisfied and _tight(c)]
    if binding:
        binds = "binds: " + ", ".join(binding)
    else:
        near = _nearest(cons)
        binds = ("no constraint binds (the minimum of the predicted error lies inside the "
                 "feasible region)" + (f"; nearest: {near}" if near else ""))
    reason = (f"minimum predicted cross-elevation error over "
              f"{counted(freqs.size, 'frequency', 'frequencies')} x "
              f"{counted(amps.size, 'amplitude')}; {binds}; "
              f"neighbouring candidates excluded by: {bounds or 'none'}")
    return DitherDesign(
        feasible=True, reason=reason, amplitude=d0, frequency=f0, waveform=waveform,
        rate=predictor.rate, predicted_cross_elevation_error=xel, predicted_elevation_error=el,
        wheel_amplitude=float(one.wheel_amplitude[row, 0]),
        dither_leakage=float(one.dither_leakage[row, 0]),
        harmonic_leakage=float(one.harmonic_leakage[row, 0]),
        residual=float(one.residual[row, 0]),
        transient=float(one.transient[row, 0]), constraints=tuple(cons), averaged=av,
        binding=tuple(binding), **_record(predictor))


def _nearest(cons) -> str:
    """The satisfied constraint closest to its bound, as ``"name (value/bound = r)"``."""
    best = None
    for c in cons:
        if c.bound == 0 or not c.satisfied:
            continue
        r = c.value / c.bound
        slack = abs(math.log(r)) if r > 0 else math.inf
        if best is None or slack < best[0]:
            best = (slack, c.name, r)
    return "" if best is None else f"{best[1]} (value/bound = {best[2]:.3g})"


def _record(predictor: DitherPredictor) -> dict:
    """What a design records of the settings it was made with."""
    return {"settings": predictor.settings, "mode_frequency": predictor.mode_frequency,
            "sample_rate": predictor.sample_rate}


def _neighbour_bounds(masks: dict, i_f: int, i_a: int) -> str:
    """Which constraints exclude the grid neighbours of the chosen point."""
    shape = next(iter(masks.values())).shape
    out = []
    for label, (j_f, j_a) in (("lower frequency", (i_f - 1, i_a)),
                              ("higher frequency", (i_f + 1, i_a)),
                              ("smaller amplitude", (i_f, i_a - 1)),
                              ("larger amplitude", (i_f, i_a + 1))):
        if not (0 <= j_f < shape[0] and 0 <= j_a < shape[1]):
            continue
        failed = [k for k, m in masks.items() if not m[j_f, j_a]]
        if failed:
            out.append(f"{', '.join(failed)} ({label})")
    return "; ".join(out)


#: predictions within this factor of the best count as ties (below the accuracy)
TIE = 1.01


def _pick(score: np.ndarray, amps: np.ndarray) -> tuple[int, int]:
    """Grid index of the best score; ties within ``TIE`` go to the smallest amplitude,
    then to the lowest frequency."""
    best = score.min()
    cand = np.argwhere(score <= best * TIE)
    order = np.lexsort((cand[:, 0], amps[cand[:, 1]]))
    i_f, i_a = cand[order[0]]
    return int(i_f), int(i_a)


def _start_error(pred: _Predictor, given) -> dict:
    """Start-up error per pointing output, rad: the first breakaway from rest, or
    scaled so that its cross-elevation part is the ``given`` value."""
    first = pred.first_breakaway_error(pred.outs[1:])[1]
    if given is None:
        return first
    ref = first.get("cross_elevation_error", 0.0)
    if ref > 0.0:
        return {k: v * given / ref for k, v in first.items()}
    return {k: given for k in first}


def _tight(c: Constraint) -> bool:
    if c.bound == 0:
        return False
    return abs(c.value / c.bound - 1.0) < 0.02


def _constraints(pred: DitherPredictor, one: Evaluation, row, col) -> list[Constraint]:
    st = pred.settings
    m = one.masks
    f0 = float(one.frequencies[row])
    a = float(one.wheel_amplitude[row, col])
    margin = st.margin
    cons = [
        Constraint("breakaway", float(one.breakaway[row, col]),
                   margin * pred.torque_required, ">=",
                   bool(m["breakaway"][row, col]),
                   (f"design margin {margin:g} x: " if margin != 1.0 else "") + (
                    "torque at the wheel's reversal, w J a (J = 1/(C_v B_f), a the wheel "
                    "amplitude), scaled by sqrt(Ts^2 + (pi Tc/2)^2) / sqrt(Ts^2 + (pi Tc/2)^2"
                    " - (4 Tc/pi)^2) to the applied-torque amplitude of an inertial wheel "
                    "(N m), against sqrt(Ts^2 + (pi Tc/2)^2), the torque that reverses an "
                    "inertial wheel every cycle without sticking"
                    if pred.inertia is not None else
                    "fundamental applied torque on the held wheel, |H_dv/H_fv| |c1| d0 "
                    "(N m), against sqrt(Ts^2 + (pi Tc/2)^2), the torque that reverses an "
                    "inertial wheel every cycle without sticking"), "N m"),
        Constraint("linear_band", float(one.band_ratio[row, col]), pred.band, "<=",
                   bool(m["linear_band"][row, col]),
                   f"slow wheel rate / wheel dither amplitude ({a:.4g} rad/s): the "
                   f"linearised smooth image is within 5 % below the bound", "1"),
        Constraint("structure", f0, pred.f_struct, ">=",
                   bool(m["structure"][row, col]),
                   f"dither frequency (Hz) against {st.min_mode_ratio:g} x the highest "
                   f"significant structural mode, {pred.mode_frequency:.4g} Hz, from "
                   f"{pred.mode_source}", "Hz"),
    ]
    k = float(one.viscous_gain[row, col])
    sig = float(pred.slowest_decay([k])[0])
    cons.append(Constraint(
        "settling", sig, 0.0, "<", bool(sig < 0.0),
        f"slowest pole of the averaged loop (eq. 15, friction as the viscous gain k = "
        f"{k:.4g} N m s/rad), real part in 1/s: the slow loop must "
        f"be stable; the start-up error {pred.start_error.get('cross_elevation_error', 0):.3g}"
        f" rad decays to {float(one.transient[row, col]):.3g} rad in "
        f"{st.transient_time:g} s, which the prediction includes. Too small a dither "
        f"makes k so large that it slows or destabilises the position loop", "1/s"))
    if "delivery" in m:
        cons.append(Constraint(
            "delivery", float(one.delivery[row]), st.min_delivery, ">=",
            bool(m["delivery"][row, col]),
            "|H_dv(j w0)| / max |H_dv| over [structural limit, w0]: roll-off of the wheel "
            "rate per commanded dither, i.e. what the rate loop and drives still deliver "
            "at the dither frequency compared with the lowest admissible frequencies", "1"))
    if "sampling" in m:
        cons.append(Constraint(
            "sampling", pred.sample_rate / f0, st.samples_per_period, ">=",
            bool(m["sampling"][row, col]),
            f"controller samples per dither period at {pred.sample_rate:g} Hz", "1"))
    if "budget" in m:
        cons.append(Constraint(
            "budget", float(one.cross_elevation_error[row, col]), st.budget, "<=",
            bool(m["budget"][row, col]),
            "predicted maximum cross-elevation (and elevation) error, rad", "rad"))
    return cons


def _infeasible(pred: DitherPredictor, grid: Evaluation) -> DitherDesign:
    conflicts = _conflicts(pred, grid)
    why = "; ".join(c.text for c in conflicts)
    return DitherDesign(
        feasible=False, reason=why, amplitude=None, frequency=None,
        waveform=pred.settings.waveform, rate=pred.rate, predicted_cross_elevation_error=None,
        predicted_elevation_error=None, wheel_amplitude=None, dither_leakage=None,
        harmonic_leakage=None, residual=None, constraints=(), conflicts=tuple(conflicts),
        **_record(pred))


def _g(x: float) -> str:
    return f"{x:.4g}"


def _conflicts(pred: DitherPredictor, grid: Evaluation) -> list[Conflict]:
    """Why no candidate is feasible: the conflicting constraints with their limits in
    units and the options that relax each.

    The frequency constraints are checked as intervals first (the structure's lower
    bound against the sampling's upper bound, independently of the candidate grid),
    then the constraints that no candidate at an admissible frequency meets, then the
    budget against the smallest error predicted where every other constraint holds.
    When each constraint holds somewhere but never all together, the two met least
    often are named.
    """
    from toolkit.core.units import DEG, MDEG
    st = pred.settings
    masks, f, amps = grid.masks, grid.frequencies, grid.amplitudes
    sr, spp, mmr, f_mode = (pred.sample_rate, st.samples_per_period, st.min_mode_ratio,
                            pred.mode_frequency)
    f_struct = pred.f_struct
    f_samp = None if sr is None else sr / spp
    out: list[Conflict] = []

    def structure(f_avail, extra=()):
        relax = list(extra)
        if f_avail is not None and f_mode > 0 and f_avail / f_mode >= 1.0:
            relax.append(Relaxation(
                "min_mode_ratio", "--min-mode-ratio",
                f"lower it to <= {_g(f_avail / f_mode)} (now {_g(mmr)}), accepting a dither "
                f"closer to the structure"))
        return Conflict("structure", ">=", f_struct, "Hz",
                        f"structure needs >= {_g(f_struct)} Hz ({_g(mmr)} x the highest "
                        f"structural mode, {_g(f_mode)} Hz)", tuple(relax))

    def sampling(f_need, extra=()):
        relax = list(extra)
        if sr / f_need >= 2.0:
            relax.append(Relaxation(
                "samples_per_period", "--samples-per-period",
                f"lower it to <= {_g(sr / f_need)} (now {_g(spp)})"))
        relax.append(Relaxation("sample_rate", "--sample-rate",
                                f"a controller at >= {_g(spp * f_need)} Hz (now {_g(sr)} Hz)"))
        return Conflict("sampling", "<=", f_samp, "Hz",
                        f"sampling allows <= {_g(f_samp)} Hz at {_g(sr)} Hz "
                        f"({_g(spp)} samples per period)", tuple(relax))

    if f_samp is not None and f_struct > f_samp:
        return [structure(f_samp), sampling(f_struct)]
    if st.frequencies is not None:
        if not masks["structure"].any():
            out.append(structure(float(f.max()), (Relaxation(
                "frequencies", "--frequency",
                f"a frequency >= {_g(f_struct)} Hz (given: at most {_g(f.max())} Hz)"),)))
        if "sampling" in masks and not masks["sampling"].any():
            out.append(sampling(float(f.min()), (Relaxation(
                "frequencies", "--frequency",
                f"a frequency <= {_g(f_samp)} Hz (given: at least {_g(f.min())} Hz)"),)))
    deliv = grid.delivery
    if not masks["delivery"].any():
        j = int(np.argmax(deliv))
        out.append(Conflict(
            "delivery", ">=", st.min_delivery, "1",
            f"delivery needs >= {_g(st.min_delivery)} of the rate loop's response; the "
            f"best candidate frequency, {_g(f[j])} Hz, delivers {_g(deliv[j])}",
            (Relaxation("min_delivery", "--min-delivery",
                        f"lower it to <= {_g(deliv[j])} (now {_g(st.min_delivery)})"),)))
    if out:
        return out
    rows = np.ones(f.size, dtype=bool)
    for name in ("structure", "sampling", "delivery"):
        if name in masks:
            rows &= masks[name][:, 0]
    more = (Relaxation("amplitudes", None,
                       f"include larger amplitudes (given: at most {_g(amps.max() / DEG)} "
                       f"deg/s)"),) if st.amplitudes is not None else ()
    margin = st.margin
    bound = margin * pred.torque_required
    if not masks["valid"][rows].any():
        return [Conflict(
            "breakaway", ">=", bound, "N m",
            f"breakaway needs >= {_g(bound)} N m at the wheel's reversal ({_g(margin)} x "
            f"{_g(pred.torque_required)} N m); no candidate amplitude reverses the wheel at "
            f"all (its dither amplitude stays below the slow wheel rate)", more)]
    if not masks["breakaway"][rows].any():
        best = float(np.max(grid.breakaway[rows]))
        relax = list(more)
        if best >= pred.torque_required:
            relax.append(Relaxation("margin", "--margin",
                                    f"lower it to <= {_g(best / pred.torque_required)} "
                                    f"(now {_g(margin)})"))
        out.append(Conflict(
            "breakaway", ">=", bound, "N m",
            f"breakaway needs >= {_g(bound)} N m at the wheel's reversal ({_g(margin)} x "
            f"{_g(pred.torque_required)} N m); the candidates reach at most {_g(best)} N m",
            tuple(relax)))
    if not masks["linear_band"][rows].any():
        best = float(np.min(grid.band_ratio[rows]))
        out.append(Conflict(
            "linear_band", "<=", pred.band, "1",
            f"linear band allows slow / dither wheel rate <= {_g(pred.band)}; the candidates "
            f"reach at best {_g(best)}", more))
    if not masks["settling"][rows].any():
        best = float(np.min(grid.decay[rows]))
        out.append(Conflict(
            "settling", "<=", 0.0, "1/s",
            f"settling needs a stable averaged loop; its slowest pole is at "
            f"{_g(best)} 1/s or slower on every candidate", more))
    if out:
        return out
    others = np.ones(grid.feasible.shape, dtype=bool)
    for name, m in masks.items():
        if name != "budget":
            others &= m
    if "budget" in masks and others.any():
        best = float(np.min(grid.cross_elevation_error[others]))
        if grid.elevation_error is not None:
            best = float(np.min(np.maximum(grid.cross_elevation_error,
                                           grid.elevation_error)[others]))
        return [Conflict(
            "budget", "<=", st.budget, "rad",
            f"budget allows <= {_g(st.budget / MDEG)} mdeg; the smallest predicted "
            f"maximum error of a dither meeting every other constraint is "
            f"{_g(best / MDEG)} mdeg",
            (Relaxation("budget", "--budget",
                        f"raise it to >= {_g(best / MDEG)} mdeg (now "
                        f"{_g(st.budget / MDEG)} mdeg)"),))]
    total = grid.feasible.size
    counts = {k: int(np.count_nonzero(m)) for k, m in masks.items()}
    least = sorted(counts, key=counts.get)[:2]
    return [Conflict(
        k, "", 0.0, "1",
        f"{k} holds on {counts[k]} of {total} candidates, never together with the others",
        more) for k in least]


# ---------------------------------------------------------------------------------------
# design chart
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, repr=False)
class DesignChart(_summary.Summary):
    """Predicted maximum cross-elevation error over an (amplitude, frequency) grid.

    Attributes
    ----------
    amplitudes : numpy.ndarray
        Commanded amplitudes, rad/s, shape (na,).
    frequencies : numpy.ndarray
        Frequencies, Hz, shape (nf,).
    cross_elevation_error : numpy.ndarray
        Predicted maximum error, rad, shape (nf, na); NaN where ``predicted`` is False.
    predicted : numpy.ndarray of bool
        Where the prediction applies (the dither reverses the wheel).
    feasible : numpy.ndarray of bool
        Where every constraint holds.
    masks : dict of str to numpy.ndarray of bool
        Each constraint's own region.
    design : DitherDesign
        The chosen point.
    """

    amplitudes: np.ndarray
    frequencies: np.ndarray
    cross_elevation_error: np.ndarray
    predicted: np.ndarray
    feasible: np.ndarray
    masks: dict
    design: DitherDesign

    def _summary(self):
        finite = self.cross_elevation_error[np.isfinite(self.cross_elevation_error)]
        best = float(finite.min()) if finite.size else None
        return (f"DesignChart: {self.frequencies.size} x {self.amplitudes.size} "
                f"(frequency x amplitude) grid, {self.design.waveform} dither", [
                    ("amplitudes", self.amplitudes, "deg/s"),
                    ("frequencies", self.frequencies, "Hz"),
                    ("predicted points", int(np.count_nonzero(self.predicted)), ""),
                    ("feasible points", int(np.count_nonzero(self.feasible)), ""),
                    ("least predicted max |cross-el|", best, "mdeg"),
                    ("chosen amplitude", self.design.amplitude, "deg/s"),
                    ("chosen frequency", self.design.frequency, "Hz"),
                    ("constraints", tuple(self.masks), "")])

    def plot(self, ax=None, *, amplitude_unit: str = "deg/s", error_unit: str = "mdeg"):
        """Contour map of the predicted error (log scales), feasible region, chosen point;
        returns a ``matplotlib.figure.Figure``.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Draw there instead of on a new figure.
        amplitude_unit : {"deg/s", "mdeg/s", "arcsec/s", "rad/s"}
            Unit of the amplitude axis.
        error_unit : {"mdeg", "arcsec", "deg", "rad"}
            Unit of the error (``dither --units``).
        """
        from toolkit.plotting import figures

        ua = figures.unit_factor("amplitude_unit", amplitude_unit,
                                 ("deg/s", "mdeg/s", "arcsec/s", "rad/s"))
        ue = figures.unit_factor("error_unit", error_unit, ("mdeg", "arcsec", "deg", "rad"))
        fig, (a,) = figures.result_axes(ax, 1, height=4.2)
        a.grid(False)
        A, F = np.meshgrid(self.amplitudes / ua, self.frequencies)
        Z = np.where(self.predicted, self.cross_elevation_error / ue, np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            logz = np.log10(Z)
        cs = a.contourf(A, F, logz, levels=20, cmap="viridis")
        cb = fig.colorbar(cs, ax=a)
        cb.set_label(f"log10 predicted max |cross-elevation error| [{error_unit}]")
        a.contour(A, F, self.feasible.astype(float), levels=[0.5], colors="w", linewidths=1.5)
        if self.design.feasible:
            a.plot([self.design.amplitude / ua], [self.design.frequency], "r*", ms=14,
                   label=f"chosen: {self.design.amplitude / ua:.3g} {amplitude_unit}, "
                         f"{self.design.frequency:.3g} Hz")
            a.legend(loc="upper left", fontsize=8)
        a.set_xscale("log")
        a.set_yscale("log")
        figures._plain_log_ticks(a.xaxis, self.amplitudes / ua)
        figures._plain_log_ticks(a.yaxis, self.frequencies)
        a.set_xlabel(f"commanded dither amplitude [{amplitude_unit}]")
        a.set_ylabel("dither frequency [Hz]")
        rate = self.design.rate
        at = "" if rate is None else f" at {_summary.show(rate, 'mdeg/s')} mdeg/s"
        return figures.titled(fig, f"Design chart, {self.design.waveform} dither{at}: "
                                   f"predicted max cross-elevation error; white: edge of "
                                   f"the feasible region", ax)


@single_blas
def design_chart(model_or_plant, friction=None, rate=None, amplitudes=None,
                 frequencies=None, *, settings: DesignSettings | None = None,
                 **options) -> DesignChart:
    """Predicted maximum cross-elevation error over an (amplitude, frequency) grid.

    Parameters
    ----------
    model_or_plant, friction, rate
        As for :func:`select_dither`.
    amplitudes : array_like, optional
        Commanded amplitudes, rad/s; default 60 log-spaced from 1/20 to 20 times the
        chosen one (around the breakaway amplitudes when nothing is feasible).
    frequencies : array_like, optional
        Frequencies, Hz; default 40 log-spaced from half the structural limit to the
        sampling limit (or 20 x the structural limit).
    settings : DesignSettings, optional
        The design's options, as for :func:`select_dither` (its candidate frequencies
        and amplitudes choose the design; the chart's grid is ``amplitudes`` x
        ``frequencies``).
    **options
        Fields of :class:`DesignSettings` by keyword, set on ``settings``.

    Returns
    -------
    DesignChart
    """
    settings = _settings_of(settings, options)
    design = select_dither(model_or_plant, friction, rate, settings=settings)
    # the design records the sample rate and the structural mode it was made with
    sr = design.sample_rate
    f_struct = settings.min_mode_ratio * design.mode_frequency
    if frequencies is None:
        lo = max(0.5 * f_struct, 0.5)
        hi = sr / 2.0 * 0.99 if sr is not None else 20.0 * max(f_struct, 1.0)
        frequencies = np.geomspace(lo, hi, 40)
    pred = DitherPredictor(model_or_plant, replace(settings, frequencies=frequencies),
                           friction=friction, rate=rate)
    if amplitudes is None:
        if design.feasible:
            amps = design.amplitude * np.geomspace(0.05, 20.0, 60)
        else:
            d_break = pred.breakaway_amplitudes()
            amps = np.geomspace(0.2 * d_break.min(), 20.0 * d_break.max(), 60)
    else:
        amps = np.unique(check.finite_array("amplitudes", amplitudes, positive_=True).ravel())
    grid = pred.evaluate(amps)
    xel = np.where(grid.predicted, grid.cross_elevation_error, np.nan)
    return DesignChart(amplitudes=amps, frequencies=pred.frequencies,
                       cross_elevation_error=xel, predicted=np.asarray(grid.predicted),
                       feasible=np.asarray(grid.feasible),
                       masks={k: np.asarray(v) for k, v in grid.masks.items()},
                       design=design)
