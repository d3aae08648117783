"""The eight sections of the dither design document.

Each function takes the build's :class:`reports.context.Context` and returns a
:class:`reports.markup.Section` (typst markup and figures). A section reads every number it
prints from the toolkit's results through the context; a missing result raises
:class:`reports.markup.ReportError`, which fails the build.

Sections 2-6 are written here; section 1, the summary, is
:func:`reports.summary.summary`, section 7, the validation,
:func:`reports.validation.validation` and section 8, the errata and reproducibility,
:func:`reports.reproducibility.reproducibility` (all importable from here too); the pieces they
share (numbers in their units, window statistics, figures) are in
:mod:`reports.snippets`.
"""

from __future__ import annotations

import math
import re

import numpy as np

from reports.context import PAPER, plant_of
from reports.drives import drive_arrangement
from reports.figcache import lazy
from reports.markup import (
    ReportError,
    Section,
    esc,
    mdeg,
    num,
    pretty_unit,
    table,
)
from reports.reproducibility import ERRATA, reproducibility
from reports.robust import robust_design as _robust_design
from reports.snippets import (
    EL,
    XEL,
    conflicts_table,
    errors,
    exact_error_cause,
    figure,
    fmt_amp,
    fmt_ms,
    fmt_pct,
    fmt_pct_abs,
    fmt_rate,
    fmt_udeg,
    lc_reason,
    plural,
    window_stats,
)
from reports.summary import summary
from reports.validation import validation
from toolkit.core.units import DEG, MDEG, display_units

__all__ = ["summary", "model", "friction", "without_dither", "theory", "dither_design",
           "validation", "reproducibility", "ERRATA"]


# ---------------------------------------------------------------------------------------
# 2. The model
# ---------------------------------------------------------------------------------------
def _derived(name: str):
    """The function of :mod:`reports.derivations` named ``name``, imported (with sympy)
    only when the cache does not hold its markup."""
    def run():
        from reports import derivations

        return getattr(derivations, name)()

    return run


def _param_value(p) -> str:
    """The value in the unit an engineer reads: small angles and rates in mdeg."""
    vals = p.value if isinstance(p.value, tuple) else (p.value,)
    unit, f = p.unit, 1.0
    if unit in ("rad", "rad/s"):
        small = all(abs(v) < 0.01 for v in vals)
        unit, f = ("m" if small else "") + "deg" + unit[3:], MDEG if small else DEG
    shown = ", ".join(num(v, digits=4, factor=f) for v in vals)
    shown_unit = unit
    if unit not in ("1", ""):  # one box: the unit never on a line of its own
        shown = f"#box[{shown} {esc(pretty_unit(shown_unit))}]"
    given = " ".join(str(getattr(p, "given", "") or "").split())
    origin = str(getattr(p, "origin", "") or "")
    # as the user's file wrote it, where that file set it in a unit other than the one shown
    m = re.match(r"[-+0-9.eE, \[\]]+\s*(.*)", given)
    given_unit = m.group(1).strip() if m else ""
    if (given and given_unit and not origin.startswith("base") and origin != "caller"
            and pretty_unit(given_unit) != pretty_unit(shown_unit)):
        shown += f" #linebreak() #text(size: 7.5pt)[(file: {esc(pretty_unit(given))})]"
    return shown


