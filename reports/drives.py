"""The design document's lines on an axis file's drives (``[[drives]]``): the
arrangement, the biases, and the backlash and torque margins of the chosen dither at
every friction corner (:mod:`toolkit.design.drives`)."""

from __future__ import annotations

import math

from reports.markup import esc, num, table
from reports.snippets import fmt_amp
from toolkit.core.units import MDEG

__all__ = ["drive_arrangement"]


def _margin(x: float) -> str:
    return "∞" if not math.isfinite(x) else num(x, digits=3)


def _rows(arr, rep) -> list:
    rows = []
    for i, g in enumerate(arr.groups):
        lash, torque = rep.worst(i)
        lim = min(c[i].amplitude_limit for c in rep.margins)
        biased = float(g.bias.value) != 0.0
        bias = num(g.bias.value, "N m", digits=4)
        if g.schedule == "linear":
            bias += f" (released by {num(g.release.value, 'N m', digits=3)})"
        rows.append([
            esc(g.name) + (f" ({esc('paired with ' + g.pair)})" if g.pair else ""),
            str(g.count), num(g.gear_stiffness.value, "N m/rad", digits=3),
            "—" if g.backlash is None else num(g.backlash.value, "mdeg", digits=3,
                                               factor=MDEG),
            bias,
            "—" if g.torque_limit is None else num(g.torque_limit.value, "N m", digits=3),
            _margin(lash) if biased else "0 (no bias)",
            fmt_amp(lim) if biased and math.isfinite(lim) else "—",
            _margin(torque)])
    return rows


def drive_arrangement(ctx) -> str:
    """The drives' paragraph and table of the dither design; "" for an axis with one
    lumped drive (no ``[[drives]]``) or without a feasible dither.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context (its model and design).

    Returns
    -------
    str
        The markup.
    """
    arr = getattr(ctx.model, "drive_arrangement", None)
    d = ctx.design
    if arr is None or not getattr(d, "feasible", False):
        return ""
    from toolkit.design.drives import drive_report  # a design that stopped before one

    dd = ctx.drives_design
    rep = dd.report if dd.report is not None else ctx.step(
        "the drives' margins", lambda: drive_report(ctx.model, amplitude=d.amplitude,
                                                    frequency=d.frequency))
    if not dd.bound_by:
        cap = ""
    elif dd.max_amplitude > 0:
        cap = (f" The design ran with its amplitude capped at {fmt_amp(dd.max_amplitude)}, "
               f"the {dd.bound_by} limit over {num(dd.margin, digits=3)}.")
    else:
        cap = (" No amplitude keeps every biased mesh closed at every corner: the friction "
               "the dither reverses opens one alone (its amplitude limit is 0), and the "
               "design shown is the last one run.")
    preload = ("" if not hasattr(ctx.model, "gravity_bias") else
               f" Every mesh also carries the gravity unbalance's preload of "
               f"{num(ctx.model.gravity_bias, 'N m', digits=4)} per drive.")
    tab = table(["drives", "count", "gear stiffness", "backlash", "bias", "torque limit",
                 "backlash margin", "closed up to", "torque margin"], _rows(arr, rep),
                caption="The drives of the axis file and the chosen dither's margins, the "
                        f"smallest over {len(rep.corners)} friction "
                        f"corner{'s' if len(rep.corners) > 1 else ''} (linear bound with "
                        "every mesh closed; per drive, at the pinion). Backlash margin: "
                        "bias over the bound on the mesh torque's excursion (> 1: the mesh "
                        "stays closed); torque margin: limit over the bound on the motor "
                        "torque.", label="tab-drives",
                align="(left, right, right, right, right, right, right, right, right)",
                columns="(1.4fr, auto, auto, auto, auto, auto, auto, auto, auto)")
    if rep.closed and rep.torque_margin > 1:
        verdict = ("every biased mesh stays closed and every motor within its limit at "
                   "every corner: the dither is safe to try on these gears")
    else:
        parts = []
        if not rep.closed:
            parts.append("a mesh may open (its pinion crosses the play: the gears clatter)")
        if rep.torque_margin <= 1:
            parts.append("a motor may exceed its torque limit")
        verdict = ("by the bound " + " and ".join(parts) + "; the bound is an upper one, "
                   "but a design that breaks it is not safe to try on these gears without "
                   "more bias or a smaller dither")
    return f"""
*Drives.* The axis file describes {esc(arr.describe())}. With every mesh closed a drive
carries its stiffness's share of the gear torque and the servo's torque shared equally,
each drive adding its bias (@tab-drives).{preload}{cap} Under the chosen dither
({fmt_amp(d.amplitude)} at {num(d.frequency, 'Hz')}) {verdict}.

{tab}
"""
