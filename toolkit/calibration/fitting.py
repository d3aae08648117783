"""Calibrate an axis model to measured numbers: fit named parameters within bounds.

A *targets file* names the parameters to fit (with bounds) and the measured numbers::

    [parameters.rate_bandwidth]
    bounds = ["0.1 Hz", "2 Hz"]

    [[target]]
    quantity = "cross_elevation_pp"
    rate = "0.3 mdeg/s"
    value = "1.4 mdeg"
    tolerance = "10 %"

    [[target]]
    quantity = "breakaway_torque"
    value = "1400 N m"

:func:`fit` moves the free parameters until the model's values of the quantities match
the targets; :func:`write_calibrated` writes an axis file whose ``base`` is the
calibrated model's file and whose ``[parameters]`` are the fitted values, each with
``provenance = "calibrated"`` and the targets it serves. ``dither calibrate`` is the
command line of it; ``python -m toolkit.calibration.paper`` (the GBT-like model against the
paper's numbers) is one use of it.

Quantities (:data:`QUANTITIES`), all on the reference simulator from rest (every
state zero, the paper's start), without dither unless the target names one, or on the
friction-free linear loop:

=====================  ======  ===========================================================
quantity               unit    meaning
=====================  ======  ===========================================================
cross_elevation_pp     rad     peak-to-peak cross-elevation error at ``rate``, in the
                               window (default 35-40 s of a 40 s run)
cross_elevation_max    rad     max absolute cross-elevation error, same run and window
elevation_max          rad     max absolute elevation error, same run and window
best_dither_amplitude  rad/s   the dither amplitude (of ``Settings.dither_amplitudes``)
                               whose run at ``rate`` has the smallest max absolute
                               cross-elevation error in the window (the paper's Fig. 8)
stuck_fraction         1       fraction of steps stuck after ``transient`` (default 20 s)
stick_slip_onset       rad/s   the tracking rate above which a run from rest no longer
                               sticks after ``transient`` (geometric bisection of the
                               simulator, to 0.2 %, in ``onset_bracket``)
breakaway_torque       N m     stiction torque per drive at the pinion, Ts / wheels
rate_bandwidth         Hz      gain crossover of the rate loop (TelescopeModel.margins)
position_bandwidth     Hz      gain crossover of the position loop
rate_gain_margin       1       gain margins (factor) ...
position_gain_margin   1
rate_phase_margin      rad     ... and phase margins of the two loops (write "40 deg")
position_phase_margin  rad
min_damping            1       lowest damping ratio of the closed-loop poles (> 0: stable)
=====================  ======  ===========================================================

The three window quantities may name a sine dither, ``dither_amplitude`` (rad/s, added
at the plant's ``dither`` input) and ``dither_frequency`` (Hz): the run then carries it,
ramped in over ``Settings.dither_ramp`` (default the paper's protocol's, 0 s: switched on
at t = 0, :data:`toolkit.simulation.protocol.PAPER_RUN`), at the step ``Settings.dither_dt``
(default the step that resolves it, :func:`toolkit.simulation.steps.resolving_step`);
``best_dither_amplitude`` needs ``dither_frequency`` only.

A target has ``value`` (matched within ``tolerance``, relative, default 5 %) or bounds
``at_least`` / ``at_most`` / ``above`` / ``below`` (constraints). The cost of a value
target is ``(ln(measured / value) / ln(1 + tolerance))^2``, so the tolerance is the
relative error that costs 1; a measured value below 1e-3 of the target counts as 1e-3
of it (a run that does not stick has zero peak-to-peak, and the log needs a floor). A
violated constraint costs ``1e3 (1 + relative violation)``; in a grid search it
excludes the grid point.

Methods: ``"auto"`` (default): in log space for positive bounds, a coarse grid over
the box (9 points for one parameter, 5 per axis for two, 3 beyond), then a compass
search from the grid's best point, to 0.1 % in log (comparing costs only: stick-slip
statistics are piecewise smooth, which defeats finite-difference gradients);
``"grid"``: every combination of each parameter's ``values``, the lowest cost among
the feasible points, the first found winning a tie. Per-mode (list) parameters
are fitted as one factor on all entries (``scale = [lo, hi]``).

Assumptions: the simulator steps are the toolkit's converged ones for runs without
dither (1 ms, settable as ``dt``); the objective is evaluated on the same runs every
time, so it is deterministic, but stick-slip statistics are only piecewise smooth in
the parameters, and a local search can stop in a local minimum: give bounds that bracket
the answer, or a grid.
"""