def model(ctx) -> Section:
    """Section 2, the model: its parameters with units, coordinates and provenance, and
    the stability margins of its linear loops.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section.
    """
    m = ctx.model
    params = getattr(m, "params", None)
    if not params:
        raise ReportError("the model states no parameters")
    rows = []
    counts = {"published": 0, "assumed": 0, "calibrated": 0}
    for name, p in params.items():
        counts[p.provenance] = counts.get(p.provenance, 0) + 1
        note = esc(getattr(p, "note", "") or getattr(p, "source", ""))
        rows.append([esc(name.replace("_", " ")), _param_value(p), esc(p.coordinate),
                     f"*{esc(p.provenance)}*" if p.provenance != "published" else "published",
                     f"#text(size: 7.5pt)[{note}]"])
    tab = table(["parameter", "value", "coordinate", "provenance", "source, reason or target"],
                rows, caption="Parameters of the model, with units, coordinates and provenance.",
                label="tab-params", align="(left, right, left, left, left)",
                columns="(auto, auto, auto, auto, 1fr)")
    mg = m.margins()
    if not mg.stable or mg.unstable_loop is not None:
        raise ReportError(f"the linear loop (friction removed) does not close stably: "
                          f"{mg.instability}; no margins and no design until it is "
                          f"stabilised")
    mrows = [
        ["rate loop (motor tachometer, PI)", _gm(mg.rate_gain_margin),
         num(mg.rate_phase_margin, "deg"), num(mg.rate_crossover, "Hz")],
        [f"position loop ({ctx.axis} encoder, PI)", _gm(mg.position_gain_margin),
         num(mg.position_phase_margin, "deg"), num(mg.position_crossover, "Hz")],
    ]
    mtab = table(["loop", "gain margin", "phase margin", "crossover"], mrows,
                 caption="Stability margins of the linear loops (friction removed).",
                 label="tab-margins")
    nstates = plant_of(m).n
    fr = m.friction
    dithered_step = (f" and at {fmt_ms(ctx.dither_dt(ctx.chosen_dither))} with the chosen "
                     "dither (section 8 says why)" if ctx.dithered else "")
    n_cal = counts.get("calibrated", 0)
    calibrated_text = (
        "none calibrated" if n_cal == 0 else
        f"{n_cal} calibrated so that the reference simulator reproduces the paper's headline "
        "numbers" if ctx.paper_case else
        f"{n_cal} calibrated (each to the target named in its row)")
    if ctx.axis == "elevation":
        return _elevation_model(ctx, counts=counts, calibrated=calibrated_text,
                                dithered_step=dithered_step, tables=(mtab, tab))
    body = f"""
The model is the azimuth axis of a wheel-and-track telescope as one continuous
state-space system with {nstates} states: the structure in modal coordinates, the drives
(motors, gearboxes with their stiffness, wheels and a local wheel compliance), a PI rate
loop on the motor tachometers into whose command the dither is added, and a PI position
loop on the azimuth encoder with rate feed-forward. The friction law reads the wheel rate.
The simulator discretises the system exactly (zero-order hold, the paper's eq. 4) at
{fmt_ms(ctx.dt)} without dither{dithered_step}.

Of its {len(params)} parameters, {plural(counts.get('published', 0), 'is', 'are')} published,
{counts.get('measured', 0)} measured, {counts.get('assumed', 0)} assumed (with the reason)
and {calibrated_text} (@tab-params). The total friction at the wheels is
$T_c$ = {num(fr.Tc, 'N m', digits=4)} and $T_s$ = {num(fr.Ts, 'N m', digits=4)}, with the
band $v_c$ = {fmt_rate(fr.vc)} of wheel rate; one wheel rate is
{num(getattr(m, 'wheel_ratio', float('nan')), digits=4)} times the azimuth rate.

The linear loop is stable: every closed-loop pole lies in the left half-plane, the
smallest damping ratio is {num(mg.min_damping, digits=3)} (@tab-margins).

{mtab}

{tab}
"""
    return Section("The model", body)


def _elevation_model(ctx, *, counts, calibrated, dithered_step, tables) -> Section:
    """Section 2 for an elevation axis (:mod:`toolkit.models.elevation`)."""
    m, (mtab, tab) = ctx.model, tables
    fr, mg = m.friction, m.margins()
    body = f"""
The model is the elevation axis of a telescope as one continuous state-space system with
{plant_of(m).n} states: the tipping structure on its elevation bearings, which carry the
friction, with its elevation modes in modal coordinates; {m.drives} drives (motors and
gearboxes) whose pinions mesh with the bull gear through their stiffness; the gravity
unbalance, linearised about the operating elevation; a PI rate loop on the motor
tachometers into whose command the dither is added, and a PI position loop on the
elevation encoder with rate feed-forward. The friction law reads the bearing rate, the
elevation rate of the structure. The simulator discretises the system exactly (zero-order
hold) at {fmt_ms(ctx.dt)} without dither{dithered_step}.

Of its {len(m.params)} parameters, {plural(counts.get('published', 0), 'is', 'are')}
published, {counts.get('measured', 0)} measured, {counts.get('assumed', 0)} assumed (with
the reason) and {calibrated} (@tab-params). The total friction at the bearings is
$T_c$ = {num(fr.Tc, 'N m', digits=4)} and $T_s$ = {num(fr.Ts, 'N m', digits=4)}, with the
band $v_c$ = {fmt_rate(fr.vc)} of elevation rate. The gravity unbalance loads each pinion
with {num(m.gravity_bias, 'N m', digits=4)} on one flank at the operating elevation; its
gradient is a negative stiffness of {num(m.gravity_stiffness, 'N m/rad', digits=4)}.

The linear loop is stable: every closed-loop pole lies in the left half-plane, the
smallest damping ratio is {num(mg.min_damping, digits=3)} (@tab-margins).

{mtab}

{tab}
"""
    return Section("The model", body)


