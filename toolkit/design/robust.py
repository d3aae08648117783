"""The robust dither design: a friction known only within a range.

The friction of a real axis is known only within a range (the paper gives mu 0.0012-0.002
and a = Ts/Tc 1.2-1.3 for hard steel); a dither chosen at the nominal friction, just
above the predicted quench there, may let the wheel stick at the range's far corner. With
ranges (an axis file's ``mu = { min = 0.0012, max = 0.002 }``, or
``DesignSettings.friction_range``) :func:`robust_design` chooses the dither that
minimises the *worst* predicted error over the range and meets every constraint at every
point it checks.

What is checked, and why it suffices for the linear prediction:

- The prediction reads the friction through its Coulomb and static levels alone, ``Tc =
  mu r F`` and ``Ts = a Tc`` (:func:`toolkit.design.selection.select_dither`, Notes); the
  Karnopp band ``vc`` does not enter it, so a range of ``vc`` is recorded but adds no
  case. The cases are the corners of the (mu, a) box and the nominal point.
- The quench amplitude, the binding constraint of most designs, is monotone in both: the
  torque that reverses the wheel, ``sqrt(Ts^2 + (pi Tc / 2)^2)``, grows with Tc and Ts,
  and the wheel motion a dither produces falls as the friction's describing function
  grows with Tc. Its worst case is the (mu max, a max) corner; the design checks this
  on the scan below (``RobustDesign.quench_monotone``).
- The predicted error is not monotone: the leakage of the friction's harmonics grows
  with Tc, the start-up remainder depends on the smooth image's gain ``k ~ Tc / a_w``
  and on how far the dither is above that corner's quench. So at the chosen dither the
  design scans the box on a :data:`SCAN` x :data:`SCAN` grid (both ends and interior
  points of each range); an interior point predicted worse than every case by more than
  the ties (:data:`toolkit.design.search.TIE`), or infeasible there, becomes a case and
  the search runs again (at most :data:`ROUNDS` times).

The search is that of :func:`toolkit.design.search.periodic_design` on the same grid of
candidates, with the objective the largest over the cases and the feasible set the
intersection of theirs. A corner's law is the given law with ``Tc`` and ``Ts`` set to the
corner's (the Stribeck and LuGre laws keep their other parameters: their Stribeck speed
and bristle stiffness, which the linear prediction does not read). A LuGre law's sliding
check (:func:`toolkit.design.law_validation.design_for_law`) is made at the corner of the
largest mu and a, where it is hardest.

The error sources of the real servo (the rate sensor's noise, the wind:
:mod:`toolkit.models.budget`) are not in the objective: their linear prediction runs
through the friction-free loop and does not depend on the dither, so they would add the
same amount to every candidate and change neither the choice nor the corner that sets the
worst case; the design's error budget gives them beside it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.design.conflicts import infeasible_design
from toolkit.design.predictor import DitherPredictor
from toolkit.design.results import DitherDesign
from toolkit.design.search import (
    TIE,
    _constraints,
    _neighbour_bounds,
    _objective,
    _pick,
    chosen_design,
    periodic_design,
    quench_amplitude,
)
from toolkit.models.ranges import friction_at

__all__ = ["SCAN", "ROUNDS", "FrictionCase", "RobustDesign", "robust_design",
           "friction_cases"]

#: points per ranged parameter of the scan of the range at the chosen dither (both ends
#: and the middle: the edges' midpoints and the centre of the box are the interior points)
SCAN = 3
#: most searches (the first, and one more per round of interior points added)
ROUNDS = 3

#: the parameters that move the prediction (vc does not enter it)
_PREDICTED = ("mu", "a")


@keywords
@dataclass(frozen=True, repr=False)
class FrictionCase(_summary.Summary):
    """One friction of the range, at the chosen dither.

    Parameters
    ----------
    label, kind, values, Tc, Ts, predicted_cross_elevation_error, objective
        The attributes of the same names.
    quench_amplitude, quench_margin, satisfied, failed, binding
        The attributes of the same names.

    Attributes
    ----------
    label : str
        The point, ``"mu=0.002, a=1.3"``.
    kind : str
        ``"corner"``, ``"nominal"`` or ``"interior"`` (a point of the scan that the
        search added).
    values : tuple of (str, float)
        The ranged parameters' values there (SI).
    Tc, Ts : float
        The friction's Coulomb and static levels there, N m.
    predicted_cross_elevation_error : float
        The predicted maximum cross-elevation error of the chosen dither there, rad.
    objective : float
        What the search minimised there (the error with its start-up remainder weighted,
        ``transient_weight``), rad.
    quench_amplitude : float or None
        The predicted quench amplitude at the chosen frequency there, rad/s (None: none
        quenches).
    quench_margin : float or None
        The chosen amplitude over that quench amplitude.
    satisfied : bool
        Whether every constraint holds there.
    failed : tuple of str
        The constraints that do not hold there.
    binding : tuple of str
        The constraints within 2 % of their bound there.
    """

    label: str
    kind: str
    values: tuple
    Tc: float
    Ts: float
    predicted_cross_elevation_error: float
    objective: float
    quench_amplitude: float | None
    quench_margin: float | None
    satisfied: bool
    failed: tuple = ()
    binding: tuple = ()

    def _summary(self):
        return (f"FrictionCase {self.label} ({self.kind})", [
            ("predicted max |cross-el|", self.predicted_cross_elevation_error, "mdeg"),
            ("quench amplitude", self.quench_amplitude, "deg/s"),
            ("quench margin", self.quench_margin, "1"),
            ("constraints met", self.satisfied, "")])


@keywords
@dataclass(frozen=True, repr=False)
class RobustDesign(_summary.Summary):
    """The worst case of a dither design over its friction's range.

    Parameters
    ----------
    ranges, cases, worst, scanned, scan_worst, scan_worst_label, quench_monotone
        The attributes of the same names.
    added, nominal_design, searches
        The attributes of the same names.

    Attributes
    ----------
    ranges : tuple of (str, float, float)
        The ranged parameters with their ends (SI).
    cases : tuple of FrictionCase
        The points the worst case was taken over (the corners of the (mu, a) box, the
        nominal point and any interior point the scan added), at the chosen dither.
    worst : FrictionCase
        The case with the largest predicted error: the corner that sets the worst case.
    scanned : int
        Points of the scan of the box at the chosen dither (:data:`SCAN` per ranged
        parameter that moves the prediction).
    scan_worst : float
        The largest predicted error on the scan, rad (at most ``worst``'s, within the
        ties, once the search has settled).
    scan_worst_label : str
        Where on the scan it lies.
    quench_monotone : bool
        Whether the predicted quench amplitude on the scan grows with mu and with a (so
        that the (mu max, a max) corner sets the quench).
    added : tuple of str
        The interior points the scan added to the cases.
    nominal_design : dict or None
        The design at the nominal friction alone, for comparison: its ``amplitude``
        (rad/s), ``frequency`` (Hz), ``worst_error`` over the same cases (rad),
        ``worst_label``, ``least_quench_margin`` and ``feasible_everywhere``; None when
        the nominal design is infeasible.
    searches : int
        The searches run (1 + rounds that added interior points).
    """

    ranges: tuple
    cases: tuple
    worst: FrictionCase
    scanned: int
    scan_worst: float
    scan_worst_label: str
    quench_monotone: bool
    added: tuple = ()
    nominal_design: dict | None = None
    searches: int = 1

    def _summary(self):
        return ("RobustDesign: worst case over the friction's range", [
            ("ranges", ", ".join(f"{k} {lo:g}-{hi:g}" for k, lo, hi in self.ranges), ""),
            ("worst predicted max |cross-el|",
             self.worst.predicted_cross_elevation_error, "mdeg"),
            ("set by", self.worst.label, ""),
            ("quench margin there", self.worst.quench_margin, "1"),
            ("scanned points", self.scanned, ""),
            ("quench monotone in mu and a", self.quench_monotone, "")])

    def to_dict(self) -> dict:
        """Plain data (SI numbers, strings, lists) for JSON output.

        Returns
        -------
        dict
        """
        def case(c):
            return {"label": c.label, "kind": c.kind, "values": dict(c.values),
                    "Tc": c.Tc, "Ts": c.Ts,
                    "predicted_cross_elevation_error": c.predicted_cross_elevation_error,
                    "objective": c.objective, "quench_amplitude": c.quench_amplitude,
                    "quench_margin": c.quench_margin, "satisfied": c.satisfied,
                    "failed": list(c.failed), "binding": list(c.binding)}
        return {"ranges": {k: [lo, hi] for k, lo, hi in self.ranges},
                "worst_case_error": self.worst.predicted_cross_elevation_error,
                "worst_case": self.worst.label,
                "worst_case_quench_margin": self.worst.quench_margin,
                "cases": [case(c) for c in self.cases], "scanned": self.scanned,
                "scan_worst_error": self.scan_worst, "scan_worst": self.scan_worst_label,
                "quench_monotone": self.quench_monotone, "added": list(self.added),
                "nominal_design": self.nominal_design, "searches": self.searches,
                "lines": self.lines()}

    def lines(self) -> list[str]:
        """The worst case in words, one line each (rad, rad/s: the command line and the
        design document convert them).

        Returns
        -------
        list of str
        """
        w = self.worst
        rng = ", ".join(f"{k} {lo:.4g} to {hi:.4g}" for k, lo, hi in self.ranges)
        least = min((c for c in self.cases if c.quench_margin is not None),
                    key=lambda c: c.quench_margin, default=None)
        corners = sum(c.kind == "corner" for c in self.cases)
        moved = [k for k, _, _ in self.ranges if k in _PREDICTED]
        out = [f"friction range: {rng}; the dither minimises the worst predicted error over "
               f"{len(self.cases)} cases ("
               + (f"the {corners} corners of the range of {' and '.join(moved)}, "
                  if corners else "") + "the nominal point"
               + (f", {len(self.added)} interior point(s) the scan found worse"
                  if self.added else "") + ")"
               + ("; vc does not enter the prediction" if any(
                   k == "vc" for k, _, _ in self.ranges) else ""),
               f"worst case: predicted max cross-elevation error "
               f"{w.predicted_cross_elevation_error:.4g} rad at {w.label} ({w.kind}); "
               f"quench margin there {_margin(w.quench_margin)} (amplitude over the "
               f"predicted quench amplitude {_rate(w.quench_amplitude)})"]
        if least is not None and least is not w:
            out.append(f"least quench margin: {least.quench_margin:.3g} x at {least.label}")
        out.append(f"scan of the range at the chosen dither: {self.scanned} points, largest "
                   f"predicted error {self.scan_worst:.4g} rad at {self.scan_worst_label}; "
                   f"predicted quench amplitude "
                   + ("grows with mu and a (the high corner sets it)" if self.quench_monotone
                      else "not monotone in mu and a on the scan"))
        n = self.nominal_design
        if n is not None:
            out.append(
                f"the nominal-friction design (amplitude {n['amplitude']:.4g} rad/s, "
                f"{n['frequency']:.4g} Hz) would have a worst case of "
                f"{n['worst_error']:.4g} rad at {n['worst_label']} with a least quench "
                f"margin of {_margin(n['least_quench_margin'])}"
                + ("" if n["feasible_everywhere"] else
                   " and constraints that fail inside the range"))
        return out


def _margin(m):
    return "none (no amplitude quenches)" if m is None else f"{m:.3g} x"


def _rate(q):
    return "none" if q is None else f"{q:.4g} rad/s"


@keywords
def friction_cases(model_or_plant, friction, *, ranges: tuple) -> list[tuple]:
    """The corners and the nominal point of a friction's range, as laws.

    Parameters
    ----------
    model_or_plant : TelescopeModel
        The axis (:func:`toolkit.models.ranges.friction_at` gives its Karnopp law at a
        point).
    friction : friction law
        The law the design is made for (the model's, or a Stribeck or LuGre law of it):
        at a point its ``Tc`` and ``Ts`` are scaled as the model's Karnopp law's are.
    ranges : tuple of (str, float, float)
        The ranged parameters and their ends (SI).

    Returns
    -------
    list of (label, kind, values, law)
        The nominal point first, then the corners of the parameters that move the
        prediction (mu, a).
    """
    nominal = {k: model_or_plant.params[k].value for k in _PREDICTED}
    axes = [(k, (lo, hi)) for k, lo, hi in ranges if k in _PREDICTED]
    out = [("nominal " + _label(nominal), "nominal", tuple(nominal.items()),
            friction)]
    for ends in (itertools.product(*(e for _, e in axes)) if axes else ()):
        vals = {**nominal, **{k: v for (k, _), v in zip(axes, ends, strict=True)}}
        out.append((_label(vals), "corner", tuple(vals.items()),
                    law_at(model_or_plant, friction, vals)))
    return out


@keywords
def law_at(model_or_plant, friction, values: dict):
    """``friction`` with the Coulomb and static levels of the model's law at ``values``.

    Parameters
    ----------
    model_or_plant : TelescopeModel
        The axis.
    friction : friction law
        The nominal law (anything with ``Tc`` and ``Ts``: Karnopp, Stribeck, LuGre).
    values : dict
        ``mu`` and ``a`` (and ``vc``) at the point, SI.

    Returns
    -------
    friction law
    """
    at = friction_at(model_or_plant, **values)
    base = model_or_plant.friction
    if friction is base or (friction.Tc == base.Tc and friction.Ts == base.Ts
                            and type(friction) is type(base)):
        return at
    return replace(friction, Tc=friction.Tc * at.Tc / base.Tc,
                   Ts=friction.Ts * at.Ts / base.Ts)


def _label(values: dict) -> str:
    return ", ".join(f"{k}={v:.4g}" for k, v in values.items())


@keywords
def robust_design(predictor: DitherPredictor, model_or_plant, *, ranges: tuple
                  ) -> DitherDesign:
    """The periodic dither that minimises the worst predicted error over a friction
    range (the module docstring says what is checked).

    Parameters
    ----------
    predictor : DitherPredictor
        The nominal friction's predictor (axis, rate, settings, candidates).
    model_or_plant : TelescopeModel
        The axis (:func:`toolkit.models.ranges.friction_at` gives its law at a point of
        the range).
    ranges : tuple of (str, float, float)
        The ranged parameters and their ends (SI).

    Returns
    -------
    DitherDesign
        The design at the nominal friction (its constraints, prediction and quench
        amplitude are the nominal friction's) with ``robust`` the worst case over the
        range; an infeasible design when no candidate meets every constraint at every
        case.
    """
    cases = friction_cases(model_or_plant, predictor.friction, ranges=ranges)
    nominal = periodic_design(predictor)
    added = []
    design = robust = None
    for search in range(1, ROUNDS + 1):
        preds = [predictor.with_friction(law) if kind != "nominal" else predictor
                 for _, kind, _, law in cases]
        found = _search(predictor, preds)
        if found is None:
            design = infeasible_design(predictor, predictor.evaluate(
                _amplitudes(predictor, preds), feasible_only=True))
            why = "no candidate meets every constraint at every corner"
            if nominal.feasible:  # what the nominal friction's own choice fails, where
                fails = []
                for case, p in zip(cases, preds, strict=True):
                    c = _case(case, p.at_frequencies([nominal.frequency]), nominal.amplitude)
                    if c.failed:
                        fails.append(f"{', '.join(c.failed)} at {c.label}")
                why += (f" (the conflicts above are the nominal friction's; the nominal "
                        f"friction alone admits a dither of amplitude "
                        f"{nominal.amplitude:.4g} rad/s at "
                        f"{nominal.frequency:.4g} Hz, which fails "
                        + ("; ".join(fails) or "nothing") + ")")
            return replace(design, reason=design.reason + "; with the friction's range, " + why)
        design, d0, f0 = found
        at_f0 = [p.at_frequencies([f0]) for p in preds]
        rows = [_case(c, p, d0) for c, p in zip(cases, at_f0, strict=True)]
        scan = _scan(model_or_plant, predictor, at_f0[0], d0, ranges, known=rows)
        top = max(r.objective for r in rows)
        worse = [s for s in scan["points"] if s["objective"] > top * TIE or not s["ok"]]
        if not worse or search == ROUNDS:
            break
        new = max(worse, key=lambda s: (not s["ok"], s["objective"]))
        added.append(new["label"])
        cases.append((new["label"], "interior", tuple(new["values"].items()), new["law"]))
    worst = max(rows, key=lambda r: r.predicted_cross_elevation_error)
    robust = RobustDesign(
        ranges=tuple(ranges), cases=tuple(rows), worst=worst, scanned=len(scan["points"]),
        scan_worst=scan["worst"], scan_worst_label=scan["worst_label"],
        quench_monotone=scan["monotone"], added=tuple(added),
        nominal_design=_nominal_worst(nominal, cases, predictor), searches=search)
    # what binds at any case (the quench at the high-friction corner, most often)
    binding = tuple(dict.fromkeys(b for r in rows for b in r.binding))
    where = "; ".join(f"{', '.join(r.binding)} at {r.label}" for r in rows if r.binding)
    return replace(design, robust=robust, binding=binding, reason=(
        f"worst case over the friction's range ({len(rows)} cases): " + design.reason
        + (f"; over the range binds: {where}" if where else "")))


def _amplitudes(predictor, preds) -> np.ndarray:
    """The candidate amplitudes of the search: the given ones, or the periodic design's
    grid spanning the breakaway amplitudes of every case."""
    if predictor.settings.amplitudes is not None:
        return np.unique(predictor.settings.amplitudes)
    lo = min(float(p.breakaway_amplitudes().min()) for p in preds)
    hi = max(float(p.breakaway_amplitudes().max()) for p in preds)
    return np.geomspace(0.5 * lo, 30.0 * hi, 120)


def _worst_of(grids, settings, loop):
    """The feasible set (every case's) and the worst objective over the cases there."""
    feas = np.ones(grids[0].feasible.shape, dtype=bool)
    for g in grids:
        feas &= g.feasible
    score = np.full(feas.shape, -np.inf)
    for g in grids:
        score = np.maximum(score, np.where(feas, _objective(g, settings, loop), -np.inf))
    return feas, np.where(feas, score, np.inf)


def _search(predictor, preds):
    """The grid search and its refinement at the chosen frequency over the cases;
    ``(design at the nominal friction, d0, f0)`` or None when nothing is feasible."""
    s = predictor.settings
    amps = _amplitudes(predictor, preds)
    grids = [p.evaluate(amps, feasible_only=True) for p in preds]
    feas, score = _worst_of(grids, s, predictor.loop)
    if not np.any(feas):
        return None
    i_f, i_a = _pick(score, amps)
    f0, d0 = float(predictor.frequencies[i_f]), float(amps[i_a])
    masks = {k: np.logical_and.reduce([g.masks[k] for g in grids]) for k in grids[0].masks}
    bounds = _neighbour_bounds(masks, i_f, i_a)
    at = [p.at_frequencies([f0]) for p in preds]
    if s.amplitudes is None:
        fine = np.geomspace(amps[max(i_a - 1, 0)], amps[min(i_a + 1, amps.size - 1)], 101)
        f_feas, f_score = _worst_of([p.evaluate(fine, feasible_only=True) for p in at], s,
                                    predictor.loop)
        if np.any(f_feas):
            d0 = float(fine[_pick(f_score, fine)[1]])
    one = at[0].evaluate(np.array([d0]))
    head = (f"minimum of the worst predicted cross-elevation error over "
            f"{predictor.frequencies.size} frequencies x {amps.size} amplitudes")
    return chosen_design(predictor, at[0], one, 0, d0=d0, f0=f0, head=head,
                         bounds=bounds), d0, f0


def _case(case, at_f0: DitherPredictor, d0: float) -> FrictionCase:
    """One case at the chosen dither (``at_f0``: its predictor at the chosen frequency)."""
    label, kind, values, _ = case
    one = at_f0.evaluate(np.array([d0]))
    q = quench_amplitude(at_f0)
    cons = _constraints(at_f0, one, 0, 0, quench=q)
    return FrictionCase(
        label=label, kind=kind, values=values, Tc=at_f0.Tc, Ts=at_f0.Ts,
        predicted_cross_elevation_error=float(one.cross_elevation_error[0, 0]),
        objective=float(_objective(one, at_f0.settings, at_f0.loop)[0, 0]),
        quench_amplitude=q, quench_margin=None if q is None else d0 / q,
        satisfied=all(c.satisfied for c in cons),
        failed=tuple(c.name for c in cons if not c.satisfied),
        binding=tuple(c.name for c in cons if c.satisfied and c.bound != 0
                      and abs(c.value / c.bound - 1.0) < 0.02))


def _scan(model_or_plant, predictor, at_nominal: DitherPredictor, d0: float,
          ranges: tuple, *, known) -> dict:
    """The predicted error, feasibility and quench amplitude of the chosen dither on a
    :data:`SCAN` x :data:`SCAN` grid of the (mu, a) box (the points of ``known``, the
    cases at the chosen dither, taken from there)."""
    done = {c.label: c for c in known}
    nominal = {k: model_or_plant.params[k].value for k in _PREDICTED}
    axes = {k: np.linspace(lo, hi, SCAN) for k, lo, hi in ranges if k in _PREDICTED}
    names = list(axes)
    points, quench = [], {}
    for idx in itertools.product(*(range(SCAN) for _ in names)):
        vals = {**nominal, **{k: float(axes[k][i]) for k, i in zip(names, idx, strict=True)}}
        label = _label(vals)
        c = done.get(label) or done.get("nominal " + label)
        if c is not None:
            quench[idx] = math.inf if c.quench_amplitude is None else c.quench_amplitude
            points.append({"label": label, "values": vals, "law": None,
                           "error": c.predicted_cross_elevation_error,
                           "objective": c.objective, "ok": c.satisfied})
            continue
        law = law_at(model_or_plant, predictor.friction, vals)
        p = at_nominal.with_friction(law)
        one = p.evaluate(np.array([d0]))
        q = quench_amplitude(p)
        quench[idx] = math.inf if q is None else q
        points.append({"label": label, "values": vals, "law": law,
                       "error": float(one.cross_elevation_error[0, 0]),
                       "objective": float(_objective(one, p.settings, p.loop)[0, 0]),
                       "ok": bool(one.feasible[0, 0])})
    monotone = True
    for idx, q in quench.items():
        for j in range(len(names)):
            nxt = tuple(i + (1 if k == j else 0) for k, i in enumerate(idx))
            if nxt in quench and quench[nxt] < q * (1 - 1e-9):
                monotone = False
    w = max(points, key=lambda s: s["error"])
    return {"points": points, "worst": w["error"], "worst_label": w["label"],
            "monotone": monotone}


def _nominal_worst(nominal: DitherDesign, cases, predictor) -> dict | None:
    """The nominal-friction design's worst case over ``cases``."""
    if not nominal.feasible:
        return None
    rows = []
    for case in cases:
        law = case[3]
        p = (predictor if case[1] == "nominal" else predictor.with_friction(law)
             ).at_frequencies([nominal.frequency])
        rows.append(_case(case, p, nominal.amplitude))
    w = max(rows, key=lambda r: r.predicted_cross_elevation_error)
    margins = [r.quench_margin for r in rows if r.quench_margin is not None]
    return {"amplitude": float(nominal.amplitude), "frequency": float(nominal.frequency),
            "worst_error": w.predicted_cross_elevation_error, "worst_label": w.label,
            "least_quench_margin": min(margins) if len(margins) == len(rows) else None,
            "feasible_everywhere": all(r.satisfied for r in rows)}
