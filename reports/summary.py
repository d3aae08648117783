"""Section 1 of the design document, the summary: the verdict, the chosen dither and
what it does, against the paper's numbers when the model is the paper's case (the GBT-like
model at its rate), and the conflicts when no dither is feasible.
"""

from __future__ import annotations

import math

from reports.context import PAPER
from reports.markup import Section, esc, mdeg, num, table
from reports.snippets import (
    XEL,
    compare,
    conflicts_table,
    errors,
    fmt_amp,
    fmt_ms,
    fmt_pct_abs,
    fmt_rate,
    fmt_ratio,
    fmt_udeg,
    lc_exists,
    lc_reason,
    model_name,
    moves,
    negligible,
    peak_to_peak,
    window_stats,
)
from toolkit.core.units import DEG, MDEG, display_units
from toolkit.design.choice import TARGET
from toolkit.simulation.protocol import PAPER_RUN

__all__ = ["summary"]


def _exact_says(ctx) -> str:
    """What the exact stick-slip analysis says of the need for a dither, as a sentence."""
    d = ctx.design
    if not d.undithered:
        return "Whether a dither is needed was not decided."
    text = display_units(d.undithered)
    for prefix in ("no dither needed: ", "dither needed: "):
        if text.startswith(prefix):
            text = text[len(prefix):].replace(" without it", " without dither", 1)
            break
    return f"The exact stick-slip analysis: {esc(text)}."


def _summary_infeasible(ctx) -> Section:
    d = ctx.design
    off = window_stats(ctx.run_off, ctx)
    t0, t1 = ctx.window
    er = errors(ctx)
    body = f"""
#keybox[
*Axis:* {ctx.axis} of {esc(model_name(ctx))}, tracking at {fmt_rate(ctx.rate)}. \\
*Without dither* the axis *{moves(off)}* in the reference simulation: over
{t0:g}-{t1:g} s the peak-to-peak {er.name} error is {mdeg(off['pp_' + er.key])} and the
wheels are stuck {100 * off['stuck_fraction']:.0f} % of the time. {_exact_says(ctx)} \\
*Verdict of the design: no feasible dither.* {esc(display_units(d.reason))}.
]

No dither amplitude and frequency meets every constraint of the design (section 6) for
this axis at this rate. @tab-conflicts names the conflicting constraints with their
numbers and the options of `dither select` (and of `toolkit.design.selection.select_dither`) that
relax each; a rebuild after the change gives the design, its validation and the
dithered runs.

{conflicts_table(d)}
"""
    return Section("Summary", body)


def _longest(off) -> str:
    """`` (the longest stuck stretch 2 ms)``, or nothing when the wheels never stick."""
    if not off["max_stuck_time"] > 0:
        return ""
    return f" (the longest stuck stretch {num(off['max_stuck_time'] * 1e3, 'ms', digits=3)})"


def _summary_not_needed(ctx) -> Section:
    """The summary of an axis that slides steadily without dither at this rate."""
    d = ctx.design
    off = window_stats(ctx.run_off, ctx)
    t0, t1 = ctx.window
    # the axis's own error: cross-elevation for an azimuth, elevation for an elevation axis
    err = ("max_el", "elevation") if ctx.axis == "elevation" else ("max_xel", "cross-elevation")
    small = (f"{mdeg(off[err[0]])}" if not negligible(off[err[0]]) else
             f"{mdeg(off[err[0]])} (numerically zero)")
    infeasible = ("" if ctx.feasible else
                  f" No dither would meet every constraint at this rate either: "
                  f"{esc(display_units(d.reason))} (section 6).")
    body = f"""
#keybox[
*Axis:* {ctx.axis} of {esc(model_name(ctx))}, tracking at {fmt_rate(ctx.rate)}. \\
*Verdict: no dither needed: do not dither at this rate.* Without dither the axis
*moves continuously* in the reference simulation: over {t0:g}-{t1:g} s the wheels are
stuck {100 * off['stuck_fraction']:.0f} % of the time{_longest(off)} and the maximum
{err[1]} error is {small}. {_exact_says(ctx)} \\
A dither removes stick-slip; where there is none it only adds its own leakage to the
pointing. This document therefore designs, runs and validates no dither.{infeasible}
]

It applies the method of Gawronski and Parvin (1997) to this axis: it predicts the
undithered motion without simulation (section 4) and checks the prediction against the
reference simulator of the raw friction law (section 7).
"""
    return Section("Summary", body)