def _gm(g) -> str:
    if g is None:  # the loop's closure is unstable: no margin (model() refuses it first)
        raise ReportError("a gain margin is missing: its loop's closure is unstable")
    if not np.isfinite(g):
        return "∞ (no phase crossover)"
    return f"{num(g, digits=3)} ({num(20 * math.log10(g), 'dB', digits=3)})"


# ---------------------------------------------------------------------------------------
# 3. Friction
# ---------------------------------------------------------------------------------------
def friction(ctx) -> Section:
    """Section 3, friction: the law of the paper's eq. 1-3 for this model, and the stick
    torque of eq. 5-7 as theory/ derives it.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section.
    """
    fr = ctx.model.friction
    eqs = ctx.step("deriving the stick torque (sympy)",
                   lambda: ctx.cache.get("stick", (), _derived("stick_equations")))
    pin_c, pin_s = getattr(ctx.model, "pinion_friction", (None, None))
    paper_bound = (f"; the paper bounds it by {num(PAPER['friction_bound'], 'N m', digits=4)} "
                   "(50,000 lb-in) for its telescope" if ctx.paper_case else "")
    body = f"""
The friction law is the paper's eq. 1: constant Coulomb friction $T_c$ against the motion
when the wheel rate exceeds the numerical zero $v_c$; inside the band the friction
balances the applied torque $T_d$ up to the stiction $T_s = a T_c$ (eq. 3), and the
wheels stick (@fig2). With rolling friction coefficient $mu$, wheel radius $r$ and normal
force $F$, $T_c = mu r F$ (eq. 2). Per drive this model's friction at the pinion is
{num(pin_c, 'N m', digits=4)} Coulomb and {num(pin_s, 'N m', digits=4)} stiction{paper_bound}.

{figure('fig2', 'Friction torque against wheel rate, the law of eq. 1 (Fig. 2 of the paper), '
      'for this model.')}

*Stick torque (eq. 5-7).* The simulator advances the discrete plant (eq. 4) one step and
asks whether the wheel rate would leave the band. If not, it applies the friction torque
that makes the next wheel rate exactly zero. Left-multiplying eq. 4a by $C_d$ and setting
$v(i+1) = 0$ gives, by sympy from theory/:

{eqs}
The divisor is a scalar (the paper's eq. 6 prints it as a matrix fraction). If
$|T_d| > T_s$ the wheels break away and the friction falls at once to the Coulomb level,
$-T_c op("sgn") T_d$ (the continuous-time reading: eq. 1a read literally would hold $T_s$
while the rate is still inside the band, which makes the result depend on $v_c$).
"""
    where = "bearing" if ctx.axis == "elevation" else "wheel"  # the rate the law reads
    return Section("Friction", body, {"fig2": lazy("fig2_friction", fr, coordinate=where)})


