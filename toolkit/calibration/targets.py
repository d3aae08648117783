"""What a calibration fits and to what: the targets (measured numbers of the axis), the
free parameters with their bounds, and the settings of the runs that evaluate them.
The quantities, the cost of a target and the search are described in
:mod:`toolkit.calibration.fitting`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import KW_ONLY, dataclass, field

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.core.units import MDEG, UNITS
from toolkit.models.schema import SCHEMA, check_value
from toolkit.simulation.protocol import PAPER_RUN

__all__ = ["QUANTITIES", "KIND_ORDER", "BOUNDS", "DITHERED", "Target", "FreeParameter",
           "Settings", "unit_shown", "show_value"]

#: quantity -> (SI unit, needs a rate, kind of evaluation)
QUANTITIES: Mapping[str, tuple[str, bool, str]] = {
    "cross_elevation_pp": ("rad", True, "window"),
    "cross_elevation_max": ("rad", True, "window"),
    "elevation_max": ("rad", True, "window"),
    "best_dither_amplitude": ("rad/s", True, "sweep"),
    "stuck_fraction": ("1", True, "late"),
    "stick_slip_onset": ("rad/s", False, "onset"),
    "breakaway_torque": ("N m", False, "closed"),
    "rate_bandwidth": ("Hz", False, "linear"),
    "position_bandwidth": ("Hz", False, "linear"),
    "rate_gain_margin": ("1", False, "linear"),
    "position_gain_margin": ("1", False, "linear"),
    "rate_phase_margin": ("rad", False, "linear"),
    "position_phase_margin": ("rad", False, "linear"),
    "min_damping": ("1", False, "linear"),
}
#: the order in which :func:`~toolkit.calibration.quantities.measure` evaluates the kinds
#: of quantity (the cheap first)
KIND_ORDER = {"closed": 0, "linear": 1, "window": 2, "late": 3, "onset": 4, "sweep": 5}
#: the constraints a target may have
BOUNDS = ("at_least", "at_most", "above", "below")
_FLOOR = 1e-3
#: the quantities whose runs may carry a dither
DITHERED = ("cross_elevation_pp", "cross_elevation_max", "elevation_max")


@keywords
@dataclass(frozen=True)
class Target:
    """One measured number of the axis.

    Parameters
    ----------
    quantity, value, rate, tolerance, bounds, name, dither_amplitude, dither_frequency
        The attributes of the same names.

    Attributes
    ----------
    quantity : str
        A key of :data:`QUANTITIES`.
    value : float or None
        The measured value, SI (None for a pure constraint).
    rate : float or None
        Azimuth tracking rate of the measurement, rad/s (simulated quantities only).
    tolerance : float
        Relative error that costs 1 (and up to which the target counts as met).
    bounds : dict
        Constraints ``at_least``, ``at_most``, ``above``, ``below`` (SI).
    name : str
        How the target is named in messages and in the written file.
    dither_amplitude : float or None
        Amplitude of a sine dither in the run, rad/s (window quantities only).
    dither_frequency : float or None
        Its frequency, Hz (window quantities, and ``best_dither_amplitude``).
    """

    quantity: str
    _: KW_ONLY
    value: float | None = None
    rate: float | None = None
    tolerance: float = 0.05
    bounds: Mapping = field(default_factory=dict)
    name: str = ""
    dither_amplitude: float | None = None
    dither_frequency: float | None = None

    def __post_init__(self):
        check.choice("quantity", self.quantity, QUANTITIES)
        unit, needs_rate, _ = QUANTITIES[self.quantity]
        if needs_rate and self.rate is None:
            raise check.ParameterError(
                "target", f"target {self.quantity}: needs a rate (the tracking rate of "
                          f"the measurement, e.g. rate = \"0.3 mdeg/s\")")
        if not needs_rate and self.rate is not None:
            raise check.ParameterError(
                "target", f"target {self.quantity}: takes no rate, got {self.rate!r}")
        if self.rate is not None:
            check.positive(f"target {self.quantity}: rate", self.rate)
        kind = QUANTITIES[self.quantity][2]
        if kind not in ("window", "sweep") and (self.dither_amplitude is not None
                                                or self.dither_frequency is not None):
            raise check.ParameterError(
                "dither_amplitude", f"target {self.quantity}: takes no dither (only "
                                    f"{', '.join(DITHERED)} do)")
        if kind == "sweep":
            if self.dither_frequency is None:
                raise check.ParameterError(
                    "dither_frequency", f"target {self.quantity}: needs dither_frequency "
                                        f"(e.g. dither_frequency = \"30 Hz\")")
            if self.dither_amplitude is not None:
                raise check.ParameterError(
                    "dither_amplitude", f"target {self.quantity}: takes no "
                                        f"dither_amplitude (it sweeps the amplitude)")
        elif (self.dither_amplitude is None) != (self.dither_frequency is None):
            raise check.ParameterError(
                "dither_amplitude", f"target {self.quantity}: give both dither_amplitude "
                                    f"and dither_frequency, or neither")
        for k in ("dither_amplitude", "dither_frequency"):
            if getattr(self, k) is not None:
                object.__setattr__(self, k, check.positive(f"target {self.quantity}: {k}",
                                                           getattr(self, k)))
        if self.value is None and not self.bounds:
            raise check.ParameterError(
                "target", f"target {self.quantity}: give value, or a bound "
                          f"({', '.join(BOUNDS)})")
        if self.value is not None:
            check.positive(f"target {self.quantity}: value", self.value)
        check.in_range(f"target {self.quantity}: tolerance", self.tolerance, 0.0, 10.0,
                       lo_open=True)
        for k, v in self.bounds.items():
            check.choice(f"target {self.quantity}: bound", k, BOUNDS)
            check.real_scalar(f"target {self.quantity}: {k}", v)
        if not self.name:
            object.__setattr__(self, "name", self.describe())

    def describe(self, *, measured: float | None = None, angle_unit: str = "mdeg") -> str:
        """Text of the target with units, e.g. ``cross_elevation_pp 1.4 mdeg at 0.3
        mdeg/s``.

        Parameters
        ----------
        measured : float, optional
            The value reached (SI), shown too.
        angle_unit : str
            Unit of angles, ``"mdeg"`` or ``"arcsec"`` (rates are in mdeg/s).
        """
        unit = unit_shown(self.quantity)
        parts = [self.quantity]
        if self.value is not None:
            parts.append(show_value(self.value, unit=unit, angle_unit=angle_unit))
        for k, v in self.bounds.items():
            parts.append(f"{k.replace('_', ' ')} {show_value(v, unit=unit, angle_unit=angle_unit)}")
        if self.rate is not None:
            parts.append(f"at {show_value(self.rate, unit='rad/s')}")
        if self.dither_amplitude is not None:
            parts.append(f"with a {self.dither_frequency:g} Hz, "
                         f"{show_value(self.dither_amplitude, unit='rad/s-deg')} dither")
        elif self.dither_frequency is not None:
            parts.append(f"with a {self.dither_frequency:g} Hz dither")
        text = " ".join(parts)
        if measured is not None:
            text += f" (reached {show_value(measured, unit=unit, angle_unit=angle_unit)})"
        return text

    def cost(self, measured: float) -> float:
        """The target's cost for the model's value ``measured`` (SI); see
        :mod:`toolkit.calibration.fitting`.

        Parameters
        ----------
        measured : float
            The model's value of the quantity, SI.

        See Also
        --------
        met
        """
        if math.isnan(measured):
            return 1e6
        c = 0.0
        for k, b in self.bounds.items():
            ok = {"at_least": measured >= b, "at_most": measured <= b,
                  "above": measured > b, "below": measured < b}[k]
            if not ok:
                c += 1e3 * (1.0 + abs(measured - b) / max(abs(b), 1e-300))
        if self.value is not None:
            if not math.isfinite(measured):
                return c + 1e6
            m = max(measured, _FLOOR * self.value)
            c += (math.log(m / self.value) / math.log1p(self.tolerance)) ** 2
        return c

    def met(self, measured: float) -> bool:
        """Within the tolerance and inside every bound.

        Parameters
        ----------
        measured : float
            The model's value of the quantity, SI.

        See Also
        --------
        cost
        """
        if math.isnan(measured) or (self.value is not None and not math.isfinite(measured)):
            return False
        inside = all({"at_least": measured >= b, "at_most": measured <= b,
                      "above": measured > b, "below": measured < b}[k]
                     for k, b in self.bounds.items())
        if self.value is None:
            return inside
        return inside and abs(measured / self.value - 1.0) <= self.tolerance


@keywords
@dataclass(frozen=True)
class FreeParameter:
    """A parameter to fit: scalar bounds (SI), or a factor on a per-mode list.

    Parameters
    ----------
    name, bounds, values
        The attributes of the same names.

    Attributes
    ----------
    name : str
        A parameter of :data:`toolkit.models.schema.SCHEMA`.
    bounds : (float, float) or None
        Search interval, SI (for a list parameter: of the factor on all its entries).
    values : tuple of float or None
        Grid values (method ``"grid"``), SI (factors for a list parameter).
    """

    name: str
    _: KW_ONLY
    bounds: tuple[float, float] | None = None
    values: tuple[float, ...] | None = None

    def __post_init__(self):
        if self.name not in SCHEMA:
            raise check.ParameterError(
                "parameters", f"parameters: unknown parameter {self.name!r}; allowed: "
                              f"{', '.join(SCHEMA)}")
        if self.bounds is None and self.values is None:
            raise check.ParameterError(
                f"parameters.{self.name}",
                f"parameters.{self.name}: give bounds = [lo, hi] (or values "
                f"for a grid)")
        if self.bounds is not None:
            lo, hi = self.bounds
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise check.ParameterError(
                    f"parameters.{self.name}",
                    f"parameters.{self.name}: bounds must be finite with "
                    f"lo < hi, got {self.bounds!r}")
        # every end of the search a value the parameter may take (a bound of 0 on a
        # positive parameter left the search nowhere to start and the value unchanged)
        for what, xs in (("scale" if self.is_list else "bounds", self.bounds or ()),
                         ("values", self.values or ())):
            for i, x in enumerate(xs):
                where = f"parameters.{self.name}.{what}[{i}]"
                if self.is_list and what == "scale":
                    if not x > 0.0:
                        raise check.ParameterError(
                            where, f"{where}: a scale factor must be > 0, got {x!r}")
                    continue
                if self.is_list:
                    continue
                try:
                    check_value(self.name, x)
                except check.ParameterError as exc:
                    raise check.ParameterError(where, f"{where}: {exc}") from None

    @property
    def is_list(self) -> bool:
        """A per-mode (list) parameter, fitted as one factor on all its entries."""
        return SCHEMA[self.name][1].startswith("*")


@keywords
@dataclass(frozen=True, kw_only=True)
class Settings:
    """How the simulated quantities are run and the search is made (SI: s, rad/s).

    Parameters
    ----------
    duration : float
        Length of each run from rest, s (default the paper's protocol's, 40 s).
    window : (float, float)
        Window of the window statistics, s.
    transient : float
        Stuck fraction and onset count the sticking after it, s.
    dt : float
        Step of the runs without dither, s.
    onset_bracket : (float, float)
        Rates searched for the stick-slip onset, rad/s.
    method : str
        ``"auto"`` (a coarse grid, then a compass search) or ``"grid"``.
    max_evaluations : int
        Most models the compass search evaluates.
    dither_ramp : float
        Ramp-in of the dither of dithered runs, s.
    dither_dt : float or None
        Step of dithered runs, s (None: the step that resolves the dither).
    dither_amplitudes : sequence of float, optional
        The amplitudes swept for ``best_dither_amplitude``, rad/s.
    """

    duration: float = PAPER_RUN.duration
    window: tuple[float, float] = PAPER_RUN.window
    transient: float = 20.0
    dt: float = PAPER_RUN.dt
    onset_bracket: tuple[float, float] = (1e-2 * math.pi / 180e3, 10.0 * math.pi / 180e3)
    method: str = "auto"
    max_evaluations: int = 200
    dither_ramp: float = PAPER_RUN.ramp
    dither_dt: float | None = PAPER_RUN.dt_dither
    dither_amplitudes: tuple[float, ...] | None = None

    def __post_init__(self):
        check.positive("settings.duration", self.duration)
        check.positive("settings.dt", self.dt)
        t0, t1 = self.window
        if not 0.0 <= t0 < t1 <= self.duration:
            raise check.ParameterError(
                "settings.window", f"settings.window must satisfy 0 <= t0 < t1 <= duration "
                                   f"({self.duration:g} s), got {self.window!r} s")
        if not 0.0 <= self.transient < self.duration:
            raise check.ParameterError(
                "settings.transient", f"settings.transient must lie in [0, duration), got "
                                      f"{self.transient!r} s")
        lo, hi = self.onset_bracket
        if not 0.0 < lo < hi:
            raise check.ParameterError(
                "settings.onset_bracket", f"settings.onset_bracket must satisfy 0 < lo < hi, got "
                                          f"{self.onset_bracket!r} rad/s")
        check.choice("settings.method", self.method, ("auto", "grid"))
        check.integer("settings.max_evaluations", self.max_evaluations, minimum=1)
        check.nonnegative("settings.dither_ramp", self.dither_ramp)
        if self.dither_dt is not None:
            check.positive("settings.dither_dt", self.dither_dt)
        if self.dither_amplitudes is not None:
            amps = tuple(sorted(float(a) for a in check.finite_array(
                "settings.dither_amplitudes", self.dither_amplitudes, positive_=True).ravel()))
            if not amps:
                raise check.ParameterError("settings.dither_amplitudes",
                                           "settings.dither_amplitudes must not be empty")
            object.__setattr__(self, "dither_amplitudes", amps)


@keywords
def unit_shown(quantity: str) -> str:
    """The SI unit of a quantity, with "rad-deg" for angles shown in degrees.

    Parameters
    ----------
    quantity : str
        A key of :data:`QUANTITIES`.

    See Also
    --------
    show_value
    """
    return "rad-deg" if quantity.endswith("phase_margin") else QUANTITIES[quantity][0]


@keywords
def show_value(value: float, *, unit: str, angle_unit: str = "mdeg") -> str:
    """A value with its unit for a message: angles in ``angle_unit``, rates in mdeg/s.

    Parameters
    ----------
    value : float
        SI.
    unit : str
        Its unit as :func:`unit_shown` gives it (``"rad-deg"``: an angle in degrees,
        ``"rad/s-deg"``: a rate in deg/s).
    angle_unit : str
        ``"mdeg"`` or ``"arcsec"``.
    """
    if unit == "rad-deg":
        return f"{math.degrees(value):.4g} deg"
    if unit == "rad":
        return f"{value / UNITS[angle_unit][1]:.4g} {angle_unit}"
    if unit == "rad/s":
        return f"{value / MDEG:.4g} mdeg/s"
    if unit == "rad/s-deg":
        return f"{value / (1e3 * MDEG):.4g} deg/s"
    if unit == "1":
        return f"{value:.4g}"
    return f"{value:.4g} {unit}"
