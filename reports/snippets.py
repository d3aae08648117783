"""The pieces the sections of the design document share: numbers in their units
(rates in mdeg/s, dither amplitudes in deg/s, steps in ms, small angles in μdeg, relative
errors in %), the window statistics of a run, a floating figure, the verdict of a
limit-cycle prediction, the model's name and the table of a design's conflicts.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from reports.markup import ReportError, esc, num, table
from toolkit.core.units import DEG, MDEG
from toolkit.studies.sweeps import window_statistics

__all__ = ["XEL", "EL", "figure", "window_stats", "fmt_ratio", "NEGLIGIBLE", "negligible",
           "compare", "plural", "fmt_rate", "fmt_amp", "moves",
           "fmt_ms", "fmt_udeg", "fmt_pct", "fmt_pct_abs", "lc_exists", "lc_reason",
           "peak_to_peak", "model_name", "conflicts_table", "exact_error_cause", "Errors",
           "errors"]

#: the outputs the document reports: the cross-elevation and the elevation pointing errors
XEL, EL = "cross_elevation_error", "elevation_error"


def figure(name: str, caption: str, width: str = "100%") -> str:
    """A figure that floats to the top or bottom of a page (no half-empty pages).

    Parameters
    ----------
    name : str
        The figure's name: its file ``<name>.svg`` and its label ``<name>``.
    caption : str
        The caption (typst markup).
    width : str
        The width of the image, typst.

    Returns
    -------
    str
        The typst markup.
    """
    return (f'#figure(image("{name}.svg", width: {width}), placement: auto,\n'
            f"  caption: [{caption}]) <{name}>\n")


def window_stats(res, ctx) -> dict:
    """:func:`toolkit.studies.sweeps.window_statistics` over the document's window, with
    ``cycling`` when a stuck stretch outlasts a quarter of the chosen dither's period
    (the criterion of toolkit.studies.sweeps.robustness: under dither the wheels rest a step or
    so at each reversal, in stick-slip for seconds).

    Parameters
    ----------
    res : toolkit.simulation.simulator.SimResult
        The run.
    ctx : reports.context.Context
        The build's context (its window and its stuck threshold).

    Returns
    -------
    dict
        The statistics, and ``cycling``.
    """
    st = window_statistics(res, t0=ctx.window[0], t1=ctx.window[1])
    st["cycling"] = st["max_stuck_time"] > ctx.stuck_threshold
    return st


def fmt_ratio(a, b) -> str:
    """``a / b`` as ``"3.2 ×"``, three significant digits; undefined (a
    :class:`reports.markup.ReportError`) unless ``b > 0``.

    Parameters
    ----------
    a, b : float
        The numbers.

    Returns
    -------
    str
        The text.
    """
    if b is None or a is None or not (b > 0):
        raise ReportError(f"ratio of {a!r} to {b!r} is undefined")
    return f"{a / b:.3g}~×"


#: A pointing error below this, rad, is numerically zero: 1e-6 mdeg (0.001 μdeg,
#: 3.6 μarcsec), a thousandth of the finest azimuth encoders' resolution (about 0.01
#: arcsec, 2.8 μdeg) and 50 times below the smallest dithered error of the documents
#: (0.05 μdeg); what is left of a steadily sliding axis's start from rest, or round-off.
#: A ratio against it is not an improvement or a deterioration, and is not printed.
NEGLIGIBLE = 1e-6 * MDEG


def negligible(x) -> bool:
    """Whether a pointing error (rad) is below :data:`NEGLIGIBLE`.

    Parameters
    ----------
    x : float
        The error, rad.

    Returns
    -------
    bool
    """
    return abs(float(x)) < NEGLIGIBLE


def compare(a, b) -> str:
    """How much smaller ``b`` is than ``a`` (``"706 ×"``), or larger (``"3.1 × larger"``);
    ``"— (numerically zero)"`` when either is below :data:`NEGLIGIBLE`.

    Parameters
    ----------
    a, b : float
        Two pointing errors, rad (without and with a dither).

    Returns
    -------
    str
        The markup.
    """
    if negligible(a) or negligible(b):
        return "— (numerically zero)"
    return fmt_ratio(a, b) if a >= b else f"{fmt_ratio(b, a)} larger"


def fmt_rate(x) -> str:
    """A rate (rad/s) in mdeg/s.

    Parameters
    ----------
    x : float
        The rate, rad/s.

    Returns
    -------
    str
        The text.
    """
    return num(x, "mdeg/s", factor=MDEG, what="a rate")


def fmt_amp(x) -> str:
    """A dither amplitude (rad/s) in deg/s.

    Parameters
    ----------
    x : float
        The amplitude, rad/s.

    Returns
    -------
    str
        The text.
    """
    return num(x, "deg/s", factor=DEG, what="a dither amplitude")


def moves(st: dict) -> str:
    """How the axis moves in a run: ``"limit-cycles"`` or ``"moves continuously"``.

    Parameters
    ----------
    st : dict
        The run's statistics (:func:`window_stats`).

    Returns
    -------
    str
        The text.
    """
    return "limit-cycles" if st["cycling"] else "moves continuously"


def fmt_ms(dt) -> str:
    """A simulator step (s) in ms.

    Parameters
    ----------
    dt : float
        The step, s.

    Returns
    -------
    str
        The text.
    """
    return num(dt * 1e3, "ms", digits=3, what="a simulator step")


def fmt_udeg(x) -> str:
    """A small angle (rad) in μdeg.

    Parameters
    ----------
    x : float
        The angle, rad.

    Returns
    -------
    str
        The text.
    """
    return num(x, "μdeg", factor=MDEG * 1e-3, digits=3, what="a small angle")


def fmt_pct(err) -> str:
    """A relative error as a signed percentage, three significant digits.

    Parameters
    ----------
    err : float or None
        The relative error; None or not finite: ``"—"``.

    Returns
    -------
    str
        The text.

    See Also
    --------
    fmt_pct_abs : its magnitude, two digits.
    """
    if err is None or not np.isfinite(err):
        return "—"
    text = num(100 * err, digits=3, what="an error")
    return ("+" + text if err > 0 else text) + " %"


def fmt_pct_abs(err) -> str:
    """The magnitude of a relative error as a percentage, two significant digits.

    Parameters
    ----------
    err : float
        The relative error.

    Returns
    -------
    str
        The text.
    """
    return num(100 * abs(err), digits=2, what="an error") + " %"


def lc_exists(lc) -> bool:
    """Whether a limit-cycle prediction found a cycle.

    Parameters
    ----------
    lc : toolkit.analysis.limitcycle.LimitCycle
        The prediction.

    Returns
    -------
    bool
    """
    for attr in ("exists", "cycle", "has_cycle"):
        if hasattr(lc, attr):
            return bool(getattr(lc, attr))
    return getattr(lc, "period", None) is not None and np.isfinite(lc.period)


def lc_reason(lc) -> str:
    """The reason a limit-cycle prediction gives for its verdict.

    Parameters
    ----------
    lc : toolkit.analysis.limitcycle.LimitCycle
        The prediction.

    Returns
    -------
    str
        The text.
    """
    return str(getattr(lc, "reason", "") or getattr(lc, "verdict", "") or "no reason given")


def peak_to_peak(lc, name):
    """The peak-to-peak of output ``name`` over a predicted cycle; a
    :class:`reports.markup.ReportError` when the prediction has none.

    Parameters
    ----------
    lc : toolkit.analysis.limitcycle.LimitCycle
        The prediction.
    name : str
        The output (``XEL``, ``EL``, ...).

    Returns
    -------
    float
        The peak-to-peak, rad.
    """
    pp = getattr(lc, "peak_to_peak", None)
    if not pp or name not in pp:
        raise ReportError(f"limit-cycle prediction has no peak-to-peak {name}")
    return pp[name]


def model_name(ctx) -> str:
    """The model as the document names it: the built-in one, or the user's with its file.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    str
        The text.
    """
    name = getattr(ctx.model, "name", None)
    if ctx.opts.config is None:
        return "the built-in GBT-like model"
    return (f"{name} ({ctx.opts.config.name})" if name else
            f"the model of {ctx.opts.config.name}")


def conflicts_table(d) -> str:
    """The conflicting constraints of an infeasible design and what relaxes each.

    Parameters
    ----------
    d : toolkit.design.selection.DitherDesign
        The infeasible design.

    Returns
    -------
    str
        The table's typst markup, label ``tab-conflicts``.
    """
    rows = []
    for c in d.conflicts:
        # flags and keywords are [a-z_-]: raw text needs no escaping
        relax = "; ".join(
            f"`{r.flag}` / `{r.keyword}`: {esc(r.advice)}" if r.flag else
            f"`{r.keyword}` (API): {esc(r.advice)}" for r in c.relax) or "—"
        rows.append([esc(c.constraint.replace("_", " ")), esc(c.text),
                     f"#text(size: 8pt)[{relax}]"])
    return table(["constraint", "what it needs or allows", "relaxed by (command line / API)"],
                 rows, caption="Why no dither is feasible: the constraints that conflict, "
                               "with their limits, and the options that relax each.",
                 label="tab-conflicts", align="(left, left, left)",
                 columns="(auto, 1.2fr, 1fr)")


def plural(n: int, one: str, many: str) -> str:
    """``"1 is"`` or ``"4 are"``: a count with the word that agrees with it.

    Parameters
    ----------
    n : int
        The count.
    one, many : str
        The word for one and for any other count.

    Returns
    -------
    str
        The text.
    """
    return f"{n} {one if n == 1 else many}"


def exact_error_cause(ctx, cyc) -> str:
    """What the exact orbit's error against the settled simulation is: the simulator's
    step alone for a continuous controller; for a sampled one, the sampling, which the
    exact orbit (of the continuous loop) does not model, as well.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context (its model).
    cyc : toolkit.analysis.simulated.SimulatedCycle
        The settled cycle.

    Returns
    -------
    str
        The clause.
    """
    if getattr(cyc, "simulator", "continuous") != "sampled":
        return f"the simulator's own discretisation error at its {fmt_ms(cyc.dt)} step"
    m = ctx.model
    d = m.delay_samples
    return (f"this axis's controller is sampled at {num(m.sample_rate, 'Hz', digits=4)} "
            f"with {d} sample{'s' if d != 1 else ''} of computation delay and a hold, and "
            "the settled simulation runs it so, while the exact orbit is that of the "
            "continuous loop (its method does not model the sampling): the difference is "
            "mostly the sampling's effect on the cycle, the simulator's step adding its own "
            f"at {fmt_ms(cyc.dt)}")


class Errors(NamedTuple):
    """The pointing errors of a document: the one the design minimises (``own``) and
    the other one, with the keys of :func:`window_stats` and their names in the text.

    Parameters
    ----------
    own, other : str
        The outputs (:data:`XEL` or :data:`EL`).
    name, other_name : str
        Their names in the text (``"cross-elevation"``, ``"elevation"``).
    key, other_key : str
        Their :func:`window_stats` stem (``"xel"``, ``"el"``): ``max_xel``, ``pp_xel``.
    coupling : str
        How the text calls the other error ("" for an azimuth axis; ", its
        cross-coupling" for an elevation axis).
    """

    own: str
    other: str
    name: str
    other_name: str
    key: str
    other_key: str
    coupling: str


def errors(ctx) -> Errors:
    """The document's pointing errors: an azimuth axis's cross-elevation error (beside
    its elevation error), an elevation axis's elevation error (beside the
    cross-elevation error, its cross-coupling).

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    Errors
        The two errors, the document's own first.
    """
    if getattr(ctx, "axis", "azimuth") == "elevation":
        return Errors(EL, XEL, "elevation", "cross-elevation", "el", "xel",
                      " (its cross-coupling)")
    return Errors(XEL, EL, "cross-elevation", "elevation", "xel", "el", "")
