"""What a dither design returns, as data: the chosen dither (:class:`DitherDesign`), its
constraints (:class:`Constraint`), and for an infeasible design the conflicting
constraints (:class:`Conflict`) with the options that relax them (:class:`Relaxation`);
the waveform comparison (:class:`WaveformVerdict`).

Made by :func:`toolkit.design.selection.select_dither`; read by
:func:`toolkit.design.validation.validate` and :mod:`toolkit.design.law_validation`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.design.settings import DesignSettings
from toolkit.friction.dither import Dither
from toolkit.simulation.protocol import PAPER_RUN

__all__ = ["Constraint", "Relaxation", "Conflict", "WaveformVerdict", "DitherDesign"]


@keywords
@dataclass(frozen=True, repr=False)
class Constraint(_summary.Summary):
    """One bound on the dither choice, evaluated at the chosen point.

    Parameters
    ----------
    name, value, bound, kind, satisfied, explanation, unit
        The attributes of the same names.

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


@keywords
@dataclass(frozen=True)
class Relaxation:
    """An option that relaxes a constraint of an infeasible design.

    Parameters
    ----------
    keyword, flag, advice
        The attributes of the same names.

    Attributes
    ----------
    keyword : str
        Keyword of :func:`toolkit.design.selection.select_dither`.
    flag : str or None
        Option of ``dither select`` (None when only the API offers it).
    advice : str
        What to set it to, with the number and its unit.
    """

    keyword: str
    flag: str | None
    advice: str


@keywords
@dataclass(frozen=True, repr=False)
class Conflict(_summary.Summary):
    """One constraint that, with the others, leaves no feasible dither.

    Parameters
    ----------
    constraint, kind, limit, unit, text, relax
        The attributes of the same names.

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


@keywords
@dataclass(frozen=True, repr=False)
class WaveformVerdict(_summary.Summary):
    """How one waveform fares at its own best amplitude (``choose_waveform=True``).

    ``amplitude`` in rad/s (peak; standard deviation for gaussian), ``frequency`` in Hz
    (the hold rate for gaussian), ``predicted_cross_elevation_error`` in rad,
    ``fundamental_ratio`` the fundamental per unit peak of a periodic waveform.

    Parameters
    ----------
    waveform : str
        The waveform.
    feasible : bool
        Whether a dither of this waveform meets every constraint.
    amplitude : float or None
        Its best amplitude, rad/s (peak; standard deviation for gaussian).
    predicted_cross_elevation_error : float or None
        The predicted maximum of the design's error output there (cross-elevation for
        an azimuth axis, elevation for an elevation axis), rad.
    fundamental_ratio : float or None
        The fundamental per unit peak of a periodic waveform.
    explanation : str
        Why it fares as it does.
    frequency : float, optional
        Its frequency, Hz (the hold rate for gaussian).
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


@keywords
@dataclass(frozen=True, repr=False)
class DitherDesign(_summary.Summary):
    """A chosen dither and the reasoning behind it, as data.

    Parameters
    ----------
    feasible, reason, amplitude, frequency, waveform, rate, predicted_cross_elevation_error
        The attributes of the same names.
    predicted_elevation_error, wheel_amplitude, dither_leakage, harmonic_leakage, residual
        The attributes of the same names.
    transient, constraints, waveforms, averaged, settings, needed, undithered, conflicts
        The attributes of the same names.
    binding, mode_frequency, sample_rate, quench_amplitude, notes, robust, error_output
        The attributes of the same names.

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
    quench_amplitude : float or None
        Predicted smallest commanded amplitude at the chosen frequency that quenches the
        stick-slip (the breakaway bound without the design margin), rad/s.
    notes : tuple of str
        What the design cannot check or misses, each in words with its numbers: the
        target it cannot check without a simulation, a dither the axis does not need,
        a choice close to the predicted quench.
    robust : RobustDesign or None
        With the friction given as a range: the worst case over it, the case that
        sets it and the quench margin there (:mod:`toolkit.design.robust`); the other
        fields are then the nominal friction's at the chosen dither. None without a
        range.
    error_output : str
        The plant's error output the design minimised (``"cross_elevation_error"`` for
        an azimuth axis, ``"elevation_error"`` for an elevation axis).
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
    quench_amplitude: float | None = None
    notes: tuple = ()
    robust: object = None
    error_output: str = "cross_elevation_error"

    @property
    def predicted_error(self) -> float | None:
        """The predicted maximum of the error the design minimised, rad
        (:attr:`error_output`)."""
        return getattr(self, f"predicted_{self.error_output}")

    @property
    def verdict(self) -> str:
        """``"feasible"`` or ``"infeasible"``: the design's decided verdict."""
        return "feasible" if self.feasible else "infeasible"

    def _summary(self):
        rate = _summary.show(self.rate, unit="mdeg/s")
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

    def dither(self, *, ramp: float = PAPER_RUN.ramp) -> Dither:
        """The chosen dither as a ``toolkit.friction.dither.Dither`` with a ramp-in of ``ramp`` s
        (default the paper's protocol's, :data:`toolkit.simulation.protocol.PAPER_RUN`: switched on
        at t = 0).

        Parameters
        ----------
        ramp : float
            The ramp-in time, s (0: switched on at t = 0).
        """
        if not self.feasible:
            raise ValueError(f"design is not feasible ({self.reason}); there is no dither")
        return Dither(self.amplitude, self.frequency, self.waveform, ramp=ramp)

    def to_dict(self) -> dict:
        """Plain data (numbers in SI, strings, lists) for JSON output."""
        keys = ("feasible", "reason", "amplitude", "frequency", "waveform", "rate",
                "predicted_cross_elevation_error", "predicted_elevation_error",
                "wheel_amplitude", "dither_leakage", "harmonic_leakage", "residual",
                "transient", "needed", "undithered", "quench_amplitude")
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
        out["notes"] = list(self.notes)
        out["robust"] = None if self.robust is None else self.robust.to_dict()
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