from __future__ import annotations

import itertools
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.threads import single_blas
from toolkit.simulation.protocol import PAPER_RUN

__all__ = ["Target", "FreeParameter", "Settings", "FitResult", "QUANTITIES", "measure",
           "fit", "read_targets", "write_calibrated", "write_axis_file", "stick_slip_onset"]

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
_ORDER = {"closed": 0, "linear": 1, "window": 2, "late": 3, "onset": 4, "sweep": 5}
_BOUNDS = ("at_least", "at_most", "above", "below")
_FLOOR = 1e-3
#: the quantities whose runs may carry a dither
_DITHERED = ("cross_elevation_pp", "cross_elevation_max", "elevation_max")


@dataclass(frozen=True)
class Target:
    """One measured number of the axis.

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
    value: float | None = None
    rate: float | None = None
    tolerance: float = 0.05
    bounds: Mapping = field(default_factory=dict)
    name: str = ""
    dither_amplitude: float | None = None
    dither_frequency: float | None = None

    def __post_init__(self):
        from toolkit.core import checks as check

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
                                    f"{', '.join(_DITHERED)} do)")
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
                          f"({', '.join(_BOUNDS)})")
        if self.value is not None:
            check.positive(f"target {self.quantity}: value", self.value)
        check.in_range(f"target {self.quantity}: tolerance", self.tolerance, 0.0, 10.0,
                       lo_open=True)
        for k, v in self.bounds.items():
            check.choice(f"target {self.quantity}: bound", k, _BOUNDS)
            check.real_scalar(f"target {self.quantity}: {k}", v)
        if not self.name:
            object.__setattr__(self, "name", self.describe())

    def describe(self, measured: float | None = None, angle_unit: str = "mdeg") -> str:
        """Text of the target with units, e.g. ``cross_elevation_pp 1.4 mdeg at 0.3
        mdeg/s``; with ``measured``, the value reached too. Angles in ``angle_unit``
        (``"mdeg"`` or ``"arcsec"``), rates in mdeg/s."""
        unit = _unit_shown(self.quantity)
        parts = [self.quantity]
        if self.value is not None:
            parts.append(_show(self.value, unit, angle_unit))
        for k, v in self.bounds.items():
            parts.append(f"{k.replace('_', ' ')} {_show(v, unit, angle_unit)}")
        if self.rate is not None:
            parts.append(f"at {_show(self.rate, 'rad/s')}")
        if self.dither_amplitude is not None:
            parts.append(f"with a {self.dither_frequency:g} Hz, "
                         f"{_show(self.dither_amplitude, 'rad/s-deg')} dither")
        elif self.dither_frequency is not None:
            parts.append(f"with a {self.dither_frequency:g} Hz dither")
        text = " ".join(parts)
        if measured is not None:
            text += f" (reached {_show(measured, unit, angle_unit)})"
        return text

    def cost(self, measured: float) -> float:
        """The target's cost for the model's value ``measured`` (SI); see the module."""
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
        """Within the tolerance and inside every bound."""
        if math.isnan(measured) or (self.value is not None and not math.isfinite(measured)):
            return False
        inside = all({"at_least": measured >= b, "at_most": measured <= b,
                      "above": measured > b, "below": measured < b}[k]
                     for k, b in self.bounds.items())
        if self.value is None:
            return inside
        return inside and abs(measured / self.value - 1.0) <= self.tolerance


@dataclass(frozen=True)
class FreeParameter:
    """A parameter to fit: scalar bounds (SI), or a factor on a per-mode list.

    Attributes
    ----------
    name : str
        A parameter of :data:`toolkit.models.telescope.SCHEMA`.
    bounds : (float, float) or None
        Search interval, SI (for a list parameter: of the factor on all its entries).
    values : tuple of float or None
        Grid values (method ``"grid"``), SI (factors for a list parameter).
    """

    name: str
    bounds: tuple[float, float] | None = None
    values: tuple[float, ...] | None = None

    def __post_init__(self):
        from toolkit.models.telescope import SCHEMA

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

    @property
    def is_list(self) -> bool:
        from toolkit.models.telescope import SCHEMA

        return SCHEMA[self.name][1].startswith("*")


@dataclass(frozen=True)
class Settings:
    """How the simulated quantities are run (SI: s, rad/s).

    ``duration`` of each run from rest, ``window`` of the window statistics,
    ``transient`` (stuck fraction and onset count sticking after it), ``dt`` the step,
    ``onset_bracket`` the rates searched for the onset. Dithered runs: ``dither_ramp``
    (s) the ramp-in of the dither, ``dither_dt`` (s) their step (None: the step that
    resolves the dither), ``dither_amplitudes`` (rad/s) the sweep of
    ``best_dither_amplitude``.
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
        from toolkit.core import checks as check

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
        check.integer("settings.max_evaluations", self.max_evaluations, 1)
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