def summary(ctx) -> Section:
    """Section 1, the summary: the verdict, the chosen dither and what it does.

    Against the paper's numbers when the model is the paper's case; a model of the user's
    gets its own numbers only (:func:`_summary_own_axis`), an infeasible design its conflicts
    (:func:`_summary_infeasible`).

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section.
    """
    if not ctx.needed:
        return _summary_not_needed(ctx)
    if not ctx.feasible:
        return _summary_infeasible(ctx)
    if not ctx.paper_case:
        return _summary_own_axis(ctx)
    off, on, pap = (window_stats(ctx.run_off, ctx), window_stats(ctx.run_on, ctx),
                    window_stats(ctx.run_paper, ctx))
    verdict = _verdict(ctx, off)
    keybox = _keybox(ctx, verdict, off, on)
    tab = _paper_table(ctx, off, on, pap)
    body = keybox + f"""\

The paper (Gawronski and Parvin, 1997) found for the Green Bank Telescope that tracking at
0.3 mdeg/s makes the azimuth wheels stick and slip, with 1.4 mdeg peak-to-peak
cross-elevation error, and that a 30 Hz, 0.18 deg/s sine dither on the rate command
reduces the maximum elevation and cross-elevation errors 14 and 18 times. It chose the
amplitude by a sweep of simulations (its Fig. 8). This document reproduces those results
on a documented model (@tab-summary; how its numbers compare with the paper's is said
under the table), predicts the limit cycle without simulation (section 4), chooses the
dither from linear analysis (section 6), and checks every prediction against the
reference simulator of the raw friction law (section 7).

{tab}

""" + _reading(ctx, off, on, pap)
    return Section("Summary", body)


def _verdict(ctx, off) -> str:
    """The verdict of the summary: how the axis moves without dither, and what the exact
    stick-slip analysis predicts of it."""
    exact = ctx.predictions["exact"]
    t0, t1 = ctx.window
    pred_cycle = lc_exists(exact)
    cyc, why = ctx.settled
    if off["cycling"] and cyc is not None:
        sim_cycle = (f": once settled, an orbit of {num(cyc.period, 's', digits=4)} with "
                     f"{cyc.events_per_period} stick-slips and "
                     f"{mdeg(cyc.peak_to_peak[XEL], digits=4)} peak-to-peak cross-elevation "
                     f"error, the wheels stuck {100 * cyc.stuck_fraction:.0f} % of it")
    else:
        sim_cycle = (f"; the wheels are stuck {100 * off['stuck_fraction']:.0f} % of the time over "
                     f"{t0:g}-{t1:g} s")
    if pred_cycle and cyc is not None:
        pred_text = (f"The exact stick-slip analysis predicts that orbit without simulation, "
                     f"period {num(exact.period, 's', digits=4)} and peak-to-peak "
                     f"{mdeg(peak_to_peak(exact, XEL), digits=4)}, within "
                     f"{fmt_pct_abs(cyc.period_error)} and "
                     f"{fmt_pct_abs(cyc.peak_to_peak_error[XEL])} of the settled simulation "
                     f"(section 4). Over the paper's window, {t0:g}-{t1:g} s of a run from "
                     f"rest, which holds part of one orbit, the peak-to-peak is "
                     f"{mdeg(off['pp_xel'])} (paper: 1.4 mdeg).")
    elif pred_cycle:
        pred_text = (f"The exact stick-slip analysis predicts a cycle of period "
                     f"{num(exact.period, 's', digits=4)} and peak-to-peak cross-elevation "
                     f"error {mdeg(peak_to_peak(exact, XEL))}; the simulation gives none to "
                     f"compare "
                     f"({esc(display_units(why))}).")
    else:
        pred_text = (f"The exact stick-slip analysis finds no limit cycle "
                     f"({esc(lc_reason(exact))}).")
    verdict = (f"Without dither the azimuth axis *{moves(off)}* at {fmt_rate(ctx.rate)} in the "
               f"reference simulation{sim_cycle}. {pred_text}")
    return verdict


