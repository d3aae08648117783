"""The search of a calibration: move the free parameters until the model's values of the
quantities match the targets (the method is described in
:mod:`toolkit.calibration.fitting`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.calibration.quantities import measure
from toolkit.calibration.targets import FreeParameter, Settings, Target, show_value, unit_shown
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.core.threads import single_blas
from toolkit.core.units import ANGLE_UNITS
from toolkit.models.schema import SCHEMA, check_modes, check_value
from toolkit.models.telescope import TelescopeModel

__all__ = ["FitResult", "fit"]


@keywords
@dataclass(repr=False)
class FitResult(_summary.Summary):
    """The outcome of :func:`fit`.

    Parameters
    ----------
    values, model, targets, before, after, cost, evaluations
        The attributes of the same names.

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
        """Every target met."""
        return all(t.met(v) for t, v in zip(self.targets, self.after, strict=True))

    def _summary(self):
        met = sum(bool(t.met(v)) for t, v in zip(self.targets, self.after, strict=True))
        rows = [("targets met", f"{met} of {len(self.targets)}", ""), ("cost", self.cost, "1"),
                ("evaluations", self.evaluations, ""),
                ("model", getattr(self.model, "name", None), "")]
        rows += [(f"fitted {k}", v, _summary.display_unit(SCHEMA[k][0]) if k in SCHEMA else "")
                 for k, v in self.values.items()]
        return f"FitResult: {'every target met' if self.met else 'targets missed'}", rows

    def lines(self, *, angle_unit: str = "mdeg") -> list[str]:
        """One line per target: met or missed, the target and the values reached.

        Parameters
        ----------
        angle_unit : str
            Unit of angles, ``"mdeg"`` or ``"arcsec"``.
        """
        check.choice("angle_unit", angle_unit, ANGLE_UNITS)
        out = []
        for t, b, a in zip(self.targets, self.before, self.after, strict=True):
            unit = unit_shown(t.quantity)
            out.append(f"[{'met' if t.met(a) else 'MISSED'}] "
                       f"{t.describe(angle_unit=angle_unit)}"
                       f": {show_value(b, unit=unit, angle_unit=angle_unit)} before, "
                       f"{show_value(a, unit=unit, angle_unit=angle_unit)} after")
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
    params = dict(getattr(model, "all_params", model.params))  # the servo's too
    for k, v in values.items():
        old = params[k]
        params[k] = type(old)(check_value(k, v), old.unit, old.coordinate, "calibrated",
                              "fitted", origin="fit")
    check_modes(params)
    return TelescopeModel(params, name=model.name, path=model.path,
                          description=model.description)


class _Objective:
    """The cost of a point of the free parameters, each point evaluated once."""

    def __init__(self, model, free, targets, settings, verbose):
        self.model, self.free, self.targets = model, free, targets
        self.settings, self.verbose = settings, verbose
        self.names = [p.name for p in free]
        self.count = 0
        self.cache: dict = {}

    def __call__(self, x, *, skip=False):
        key = tuple(float(v) for v in x)
        if key in self.cache:
            return self.cache[key]
        self.count += 1
        try:
            m = _rebuild(self.model, _apply(self.model, self.free, x))
            vals = measure(m, targets=self.targets, settings=self.settings,
                           stop_on_violation=skip)
        except ValueError:  # a point the schema rejects (e.g. a damping >= 1)
            self.cache[key] = (math.inf, None)
            return self.cache[key]
        if skip and any(math.isnan(v) for v in vals):
            self.cache[key] = (math.inf, vals)
            return self.cache[key]
        c = sum(t.cost(v) for t, v in zip(self.targets, vals, strict=True))
        if self.verbose:
            print("  " + ", ".join(f"{n} {v:.5g}" for n, v in zip(self.names, key, strict=True))
                  + f": cost {c:.4g}")
        self.cache[key] = (c, vals)
        return self.cache[key]


def _check_problem(free: list, targets: list) -> None:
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


def _grid_search(evaluate: _Objective, free: list) -> list:
    """Every combination of the parameters' ``values``: the lowest cost among the
    feasible points, the first found winning a tie."""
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
    return list(best)


def _compass_search(evaluate: _Objective, free: list, max_evaluations: int) -> list:
    """A coarse grid over the box, then a compass search from its best point (in log
    space for positive bounds)."""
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
    while np.max(step) > 1e-3 and evaluate.count < max_evaluations:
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
    return to_x(list(u_best))


@keywords
@single_blas
def fit(model, *, free: Sequence[FreeParameter], targets: Sequence[Target],
        settings: Settings | None = None, verbose: bool = False) -> FitResult:
    """Fit the ``free`` parameters of ``model`` to ``targets`` (see
    :mod:`toolkit.calibration.fitting`).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The starting model; its values start the local search.
    free : sequence of FreeParameter
        The parameters to fit, with their bounds (or grid values).
    targets : sequence of Target
        The measured numbers to match.
    settings : Settings, optional
        The runs and the method (``"auto"`` or ``"grid"``); default ``Settings()``.
    verbose : bool
        Print each evaluated point.

    Returns
    -------
    FitResult

    See Also
    --------
    toolkit.calibration.quantities.measure : the model's values of the quantities.
    toolkit.calibration.targetfile.read_targets : the problem from a targets file.
    toolkit.calibration.writer.write_calibrated : the fit as an axis file.
    """
    settings = Settings() if settings is None else settings
    free, targets = list(free), list(targets)
    _check_problem(free, targets)
    evaluate = _Objective(model, free, targets, settings, verbose)
    before = measure(model, targets=targets, settings=settings)
    if settings.method == "grid":
        xbest = _grid_search(evaluate, free)
    else:
        xbest = _compass_search(evaluate, free, settings.max_evaluations)
    values = _apply(model, free, xbest)
    fitted = _rebuild(model, values)
    after = measure(fitted, targets=targets, settings=settings)
    cost = sum(t.cost(v) for t, v in zip(targets, after, strict=True))
    return FitResult(values, fitted, targets, before, after, cost, evaluate.count)