def _unit_shown(quantity: str) -> str:
    """The SI unit of a quantity, with "rad-deg" for angles shown in degrees."""
    return "rad-deg" if quantity.endswith("phase_margin") else QUANTITIES[quantity][0]


def _show(value: float, unit: str, angle_unit: str = "mdeg") -> str:
    from toolkit.core.units import MDEG, UNITS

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


# ----------------------------------------------------------------------------- measuring
def measure(model, targets: Sequence[Target], settings: Settings = Settings(), *,
            stop_on_violation: bool = False) -> list[float]:
    """The model's value of each target's quantity (SI), in the targets' order.

    Runs sharing a rate and window are simulated once, in one batch. With
    ``stop_on_violation`` the cheap quantities go first and, once a constraint is
    violated, the rest are NaN (a grid search skips the point).
    """
    from toolkit.simulation.simulator import simulate_batch

    out = [math.nan] * len(targets)
    order = sorted(range(len(targets)), key=lambda i: _ORDER[QUANTITIES[targets[i].quantity][2]])
    margins = None
    runs: dict = {}

    def batch(kind: str, keys) -> None:
        """Simulate the runs ``keys`` (rate, dither amplitude, dither frequency; None
        for no dither) not yet run: the undithered ones at ``settings.dt``, the
        dithered ones in one batch at ``settings.dither_dt``."""
        win = settings.window if kind == "window" else (settings.transient,
                                                         settings.duration)
        need = [k for k in keys if (kind, k) not in runs]
        for dithered in (False, True):
            group = [k for k in need if (k[1] is not None) == dithered]
            if not group:
                continue
            S = simulate_batch(model.plant, [{"inputs": _run_inputs(k, settings)}
                                             for k in group],
                               settings.duration,
                               settings.dither_dt if dithered else settings.dt,
                               friction=model.friction, summary=win)
            for i, k in enumerate(group):
                runs[(kind, k)] = (S, i)

    def key(x):
        return (x.rate, x.dither_amplitude, x.dither_frequency)

    for i in order:
        t = targets[i]
        kind = QUANTITIES[t.quantity][2]
        if kind == "closed":
            val = model.pinion_friction[1]
        elif kind == "linear":
            if margins is None:
                margins = model.margins()
            loop, what = t.quantity.split("_", 1)
            if t.quantity == "min_damping":
                val = margins.min_damping
            elif what == "bandwidth":
                val = _crossover(model, loop, getattr(margins, f"{loop}_crossover"))
            elif what == "gain_margin":
                val = getattr(margins, f"{loop}_gain_margin")
            else:
                val = math.radians(getattr(margins, f"{loop}_phase_margin"))
        elif kind == "window":
            batch("window", sorted({key(x) for x in targets
                                    if QUANTITIES[x.quantity][2] == "window"},
                                   key=_sort_key))
            S, j = runs[("window", key(t))]
            stat, output = {"cross_elevation_pp": ("peak_to_peak", "cross_elevation_error"),
                            "cross_elevation_max": ("max_abs", "cross_elevation_error"),
                            "elevation_max": ("max_abs", "elevation_error")}[t.quantity]
            val = getattr(S, stat)(output)[j]
        elif kind == "late":
            batch("late", sorted({key(x) for x in targets
                                  if QUANTITIES[x.quantity][2] == "late"}, key=_sort_key))
            S, j = runs[("late", key(t))]
            val = S.stuck_fraction[j]
        elif kind == "sweep":
            amps = settings.dither_amplitudes
            if amps is None:
                raise check.ParameterError(
                    "settings.dither_amplitudes",
                    f"target {t.quantity}: needs settings.dither_amplitudes, the "
                    f"amplitudes to sweep (rad/s)")
            keys = [(t.rate, a, t.dither_frequency) for a in amps]
            batch("window", keys)
            xel = [runs[("window", k)][0].max_abs("cross_elevation_error")[
                runs[("window", k)][1]] for k in keys]
            val = amps[int(np.argmin(xel))]
        else:
            val = stick_slip_onset(model, settings)
        out[i] = float(val)
        if stop_on_violation and t.bounds and not t.met(out[i]) and t.value is None:
            break
    return out


