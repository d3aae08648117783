"""The options of a dither design (:class:`DesignSettings`), each with its default and
checked when made.

:func:`toolkit.design.selection.select_dither`, :func:`toolkit.design.selection.design_chart`,
:class:`toolkit.design.selection.DitherPredictor` and :func:`toolkit.design.validation.validate`
read them from here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.waveforms import PERIODIC_WAVEFORMS, WAVEFORMS

__all__ = ["MARGIN", "QUENCH_MARGIN", "STRIBECK_QUENCH_MARGIN", "BREAKAWAY_QUENCH_MARGIN",
           "BREAKAWAY_STRIBECK_QUENCH_MARGIN", "QUENCH_RULES", "TRANSIENT_WEIGHT",
           "MAX_AMPLITUDE", "ASSESSMENT_WINDOW", "TRANSIENT_MODELS", "DesignSettings",
           "with_options"]


#: Default design margin: the factor on the breakaway bound that a chosen dither must
#: meet (``DesignSettings.margin``, ``dither select --margin``). The bound
#: ``sqrt(Ts^2 + (pi Tc/2)^2)`` comes from a one-harmonic (describing-function) wheel
#: motion, an approximation; 1.5 keeps the choice a clear step inside it. Assumed, not
#: calibrated.
MARGIN = 1.0

#: The rules of the predicted quench amplitude (``DesignSettings.quench_rule``):
#: ``"dwell"``, the smallest amplitude whose wheel is held at its reversals for at most
#: 5 % of the dither period (:mod:`toolkit.design.dwell`), and ``"breakaway"``, the
#: smallest whose one-harmonic wheel motion meets the breakaway bound (no hold at all)
QUENCH_RULES = ("dwell", "breakaway")

#: Default factor on the predicted quench amplitude that a chosen dither must meet
#: (``DesignSettings.quench_margin``; constraint ``"quench"``) with the dwell rule. On
#: the Karnopp axes of docs/guide/design-accuracy.md the dwell rule's quench was the
#: simulated one within the sweep's resolution (4 %) on six axes and 1.13 times it on
#: the 34-m axis; where the
#: quench binds the simulated error rises steeply below it (the 20-m axis at 100 Hz:
#: stuck 9.4 % of the window and 2.5 times the error at 0.96 times its simulated
#: quench), and 1.05 keeps the choice clear of that. Calibrated on that family. A margin
#: on the amplitude, not on the torque: the wheel's amplitude rises steeply just above
#: the quench (where it bound, the former torque margin of 1.5 was 1.08 x in amplitude
#: on one axis and 1.49 x on another).
QUENCH_MARGIN = 1.05

#: The same for a design made for a Stribeck law (``law=`` a Stribeck): on the three
#: Stribeck axes of the study (Stribeck speed 1 mm/s at the rim) the simulated quench
#: was 1.19 times the dwell rule's on each (0.841 the other way round): the friction
#: stays near Ts while the wheel leaves each reversal slowly, which the Coulomb square
#: wave does not see. 1.25 is that offset times the Karnopp margin (1.23 left the 25-m
#: Stribeck axis at 1.38 x its sweep's minimum, where the simulated error falls steeply
#: just above the quench: 0.83 udeg at 1.23 and 0.60 udeg at 1.27 times the predicted
#: quench). Calibrated on that family.
STRIBECK_QUENCH_MARGIN = 1.25

#: The quench margins of the breakaway rule (``quench_rule="breakaway"``, the rule
#: before the dwell rule): its predicted quench was 0.93 to 1.33 times the simulated on
#: the Karnopp axes of the study (1.03; 1.05 left the 64-m axis at 1.52 x the sweep's
#: minimum, 1.03 at 1.43 x) and 0.845 to 0.90 times on the Stribeck axes (1.22).
#: Calibrated on that family.
BREAKAWAY_QUENCH_MARGIN = 1.03
BREAKAWAY_STRIBECK_QUENCH_MARGIN = 1.22

#: Default weight of the predicted start-up remainder in the error the design minimises
#: (``DesignSettings.transient_weight``): near the knee of the error curve the
#: simulated remainder was up to 3 times the predicted one (the compliant-drive GBT
#: variant, :func:`~toolkit.models.telescope.gbt_soft_drive`, at 41.9 Hz,
#: docs/guide/design-accuracy.md), while the leakage was predicted within 20 %; the
#: choice minimises ``leakage + 3 x remainder`` so that it stays off the knee. The
#: design's predicted error stays ``leakage + remainder``.
TRANSIENT_WEIGHT = 3.0

#: Default largest commanded dither amplitude, rad/s (1 deg/s, azimuth rate;
#: ``DesignSettings.max_amplitude``): about the slew rate of large antennas (the GBT's is
#: 35.2 deg/min, 0.59 deg/s) and well inside that of small ones, a bound on what the
#: drives are asked to add to the rate command. Assumed; the models have no drive rate
#: or torque limit, and without one the simulated error keeps falling with ever larger
#: amplitudes at ever higher frequencies (docs/guide/design-accuracy.md).
MAX_AMPLITUDE = math.radians(1.0)

#: Length of the window over which the predicted maximum errors are taken, s: the
#: paper's 35-40 s (Fig. 10), from ``transient_time`` on.
ASSESSMENT_WINDOW = 5.0

#: The start-up transient models of ``DesignSettings.transient_model``.
TRANSIENT_MODELS = ("averaged", "breakaway")


@keywords
@dataclass(frozen=True, kw_only=True)
class DesignSettings:
    """Every option of the dither design, each with its default, checked when made.

    :func:`~toolkit.design.selection.select_dither`,
    :func:`~toolkit.design.selection.design_chart`,
    :class:`~toolkit.design.selection.DitherPredictor` and
    :func:`toolkit.design.validation.validate` (through ``DitherDesign.settings``) read them
    from here; ``select_dither(model, rate=r, margin=2.0)`` is ``select_dither(model,
    rate=r, settings=DesignSettings(margin=2.0))``. Every field is keyword-only. A bad
    field, or an unknown one, raises :class:`~toolkit.errors.ParameterError` naming it
    (``.parameter`` is the field's name). Derive a variant with
    :func:`dataclasses.replace`.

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
        smallest predicted error; another waveform replaces the sine only when predicted
        1.5 times better (:data:`toolkit.design.choice.WAVEFORM_TIE`).
    min_delivery : float
        Smallest allowed delivery ``|H_dv(j w0)| / max |H_dv(j w)|``, in [0, 1e6], the
        maximum taken over ``w`` from the structural limit (``min_mode_ratio`` x the
        highest mode) up to ``w0``: how far the rate loop and drives have rolled off at
        the dither frequency compared with the lowest admissible frequencies (default
        0.03, about -30 dB, calibrated; 0.1 before the accuracy study of
        docs/guide/design-accuracy.md, where the simulated error kept falling past it
        on the compliant-drive GBT variant (``gbt_soft_drive()``): 0.45 udeg at
        35.7 Hz, delivery 0.06, against 0.90 udeg at 30.7 Hz; at 0.02 the 100-m axis
        of that study met its target against the free grid, 1.37 x instead of 1.6 x,
        but that variant's prediction at the chosen point fell to 0.475 of the
        simulated, below the validation's 1/2).
    max_amplitude : float or None
        Largest commanded dither amplitude, rad/s, > 0 (default :data:`MAX_AMPLITUDE`,
        1 deg/s, assumed; the ``"drive"`` constraint); None: no bound.
    transient_time : float
        Time from the dither reaching full amplitude to the start of the assessment
        window (:data:`ASSESSMENT_WINDOW`, 5 s, long), s, >= 0 (default 35: the paper's
        run, :data:`toolkit.simulation.protocol.PAPER_RUN`, switches the dither on at
        t = 0 and its window starts at 35 s).
    transient_model : {"averaged", "breakaway"}
        How the start-up remainder in the window is predicted. ``"averaged"`` (default):
        the run starts at rest with the dither on, the wheel moves from the first cycle
        and the slow motion is the averaged loop's step response (the smooth image as
        the viscous gain k), whose largest remainder over the window is added
        (:meth:`toolkit.design.engine.PredictionEngine.start_transient`).
        ``"breakaway"``: the error of a stuck start (``start_error``) decayed with the
        averaged loop's slowest pole over ``transient_time``, the model before the
        averaged one; on the axes of docs/guide/design-accuracy.md it overstates the
        remainder up to ten times where the dither is weak or the frequency high.
    start_error : float, optional
        Cross-elevation error (rad, >= 0) the dither has to remove when it comes on
        (read by ``transient_model="breakaway"``; the averaged model starts from rest).
        Default: the error at the first breakaway from rest, from linear analysis (on the
        GBT model it equals the stick-slip cycle's peak-to-peak). Where the undithered
        stick-slip cycle grows well beyond the first breakaway, pass its amplitude (for
        example from :func:`toolkit.analysis.limitcycle.predict_limit_cycle`).
    check_need : bool
        Also decide whether a dither is needed at all (:func:`dither_needed`, the exact
        stick-slip analysis without dither; about 0.1 s on the GBT model).
    margin : float
        Design margin, >= 1: the factor on the breakaway bound that the chosen dither
        must meet (default :data:`MARGIN`, 1: the bound itself; the margin is on the
        amplitude, ``quench_margin``).
    quench_margin : float, optional
        Factor, >= 1, on the predicted quench amplitude at the dither frequency that
        the chosen amplitude must meet (constraint ``"quench"``). Default:
        :data:`QUENCH_MARGIN` (1.05, calibrated), :data:`STRIBECK_QUENCH_MARGIN` (1.25,
        calibrated) when ``law`` is a Stribeck law; with ``quench_rule="breakaway"``
        :data:`BREAKAWAY_QUENCH_MARGIN` (1.03) and
        :data:`BREAKAWAY_STRIBECK_QUENCH_MARGIN` (1.22).
    quench_rule : {"dwell", "breakaway"}, optional
        How the quench amplitude is predicted (:data:`QUENCH_RULES`): "dwell", the
        smallest amplitude whose wheel is held at its reversals for at most 5 % of the
        dither period (:mod:`toolkit.design.dwell`; a sampled controller keeps the
        breakaway rule), or "breakaway", the smallest that reverses the one-harmonic
        wheel without any hold. Default: "dwell", "breakaway" for a LuGre ``law`` (its
        contact hardly sticks; the dwell rule was not measured there).
    transient_weight : float
        Weight, >= 1, of the predicted start-up remainder in the error the search
        minimises (default :data:`TRANSIENT_WEIGHT`, 3, calibrated); 1: the predicted
        error itself.
    law : Karnopp, Stribeck or LuGre, optional
        Design for this friction law where it changes the answer
        (:func:`toolkit.design.law_validation.design_for_law`): with a LuGre law the dither
        must also slide the contact (a ``"lugre_sliding"`` constraint: wheel amplitude
        at least 3 times ``2 pi f Ts / sigma0``), and the amplitude is raised when it
        does not. The linear analysis itself uses the Tc and Ts of the friction law.
    friction_range : mapping, optional
        The friction parameters known only within a range, ``{"mu": (0.0012, 0.002),
        "a": (1.2, 1.3)}`` (SI, keys of :data:`toolkit.models.schema.RANGED`, each
        ``low < high``; stored as a tuple of ``(name, low, high)``): the design then
        minimises the worst predicted error over the range
        (:func:`toolkit.design.robust.robust_design`). Default None: the ranges the
        model's axis file gives (:func:`toolkit.models.ranges.friction_ranges`), none for a model
        without; an empty mapping designs at the nominal friction alone.
    lugre_contact : bool
        With a LuGre ``law``: scale the predicted quench amplitude, the breakaway bound
        and the sliding check by the share of the held-wheel torque the compliant contact
        takes (:meth:`toolkit.design.predictor.DitherPredictor.contact_ratio`). Default
        False: the Karnopp quench and the full sliding check. Measured on two LuGre axes
        only (docs/guide/design-accuracy.md): it brought one within the target and not
        the other, so it is not the default.
    lugre_presliding : bool
        With a LuGre ``law``: where the dither does not slide the contact, predict with
        the contact's presliding spring-damper; where it slides it, the wheel's dither
        amplitude from the contact's describing function; and the slow loop everywhere
        with the contact's smooth image under the dither of its frequency
        (:mod:`toolkit.design.presliding`, :mod:`toolkit.design.lugre_cycle`). A
        presliding dither needs no sliding check, a sliding one need only slide
        (:data:`toolkit.design.law_validation.PRESLIDING_SLIDE_MARGIN`), and the
        design's quench amplitude is the presliding quench. Measured against simulated
        sweeps (docs/guide/design-accuracy.md): 1.00 and 1.00 x the fine sweep's minimum
        on the family's 70-m and 15-m LuGre axes (1.00 and 1.10 x the free grid's),
        predicted quench 1.19 and 1.06 x the simulated, robust worst case 1.00 x on
        both; on the GBT-like model 1.00 x with a 1 um contact and 1.01 x with 5 um, on
        the 64-m and 45-m axes with a 5 um contact 1.00 and 1.36 x. Default True; False
        gives the Karnopp prediction with the full sliding check (1.33, 7.82, 1.59,
        none, 1.35 and 3.70 x on the same six).
        Laws other than LuGre are not affected.

    Examples
    --------
    >>> from toolkit.design.selection import DesignSettings
    >>> DesignSettings(margin=2.0).samples_per_period
    10.0
    >>> DesignSettings(min_mode_ratio=0.5)
    Traceback (most recent call last):
    ...
    toolkit.errors.ParameterError: min_mode_ratio must be >= 1, got 0.5
    >>> from toolkit.errors import ParameterError
    >>> try:
    ...     DesignSettings(margn=2.0)
    ... except ParameterError as err:
    ...     print(err.parameter)
    margn

    See Also
    --------
    toolkit.design.selection.select_dither : the design these options steer.
    with_options : a settings object with some fields set by keyword.
    """

    waveform: str = "sine"
    frequencies: tuple | None = None
    amplitudes: tuple | None = None
    budget: float | None = None
    min_mode_ratio: float = 3.0
    samples_per_period: float = 10.0
    sample_rate: float | None = None
    choose_waveform: bool = False
    min_delivery: float = 0.03
    max_amplitude: float | None = MAX_AMPLITUDE
    transient_time: float = 35.0
    transient_model: str = "averaged"
    start_error: float | None = None
    check_need: bool = True
    margin: float = MARGIN
    quench_margin: float | None = None
    quench_rule: str | None = None
    transient_weight: float = TRANSIENT_WEIGHT
    law: object = None
    friction_range: object = None
    lugre_contact: bool = False
    lugre_presliding: bool = True

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        for name in ("choose_waveform", "check_need", "lugre_contact", "lugre_presliding"):
            if not isinstance(getattr(self, name), bool):
                raise check.ParameterTypeError(
                    name, f"{name} must be True or False, got {getattr(self, name)!r}")
        check.choice("transient_model", self.transient_model, TRANSIENT_MODELS)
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
        put("min_mode_ratio", check.magnitude("min_mode_ratio", mmr))
        spp = check.real_scalar("samples_per_period", self.samples_per_period)
        if spp < 2.0:
            raise check.ParameterError(
                "samples_per_period",
                f"samples_per_period must be >= 2, got {self.samples_per_period!r}")
        put("samples_per_period", check.magnitude("samples_per_period", spp))
        margin = check.real_scalar("margin", self.margin)
        if margin < 1.0:
            raise check.ParameterError(
                "margin", f"margin must be >= 1 (a factor on the breakaway bound), got "
                          f"{self.margin!r}")
        put("margin", check.magnitude("margin", margin))
        from toolkit.friction.laws import LuGre, Stribeck

        if self.quench_rule is None:
            put("quench_rule", "breakaway" if isinstance(self.law, LuGre) else "dwell")
        check.choice("quench_rule", self.quench_rule, QUENCH_RULES)
        if self.quench_margin is None:
            stribeck = isinstance(self.law, Stribeck)
            if self.quench_rule == "dwell":
                put("quench_margin", STRIBECK_QUENCH_MARGIN if stribeck else QUENCH_MARGIN)
            else:
                put("quench_margin", BREAKAWAY_STRIBECK_QUENCH_MARGIN if stribeck
                    else BREAKAWAY_QUENCH_MARGIN)
        for name in ("quench_margin", "transient_weight"):
            val = check.real_scalar(name, getattr(self, name))
            if val < 1.0:
                raise check.ParameterError(
                    name, f"{name} must be >= 1, got {getattr(self, name)!r}")
            put(name, check.magnitude(name, val))
        put("min_delivery", check.in_range("min_delivery", self.min_delivery, 0.0, 1e6))
        put("transient_time", check.nonnegative("transient_time", self.transient_time))
        # within the magnitudes the numerics hold: a sample rate of 1e300 Hz has no
        # finite dither amplitude
        for name, unit in (("budget", "rad"), ("sample_rate", "Hz"), ("max_amplitude", "rad/s")):
            if getattr(self, name) is not None:
                put(name, check.magnitude(name, getattr(self, name), unit=unit))
        if self.start_error is not None:
            put("start_error", check.nonnegative("start_error", self.start_error))
        if self.friction_range is not None:
            put("friction_range", _friction_range(self.friction_range))


def _friction_range(value) -> tuple:
    """``friction_range`` checked: a mapping (or pairs) of RANGED names to
    ``(low, high)`` -> a tuple of ``(name, low, high)`` in RANGED order."""
    from toolkit.models.schema import RANGED, check_value

    if isinstance(value, tuple) and all(isinstance(v, tuple) and len(v) == 3 for v in value):
        value = {k: (lo, hi) for k, lo, hi in value}
    if not isinstance(value, Mapping):
        raise check.ParameterTypeError(
            "friction_range", f"friction_range must be a mapping such as {{'mu': (0.0012, "
                              f"0.002)}}, got {value!r}")
    out = []
    for k in value:
        if k not in RANGED:
            raise check.ParameterError(
                "friction_range", f"friction_range: {k!r} is not a friction parameter; "
                                  f"allowed: {', '.join(RANGED)}")
    for k in RANGED:
        if k not in value:
            continue
        pair = value[k]
        if not isinstance(pair, tuple | list) or len(pair) != 2:
            raise check.ParameterError(
                "friction_range", f"friction_range[{k!r}] must be (low, high), got {pair!r}")
        lo, hi = check_value(k, pair[0]), check_value(k, pair[1])
        if not lo < hi:
            raise check.ParameterError(
                "friction_range", f"friction_range[{k!r}]: low {lo!r} must be below high "
                                  f"{hi!r}")
        out.append((k, float(lo), float(hi)))
    return tuple(out)


@keywords
def with_options(settings: DesignSettings | None, /, **options) -> DesignSettings:
    """``settings`` (default :class:`DesignSettings`) with the fields ``options`` set.

    Parameters
    ----------
    settings : DesignSettings or None
        The options to start from; None: the defaults.
    **options
        Fields of :class:`DesignSettings` by name; an unknown one is a
        :class:`~toolkit.errors.ParameterError` naming it.

    Returns
    -------
    DesignSettings

    See Also
    --------
    toolkit.design.selection.select_dither : takes these options as keywords.
    """
    names = [f.name for f in fields(DesignSettings)]
    unknown = [k for k in options if k not in names]
    if unknown:
        raise check.ParameterError(
            unknown[0], f"{unknown[0]!r} is not a design option; the options (fields of "
                        f"DesignSettings) are: {', '.join(names)}")
    if settings is None:
        return DesignSettings(**options)
    if not isinstance(settings, DesignSettings):
        raise check.ParameterTypeError(
            "settings", f"settings must be a DesignSettings, got {type(settings).__name__}")
    return replace(settings, **options) if options else settings