# ---------------------------------------------------------------------------------------
# 4. Without dither
# ---------------------------------------------------------------------------------------
def without_dither(ctx) -> Section:
    """Section 4, without dither: the undithered run, and the limit cycle predicted
    (exact orbit, describing function) against the settled simulation.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section.
    """
    res = ctx.run_off
    off = window_stats(res, ctx)
    t0, t1 = ctx.window
    pred = ctx.predictions
    ex, df = pred["exact"], pred["df"]
    cyc, why = ctx.settled
    p_pp, p_el = (" (paper: 1.4 mdeg)", " (paper: 0.19 mdeg)") if ctx.paper_case else ("", "")
    er = errors(ctx)
    if off["cycling"]:
        motion = ("the drives wind up against the stiction, the wheels break away, slip, and "
                  "stick again")
    elif off["max_stuck_time"] > 0:
        motion = ("the wheels break away and slide: over the window no stuck stretch lasts "
                  f"longer than {num(off['max_stuck_time'] * 1e3, 'ms', digits=3)}")
    else:
        motion = "the wheels break away and slide: over the window they never stick"
    body = f"""
Tracking at {fmt_rate(ctx.rate)} from rest without dither (step {fmt_ms(ctx.dt)}), {motion}
(@fig4, @fig5). Over {t0:g}-{t1:g} s the wheels are stuck
{100 * off['stuck_fraction']:.0f} % of the time, the peak-to-peak {er.name} error is
{mdeg(off['pp_' + er.key])}{p_pp} and the maximum {er.other_name} error{er.coupling} \
{mdeg(off['max_' + er.other_key])}{p_el}.

{figure('fig4', f'Tracking at {fmt_rate(ctx.rate)} without dither (Fig. 4 of the paper): a) '
      f'{er.name} pointing error, b) pinion torque.')}

{figure('fig5', 'Tracking without dither (Fig. 5 of the paper): a) pinion angle, b) pinion rate.')}

*The limit cycle.* Whether the axis limit-cycles, and how, is predicted without
simulation in two ways. The exact method finds the periodic orbit, if there is one, of
the piecewise-linear system by shooting on the return map between zero-velocity events
(matrix exponentials, no time stepping); its stability is that of the return map (all
multipliers inside the unit circle). The describing function treats the friction as a
relay with the tracking rate as a bias; it ignores stiction and the stuck phases (Loeb
criterion for stability).
"""
    figures = {"fig4": lazy("fig4_no_dither", res, output=er.own),
               "fig5": lazy(
                   "fig5_pinion_motion", res,
                   commanded=ctx.model.commanded_angle(res.t, ctx.rate, coordinate="wheel"))}
    if cyc is None:
        body += (f"\nNo settled cycle to compare. The exact method: "
                 f"{esc(display_units(lc_reason(ex)))}; the describing function: "
                 f"{esc(display_units(lc_reason(df)))}.\n")
        body += _window_table(ctx, off, None)
        return Section("Without dither", body, figures)
    err_df = cyc.relative_errors(df)
    tab = _limit_cycle_table(ctx, cyc, ex, df, err_df)
    lc_caption = (f"The limit cycle without dither: a) wheel rate and b) {er.name} error "
                  "over the last whole orbit of the settled "
                  f"{num(cyc.duration, 's', digits=4)} run (solid) and the exact orbit "
                  f"(dashed); c) the {num(ctx.duration, 's')} run from rest, with the "
                  "paper's window shaded.")
    body += f"""
A limit cycle's period and peak-to-peak belong to one whole orbit. {_orbit_events(cyc)},
and the paper's {t1 - t0:g} s window of a {num(ctx.duration, 's')} run from rest holds
{100 * (t1 - t0) / cyc.period:.0f} % of one orbit, still in its start-up transient. The
predictions are therefore measured against the *settled* simulation: a run from rest long
enough to hold several orbits, measured over its last whole one (@tab-lc, @fig-lc); that
orbit differs from the one before it by at most {fmt_pct_abs(cyc.settling)}, so the run has
settled. The exact period differs from the settled simulation's by
{fmt_pct(cyc.period_error)}, its peak-to-peak {er.name} error by
{fmt_pct(cyc.peak_to_peak_error.get(er.own, math.nan))}: {exact_error_cause(ctx, cyc)}.
The describing function, which cannot represent the stuck phases, is off by
{fmt_pct(err_df['period']) if df.exists else '—'} in period and
{fmt_pct(err_df['peak_to_peak'].get(er.own, math.nan)) if df.exists else '—'} in
peak-to-peak {er.name} error against the same orbit.

{tab}

{figure('fig-lc', lc_caption)}

What the paper's window shows is a different statistic (@tab-window): the peak-to-peak
over {t0:g}-{t1:g} s of the {num(ctx.duration, 's')} run from rest. It is what the paper
reports and what the dither is judged by (section 6), but it is not the size of the
settled cycle.

{_window_table(ctx, off, cyc)}
"""
    figures["fig-lc"] = lazy("fig_limit_cycle", cyc, run=res, window=ctx.window, output=er.own)
    return Section("Without dither", body, figures)


def _orbit_events(cyc) -> str:
    """How many stick-slips the settled orbit holds, and what that makes of its period."""
    k = cyc.events_per_period
    if k == 1:
        return (f"On this model the orbit holds one stick-slip, so its period, "
                f"{num(cyc.period, 's', digits=4)}, is the interval between two breakaways")
    return (f"On this model the orbit holds {k} stick-slips, so the interval between two "
            f"consecutive breakaways (about {num(cyc.period / k, 's', digits=3)}) is not its "
            "period")


