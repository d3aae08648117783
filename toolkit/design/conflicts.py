"""Why no dither is feasible: the conflicting constraints, each with its limit in units and
the options that relax it (:func:`conflicts`), and the infeasible design that reports
them (:func:`infeasible_design`).
"""

from __future__ import annotations

import numpy as np

from toolkit.core.signature import keywords
from toolkit.core.units import DEG, MDEG
from toolkit.design.held import MAX_IMAGE_SHARE
from toolkit.design.predictor import DitherPredictor, Evaluation
from toolkit.design.results import Conflict, DitherDesign, Relaxation

__all__ = ["conflicts", "infeasible_design"]


@keywords
def infeasible_design(predictor: DitherPredictor, grid: Evaluation) -> DitherDesign:
    """The infeasible design of ``predictor``'s candidates, with its :func:`conflicts`.

    Parameters
    ----------
    predictor : DitherPredictor
        The axis, rate and settings of the design.
    grid : Evaluation
        The candidates' evaluation, none of them feasible.

    Returns
    -------
    DitherDesign
        ``feasible=False``, the conflicts' statements as ``reason``.

    See Also
    --------
    conflicts : the conflicting constraints.
    """
    found = conflicts(predictor, grid)
    why = "; ".join(c.text for c in found)
    return DitherDesign(
        feasible=False, reason=why, amplitude=None, frequency=None,
        waveform=predictor.settings.waveform, rate=predictor.rate,
        predicted_cross_elevation_error=None, predicted_elevation_error=None,
        wheel_amplitude=None, dither_leakage=None, harmonic_leakage=None, residual=None,
        constraints=(), conflicts=tuple(found), **predictor.recorded())


def _g(x: float) -> str:
    return f"{x:.4g}"


@keywords
def conflicts(predictor: DitherPredictor, grid: Evaluation) -> list[Conflict]:
    """Why no candidate is feasible: the conflicting constraints with their limits in
    units and the options that relax each.

    The frequency constraints are checked as intervals first (the structure's lower
    bound against the sampling's upper bound, independently of the candidate grid),
    then the constraints that no candidate at an admissible frequency meets, then the
    budget against the smallest error predicted where every other constraint holds.
    When each constraint holds somewhere but never all together, the two met least
    often are named.

    Parameters
    ----------
    predictor : DitherPredictor
        The axis, rate and settings of the design.
    grid : Evaluation
        The candidates' evaluation (:meth:`DitherPredictor.evaluate`).

    Returns
    -------
    list of Conflict

    See Also
    --------
    infeasible_design : the design that reports them.
    """
    out = _frequency_conflicts(predictor, grid)
    if out:
        return out
    masks = grid.masks
    rows = np.ones(grid.frequencies.size, dtype=bool)
    for name in ("structure", "sampling", "delivery"):
        if name in masks:
            rows &= masks[name][:, 0]
    more = (Relaxation("amplitudes", None,
                       f"include larger amplitudes (given: at most "
                       f"{_g(grid.amplitudes.max() / DEG)} deg/s)"),
            ) if predictor.settings.amplitudes is not None else ()
    out = _wheel_conflicts(predictor, grid, rows, more)
    if out:
        return out
    return _budget_conflicts(predictor, grid, more)


def _structure(pred: DitherPredictor, f_avail, extra=()) -> Conflict:
    """The structure constraint's lower bound, relaxed by ``min_mode_ratio`` down to
    ``f_avail`` (Hz)."""
    mmr, f_mode, f_struct = pred.settings.min_mode_ratio, pred.mode_frequency, pred.f_struct
    relax = list(extra)
    if f_avail is not None and f_mode > 0 and f_avail / f_mode >= 1.0:
        relax.append(Relaxation(
            "min_mode_ratio", "--min-mode-ratio",
            f"lower it to <= {_g(f_avail / f_mode)} (now {_g(mmr)}), accepting a dither "
            f"closer to the structure"))
    return Conflict("structure", ">=", f_struct, "Hz",
                    f"structure needs >= {_g(f_struct)} Hz ({_g(mmr)} x the highest "
                    f"structural mode, {_g(f_mode)} Hz)", tuple(relax))


def _sampling(pred: DitherPredictor, f_need, extra=()) -> Conflict:
    """The sampling constraint's upper bound, relaxed to reach ``f_need`` (Hz)."""
    sr, spp = pred.sample_rate, pred.settings.samples_per_period
    relax = list(extra)
    if pred.sampling_rule == "held":  # the held waveform's delivery of a sampled loop
        lim = pred.sampling_limit
        relax.append(Relaxation("sample_rate", "sample_rate",
                                f"a controller at about >= {_g(sr * f_need / lim)} Hz (now "
                                f"{_g(sr)} Hz; the images scale with f0 / fs)"))
        return Conflict("sampling", "<=", lim, "Hz",
                        f"sampling allows <= {_g(lim)} Hz at {_g(sr)} Hz (held-waveform "
                        f"images <= {_g(MAX_IMAGE_SHARE)} of the wheel's dither)", tuple(relax))
    if sr / f_need >= 2.0:
        relax.append(Relaxation(
            "samples_per_period", "--samples-per-period",
            f"lower it to <= {_g(sr / f_need)} (now {_g(spp)})"))
    relax.append(Relaxation("sample_rate", "--sample-rate",
                            f"a controller at >= {_g(spp * f_need)} Hz (now {_g(sr)} Hz)"))
    return Conflict("sampling", "<=", sr / spp, "Hz",
                    f"sampling allows <= {_g(sr / spp)} Hz at {_g(sr)} Hz "
                    f"({_g(spp)} samples per period)", tuple(relax))