def _sort_key(k):
    return tuple(-1.0 if v is None else v for v in k)


def _run_inputs(key, settings: Settings) -> dict:
    """Inputs of the run ``key`` = (rate, dither amplitude, dither frequency)."""
    rate, amp, freq = key
    if amp is None:
        return {"rate": rate}
    from toolkit.friction.dither import Dither

    return {"rate": rate, "dither": Dither(amp, freq, ramp=settings.dither_ramp)}


def _crossover(model, loop: str, f_grid: float) -> float:
    """The loop's lowest gain crossover (Hz), refined from the 0.2 % frequency grid of
    TelescopeModel.margins to 1e-9 relative by root-finding ln|L(f)| = 0."""
    from scipy.optimize import brentq

    if not math.isfinite(f_grid):
        return f_grid
    k = 0 if loop == "rate" else 1

    def g(lf):
        return math.log(abs(complex(model.loop_responses(np.array([math.exp(lf)]))[k][0])))

    a, b = math.log(f_grid) - 0.01, math.log(f_grid) + 0.01
    if g(a) * g(b) > 0:
        return f_grid
    return math.exp(brentq(g, a, b, xtol=1e-10))


def stick_slip_onset(model, settings: Settings = Settings(), rounds: int = 4,
                     points: int = 7) -> float:
    """The tracking rate (rad/s) above which a run from rest stops sticking after
    ``settings.transient``.

    Geometric search in ``settings.onset_bracket``: each round simulates ``points``
    rates spaced evenly in log between the last sticking and the first smooth rate
    (one batch), shrinking the bracket ``points + 1`` times; 4 rounds of 7 take the
    default 1000 x bracket to 0.2 %. The onset is assumed unique (sticking below,
    smooth above). Returns the bracket's end when the axis sticks at its top (onset
    above it) or is smooth at its bottom (below it); the geometric mean of the final
    bracket otherwise.
    """
    from toolkit.simulation.simulator import simulate_batch

    lo, hi = settings.onset_bracket

    def sticks(rates):
        S = simulate_batch(model.plant, [{"inputs": {"rate": r}} for r in rates],
                           settings.duration, settings.dt, friction=model.friction,
                           summary=(settings.transient, settings.duration))
        return [bool(s > 0.0) for s in S.stuck_fraction]

    ends = sticks([lo, hi])
    if not ends[0]:
        return lo
    if ends[1]:
        return hi
    for _ in range(rounds):
        rates = list(np.geomspace(lo, hi, points + 2)[1:-1])
        st = sticks(rates)
        for r, s in zip(rates, st, strict=True):
            if s:
                lo = r
            else:
                hi = r
                break
    return math.sqrt(lo * hi)


# ----------------------------------------------------------------------------- fitting
@dataclass(repr=False)
class FitResult(_summary.Summary):
    """The outcome of :func:`fit`.

    Attributes
    ----------
    values : dict
        Fitted parameter values, SI (lists for per-mode parameters).
    model : TelescopeModel
        The model with the fitted values.
    targets : list of Target
    before, after : list of float
        Each target's quantity on the starting model and on the fitted one, SI.
    cost : float
        Total cost at the fit.
    evaluations : int
        Models evaluated.
    """

    values: dict
    model: object
    targets: list
    before: list
    after: list
    cost: float
    evaluations: int

    @property
    def met(self) -> bool:
        return all(t.met(v) for t, v in zip(self.targets, self.after, strict=True))

    def _summary(self):
        met = sum(bool(t.met(v)) for t, v in zip(self.targets, self.after, strict=True))
        rows = [("targets met", f"{met} of {len(self.targets)}", ""), ("cost", self.cost, "1"),
                ("evaluations", self.evaluations, ""),
                ("model", getattr(self.model, "name", None), "")]
        from toolkit.models.telescope import SCHEMA

        rows += [(f"fitted {k}", v, _summary.display_unit(SCHEMA[k][0]) if k in SCHEMA else "")
                 for k, v in self.values.items()]
        return f"FitResult: {'every target met' if self.met else 'targets missed'}", rows

    def lines(self, angle_unit: str = "mdeg") -> list[str]:
        """One line per target: met or missed, the target and the values reached
        (angles in ``angle_unit``, ``"mdeg"`` or ``"arcsec"``)."""
        from toolkit.core import checks as check
        from toolkit.core.units import ANGLE_UNITS

        check.choice("angle_unit", angle_unit, ANGLE_UNITS)
        out = []
        for t, b, a in zip(self.targets, self.before, self.after, strict=True):
            unit = _unit_shown(t.quantity)
            out.append(f"[{'met' if t.met(a) else 'MISSED'}] {t.describe(None, angle_unit)}"
                       f": {_show(b, unit, angle_unit)} before, "
                       f"{_show(a, unit, angle_unit)} after")
        return out