def _limit_cycle_table(ctx, cyc, ex, df, err_df) -> str:
    """@tab-lc: the settled orbit of the simulation against the exact orbit and the
    describing function, every row the statistic of one whole orbit."""
    k = cyc.events_per_period
    rows = [["period", num(cyc.period, "s", digits=5), num(ex.period, "s", digits=5),
             fmt_pct(cyc.period_error), _df_cell(df, df.period, "s"),
             fmt_pct(err_df["period"]) if df.exists else "—"],
            ["stick-slips per period", str(k), str(ex.events_per_period), "", "—", ""]]
    er = errors(ctx)
    for name, label in ((er.own, f"p-p {er.name} error"),
                        (er.other, f"p-p {er.other_name} error{er.coupling}"),
                        ("encoder_error", "p-p encoder error")):
        if name not in cyc.peak_to_peak or name not in ex.peak_to_peak:
            continue
        rows.append([label, mdeg(cyc.peak_to_peak[name], digits=5),
                     mdeg(ex.peak_to_peak[name], digits=5), fmt_pct(cyc.peak_to_peak_error[name]),
                     _df_cell(df, df.peak_to_peak.get(name) if df.exists else None, "mdeg"),
                     fmt_pct(err_df["peak_to_peak"][name])
                     if name in err_df["peak_to_peak"] else "—"])
    rows.append(["stuck fraction", f"{100 * cyc.stuck_fraction:.2f} %",
                 f"{100 * ex.stuck_fraction:.2f} %",
                 f"{100 * cyc.stuck_fraction_error:+.2f} points".replace("-", "−"),
                 "not modelled", ""])
    mult = float(np.max(np.abs(ex.multipliers))) if np.size(ex.multipliers) else math.nan
    rows.append(["stable", "attracts from rest",
                 f"yes, multiplier {num(mult, digits=3)}" if ex.stable else "*no*", "",
                 {True: "yes (Loeb)", False: "*no* (Loeb)"}.get(getattr(df, "stable", None),
                                                              "undecided"), ""])
    tab = table(["quantity (one whole orbit)", "settled simulation", "exact orbit",
                 "exact error", "describing function", "DF error"], rows,
                caption=f"The limit cycle at {fmt_rate(ctx.rate)} without dither, every row the "
                        f"statistic of one whole orbit: the settled simulation is one run of "
                        f"{num(cyc.duration, 's', digits=4)} from rest at {fmt_ms(cyc.dt)}, "
                        f"measured over its last {k} stick onsets "
                        f"({num(cyc.t_start, 's', digits=5)} to "
                        f"{num(cyc.t_end, 's', digits=5)}); error = predicted / simulated − 1 "
                        "(stuck fraction: predicted − simulated).",
                label="tab-lc", columns="(1.5fr, 1.05fr, 1.05fr, 0.85fr, 1fr, 0.75fr)")
    return tab


def _window_table(ctx, off, cyc) -> str:
    t0, t1 = ctx.window
    default = (ctx.paper_case and math.isclose(ctx.rate, PAPER["rate"], rel_tol=1e-9)
               and not ctx.opts.quick)
    rows = [["p-p cross-elevation error", mdeg(PAPER["pp_xel_off"]) if default else "—",
             mdeg(off["pp_xel"]),
             mdeg(cyc.peak_to_peak[XEL]) if cyc is not None and XEL in cyc.peak_to_peak
             else "—"],
            ["p-p elevation error", "—", mdeg(off["pp_el"]),
             mdeg(cyc.peak_to_peak[EL]) if cyc is not None and EL in cyc.peak_to_peak
             else "—"],
            ["max elevation error", mdeg(PAPER["max_el_off"]) if default else "—",
             mdeg(off["max_el"]), "—"],
            ["max cross-elevation error", (mdeg(PAPER["max_xel_off"]) + " (as printed)")
             if default else "—", mdeg(off["max_xel"]), "—"],
            ["stuck fraction", "—", f"{100 * off['stuck_fraction']:.1f} %",
             f"{100 * cyc.stuck_fraction:.1f} %" if cyc is not None else "—"]]
    if ctx.axis == "elevation":  # its own error first; the other is its cross-coupling
        rows = [rows[1], rows[2], [rows[0][0] + ", its cross-coupling", *rows[0][1:]],
                [rows[3][0] + ", its cross-coupling", *rows[3][1:]], rows[4]]
    head = ["statistic", f"paper, {t0:g}-{t1:g} s", f"this model, {t0:g}-{t1:g} s",
            "settled orbit (for contrast)"]
    keep = [i for i in range(4) if (i != 1 or ctx.paper_case) and (i != 3 or cyc is not None)]
    rows = [[r[i] for i in keep] for r in rows]
    caption = (f"Without dither, over the window {t0:g}-{t1:g} s of a "
               f"{num(ctx.duration, 's')} run from rest at {fmt_ms(ctx.dt)}"
               + (": a different statistic from the orbit's of @tab-lc, shown beside it for "
                  "contrast." if cyc is not None else " (no settled cycle: section 4)."))
    if ctx.paper_case:
        caption += (" The paper prints 1.4 mdeg both as the peak-to-peak and as the maximum "
                    "cross-elevation error; this model's error swings about zero, so its "
                    "maximum is half its peak-to-peak."
                    + ("" if default else " (The paper's numbers are for 0.3 mdeg/s and "
                       "35-40 s; not shown.)"))
    return table([head[i] for i in keep], rows, caption=caption, label="tab-window")


