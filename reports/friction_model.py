"""Report section "Friction model": the chosen dither under Karnopp, Stribeck and LuGre.

Every number comes from :func:`toolkit.design.law_validation.check_laws` (the reference
simulator with each law, the document's protocol) and, for a LuGre variant whose
contact the chosen dither barely slides, from the design made for that law
(``select_dither(..., law=...)`` with its default, the presliding prediction of
:mod:`toolkit.design.presliding` and :mod:`toolkit.design.lugre_cycle`) checked the same
way.
"""

from __future__ import annotations

import numpy as np

from reports.context import RAMP, design_key, plant_of
from reports.markup import ReportError, Section, esc, num, table
from reports.snippets import errors
from toolkit.core.units import MDEG
from toolkit.design import law_validation as lv
from toolkit.design.selection import select_dither
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.simulation.protocol import ramp_text

__all__ = ["friction_model", "law_key"]


def _udeg(x) -> str:
    return num(x / (1e-3 * MDEG), "μdeg", digits=3)


def _law_cell(law) -> str:
    if isinstance(law, LuGre):
        return (f"$sigma_0$ = {num(law.sigma0, 'N m/rad', digits=3)}, "
                f"$sigma_1$ = {num(law.sigma1, 'N m s/rad', digits=3)}, "
                f"$v_s$ = {num(law.vs, 'rad/s', digits=3)}")
    if isinstance(law, Stribeck):
        return f"$v_s$ = {num(law.vs, 'rad/s', digits=3)}, $delta$ = {num(law.delta)}"
    return f"$T_c$ = {num(law.Tc, 'N m', digits=4)}, $T_s$ = {num(law.Ts, 'N m', digits=4)}"


def law_key(ctx) -> tuple:
    """The keyword arguments of the checks under other friction laws and their cache
    key's parts.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    tuple
        ``(kwargs, key)``.
    """
    m, d = ctx.model, ctx.design
    # the step the document's own rule gives the chosen dither (toolkit.simulation.steps),
    # as in every other dithered run of the document: the Karnopp row is then the run of
    # section 6
    kw = {"duration": ctx.duration, "window": ctx.window, "ramp": RAMP,
          "dt": ctx.dither_dt(ctx.chosen_dither)}
    return kw, (plant_of(m), m.friction, ctx.rate, design_key(d), sorted(kw.items()))


def _checks(ctx):
    m, d = ctx.model, ctx.design
    kw, key = law_key(ctx)
    res = ctx.step("checking the design under Stribeck and LuGre friction (14 runs)",
                   lambda: ctx.cache.get("friction_model", key,
                                         lambda: lv.check_laws(d, m, **kw)))
    # the most compliant LuGre variant the chosen dither slides least, when it slides it
    # less than SLIDE_MARGIN times (below which the Karnopp prediction was measured to
    # miss, toolkit.design.law_validation): design for it
    lugre = [k for k, s in enumerate(res.sliding_amplitude) if np.isfinite(s)]
    redesign = None
    if lugre:
        k = min(lugre, key=lambda j: res.wheel_amplitude / res.sliding_amplitude[j])
        if res.wheel_amplitude < lv.SLIDE_MARGIN * res.sliding_amplitude[k]:
            law = res.laws[k]

            def run():  # plain data: the design itself holds unpicklable parts
                # python-control (law_analysis) only when the redesign is made
                from toolkit.friction.law_analysis import lugre_sliding_amplitude

                # the design's default for a LuGre law (the presliding prediction)
                d2 = select_dither(m, m.friction, rate=ctx.rate, law=law, check_need=False)
                if not d2.feasible:
                    return (d2.amplitude, d2.reason), None
                ratio = float(d2.wheel_amplitude
                              / lugre_sliding_amplitude(law, d2.frequency))
                kw2 = {**kw, "dt": ctx.dither_dt(d2.dither(ramp=RAMP))}
                chk = lv.check_laws(d2, m, laws={res.names[k]: law}, **kw2)
                return (d2.amplitude, d2.reason, float(d2.frequency), ratio,
                        int(np.sign(d2.amplitude - d.amplitude))), chk

            redesign = (res.names[k], *ctx.step(
                f"designing for {res.names[k]}",
                lambda: ctx.cache.get("friction_model_design", (key, res.names[k]), run)))
    return lv, res, redesign


def _steady_text(res) -> str:
    """The sentence on the variants that slide steadily without dither ("" if none)."""
    calm = [k for k in range(len(res.names)) if not res.cycling[k]]
    if not calm:
        return ""
    steady = (f"{', '.join(esc(res.names[k]) for k in calm)} "
              f"{'slides' if len(calm) == 1 else 'slide'} steadily from rest even "
              "without dither")
    if all(isinstance(res.laws[k], Stribeck) and not isinstance(res.laws[k], LuGre)
           for k in calm):
        steady += (": with a Stribeck speed well above the slip rates of the "
                   "stick-slip, the friction hardly drops when the wheels break away")
    return steady + "."


def _own(res):
    """The judged maxima of a law check (cross-elevation; an elevation axis's elevation)."""
    return getattr(res, "judged_max", res.max_xel)


def _own_pred(res):
    """The judged prediction of a law check."""
    return getattr(res, "judged_predicted", res.predicted_xel)


