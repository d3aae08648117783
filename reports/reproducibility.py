"""Section 8 of the dither design document: the paper's errata, the modelling
assumptions, the simulator's steps and how the document was made."""

from __future__ import annotations

import datetime as _dt

from reports.cache import code_identity
from reports.context import file_sha256, git_commit, plant_of
from reports.markup import Section, esc, num, table
from reports.snippets import errors, fmt_ms, fmt_udeg, window_stats
from toolkit.core.units import display_units
from toolkit.simulation.protocol import PAPER_RUN

__all__ = ["reproducibility", "ERRATA"]


# ---------------------------------------------------------------------------------------
# 8. Errata, assumptions, reproducibility
# ---------------------------------------------------------------------------------------
ERRATA = [
    ("eq. 5-7", "the band test reads $|v(i+1)| <= v$; it means $<= v_c$."),
    ("eq. 6", "divides by the scalar $C_d B_(d f)$; the paper prints it as a matrix fraction."),
    ("eq. 12", "the average is over one dither period, $1/t_0 integral_t^(t+t_0)$; the "
               "paper writes $1/T_c integral_(t_0)^(t_0+T_c)$."),
    ("eq. 14", "$v = k_r r$: the slow wheel rate is proportional to the commanded rate."),
    ("eq. 15b", "$B_n$ is $B_f$, the friction input matrix."),
    ("section III", "the pointing “(-VW)” due to the input $r$ is $y_(a r)$; “rndeg” is mdeg; "
                    "“gee-synchronous” is geosynchronous."),
    ("units", "the paper gives no coordinates. Here $v$, $v_c$ and $T_c$ are wheel "
              "quantities; the dither amplitude is an azimuth rate command. Read as an "
              "azimuth rate, the paper's $v_c$ would exceed its tracking rate and no limit "
              "cycle would appear."),
]


def _dithered_steps(ctx) -> tuple[str, str]:
    """The steps of the dithered runs: the row of @tab-repro and the paragraph that says
    why, with this document's dither, step and the rule that set it."""
    from toolkit.simulation.steps import STEPS_PER_PERIOD, resolving_step

    dither = ctx.chosen_dither
    dt_on = ctx.dither_dt(dither)
    coarse, fine = window_stats(ctx.run_on_coarse, ctx), window_stats(ctx.run_on, ctx)
    er = errors(ctx)
    pred_xel = ctx.validation.chosen_predicted_error
    f = float(dither.frequency)
    rule = resolving_step(plant_of(ctx.model), ctx.model.friction,
                          inputs={"rate": ctx.rate, "dither": dither})[1]
    paper_runs = (f", {fmt_ms(ctx.dither_dt(ctx.run_paper_dither))} for the paper's"
                  if ctx.paper_case else "")
    row = (f"step {fmt_ms(dt_on)} for the chosen dither (validation sweep, Figs. 6, 8-10, "
           f"friction laws of section 9){paper_runs}; robustness cases each at the step "
           "resolving the dither at their own rate and friction "
           "(toolkit.simulation.steps), with and without it alike; "
           f"{num(ctx.duration, 's')} from rest, the dither {PAPER_RUN.ramp_text()}")
    text = f"""With a dither, a
reversal of the wheel inside a step can hold it for that step; at {fmt_ms(ctx.dt)} the
chosen {num(f, 'Hz', digits=4)} dither has {num(1.0 / (ctx.dt * f), digits=3)} steps per
period, and these one-step sticks add a slow error that is an artefact of the step (the
chosen dither in this model: maximum {er.name} error over
{ctx.window[0]:g}-{ctx.window[1]:g} s {fmt_udeg(coarse['max_' + er.key])} at {fmt_ms(ctx.dt)},
against {fmt_udeg(fine['max_' + er.key])} at {fmt_ms(dt_on)} and {fmt_udeg(pred_xel)}
predicted). Every
dithered run therefore uses the step that resolves its dither (toolkit.simulation.steps):
at least {num(STEPS_PER_PERIOD, digits=6)} steps per dither period
(toolkit.simulation.steps.STEPS_PER_PERIOD, a golden-ratio fraction so that the reversals
do not lock to the steps), or more where the wheel's dither amplitude is large against its
slow rate. Here the step is {fmt_ms(dt_on)}, set by the rule of {esc(rule)}. Each
robustness case runs at the step its own rate and friction need, the same with and
without the dither."""
    return row, text


def reproducibility(ctx) -> Section:
    """Section 8: the paper's errata, the modelling assumptions, the simulator's
    steps and how the document was made.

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
    n_unpublished = sum(1 for p in m.params.values() if p.provenance != "published")
    errata = "\n".join(f"- *{esc(where)}*: {what}" for where, what in ERRATA)
    cfg = ctx.config_path
    sha = file_sha256(cfg)
    commit = git_commit()
    cyc, why = ctx.settled
    if ctx.dithered:
        dithered_row, step_text = _dithered_steps(ctx)
    elif not ctx.needed:
        dithered_row = "none (no dither needed at this rate)"
        step_text = "No dithered run was made (no dither needed at this rate)."
    else:
        dithered_row = "none (no feasible dither)"
        step_text = "No dithered run was made (no feasible dither)."
    lc_ref = (" (the settled cycle against the exact orbit: @tab-lc)" if cyc is not None
              else "")
    rows = [
        ["toolkit version", esc(code_identity())],
        ["git commit", esc(commit) if commit else "not in a git checkout"],
        ["parameter file", esc(str(cfg.name) if cfg else "—")],
        ["parameter file SHA-256", f"#text(size: 7.5pt)[{esc(sha) if sha else '—'}]"],
        ["date", esc(_dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"))],
        ["runs without dither", f"step {fmt_ms(ctx.dt)}, {num(ctx.duration, 's')} from rest, "
                                f"statistics over {ctx.window[0]:g}-{ctx.window[1]:g} s"],
        ["settled limit cycle", (f"step {fmt_ms(cyc.dt)}, {num(cyc.duration, 's', digits=4)} "
                                 f"from rest, last {cyc.events_per_period} stick onsets")
         if cyc is not None else esc(display_units(why))],
        ["runs with a dither", dithered_row],
        ["rebuild with", f"`{ctx.opts.command}`"],
    ]
    rtab = table(["item", "value"], rows, caption="How this document was made.",
                 label="tab-repro",
                 align="(left, left)")
    body = f"""
*Errata of the paper* and how the toolkit reads them:

{errata}

*Assumptions.* Beyond the {n_unpublished} parameters not published, each with its reason
in @tab-params: the structure has no significant dynamics above the modes of the model;
the friction of all wheels is lumped into one law at the wheel rate; the dither is added
to the rate command of every drive alike; the simulations start from rest on the
commanded angle.

*Simulator steps.* The reference simulator locates each stick, slip and reversal inside
its step (root finding on the exactly propagated state) and restarts there. Without
dither {fmt_ms(ctx.dt)} resolves the stick-slip{lc_ref}.
{step_text}

*Reproducibility.* Every number in this document was computed by the build that wrote
it; the simulations are cached on disk by a hash of their inputs and of the code.

{rtab}
"""
    return Section("Errata, assumptions and reproducibility", body)