def _df_cell(df, value, unit) -> str:
    if not df.exists or value is None:
        return "no cycle"
    if unit == "mdeg":
        return mdeg(value, digits=4)
    return num(value, unit, digits=4)


# ---------------------------------------------------------------------------------------
# 5. Theory
# ---------------------------------------------------------------------------------------
def theory(ctx) -> Section:
    """Section 5, theory: the smooth image of dry friction under each dither waveform,
    its linearisation, the averaged system (eq. 15) and the describing functions.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section.
    """
    # cached: the key holds the digest of theory/'s sources, so an edit there re-derives
    tm = ctx.step("deriving the theory's equations (sympy)",
                  lambda: ctx.cache.get("theory", (), _derived("theory_markup")))
    parts, b5, b10, eq15, time_avg = (tm["parts"], tm["b5"], tm["b10"], tm["eq15"],
                                      tm["time_avg"])
    body = f"""
With a dither $w(t)$ added to the slow wheel rate $v$ the friction is
$T = -T_c op("sgn")(v + w)$ (eq. 11). Averaged over one dither period it becomes the
*smooth image* $hat(T)(v)$ (eq. 10-12; the paper's eq. 12 writes the average as
$1/T_c integral_(t_0)^(t_0+T_c)$, a typo for $1/t_0 integral_t^(t+t_0)$). Since a
period average depends only on how often $w$ takes each value, the smooth image is the
friction averaged over the dither's amplitude distribution (Zames and Shneydor, 1976).
The expressions below are derived by sympy in theory/ and printed from it; for the sine
the time average and the amplitude-distribution average are proved equal, giving
${time_avg}$ for $|v| < d_0$.

{parts}

The sine's linearisation $hat(T) approx -2 T_c v \\/ (pi d_0)$ (eq. 13) is within 5 % of
the smooth image for $|v| < {b5:.4f} d_0$ and within 10 % for $|v| < {b10:.4f} d_0$ (the
paper: "good for $v < 0.5 d_0$"). The square wave's image is zero inside the band: a
square dither leaves a dead zone, not a viscous slope, which is why it is not the choice
for smoothing the motion.

{figure('fig7', 'Smooth image of dry friction under dither (Fig. 7 of the paper), for the '
      'four waveforms, with the linearisation of the sine (dashed) and its 10 % band.')}

*Averaged system (eq. 15).* Replacing the friction by its linearised smooth image
$hat(T) approx g v$ (eq. 13, $g$ the slope above) makes the loop linear in the slow rate.
With $v = k_r r$ (eq. 14, $k_o = g k_r$) the friction input folds into the rate input,
$B_(r o) = B_r + k_o B_f$ (eq. 15b; the paper's $B_n$ is the friction input matrix $B_f$).
Written out by theory/ for a two-state plant ($A_(i j)$, $B_(r i)$, $B_(f i)$, $C_j$ the
entries of $A$, $B_r$, $B_f$, $C$; sympy proves eq. 15 from eq. 9 and 13-14 for three
states):

{eq15}
The dithered friction acts as viscous damping $g$. The two forms share the steady state;
the design of section 6 builds the feedback form numerically.

*Describing functions.* The describing-function prediction of section 4 treats the
friction as the odd element $F(v) = T_c op("sgn") v$ (friction torque $-F$) with the
sinusoidal-input gain

{tm["df"]}
all derived by sympy in theory/ (Gelb and Vander Velde, 1968).
"""
    fig7 = lazy("fig7_smooth_image", tm["waveforms"], band=b10)
    return Section("Theory", body, {"fig7": fig7})