def _redesign_text(lv, res, redesign) -> str:
    """The sentence on the dither redesigned for the worst law ("" if none was)."""
    name_err = "elevation" if getattr(res, "on_elevation", False) else "cross-elevation"
    if redesign is None:
        return ""
    name, (amp2, reason2, *more), chk = redesign
    if chk is None:
        return (f"No dither meets every constraint when designed for "
                f"{esc(name)}: {esc(reason2)}.")
    f2, ratio, moves = more
    return (f"Designed for {esc(name)} (`select_dither(..., law=...)`, which predicts "
            "that contact under the dither: its pre-sliding spring below the sliding "
            "amplitude, the bristles' periodic cycle above it), the amplitude "
            f"{ {1: 'rises to', -1: 'falls to'}.get(moves, 'stays at')} "
            f"{num(amp2 / (MDEG * 1e3), 'deg/s', digits=3)} at "
            f"{num(f2, 'Hz', digits=3)}, where the wheel's dither is "
            f"{_times(ratio)} the sliding amplitude; under that law the "
            f"maximum {name_err} error is then {_udeg(_own(chk)[0])} (predicted "
            f"{_udeg(_own_pred(chk))}), against "
            f"{_udeg(_own(res)[res.names.index(name)])} with the dither chosen for the "
            "paper's law.")


def _times(ratio) -> str:
    """"2.3 times" (two digits), or "as large as" where that rounds to 1."""
    text = num(ratio, digits=2)
    return "as large as" if text == "1" else f"{text} times"


def friction_model(ctx) -> Section:
    """Section 9, the friction model: the chosen dither under the Stribeck and LuGre
    laws, each redesigned for where it does not quench the cycle.

    Parameters
    ----------
    ctx : reports.context.Context
        The build's context.

    Returns
    -------
    reports.markup.Section
        The section.
    """
    if not ctx.dithered:
        why = ("no dither needed at this rate" if not ctx.needed else "no feasible dither")
        return Section("Friction model", f"\nWith {why} (section 6) there is no "
                       "chosen dither to check under the Stribeck and LuGre laws.\n")
    lv, res, redesign = _checks(ctx)
    er = errors(ctx)
    own, own_off = _own(res), getattr(res, "judged_max_off", res.max_xel_off)
    if not np.all(np.isfinite(own)):
        raise ReportError(f"a friction-model run gave no finite {er.name} error")
    # the prediction of section 7 (the design's, for the document's protocol): one
    # prediction of the chosen dither's error in the whole document
    pred = ctx.validation.chosen_predicted_error
    rows = []
    for k, nm in enumerate(res.names):
        sl = res.sliding_amplitude[k]
        slides = "—" if not np.isfinite(sl) else num(res.wheel_amplitude / sl, "×",
                                                     digits=2)
        verdict = ("quenched" if res.quenched[k] else "not quenched") if res.cycling[k] \
            else "no cycle"
        rows.append([esc(nm), _law_cell(res.laws[k]), verdict, _udeg(own_off[k]),
                     _udeg(own[k]), num(pred / own[k], digits=3), slides])
    short = "el" if er.key == "el" else "xel"
    tab = table(["law", "parameters (wheel coordinate)", "without dither",
                 f"max {short}, no dither", f"max {short}, dither", "predicted / simulated",
                 "wheel dither / sliding amplitude"], rows,
                caption="The chosen dither simulated under each friction law (maximum "
                        f"{er.name} error over {ctx.window[0]:g}-{ctx.window[1]:g} s; "
                        f"prediction {_udeg(pred)}, made for the law of eq. 1 and this "
                        "document's protocol, as in section 7).",
                label="tab-friction-model",
                columns="(1.3fr, 2.2fr, 0.9fr, 0.9fr, 0.9fr, 0.8fr, 0.9fr)")
    n_cyc = int(np.sum(res.cycling))
    n_q = int(np.sum(res.quenched))
    worst = int(np.argmax(own))
    steady = _steady_text(res)
    text_redesign = _redesign_text(lv, res, redesign)
    body = f"""
The design rests on the paper's law (Coulomb friction with stiction). Real rolling
friction also has a Stribeck curve, $g(v) = T_c + (T_s - T_c) e^(-(v slash v_s)^2)$,
falling from the stiction level at rest to the Coulomb level over a Stribeck speed
$v_s$, and an elastic pre-sliding regime, which the LuGre law (Canudas de Wit, Olsson,
Åström, Lischinsky, IEEE TAC 40(3), 1995) models with a bristle deflection $z$:
$dot(z) = v - sigma_0 |v| z slash g(v)$, $T = -(sigma_0 z + sigma_1 dot(z) + sigma_2 v)$.
Here every variant keeps the model's $T_c$ and $T_s$; the Stribeck speeds
{", ".join(num(v * 1e3, "mm/s") for v in lv.STRIBECK_SPEEDS)} at the wheel rim and the
micro-slip distances {", ".join(num(z * 1e6, "μm") for z in lv.MICROSLIPS)}
($sigma_0 = T_c r slash z$) span plausible ranges for steel on steel (assumed, not
measured on this axis). A LuGre contact slides only when the dither's deflection
amplitude exceeds the breakaway deflection: the last column is the design's wheel
dither amplitude over $2 pi f T_s slash sigma_0$.

{tab}

Without dither {n_cyc} of the {len(res.names)} variants limit-cycle from rest; the chosen
dither quenches {n_q} of them. {steady} The largest error with the dither,
{_udeg(own[worst])}, is under {esc(res.names[worst])}. {text_redesign}
Runs: {num(res.duration, 's')} from rest at {num(res.dt * 1e3, 'ms', digits=3)}, the
dither {ramp_text(res.ramp)}; a cycle is a stuck stretch longer than
{num(res.criteria['max_stuck_time'] * 1e3, 'ms', digits=3)} without dither, quenched
when with it none is that long and the peak-to-peak error is at most
{num(res.criteria['max_pp_ratio'])} times the undithered one (a LuGre step counts as
stuck when the wheel rate is within the model's $v_c$ of zero).
"""
    return Section("Friction model", body, {})
