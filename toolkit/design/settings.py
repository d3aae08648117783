"""The options of a dither design (:class:`DesignSettings`), each with its default and
checked when made.

:func:`toolkit.design.selection.select_dither`, :func:`toolkit.design.selection.design_chart`,
:class:`toolkit.design.selection.DitherPredictor` and :func:`toolkit.design.validation.validate`
read them from here.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.waveforms import PERIODIC_WAVEFORMS, WAVEFORMS

__all__ = ["MARGIN", "DesignSettings", "with_options"]


#: Default design margin: the factor on the breakaway bound that a chosen dither must
#: meet (``DesignSettings.margin``, ``dither select --margin``). The bound
#: ``sqrt(Ts^2 + (pi Tc/2)^2)`` comes from a one-harmonic (describing-function) wheel
#: motion, an approximation; 1.5 keeps the choice a clear step inside it. Assumed, not
#: calibrated.
MARGIN = 1.5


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
        GBT variant, ``gbt_soft_drive(mu=0.002)``, gets an amplitude whose simulated error
        is 1.505 x the sweep's minimum, at the default simulator step:
        docs/guide/gbt-dithered.md).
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