# ---------------------------------------------------------------------------------------
# 6. Dither design
# ---------------------------------------------------------------------------------------
#: each constraint as typeset math and in words (toolkit.design.selection.select_dither, Notes)
_CONDITION = {
    "breakaway": ("$omega_0 J a >= m sqrt(T_s^2 + (pi T_c \\/ 2)^2)$",
                  "the wheel reverses every dither cycle without sticking ($m$ the design "
                  "margin)"),
    "linear_band": ("$v_s \\/ a <= b_(5 %)$",
                    "the slow wheel rate stays in the smooth image's 5 % linear band"),
    "structure": ("$f_0 >= r f_\"mode\"$", "the dither stays above the structure"),
    "settling": ("$max op(\"Re\") lambda < 0$", "the averaged slow loop (eq. 15) is stable"),
    "delivery": ("$|H_(d v)(j omega_0)| \\/ max|H_(d v)| >= delta$",
                 "the rate loop still delivers the dither to the wheel"),
    "sampling": ("$f_s \\/ f_0 >= N$", "controller samples per dither period"),
    # a sampled controller's rule (toolkit.design.held): the held waveform's images
    "sampling_held": ("$sqrt(I \\/ (P + I)) <= s$",
                      "rule: held-waveform delivery (sampled controller), the share of the "
                      "wheel's dither in the hold's images"),
    "budget": ("$max |e| <= E$", "the predicted pointing error meets the budget"),
}


def _constraint_cells(c) -> list[str]:

    value, bound, unit = c.in_display_units()
    key = "sampling_held" if c.name == "sampling" and c.kind == "<=" else c.name
    math_, words = _CONDITION.get(key, (esc(c.kind), esc(c.explanation)))
    return [esc(c.name.replace("_", " ")), f"{math_} #text(size: 7.5pt)[{words}]",
            num(value, digits=4, what=c.name),
            f"{_KIND.get(c.kind, esc(c.kind))} {num(bound, digits=4, what=c.name + ' bound')}",
            esc(pretty_unit(unit)) if unit != "1" else "—", "yes" if c.satisfied else "*no*"]


def _sampling_words(ctx, s) -> str:
    """How the design's frequencies are bounded by the sampling, in words."""
    if getattr(ctx.model, "controller", "continuous") == "sampled":
        from toolkit.design.held import MAX_IMAGE_SHARE

        return (f"as far as the held waveform's images stay within "
                f"{num(MAX_IMAGE_SHARE, digits=3)} of the wheel's dither (the controller is "
                f"sampled and holds the dither)")
    return f"over {num(s.samples_per_period, digits=3)} samples per period"


def _dither_design_infeasible(ctx) -> Section:
    d = ctx.design
    s = d.settings
    body = f"""
The design searches dither frequencies from {num(s.min_mode_ratio, digits=3)} times the
highest structural mode ({num(d.mode_frequency, 'Hz', digits=4)}) up to the controller's sample
rate ({'no sampling limit' if d.sample_rate is None else num(d.sample_rate, 'Hz', digits=4)})
{_sampling_words(ctx, s)}, and amplitudes
around the breakaway amplitude, with the design margin {num(s.margin, digits=3)} on the
breakaway bound. At {fmt_rate(ctx.rate)} no candidate meets every constraint:

{conflicts_table(d).replace("<tab-conflicts>", "<tab-conflicts-6>")}

Without a feasible dither this document shows no dithered runs, no design chart and no
validation of a dither; sections 4 and 7 still give the undithered motion and its
prediction.
"""
    return Section("Dither design", body)


def _dither_design_not_needed(ctx) -> Section:
    d = ctx.design
    if ctx.feasible:
        candidate = (f"Were a dither wanted all the same, the linear analysis's choice would "
                     f"be a {esc(d.waveform)} of {fmt_amp(d.amplitude)} at "
                     f"{num(d.frequency, 'Hz', digits=4)}, with a predicted maximum "
                     f"{errors(ctx).name} error of "
                     f"{fmt_udeg(d.predicted_error)}; it is not run here.")
    else:
        candidate = ("No dither would meet every constraint at this rate either:\n\n"
                     + conflicts_table(d).replace("<tab-conflicts>", "<tab-conflicts-6>"))
    body = f"""
The axis does not limit-cycle at {fmt_rate(ctx.rate)}: the exact analysis finds that
steady sliding attracts from rest, and the reference simulation agrees (sections 4 and 7).
No dither is designed: a dither removes stick-slip, and where there is none it only adds
its own leakage to the pointing. Do not dither at this rate. {candidate}
"""
    return Section("Dither design", body)


