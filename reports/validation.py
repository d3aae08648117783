"""Section 7 of the design document, the validation: every prediction of the document
against the reference simulator, the verdicts first, and the robustness of the chosen
dither over friction uncertainty.
"""

from __future__ import annotations

import math

import numpy as np

from reports.figcache import lazy
from reports.markup import ReportError, Section, esc, num, table
from reports.snippets import (
    errors,
    figure,
    fmt_amp,
    fmt_ms,
    fmt_pct,
    fmt_rate,
    fmt_udeg,
    lc_exists,
    peak_to_peak,
    window_stats,
)
from toolkit.core.units import MDEG
from toolkit.models.ranges import friction_ranges
from toolkit.simulation.protocol import PAPER_RUN

__all__ = ["validation"]


def _predicted_cell(tag, lc) -> tuple[str, bool | None]:
    """What a prediction says of stick-slip without dither, and whether that is "yes"
    (None: undecided). The exact method's irregular stick-slip (no stable orbit of few
    events) and an axis held stuck are stick-slip too, though not a periodic cycle."""
    if tag == "exact":
        motion = str(getattr(lc, "motion", "") or "")
        if motion == "cycle" or (not motion and lc_exists(lc)):
            return "yes (a limit cycle)", True
        if motion == "irregular":
            return "yes (irregular stick-slip, no stable orbit)", True
        if motion == "stuck":
            return "yes (stays stuck)", True
        if motion == "sliding":
            return "no (steady sliding)", False
        return "undecided", None
    return ("yes (a limit cycle)", True) if lc_exists(lc) else ("no", False)


def _verdict_rows(ctx, off) -> list:
    """The rows of @tab-verdicts: does the axis stick and slip without dither?"""
    sim_cycle = bool(off["cycling"])
    rows = []
    for tag, lc in (("exact", ctx.predictions["exact"]), ("DF", ctx.predictions["df"])):
        cell, says = _predicted_cell(tag, lc)
        rows.append([f"stick-slip ({tag})", cell, "yes" if sim_cycle else "no",
                     "undecided" if says is None else
                     "agrees" if says == sim_cycle else "*disagrees*"])
    return rows


def _verdicts_table(ctx, rows) -> str:
    return table(["verdict", "predicted", "simulated", ""], rows,
                 caption=f"Does the axis stick and slip at {fmt_rate(ctx.rate)} without dither "
                         f"(simulated: a stuck stretch longer than "
                         f"{num(ctx.stuck_threshold * 1e3, 'ms', digits=3)} over "
                         f"{ctx.window[0]:g}-{ctx.window[1]:g} s)?",
                 label="tab-verdicts")


def _validation_infeasible(ctx) -> Section:
    off = window_stats(ctx.run_off, ctx)
    vtab = _verdicts_table(ctx, _verdict_rows(ctx, off))
    why = ("With no dither needed at this rate (section 6)" if not ctx.needed else
           "With no feasible dither (section 6)")
    body = f"""
{why} there is no dithered prediction to validate; the
predictions of the undithered motion are checked against the reference simulator here
(@tab-verdicts) and, where a cycle exists, over one settled orbit in section 4.

{vtab}
"""
    return Section("Validation", body)


class _Comparisons:
    """The rows of @tab-validation, and the pointing errors among them for @fig-pv."""

    def __init__(self):
        self.names, self.pred, self.sim, self.rows = [], [], [], []

    def add(self, name, stat, p, s, unit="mdeg", factor=MDEG):
        err = p / s - 1
        self.rows.append([esc(name), stat, num(p, unit, factor=factor,
                                               what=f"predicted {name}", digits=4),
                          num(s, unit, factor=factor, what=f"simulated {name}", digits=4),
                          fmt_pct(err)])
        if unit in ("mdeg", "μdeg"):
            self.names.append(name)
            self.pred.append(p)
            self.sim.append(s)