def _apply(model, free: Sequence[FreeParameter], x: Sequence[float]) -> dict:
    vals = {}
    for p, xi in zip(free, x, strict=True):
        if p.is_list:
            vals[p.name] = [float(v) * float(xi) for v in model.params[p.name].value]
        else:
            vals[p.name] = float(xi)
    return vals


def _rebuild(model, values: Mapping):
    """``model`` with ``values`` (SI) replacing its parameters; name and path kept."""
    from toolkit.models.telescope import TelescopeModel, check_modes, check_value

    params = dict(model.params)
    for k, v in values.items():
        old = params[k]
        params[k] = type(old)(check_value(k, v), old.unit, old.coordinate, "calibrated",
                              "fitted", origin="fit")
    check_modes(params)
    return TelescopeModel(params, model.name, model.path, model.description)


@single_blas
def fit(model, free: Sequence[FreeParameter], targets: Sequence[Target],
        settings: Settings = Settings(), *, verbose: bool = False) -> FitResult:
    """Fit the ``free`` parameters of ``model`` to ``targets`` (see the module).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The starting model; its values start the local search.
    free : sequence of FreeParameter
    targets : sequence of Target
    settings : Settings
    verbose : bool
        Print each evaluated point.

    Returns
    -------
    FitResult
    """
    free, targets = list(free), list(targets)
    if not free:
        raise check.ParameterError(
            "parameters", "parameters: name at least one parameter to fit")
    if not targets:
        raise check.ParameterError(
            "target", "target: give at least one target")
    names = [p.name for p in free]
    if len(set(names)) != len(names):
        raise check.ParameterError(
            "parameters", f"parameters: each parameter once, got {names}")
    count = [0]
    cache: dict = {}

    def evaluate(x, *, skip=False):
        key = tuple(float(v) for v in x)
        if key in cache:
            return cache[key]
        count[0] += 1
        try:
            m = _rebuild(model, _apply(model, free, x))
            vals = measure(m, targets, settings, stop_on_violation=skip)
        except ValueError:  # a point the schema rejects (e.g. a damping >= 1)
            cache[key] = (math.inf, None)
            return cache[key]
        if skip and any(math.isnan(v) for v in vals):
            cache[key] = (math.inf, vals)
            return cache[key]
        c = sum(t.cost(v) for t, v in zip(targets, vals, strict=True))
        if verbose:
            print("  " + ", ".join(f"{n} {v:.5g}" for n, v in zip(names, key, strict=True))
                  + f": cost {c:.4g}")
        cache[key] = (c, vals)
        return cache[key]

    before = measure(model, targets, settings)
    if settings.method == "grid":
        if any(p.values is None for p in free):
            bad = next(p.name for p in free if p.values is None)
            raise check.ParameterError(
                f"parameters.{bad}", f"parameters.{bad}: method \"grid\" needs values = [...]")
        best, best_cost = None, math.inf
        for x in itertools.product(*(p.values for p in free)):
            c, _ = evaluate(x, skip=True)
            if c < best_cost:
                best, best_cost = x, c
        if best is None:
            raise check.ParameterError(
                "parameters", "no grid point meets the constraints of the targets")
        xbest = list(best)
    else:
        for p in free:
            if p.bounds is None:
                raise check.ParameterError(
                    f"parameters.{p.name}",
                    f"parameters.{p.name}: the search needs bounds = [lo, hi]")
        logs = [p.bounds[0] > 0 for p in free]
        lo = np.array([math.log(p.bounds[0]) if lg else p.bounds[0]
                       for p, lg in zip(free, logs, strict=True)])
        hi = np.array([math.log(p.bounds[1]) if lg else p.bounds[1]
                       for p, lg in zip(free, logs, strict=True)])

        def to_x(u):
            return [math.exp(v) if lg else float(v) for v, lg in zip(u, logs, strict=True)]

        def objective(u):
            u = np.clip(np.asarray(u, dtype=float), lo, hi)
            return evaluate(to_x(u))[0]

        # a coarse grid over the box (9 points for one parameter, 5 per axis for two, 3
        # per axis beyond), then a compass search from its best point: try a step up
        # and down along each axis, move to the best improvement, halve the steps when
        # none improves, stop below 1e-3 (0.1 % in log). Stick-slip statistics are only
        # piecewise smooth (a stick event more or less in the window, an onset that
        # moves by a few % where the transient from rest is long), which defeats
        # finite-difference gradients; a compass search only compares costs.
        per_axis = {1: 9, 2: 5}.get(len(free), 3)
        axes = [np.linspace(a, b, per_axis) for a, b in zip(lo, hi, strict=True)]
        u_best, c_best = 0.5 * (lo + hi), math.inf
        for u in itertools.product(*axes):
            c = objective(u)
            if c < c_best:
                u_best, c_best = np.array(u), c
        step = (hi - lo) / (per_axis - 1) / 2
        while np.max(step) > 1e-3 and count[0] < settings.max_evaluations:
            trial = []
            for k in range(len(free)):
                for sgn in (1.0, -1.0):
                    u = u_best.copy()
                    u[k] = np.clip(u[k] + sgn * step[k], lo[k], hi[k])
                    trial.append((objective(u), tuple(u)))
            c, u = min(trial)
            if c < c_best:
                u_best, c_best = np.array(u), c
            else:
                step = step / 2
        u_best = list(u_best)
        xbest = to_x(u_best)
    values = _apply(model, free, xbest)
    fitted = _rebuild(model, values)
    after = measure(fitted, targets, settings)
    cost = sum(t.cost(v) for t, v in zip(targets, after, strict=True))
    return FitResult(values, fitted, targets, before, after, cost, count[0])