def dither_design(ctx) -> Section:
    """Section 6, the dither design: the constraints of the choice, the design chart,
    the simulated amplitude sweep, and the runs with the chosen dither.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section.
    """
    d = ctx.design
    if not ctx.needed:
        return _dither_design_not_needed(ctx)
    if not ctx.feasible:
        return _dither_design_infeasible(ctx)
    cons = getattr(d, "constraints", None)
    if not cons:
        raise ReportError("the dither design states no constraints")
    rows = [_constraint_cells(c) for c in cons]
    ctab = table(["constraint", "condition", "value", "required", "unit", "met"], rows,
                 caption="The constraints that bound the choice of the dither, at the chosen "
                         f"point; binding: {esc(', '.join(d.binding) or 'none')}; design "
                         f"margin {num(d.settings.margin, digits=3)} on the "
                         "breakaway bound.", label="tab-constraints",
                 align="(left, left, right, right, left, center)",
                 columns="(auto, 1fr, auto, auto, auto, auto)")
    chart = ctx.chart
    val = ctx.validation
    dt_on = ctx.dither_dt(ctx.chosen_dither)
    er = errors(ctx)
    fig10 = " (its own error and its cross-coupling)" if ctx.axis == "elevation" else ""
    fig_chart = lazy("fig_design_chart", chart.amplitudes, chart.frequencies,
                                      getattr(chart, "error", chart.cross_elevation_error),
                                      chosen=(d.amplitude, d.frequency),
                                      feasible=getattr(chart, "feasible", None),
                                      title=f"Design chart, {_axis_title(ctx)}",
                                      output=er.own)
    t0, t1 = ctx.window
    fig8 = lazy("fig8_amplitude_sweep", val.amplitudes, val.simulated_error,
                                     predicted=_finite(val.predicted_error),
                                     predicted_amplitudes=_finite_x(
                                         val.amplitudes, val.predicted_error),
                                     chosen=d.amplitude,
                                     paper=PAPER["amplitude"] if ctx.paper_case else None,
                                     statistic=f"maximum {er.name} error, "
                                               f"{t0:g}-{t1:g} s")
    body = f"""
The dither is chosen from linear analysis, without a simulation sweep: the friction is
replaced by its smooth image at the wheel's own dither amplitude (the commanded dither
passes through the rate loop and drives before it reaches the wheels), and the pointing
error is predicted from the averaged system and the dither's leakage through the linear
loop. The chosen dither is *{esc(d.waveform)}, {fmt_amp(d.amplitude)} at
{num(d.frequency, 'Hz')}*; @tab-constraints lists what bounds it.

{ctab}
{_robust_design(d)}
{drive_arrangement(ctx)}
{figure('fig-chart', f'Design chart: predicted maximum {er.name} error over commanded '
      'amplitude and frequency, from linear analysis; hatched where a constraint fails; the '
      'star is the chosen dither.')}

The paper chose its amplitude from a sweep of simulations (its Fig. 8); @fig8 repeats that
sweep with the reference simulator and draws the prediction on it.

{figure('fig8', f'Maximum {er.name} error over {t0:g}-{t1:g} s against commanded dither '
      f'amplitude (Fig. 8 of the paper): simulated sweep (step {fmt_ms(val.dt)}) and '
      'prediction.')}

{figure('fig6', 'Pinion torque with the chosen dither (Fig. 6 of the paper): a) the run, '
      f'b) its last 0.2 s. Step {fmt_ms(dt_on)}.')}

{figure('fig9', f'Tracking with the chosen dither (Fig. 9 of the paper): a) {er.name} '
      f'error, b) pinion angle. Step {fmt_ms(dt_on)}.')}

{figure('fig10', f'Elevation and cross-elevation errors{fig10} over {t0:g}-{t1:g} s without '
      f'and with the chosen dither (Fig. 10 of the paper); steps {fmt_ms(ctx.dt)} and '
      f'{fmt_ms(dt_on)}.')}
"""
    return Section("Dither design", body, {
        "fig-chart": fig_chart, "fig8": fig8,
        "fig6": lazy("fig6_dither_torque", ctx.run_on),
        "fig9": lazy(
            "fig9_with_dither", ctx.run_on,
            commanded=ctx.model.commanded_angle(ctx.run_on.t, ctx.rate, coordinate="wheel"),
            output=er.own),
        "fig10": lazy("fig10_window", ctx.run_off, ctx.run_on, t0=t0, t1=t1)})


_KIND = {">=": "≥", "<=": "≤", ">": ">", "<": "<"}


def _axis_title(ctx) -> str:
    """The axis and its rate, for a figure's title (plain text)."""
    name = getattr(ctx.model, "name", None) or "the model"
    return f"{name}, {ctx.design.waveform} dither at {ctx.rate / MDEG:.3g} mdeg/s"


def _finite(y):
    return np.asarray(y, dtype=float)[np.isfinite(np.asarray(y, dtype=float))]


def _finite_x(x, y):
    return np.asarray(x, dtype=float)[np.isfinite(np.asarray(y, dtype=float))]
