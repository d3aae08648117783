"""Report section "Error budget": the chosen dither's pointing error split by its
sources, and which sources the model includes.

Every number comes from :func:`toolkit.models.budget.error_budget` (runs of the
document's model that differ by one source each, the document's protocol) with the
linear predictions beside them. Its figure draws each part's linear prediction against
the commanded amplitude at the chosen frequency (:func:`budget_curves`) with the
simulated parts at the chosen dither.
"""

from __future__ import annotations

import numpy as np

from reports.figcache import lazy
from reports.markup import Section, esc, num, table
from reports.snippets import errors, figure
from toolkit.core.units import MDEG
from toolkit.models.servo import has_wind

__all__ = ["error_budget_section", "budget_curves"]

#: the amplitudes of the figure, as multiples of the chosen one
SPAN = np.geomspace(0.25, 4.0, 17)


def budget_curves(model, design, *, rate: float) -> tuple[np.ndarray, dict]:
    """The budget's linear predictions against the commanded amplitude at the design's
    frequency: the friction's part (the design's predicted residual and friction
    harmonics, :func:`toolkit.models.budget.predicted_budget`'s, NaN where the
    prediction does not apply), the dither's (linear in the amplitude,
    :func:`toolkit.models.budget.dither_rms`) and the sensors' and the wind's (which do
    not depend on the dither).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    design : toolkit.design.results.DitherDesign
        A feasible design.
    rate : float
        The tracking rate, rad/s.

    Returns
    -------
    amplitudes : numpy.ndarray
        Rad/s, :data:`SPAN` times the design's.
    parts : dict
        Source -> rms, rad (an array over the amplitudes, or one number).
    """
    from toolkit.design.selection import DitherPredictor
    from toolkit.friction.dither import Dither
    from toolkit.models.budget import dither_rms, predicted_budget

    amps = design.amplitude * SPAN
    ev = DitherPredictor(model, model.friction, rate=rate,
                         settings=design.settings).evaluate(amps, design.frequency)
    fric = np.sqrt(ev.residual[0] ** 2 + 0.5 * ev.harmonic_leakage[0] ** 2)
    fric = np.where(ev.predicted[0], fric, np.nan)
    one = dither_rms(model, Dither(design.amplitude, design.frequency,
                                   waveform=design.waveform))
    parts = {"friction": fric, "dither": SPAN * one}
    pred = predicted_budget(model, design)
    for src in ("quantisation", "sensor_noise", "wind"):
        p = pred.parts[src]
        if p.included and p.rms_predicted:
            parts[src] = float(p.rms_predicted)
    return amps, parts

#: how each source reads in the table
_NAMES = {"friction": "friction (what the dither leaves of the cycle)",
          "dither": "dither leakage (fundamental and harmonics)",
          "quantisation": "encoder quantisation", "sensor_noise": "rate-sensor noise",
          "wind": "wind"}


def _udeg(x) -> str:
    return "—" if x is None else num(x / (1e-3 * MDEG), "μdeg", digits=3)


def _sources(model) -> tuple[list[str], list[str]]:
    """The sources the model includes and those it leaves out, as text."""
    v = {k: p.value for k, p in model.all_params.items()}
    servo = (f"loops sampled at {v['sample_rate']:g} Hz with "
             f"{model.delay_samples} sample(s) of computation delay"
             if model.controller == "sampled" else "continuous loops")
    has = {"encoder quantisation": v["encoder_resolution"] > 0,
           "rate-sensor noise": v["rate_noise_density"] > 0, "wind": has_wind(v)}
    inc = ["the dry rolling friction", "the dither", servo]
    inc += [k for k, on in has.items() if on]
    return inc, [k for k, on in has.items() if not on]


def _listed(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def error_budget_section(ctx) -> Section:
    """Section "Error budget": the chosen dither's error by source.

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
    budget = ctx.error_budget
    without = ("without dither (none is needed at this rate)" if not ctx.needed else
               "without dither (none is feasible)")
    rows = [[esc(_NAMES[p.source]), "yes" if p.included else "no", _udeg(p.rms_simulated),
             _udeg(p.max_simulated), _udeg(p.rms_predicted)]
            for p in budget.parts.values()]
    rows.append(["total", "", _udeg(budget.total_rms), _udeg(budget.total_max), ""])
    tab = table(["source", "in the model", "rms, simulated", "max, simulated",
                 "rms, predicted"], rows,
                caption=f"The {errors(ctx).name} error by source over "
                        f"{ctx.window[0]:g}-{ctx.window[1]:g} s "
                        + ("with the chosen dither" if ctx.dithered else without)
                        + "; each part the difference of two runs that differ by that "
                          "source alone, the prediction linear theory's where it gives one.",
                label="tab-error-budget", columns="(2.2fr, 0.8fr, 1fr, 1fr, 1fr)")
    inc, out = _sources(m)
    left_out = (f" It leaves out {_listed(out)}: with them the error would grow, "
                f"and an axis file gives them (`encoder_resolution`, "
                f"`rate_noise_density`, the `wind_*` keys)." if out else "")
    figures, fig_text = {}, ""
    design = getattr(ctx, "design", None)
    if ctx.dithered and design is not None:
        amps, parts = budget_curves(m, design, rate=ctx.rate)
        sim = {k: p.rms_simulated for k, p in budget.parts.items() if p.included}
        figures["fig-budget"] = lazy("toolkit.plotting.budget:fig_error_budget", amps, parts,
                                     chosen=design.amplitude, simulated=sim,
                                     frequency=design.frequency)
        fig_text = "\n\n" + figure(
            "fig-budget", "The error budget's parts against the commanded dither amplitude "
            f"at the chosen {num(design.frequency, 'Hz', digits=4)}: lines the linear "
            "predictions (the friction's from the design's prediction, where it applies; "
            "the dither's leakage through the friction-free loop; the sensors' and the "
            "wind's from their models, which the dither does not change), circles the "
            "simulated parts at the chosen dither (the dashed line).")
    q = budget.parts.get("quantisation")
    q_text = ""
    if q is not None and q.included and q.rms_predicted is None:
        why = q.note.split("predicted: ", 1)[-1]
        q_text = (f" The encoder quantisation's part has no prediction: {esc(why)} (the "
                  "white model of the rounding holds only where the encoder's input moves "
                  "a count or more per reading).")
    body = f"""
The model includes {_listed(inc)}.{left_out} @tab-error-budget splits the pointing
error of the run into its sources: the dither's own response through the loop, what the
friction leaves, and what each sensor and the wind add. A residual below the encoder's
resolution or the wind's error is one that the axis cannot show.{q_text}

{tab}{fig_text}"""
    return Section("Error budget", body, figures)