def _cycle_rows(ctx, off, comps: _Comparisons) -> list:
    """The verdicts of @tab-verdicts (does the axis stick and slip without dither?), and
    the limit-cycle predictions against one settled orbit where both say it cycles."""
    cyc, why = ctx.settled
    sim_cycle = bool(off["cycling"])
    orbit = (f"one whole orbit (last {cyc.events_per_period} stick onsets of a "
             f"{num(cyc.duration, 's', digits=3)} run, {fmt_ms(cyc.dt)})" if cyc is not None
             else "")
    for tag, lc in (("exact", ctx.predictions["exact"]), ("DF", ctx.predictions["df"])):
        if lc_exists(lc) and sim_cycle and cyc is not None:
            comps.add(f"limit-cycle period ({tag})", orbit, lc.period, cyc.period, "s", 1.0)
            er = errors(ctx)
            comps.add(f"limit-cycle p-p {er.name} error ({tag})", orbit,
                      peak_to_peak(lc, er.own), cyc.peak_to_peak[er.own])
    return _verdict_rows(ctx, off)


def _dithered_rows(ctx, on, comps: _Comparisons):
    """The predicted errors with the chosen dither against the document's run, once the
    validation is checked to be of the document's protocol; returns the validation."""
    val = ctx.validation
    dt_on = ctx.dither_dt(ctx.chosen_dither)
    if not math.isclose(val.dt, dt_on, rel_tol=1e-12):
        raise ReportError(f"the validation ran at dt = {val.dt!r} s, the document's dithered "
                          f"runs at {dt_on!r} s: not the same protocol")
    t0, t1 = ctx.window
    window = (f"max over {t0:g}-{t1:g} s of a {num(ctx.duration, 's')} run from rest, "
              f"{fmt_ms(dt_on)}")
    er = errors(ctx)
    pred = {"xel": val.chosen_predicted_cross_elevation_error,
            "el": val.chosen_predicted_elevation_error}
    for key, name in ((er.key, f"{er.name} error"),
                      (er.other_key, f"{er.other_name} error{er.coupling}")):
        label = f"max {name}, chosen dither"
        p = pred[key]
        if p is None or not np.isfinite(p):
            raise ReportError(f"the validation has no predicted {label}")
        comps.add(label, window, p, on[f"max_{key}"], "μdeg", MDEG * 1e-3)
    # the validation sweep simulates the chosen point itself: it must agree with ours
    if not math.isclose(val.chosen_simulated_error, on[f"max_{er.key}"], rel_tol=1e-9):
        raise ReportError(f"the validation sweep's run at the chosen dither "
                          f"({val.chosen_simulated_error!r} rad) differs from "
                          f"the document's ({on[f'max_{er.key}']!r} rad): the two runs are "
                          "not the same protocol")
    return val


def _robustness(ctx):
    """The robustness study and its sentence."""
    rob, ranges = ctx.robustness
    rsum = rob.summary()
    qf = rob.quenched_fraction
    (r0, r1), (m0, m1), (a0, a1), (v0, v1) = (ranges["rate_range"], ranges["mu_range"],
                                              ranges["a_range"], ranges["vc_range"])
    rob_text = (
        f"Over {rob.n} random cases drawn uniformly (rate {fmt_rate(r0)}-{fmt_rate(r1)}, "
        f"$mu$ {num(m0, digits=4)}-{num(m1, digits=4)}, $a$ {num(a0)}-{num(a1)}, "
        f"$v_c$ {fmt_rate(v0)}-{fmt_rate(v1)}; seed {rob.seed}), {rob.n_cycling} limit-cycle "
        "without dither; the chosen dither quenches "
        + (f"{rsum['n_quenched']} of them ({100 * qf:.0f} %)" if qf is not None else
           "— (no case limit-cycles)")
        + (f". The worst maximum cross-elevation error with the dither is "
           f"{fmt_udeg(rob.worst_max_xel)}, the worst elevation error "
           f"{fmt_udeg(rob.worst_max_el)}." if ctx.axis != "elevation" else
           f". The worst maximum elevation error with the dither is "
           f"{fmt_udeg(rob.worst_max_el)}; in that case the cross-elevation error, its "
           f"cross-coupling, reaches {fmt_udeg(rob.worst_max_xel)}."))
    return rob, rob_text