def _frequency_conflicts(pred: DitherPredictor, grid: Evaluation) -> list[Conflict]:
    """The structure against the sampling as intervals; then the given candidate
    frequencies against each, and the delivery."""
    st, masks, f = pred.settings, grid.masks, grid.frequencies
    f_struct = pred.f_struct
    f_samp = pred.sampling_limit
    if f_samp is not None and f_struct > f_samp:
        return [_structure(pred, f_samp), _sampling(pred, f_struct)]
    out: list[Conflict] = []
    if st.frequencies is not None:
        if not masks["structure"].any():
            out.append(_structure(pred, float(f.max()), (Relaxation(
                "frequencies", "--frequency",
                f"a frequency >= {_g(f_struct)} Hz (given: at most {_g(f.max())} Hz)"),)))
        if "sampling" in masks and not masks["sampling"].any():
            out.append(_sampling(pred, float(f.min()), (Relaxation(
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
    return out


def _breakaway_bounds(pred: DitherPredictor, grid: Evaluation, rows) -> np.ndarray:
    """The breakaway bound at margin 1 at each admissible frequency (``rows``), N m, as
    the candidates' mask takes it: with the dwell rule the torque at the wheel's reversal
    at the predicted quench amplitude there (the no-hold torque where nothing quenches),
    with the breakaway rule the no-hold torque ``sqrt(Ts^2 + (pi Tc/2)^2)``; scaled by a
    LuGre contact's share (ones without one)."""
    f = grid.frequencies[rows]
    if f.size == 0:
        return np.full(0, pred.torque_required)
    if pred.engine.quench_rule == "dwell":
        bounds = pred.at_frequencies(f).engine.breakaway_bounds()
    else:
        bounds = np.full(f.size, pred.torque_required)
    return bounds * pred.contact_ratio(f)


def _wheel_conflicts(pred: DitherPredictor, grid: Evaluation, rows, more) -> list[Conflict]:
    """The constraints on the wheel's motion (breakaway, linear band, settling) that no
    candidate at an admissible frequency (``rows``) meets."""
    masks, margin, torque = grid.masks, pred.settings.margin, pred.torque_required
    dwell = pred.engine.quench_rule == "dwell"
    bounds = _breakaway_bounds(pred, grid, rows)
    if dwell and bounds.size:
        lo, hi = float(bounds.min()), float(bounds.max())
        span = _g(lo) if _g(lo) == _g(hi) else f"{_g(lo)}-{_g(hi)}"
        bound = margin * lo
        needs = (f"breakaway needs >= {_g(margin)} x the torque at the wheel's reversal "
                 f"at the predicted quench amplitude (dwell rule: {span} N m over the "
                 f"admissible frequencies)")
    else:
        bound = margin * torque
        needs = (f"breakaway needs >= {_g(bound)} N m at the wheel's reversal "
                 f"({_g(margin)} x {_g(torque)} N m)")
    if not masks["valid"][rows].any():
        return [Conflict(
            "breakaway", ">=", bound, "N m",
            f"{needs}; no candidate amplitude reverses the wheel at all (its dither "
            f"amplitude stays below the slow wheel rate)", more)]
    out = []
    if not masks["breakaway"][rows].any():
        reach = np.max(grid.breakaway[rows], axis=1)
        ratio = reach / bounds  # at margin 1, per admissible frequency
        j = int(np.argmax(ratio))
        relax = list(more)
        if ratio[j] >= 1.0:
            relax.append(Relaxation("margin", "--margin",
                                    f"lower it to <= {_g(ratio[j])} (now {_g(margin)})"))
        reached = (f"the candidates reach at most {_g(ratio[j])} x it ({_g(reach[j])} N m "
                   f"at {_g(grid.frequencies[rows][j])} Hz)" if dwell else
                   f"the candidates reach at most {_g(float(np.max(reach)))} N m")
        out.append(Conflict("breakaway", ">=", bound, "N m", f"{needs}; {reached}",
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
    return out


def _budget_conflicts(pred: DitherPredictor, grid: Evaluation, more) -> list[Conflict]:
    """The budget against the least error of the dithers that meet every other
    constraint; failing that, the two constraints met least often."""
    masks, budget = grid.masks, pred.settings.budget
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
            "budget", "<=", budget, "rad",
            f"budget allows <= {_g(budget / MDEG)} mdeg; the smallest predicted "
            f"maximum error of a dither meeting every other constraint is "
            f"{_g(best / MDEG)} mdeg",
            (Relaxation("budget", "--budget",
                        f"raise it to >= {_g(best / MDEG)} mdeg (now "
                        f"{_g(budget / MDEG)} mdeg)"),))]
    total = grid.feasible.size
    counts = {k: int(np.count_nonzero(m)) for k, m in masks.items()}
    least = sorted(counts, key=counts.get)[:2]
    return [Conflict(
        k, "", 0.0, "1",
        f"{k} holds on {counts[k]} of {total} candidates, never together with the others",
        more) for k in least]