# ----------------------------------------------------------------------------- files
def _si(key: str, raw, si_unit: str) -> float:
    from toolkit.models.axisfile import quantity_in_si

    return quantity_in_si(key, raw, None, si_unit)


def _tolerance(key: str, raw) -> float:
    if isinstance(raw, str):
        return _si(key, raw, "1")
    from toolkit.core import checks as check

    return check.positive(key, raw)


def read_targets(path) -> tuple[list[FreeParameter], list[Target], Settings, str | None]:
    """Read a targets file: ``[parameters.NAME]`` with ``bounds`` (or ``values``, or
    ``scale`` for a per-mode list), ``[[target]]`` entries, optional ``[settings]``
    (``duration``, ``window``, ``transient``, ``dt``, ``onset_bracket``, ``method``,
    ``max_evaluations``) and ``name`` (the calibrated axis's name).

    Values carry units as in axis files; bare numbers are SI. Raises ValueError naming
    the key for anything else.
    """
    from toolkit.models.telescope import SCHEMA

    p = Path(path)
    if not p.is_file():
        raise check.ParameterError(
            "path", f"--targets must be an existing TOML file, got {str(path)!r}")
    with open(p, "rb") as fh:
        try:
            table = tomllib.load(fh)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise check.ParameterError(
                "path", f"{p.name} is not valid TOML ({exc})") from None
    unknown = sorted(set(table) - {"parameters", "target", "settings", "name"})
    if unknown:
        raise check.ParameterError(
            unknown[0], f"unknown key {unknown[0]!r}; allowed: name, [parameters.NAME], "
                        f"[[target]], [settings]")
    pars = table.get("parameters", {})
    if not isinstance(pars, Mapping) or not pars:
        raise check.ParameterError(
            "parameters", "parameters: name the parameters to fit, e.g. "
                          "[parameters.rate_bandwidth] bounds = [\"0.1 Hz\", \"2 Hz\"]")
    free = []
    for name, spec in pars.items():
        if name not in SCHEMA:
            raise check.ParameterError(
                "parameters", f"parameters: unknown parameter {name!r}; allowed: "
                              f"{', '.join(SCHEMA)}")
        if not isinstance(spec, Mapping):
            raise check.ParameterError(
                f"parameters.{name}", f"parameters.{name} must be a table with bounds = [lo, hi], "
                                      f"got {spec!r}")
        is_list = SCHEMA[name][1].startswith("*")
        allowed = {"scale", "values"} if is_list else {"bounds", "values"}
        extra = sorted(set(spec) - allowed)
        if extra:
            raise check.ParameterError(
                f"parameters.{name}", f"parameters.{name}: unknown field {extra[0]!r}; allowed: "
                                      f"{', '.join(sorted(allowed))}"
                             + (" (a per-mode list is fitted as one factor: scale = "
                                "[lo, hi])" if is_list and extra[0] == "bounds" else ""))
        unit = "1" if is_list else SCHEMA[name][0]
        bkey = "scale" if is_list else "bounds"
        bounds = None
        if bkey in spec:
            b = spec[bkey]
            if not isinstance(b, list) or len(b) != 2:
                raise check.ParameterError(
                    f"parameters.{name}.{bkey}",
                    f"parameters.{name}.{bkey} must be [lo, hi], got {b!r}")
            bounds = (_si(f"parameters.{name}.{bkey}[0]", b[0], unit),
                      _si(f"parameters.{name}.{bkey}[1]", b[1], unit))
        values = None
        if "values" in spec:
            v = spec["values"]
            if not isinstance(v, list) or not v:
                raise check.ParameterError(
                    f"parameters.{name}.values",
                    f"parameters.{name}.values must be a non-empty list, "
                    f"got {v!r}")
            values = tuple(_si(f"parameters.{name}.values[{i}]", x, unit)
                           for i, x in enumerate(v))
        free.append(FreeParameter(name, bounds, values))
    raw_targets = table.get("target", [])
    if not isinstance(raw_targets, list) or not raw_targets:
        raise check.ParameterError(
            "target", "target: give at least one [[target]] with quantity and value")
    targets = []
    for i, t in enumerate(raw_targets):
        key = f"target[{i}]"
        if not isinstance(t, Mapping):
            raise check.ParameterError(
                key, f"{key} must be a table, got {t!r}")
        extra = sorted(set(t) - {"quantity", "value", "rate", "tolerance", "name",
                                 "dither_amplitude", "dither_frequency", *_BOUNDS})
        if extra:
            raise check.ParameterError(
                key, f"{key}: unknown field {extra[0]!r}; allowed: quantity, value, "
                     f"rate, tolerance, name, dither_amplitude, dither_frequency, "
                     f"{', '.join(_BOUNDS)}")
        q = t.get("quantity")
        if q not in QUANTITIES:
            raise check.ParameterError(
                f"{key}.quantity", f"{key}.quantity must be one of {', '.join(QUANTITIES)}, "
                                   f"got {q!r}")
        unit = QUANTITIES[q][0]
        kw = {}
        if "value" in t:
            kw["value"] = _si(f"{key}.value", t["value"], unit)
        if "rate" in t:
            kw["rate"] = _si(f"{key}.rate", t["rate"], "rad/s")
        if "dither_amplitude" in t:
            kw["dither_amplitude"] = _si(f"{key}.dither_amplitude", t["dither_amplitude"],
                                         "rad/s")
        if "dither_frequency" in t:
            kw["dither_frequency"] = _si(f"{key}.dither_frequency", t["dither_frequency"],
                                         "Hz")
        if "tolerance" in t:
            kw["tolerance"] = _tolerance(f"{key}.tolerance", t["tolerance"])
        if "name" in t:
            if not isinstance(t["name"], str):
                raise check.ParameterError(
                    f"{key}.name", f"{key}.name must be a text, got {t['name']!r}")
            kw["name"] = t["name"]
        kw["bounds"] = {b: _si(f"{key}.{b}", t[b], unit) for b in _BOUNDS if b in t}
        try:
            targets.append(Target(q, **kw))
        except (ValueError, TypeError) as exc:
            raise check.ParameterError(
                key, f"{key}: {exc}") from None
    s = table.get("settings", {})
    if not isinstance(s, Mapping):
        raise check.ParameterError(
            "settings", f"settings must be a table, got {s!r}")
    fields = {"duration": "s", "transient": "s", "dt": "s", "dither_ramp": "s",
              "dither_dt": "s"}
    extra = sorted(set(s) - {*fields, "window", "onset_bracket", "method", "max_evaluations",
                             "dither_amplitudes"})
    if extra:
        raise check.ParameterError(
            "settings", f"settings: unknown field {extra[0]!r}; allowed: duration, window, "
                        f"transient, dt, onset_bracket, method, max_evaluations, "
                        f"dither_ramp, dither_dt, dither_amplitudes")
    kw = {k: _time(f"settings.{k}", s[k]) for k in fields if k in s}
    if "window" in s:
        kw["window"] = _pair("settings.window", s["window"], _time)
    if "onset_bracket" in s:
        kw["onset_bracket"] = _pair("settings.onset_bracket", s["onset_bracket"],
                                    lambda k, v: _si(k, v, "rad/s"))
    for k in ("method", "max_evaluations"):
        if k in s:
            kw[k] = s[k]
    if "dither_amplitudes" in s:
        raw = s["dither_amplitudes"]
        if not isinstance(raw, list) or not raw:
            raise check.ParameterError(
                "settings.dither_amplitudes",
                f"settings.dither_amplitudes must be a non-empty list of rates, got {raw!r}")
        kw["dither_amplitudes"] = tuple(_si(f"settings.dither_amplitudes[{i}]", v, "rad/s")
                                        for i, v in enumerate(raw))
    settings = Settings(**kw)
    name = table.get("name")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise check.ParameterError(
            "name", f"name must be a non-empty text, got {name!r}")
    return free, targets, settings, name