def _paper_table(ctx, off, on, pap) -> str:
    """@tab-summary: the paper's errors beside the model's without dither, with the
    paper's and with the chosen dither."""
    d = ctx.design
    t0, t1 = ctx.window
    rows = []

    def md(x, what):
        return num(x, factor=MDEG, what=what)

    for label, key in (("max elevation error (mdeg)", "max_el"),
                       ("max cross-elevation error (mdeg)", "max_xel"),
                       ("peak-to-peak cross-elevation error (mdeg)", "pp_xel")):
        p_off = PAPER.get(f"{key}_off")
        p_on = PAPER.get(f"{key}_on")
        rows.append([
            label,
            md(p_off, label) if p_off else "—", md(p_on, label) if p_on else "—",
            fmt_ratio(p_off, p_on) if (p_off and p_on) else "—",
            md(off[key], label), md(pap[key], label), md(on[key], label),
            fmt_ratio(off[key], on[key]),
        ])
    tab = table(
        ["", "paper, no dither", "paper, 0.18 deg/s", "paper: ratio", "ours, no dither",
         "ours, paper's dither", "ours, chosen dither", "ours: ratio"],
        rows,
        caption=(f"Pointing over {t0:g}-{t1:g} s, tracking at {fmt_rate(ctx.rate)}: the paper's "
                 "section IV"
                 + ("" if math.isclose(ctx.rate, PAPER["rate"], rel_tol=1e-9) else
                    f" (its numbers are for {fmt_rate(PAPER['rate'])}, not this rate)")
                 + " against the reference simulator of this model (40 s runs from rest; "
                 f"step {fmt_ms(ctx.dt)} without dither, "
                 f"{fmt_ms(ctx.dither_dt(ctx.run_paper_dither))}"
                 f" and {fmt_ms(ctx.dither_dt(ctx.chosen_dither))} with the paper's and the "
                 "chosen dither, see section 8). Paper's dither: "
                 f"sine, {fmt_amp(PAPER['amplitude'])}, {num(PAPER['frequency'], 'Hz')}; chosen "
                 f"dither: {esc(d.waveform)}, {fmt_amp(d.amplitude)}, {num(d.frequency, 'Hz')}."),
        label="tab-summary", columns="(1.6fr,) + (1fr,) * 7")
    return tab


def _keybox(ctx, verdict: str, off, on) -> str:
    """The key box of the summary: axis, verdict, chosen dither and its result."""
    d = ctx.design
    t0, t1 = ctx.window
    one_step = (" (one simulator step)" if math.isclose(
        on["max_stuck_time"], ctx.dither_dt(ctx.chosen_dither), rel_tol=1e-6) else "")
    return f"""
#keybox[
*Axis:* {ctx.axis} of {esc(model_name(ctx))}, tracking at {fmt_rate(ctx.rate)}. \\
*Verdict:* {verdict} \\
*Chosen dither* (linear analysis, no simulation sweep): *{esc(d.waveform)}, amplitude
{num(d.amplitude, 'deg/s', factor=DEG, digits=4)}, frequency {num(d.frequency, 'Hz', digits=4)}*
({num(d.amplitude, 'rad/s', digits=4)} peak), added to the {ctx.axis} rate command. \\
*Result:* the maximum cross-elevation error over {t0:g}-{t1:g} s falls from
{mdeg(off['max_xel'])} to {fmt_udeg(on['max_xel'])} ({fmt_ratio(off['max_xel'], on['max_xel'])}),
the maximum elevation error from {mdeg(off['max_el'])} to {fmt_udeg(on['max_el'])}
({fmt_ratio(off['max_el'], on['max_el'])}); 1 μdeg = 0.001 mdeg.
{"With the dither the wheels still stick and slip" if on["cycling"] else
 "With the dither the wheels move continuously"}: the longest stuck stretch is
{num(on['max_stuck_time'] * 1e3, 'ms')}{one_step}; without dither it is
{num(off['max_stuck_time'], 's')}. \\
{_target_line(ctx)}
]
"""


def _target_line(ctx) -> str:
    """The design's promise checked against the validation sweep (section 7): met, or
    missed with the numbers, on page 1."""
    val = ctx.validation
    ratio = float(val.ratio_to_sweep_minimum)
    met = ratio <= TARGET * (1 + 1e-12)
    verdict = "met" if met else "*missed*"
    return (f"*Target:* the chosen dither's simulated maximum {errors(ctx).name} error is "
            f"{num(ratio, digits=3)} times the minimum of the simulated amplitude sweep at "
            f"its frequency ({fmt_udeg(val.sweep_minimum)}, section 7); the design's target, "
            f"at most {num(TARGET, digits=2)} times, is {verdict}.")


def _reading(ctx, off, on, pap) -> str:
    """The paragraph that reads @tab-summary."""
    t0, t1 = ctx.window
    return f"""\
*Reading @tab-summary.* Without dither the model reproduces the paper: peak-to-peak
cross-elevation error {mdeg(off['pp_xel'])} against 1.4 mdeg, maximum elevation error
{mdeg(off['max_el'])} against 0.19 mdeg{_calibrated_note(ctx)}. With the paper's dither its
maximum cross-elevation error is {mdeg(pap['max_xel'])} (paper: 0.08 mdeg) and its maximum
elevation error {mdeg(pap['max_el'])} (paper: 0.014 mdeg),
{fmt_ratio(off['max_xel'], pap['max_xel'])} and {fmt_ratio(off['max_el'], pap['max_el'])}
smaller than without dither, against the paper's 18 × and 14 ×: maxima against maxima,
the statistic the paper names. The paper prints 1.4 mdeg both as the peak-to-peak and as
the maximum cross-elevation error without dither; this model's error swings about zero,
so its maximum, {mdeg(off['max_xel'])}, is about half its peak-to-peak; set against that
peak-to-peak, the dithered maximum is {fmt_ratio(off['pp_xel'], pap['max_xel'])} smaller.
What the dither leaves is its own leakage through the stiff drive chain to the dish (the
model has no sensor noise, quantisation or wind; documentation: what sets the error a
dither leaves). These runs follow the paper's protocol, that of the model's calibration
(`python -m toolkit.calibration.paper --check`): the dither {PAPER_RUN.ramp_text()} with
the rate command, which leaves the window nearest its stationary result; a ramp-in would
delay the start-up and raise the cross-elevation maximum over {t0:g}-{t1:g} s. The dithers
are compared on one model in the last three columns: with the chosen dither the maximum
cross-elevation and elevation errors are {num(on['max_xel'] / pap['max_xel'], digits=3)}
and {num(on['max_el'] / pap['max_el'], digits=3)} times those with the paper's
0.18 deg/s (the design minimises the cross-elevation error).
"""


