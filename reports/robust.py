"""The design document's lines on a friction range: the worst case of the chosen dither
over the range, the case that sets it and each case's quench margin."""

from __future__ import annotations

from reports.markup import esc, num, table
from reports.snippets import fmt_udeg
from toolkit.core.units import display_units

__all__ = ["robust_design"]


def robust_design(d) -> str:
    """With the friction given as a range: the worst case of the chosen dither over it,
    the case that sets it and the quench margin of each case (a short table); "" without
    a range."""
    r = getattr(d, "robust", None)
    if r is None:
        return ""
    rows = [[esc(c.label), esc(c.kind), fmt_udeg(c.predicted_cross_elevation_error),
             "—" if c.quench_margin is None else num(c.quench_margin, digits=3),
             "yes" if c.satisfied else "no"] for c in r.cases]
    tab = table(["friction", "case", "predicted max cross-el.", "quench margin", "met"], rows,
                caption="The chosen dither at each case of the friction's range (linear "
                        "analysis); quench margin = amplitude / predicted quench amplitude "
                        "there.", label="tab-robust",
                align="(left, left, right, right, center)",
                columns="(1.6fr, auto, auto, auto, auto)")
    lines = " ".join(esc(display_units(x, angle="mdeg")) + "." for x in r.lines())
    return f"""
*Friction range.* The axis file gives the friction as a range: the dither minimises the
worst predicted error over it (@tab-robust). {lines}

{tab}
"""