def _time(key: str, raw) -> float:
    from toolkit.core.units import parse_quantity

    if isinstance(raw, bool) or not isinstance(raw, int | float | str):
        raise check.ParameterError(
            key, f"{key} must be a time such as \"40 s\", got {raw!r}")
    if isinstance(raw, str):
        return parse_quantity(raw, "time", name=key)
    return float(raw)


def _pair(key: str, raw, conv) -> tuple[float, float]:
    if not isinstance(raw, list) or len(raw) != 2:
        raise check.ParameterError(
            key, f"{key} must be [lo, hi], got {raw!r}")
    return conv(f"{key}[0]", raw[0]), conv(f"{key}[1]", raw[1])


def write_calibrated(result: FitResult, out, *, base: str | os.PathLike | None = None,
                     name: str | None = None, source: str = "") -> Path:
    """Write the fitted values as an axis file on ``base``.

    Parameters
    ----------
    result : FitResult
    out : path
        The new file. Never the built-in ``toolkit/models/data/gbt.toml``, nor the base itself.
    base : path or None
        The calibrated model's file (written relative to ``out``'s folder); None for the
        built-in GBT-like model (``base = "gbt"``).
    name : str, optional
        The new axis's name (default: the model's name + " (calibrated)").
    source : str
        How the file was made (e.g. the command), recorded with each value.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    name = name or f"{result.model.name} (calibrated)"
    served = "; ".join(t.describe(v) for t, v in zip(result.targets, result.after,
                                                       strict=True))
    header = f"Targets ({'all met' if result.met else 'NOT all met'}): {served}"
    return write_axis_file(out, result.values, {k: served for k in result.values},
                           base=base, name=name, source=source, header=header)


def write_axis_file(out, values: Mapping, targets: Mapping, *, base=None, name: str,
                    source: str = "", header: str = "") -> Path:
    """Write ``values`` (SI) as an axis file on ``base`` with provenance "calibrated".

    ``targets`` maps each parameter to the text of the target(s) it serves; ``base`` is
    a file (written relative to ``out``'s folder) or None for the built-in model. The
    built-in ``toolkit/models/data/gbt.toml`` is never written, nor the base itself.
    """
    from toolkit.models.telescope import GBT_TOML, SCHEMA, is_built_in
    from toolkit.studies.sweeps import atomic_write

    out = Path(out)
    if is_built_in(out):
        raise check.ParameterError(
            "out", f"out: {str(out)!r} is the built-in model file, which is never "
                   f"written; choose another file")
    if base is None or Path(base).resolve() == GBT_TOML.resolve():
        base_text = "gbt"
    else:
        if Path(base).resolve() == out.resolve():
            raise check.ParameterError(
                "out", f"out: {str(out)!r} is the model being calibrated; write the "
                       f"calibration to another file (it names this one as base)")
        base_text = os.path.relpath(Path(base).resolve(), out.resolve().parent)
    lines = [f"# Calibrated axis: the fitted parameters on base {base_text}."]
    if header:
        lines.append(f"# {header}")
    lines += ["", f"name = {_toml_str(name)}", f"base = {_toml_str(base_text)}", "",
              "[parameters]"]
    for key, val in values.items():
        unit = SCHEMA[key][0]
        if isinstance(val, list | tuple):
            text = "[" + ", ".join(repr(float(v)) for v in val) + "]"
        elif unit == "1":
            text = repr(float(val))
        else:
            text = _toml_str(f"{float(val)!r} {unit}")
        lines.append(f"{key} = {{ value = {text}, provenance = \"calibrated\", "
                     f"target = {_toml_str(targets[key])}"
                     + (f", source = {_toml_str(source)}" if source else "") + " }")
    atomic_write(out, "\n".join(lines) + "\n")
    return out


def _toml_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