def _calibrated_note(ctx) -> str:
    """``" (calibrated to these targets, section 2)"`` only when the model has
    calibrated parameters: the document claims a calibration only where one was made."""
    return " (calibrated to these targets, section 2)" if ctx.calibrated else ""


def _binding(d) -> str:
    """Which constraints bound the choice, as a phrase."""
    names = [esc(b.replace("_", " ")) for b in d.binding]
    if not names:
        return "no constraint is binding (the smallest predicted error lies inside them all)"
    return ("binding constraint" if len(names) == 1 else "binding constraints") + ": " + \
        ", ".join(names)


def _summary_own_axis(ctx) -> Section:
    """The summary of a model that is not the paper's case: its own numbers only."""
    d = ctx.design
    off, on = window_stats(ctx.run_off, ctx), window_stats(ctx.run_on, ctx)
    t0, t1 = ctx.window
    rows = []
    rows_of = ((("max elevation error (mdeg)", "max_el"),
                ("max cross-elevation error (mdeg)", "max_xel"),
                ("peak-to-peak cross-elevation error (mdeg)", "pp_xel"))
               if ctx.axis != "elevation" else
               (("max elevation error (mdeg)", "max_el"),
                ("peak-to-peak elevation error (mdeg)", "pp_el"),
                ("max cross-elevation error, its cross-coupling (mdeg)", "max_xel")))
    for label, key in rows_of:
        rows.append([label, num(off[key], factor=MDEG, what=label),
                     num(on[key], factor=MDEG, what=label),
                     compare(off[key], on[key])])
    tab = table(["", "no dither", "chosen dither", "ratio"], rows,
                caption=(f"Pointing over {t0:g}-{t1:g} s of {num(ctx.duration, 's')} runs "
                         f"from rest at {fmt_rate(ctx.rate)} (steps {fmt_ms(ctx.dt)} without "
                         f"dither, {fmt_ms(ctx.dither_dt(ctx.chosen_dither))} with it)."),
                label="tab-summary", columns="(2fr, 1fr, 1fr, 0.8fr)")
    # the axis's own error first: cross-elevation for an azimuth, elevation for an
    # elevation axis
    err = ("max_el", "elevation") if ctx.axis == "elevation" else ("max_xel", "cross-elevation")
    # an elevation axis's validation judged by its elevation error, on page 1
    target = f" \\\n{_target_line(ctx)}" if ctx.axis == "elevation" else ""
    body = f"""
#keybox[
*Axis:* {ctx.axis} of {esc(model_name(ctx))}, tracking at {fmt_rate(ctx.rate)}. \\
*Without dither* the axis *{moves(off)}* in the reference simulation (wheels stuck
{100 * off['stuck_fraction']:.0f} % of {t0:g}-{t1:g} s). {_exact_says(ctx)} \\
*Chosen dither* (linear analysis, no simulation sweep): *{esc(d.waveform)}, amplitude
{num(d.amplitude, 'deg/s', factor=DEG, digits=4)}, frequency {num(d.frequency, 'Hz', digits=4)}*,
added to the {ctx.axis} rate command; {_binding(d)}. \\
*Result:* the maximum {err[1]} error over {t0:g}-{t1:g} s is {mdeg(off[err[0]])}
without and {fmt_udeg(on[err[0]])} with the dither; the longest stuck stretch with it is
{num(on['max_stuck_time'] * 1e3, 'ms')}.{target}
]

This document applies the method of Gawronski and Parvin (1997) to this axis: it
predicts the undithered motion without simulation (section 4), chooses the dither from
linear analysis (section 6) and checks every prediction against the reference simulator
of the raw friction law (section 7).
The paper's own numbers belong to its telescope and are not compared here.

{tab}
"""
    return Section("Summary", body)