def validation(ctx) -> Section:
    """Section 7, the validation: every prediction of the document against the reference
    simulator, and the robustness of the chosen dither.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section (only the undithered verdicts when no dither is feasible).
    """
    if not ctx.dithered:
        return _validation_infeasible(ctx)
    on, off = window_stats(ctx.run_on, ctx), window_stats(ctx.run_off, ctx)
    comps = _Comparisons()
    verdicts = _cycle_rows(ctx, off, comps)
    val = _dithered_rows(ctx, on, comps)
    if not comps.rows:
        raise ReportError("no prediction to compare with the simulation")
    tab = table(["quantity", "statistic (simulated and predicted alike)", "predicted",
                 "simulated", "error"], comps.rows,
                caption="Every prediction of this document against the reference simulator; "
                        "error = predicted / simulated − 1.",
                label="tab-validation", columns="(1.5fr, 1.6fr, 0.8fr, 0.8fr, 0.7fr)",
                align="(left, left, right, right, right)")
    vtab = _verdicts_table(ctx, verdicts)
    rob, rob_text = _robustness(ctx)
    fig_pv = lazy("fig_prediction_vs_simulation", comps.names, comps.pred,
                                               comps.sim) if comps.names else None
    tb = rob.table
    er = errors(ctx)
    other_pred = (val.chosen_predicted_cross_elevation_error if er.other_key == "xel"
                  else val.chosen_predicted_elevation_error)
    fig_rob = lazy("fig_robustness", tb["rate"], tb["mu"], tb["cycling"], tb["quenched"])
    body = f"""
@tab-validation sets every prediction of the linear and stick-slip analyses beside the
reference simulation, each with the statistic it is: a limit cycle is compared over one
whole settled orbit (section 4), a dithered error over the paper's window. The verdicts
come first (@tab-verdicts): a number is compared only where prediction and simulation
agree that there is a cycle.

{vtab}

{tab}

*Without a sweep, how good is the chosen amplitude?* The simulated sweep of @fig8
({len(val.amplitudes)} amplitudes at {num(val.frequency, 'Hz', digits=4)}) has its smallest
maximum {er.name} error, {fmt_udeg(val.sweep_minimum)}, at
{fmt_amp(val.sweep_best_amplitude)}; at the chosen {fmt_amp(val.chosen_amplitude)} the simulated
error is {fmt_udeg(val.chosen_simulated_error)},
{num(val.ratio_to_sweep_minimum, digits=3)} times the sweep's minimum (the design target:
at most 1.5 times). The predicted error at the chosen point is
{num(val.prediction_ratio, digits=3)} times the simulated one (the design target: within
a factor of 2); for the maximum {er.other_name} error{er.coupling}, which the design does
not minimise, the ratio is {num(other_pred / on[f'max_{er.other_key}'], digits=3)}. The
predictions for the
chosen dither are made for this document's protocol: runs from rest, the dither
{PAPER_RUN.ramp_text()}, statistics over {ctx.window[0]:g}-{ctx.window[1]:g} s, the
simulator at {fmt_ms(val.dt)} ({num(1 / (val.dt * val.frequency), digits=4)} steps per
dither period; at 1 ms the step itself adds a slow error, section 8).

{figure('fig-pv', 'Predicted against simulated pointing errors.') if fig_pv else ''}

*Robustness over friction uncertainty.* The friction is known only within
{"the axis file's" if friction_ranges(ctx.model) else "the paper's"}
ranges. {rob_text} A case counts as limit-cycling when without dither its wheels stay
stuck longer than {num(rob.criteria['max_stuck_time'] * 1e3, 'ms')} at a stretch in the
window, and as quenched when with the dither no stuck stretch is that long and the
peak-to-peak {er.name} error is at most {num(rob.criteria['max_pp_ratio'])} times the
undithered one (@fig-rob).

{figure('fig-rob', 'Robustness of the chosen dither over friction uncertainty and tracking '
      'rate: every random case, by its verdict.')}
"""
    figures = {"fig-rob": fig_rob}
    if fig_pv:
        figures["fig-pv"] = fig_pv
    return Section("Validation", body, figures)
