"""The eight sections of the dither design document.

Each function takes the build's :class:`reports.build.Context` and returns a
:class:`reports.build.Section` (typst markup and figures). A section reads every number it
prints from the toolkit's results through the context; a missing result raises
:class:`reports.build.ReportError`, which fails the build.
"""

from __future__ import annotations

import math

import numpy as np

from reports.build import (
    DEG,
    MDEG,
    PAPER,
    RAMP,
    ReportError,
    Section,
    equation,
    esc,
    file_sha256,
    git_commit,
    mdeg,
    need,
    num,
    pretty_unit,
    table,
)
from reports.cache import code_identity

XEL, EL = "cross_elevation_error", "elevation_error"


def _fig(name: str, caption: str, width: str = "100%") -> str:
    """A figure that floats to the top or bottom of a page (no half-empty pages)."""
    return (f'#figure(image("{name}.svg", width: {width}), placement: auto,\n'
            f"  caption: [{caption}]) <{name}>\n")


def _figures():
    return need("toolkit.figures", "figures", lambda: __import__("toolkit.figures",
                                                                   fromlist=["x"]))


def _stats(res, ctx) -> dict:
    """Statistics over the window; ``cycling`` when a stuck stretch outlasts a quarter
    of the chosen dither's period (the criterion of toolkit.sweep.robustness: under
    dither the wheels rest a step or so at each reversal, in stick-slip for seconds)."""
    from toolkit.sweep import longest_stuck_time

    t0, t1 = ctx.window
    longest = longest_stuck_time(res, t0, t1)
    return {"max_el": res.max_abs(EL, t0, t1), "max_xel": res.max_abs(XEL, t0, t1),
            "pp_xel": res.peak_to_peak(XEL, t0, t1), "pp_el": res.peak_to_peak(EL, t0, t1),
            "stuck": res.stuck_fraction(t0, t1), "longest_stuck": longest,
            "cycling": longest > ctx.stuck_threshold}


def _ratio(a, b) -> str:
    if b is None or a is None or not (b > 0):
        raise ReportError(f"ratio of {a!r} to {b!r} is undefined")
    return f"{a / b:.3g} ×"


def _rate(x) -> str:
    return num(x, "mdeg/s", factor=MDEG, what="a rate")


def _amp(x) -> str:
    return num(x, "deg/s", factor=DEG, what="a dither amplitude")


def _moves(st: dict) -> str:
    return "limit-cycles" if st["cycling"] else "moves continuously"


# ---------------------------------------------------------------------------------------
# 1. Summary
# ---------------------------------------------------------------------------------------
def summary(ctx) -> Section:
    d = ctx.design
    off, on, pap = _stats(ctx.run_off, ctx), _stats(ctx.run_on, ctx), _stats(ctx.run_paper, ctx)
    exact = ctx.predictions["exact"]
    t0, t1 = ctx.window
    pred_cycle = _lc_exists(exact)
    sim_period = _simulated_period(ctx.run_off, ctx)
    cyc = _cycle_stats(ctx.run_off, ctx)
    sim_cycle = (f" (period {num(sim_period, 's')}, peak-to-peak cross-elevation error "
                 f"{mdeg(cyc['pp_xel'])})" if off["cycling"] and sim_period else "")
    verdict = (
        f"Without dither the azimuth axis *{_moves(off)}* "
        f"at {_rate(ctx.rate)} in the reference simulation{sim_cycle}; the wheels are stuck "
        f"{100 * off['stuck']:.0f} % of the time over {t0:g}-{t1:g} s. "
        + (f"The exact stick-slip analysis predicts a cycle of period "
           f"{num(exact.period, 's')} and peak-to-peak cross-elevation error "
           f"{mdeg(_pp(exact, XEL))} (section 4)." if pred_cycle else
           f"The exact stick-slip analysis finds no limit cycle ({esc(_lc_reason(exact))}).")
    )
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
            _ratio(p_off, p_on) if (p_off and p_on) else "—",
            md(off[key], label), md(pap[key], label), md(on[key], label),
            _ratio(off[key], on[key]),
        ])
    tab = table(
        ["", "paper, no dither", "paper, 0.18 deg/s", "paper: ratio", "ours, no dither",
         "ours, paper's dither", "ours, chosen dither", "ours: ratio"],
        rows,
        caption=(f"Pointing over {t0:g}-{t1:g} s, tracking at {_rate(ctx.rate)}: the paper's "
                 "section IV"
                 + ("" if math.isclose(ctx.rate, PAPER["rate"], rel_tol=1e-9) else
                    f" (its numbers are for {_rate(PAPER['rate'])}, not this rate)")
                 + " against the reference simulator of this model. Paper's dither: "
                 f"sine, {_amp(PAPER['amplitude'])}, {num(PAPER['frequency'], 'Hz')}; chosen "
                 f"dither: {esc(d.waveform)}, {_amp(d.amplitude)}, {num(d.frequency, 'Hz')}."),
        label="tab-summary", columns="(1.6fr,) + (1fr,) * 7")
    body = f"""
#keybox[
*Axis:* azimuth of {esc(_model_name(ctx))}, tracking at {_rate(ctx.rate)}. \\
*Verdict:* {verdict} \\
*Chosen dither* (linear analysis, no simulation sweep): *{esc(d.waveform)}, amplitude
{num(d.amplitude, 'deg/s', factor=DEG, digits=4)}, frequency {num(d.frequency, 'Hz', digits=4)}*
({num(d.amplitude, 'rad/s', digits=4)} peak), added to the azimuth rate command. \\
*Result:* the maximum cross-elevation error over {t0:g}-{t1:g} s falls from
{mdeg(off['max_xel'])} to {mdeg(on['max_xel'])} ({_ratio(off['max_xel'], on['max_xel'])}),
the maximum elevation error from {mdeg(off['max_el'])} to {mdeg(on['max_el'])}
({_ratio(off['max_el'], on['max_el'])}).
{"With the dither the wheels still stick and slip" if on["cycling"] else
 "With the dither the wheels move continuously"}: the longest stuck stretch is
{num(on['longest_stuck'] * 1e3, 'ms')} (without: {num(off['longest_stuck'], 's')}).
]

The paper (Gawronski and Parvin, 1997) found for the Green Bank Telescope that tracking at
0.3 mdeg/s makes the azimuth wheels stick and slip, with 1.4 mdeg peak-to-peak
cross-elevation error, and that a 30 Hz, 0.18 deg/s sine dither on the rate command
reduces the maximum elevation and cross-elevation errors 14 and 18 times. It chose the
amplitude by a sweep of simulations (its Fig. 8). This document reproduces those results
on a documented model (@tab-summary), predicts the limit cycle without simulation
(section 4), chooses the dither from linear analysis (section 6), and checks every
prediction against the reference simulator of the raw friction law (section 7).

{tab}
"""
    return Section("Summary", body)


def _model_name(ctx) -> str:
    if ctx.opts.config is None:
        return "the built-in GBT-like model"
    return f"the model of {ctx.opts.config.name}"


def _lc_exists(lc) -> bool:
    for attr in ("exists", "cycle", "has_cycle"):
        if hasattr(lc, attr):
            return bool(getattr(lc, attr))
    return getattr(lc, "period", None) is not None and np.isfinite(lc.period)


def _lc_reason(lc) -> str:
    return str(getattr(lc, "reason", "") or getattr(lc, "verdict", "") or "no reason given")


def _pp(lc, name):
    pp = getattr(lc, "peak_to_peak", None)
    if not pp or name not in pp:
        raise ReportError(f"limit-cycle prediction has no peak-to-peak {name}")
    return pp[name]


# ---------------------------------------------------------------------------------------
# 2. The model
# ---------------------------------------------------------------------------------------
def _param_value(p) -> str:
    """The value in the unit an engineer reads: small angles and rates in mdeg."""
    vals = p.value if isinstance(p.value, tuple) else (p.value,)
    unit, f = p.unit, 1.0
    if unit in ("rad", "rad/s"):
        small = all(abs(v) < 0.01 for v in vals)
        unit, f = ("m" if small else "") + "deg" + unit[3:], MDEG if small else DEG
    shown = ", ".join(num(v, digits=4, factor=f) for v in vals)
    return shown + (f" {esc(pretty_unit(unit))}" if unit not in ("1", "") else "")


def model(ctx) -> Section:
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
    if not mg.stable:
        raise ReportError("the linear loop (friction removed) is unstable; no design is "
                          "possible until it is stabilised")
    mrows = [
        ["rate loop (motor tachometer, PI)", _gm(mg.rate_gain_margin),
         num(mg.rate_phase_margin, "deg"), num(mg.rate_crossover, "Hz")],
        ["position loop (azimuth encoder, PI)", _gm(mg.position_gain_margin),
         num(mg.position_phase_margin, "deg"), num(mg.position_crossover, "Hz")],
    ]
    mtab = table(["loop", "gain margin", "phase margin", "crossover"], mrows,
                 caption="Stability margins of the linear loops (friction removed).",
                 label="tab-margins")
    nstates = m.plant.nstates
    fr = m.friction
    body = f"""
The model is the azimuth axis of a wheel-and-track telescope as one continuous
state-space system with {nstates} states: the structure in modal coordinates, the drives
(motors, gearboxes with their stiffness, wheels and a local wheel compliance), a PI rate
loop on the motor tachometers into whose command the dither is added, and a PI position
loop on the azimuth encoder with rate feed-forward. The friction law reads the wheel rate.
The simulator discretises the system exactly (zero-order hold) at the step
{num(ctx.dt * 1e3, 'ms')}, the paper's eq. 4.

Of its {len(params)} parameters, {counts.get('published', 0)} are published (the paper or
GBT sources), {counts.get('assumed', 0)} assumed (with the reason) and
{counts.get('calibrated', 0)} calibrated so that the reference simulator reproduces the
paper's headline numbers (@tab-params). The total friction at the wheels is
$T_c$ = {num(fr.Tc, 'N m', digits=4)} and $T_s$ = {num(fr.Ts, 'N m', digits=4)}, with the
band $v_c$ = {_rate(fr.vc)} of wheel rate; one wheel rate is
{num(getattr(m, 'wheel_ratio', float('nan')), digits=4)} times the azimuth rate.

The linear loop is stable: every closed-loop pole lies in the left half-plane, the
smallest damping ratio is {num(mg.min_damping, digits=3)} (@tab-margins).

{mtab}

{tab}
"""
    return Section("The model", body)


def _gm(g) -> str:
    if g is None or not np.isfinite(g):
        return "∞ (no phase crossover)"
    return f"{num(g, digits=3)} ({num(20 * math.log10(g), 'dB', digits=3)})"


# ---------------------------------------------------------------------------------------
# 3. Friction
# ---------------------------------------------------------------------------------------
def friction(ctx) -> Section:
    figs = _figures()
    fr = ctx.model.friction
    stick = need("theory.stick (stick torque, eq. 5-7)", "the friction section",
                 lambda: __import__("theory.stick", fromlist=["x"]))
    eqs = ctx.step("deriving the stick torque (sympy)",
                   lambda: ctx.cache.get("stick", (), lambda: _stick_equations(stick)))
    pin_c, pin_s = getattr(ctx.model, "pinion_friction", (None, None))
    body = f"""
The friction law is the paper's eq. 1: constant Coulomb friction $T_c$ against the motion
when the wheel rate exceeds the numerical zero $v_c$; inside the band the friction
balances the applied torque $T_d$ up to the stiction $T_s = a T_c$ (eq. 3), and the
wheels stick (@fig2). With rolling friction coefficient $mu$, wheel radius $r$ and normal
force $F$, $T_c = mu r F$ (eq. 2). Per drive this model's friction at the pinion is
{num(pin_c, 'N m', digits=4)} Coulomb and {num(pin_s, 'N m', digits=4)} stiction; the paper
bounds it by {num(PAPER['friction_bound'], 'N m', digits=4)} (50,000 lb-in).

{_fig('fig2', 'Friction torque against wheel rate, the law of eq. 1 (Fig. 2 of the paper), '
      'for this model.')}

*Stick torque (eq. 5-7).* The simulator advances the discrete plant (eq. 4) one step and
asks whether the wheel rate would leave the band. If not, it applies the friction torque
that makes the next wheel rate exactly zero. Left-multiplying eq. 4a by $C_d$ and setting
$v(i+1) = 0$ gives, by sympy from theory/:

{eqs}
The divisor is a scalar (the paper's eq. 6 prints it as a matrix fraction). If
$|T_d| > T_s$ the wheels break away and the friction is $-T_s op("sgn") T_d$.
"""
    return Section("Friction", body, {"fig2": figs.fig2_friction(fr)})


def _stick_equations(stick) -> str:
    """Eq. 6-7 as theory/ derives them (a two-state plant written out), checked here."""
    import sympy as sp

    from reports.typstmath import typst_math

    st = stick.stick_torque(2)
    if sp.simplify(st["T"] - st["paper"]) != 0:
        raise ReportError("theory.stick: the solution of v(i+1) = 0 differs from eq. 6")
    if sp.simplify(stick.general_dimension_check(4)) != 0:
        raise ReportError("theory.stick: eq. 6 does not give v(i+1) = 0 for n = 4")
    T, Td = sp.Symbol("T"), sp.Symbol("T_d")
    return (equation(typst_math(sp.Eq(T, st["paper"], evaluate=False)), "eq-stick", "eq. 6")
            + equation(typst_math(sp.Eq(Td, -st["paper"], evaluate=False)), "eq-applied",
                       "eq. 7")
            + f"with divisor $C_d B_(d f) = {typst_math(st['divisor'])}$, written out for a "
            "two-state plant ($a_(i j)$, $b_(r i)$, $b_(f i)$, $c_j$ the entries of $A_d$, "
            "$B_(d r)$, $B_(d f)$, $C_d$). sympy's solution of $v(i+1) = 0$ equals the "
            "paper's eq. 6, and substituting eq. 6 with matrix symbols of a four-state plant "
            "gives $v(i+1) = 0$ identically; both checks ran for this document.\n")


# ---------------------------------------------------------------------------------------
# 4. Without dither
# ---------------------------------------------------------------------------------------
def without_dither(ctx) -> Section:
    figs = _figures()
    res = ctx.run_off
    off = _stats(res, ctx)
    t0, t1 = ctx.window
    pred = ctx.predictions
    ex, df = pred["exact"], pred["df"]
    sim_period = _simulated_period(res, ctx)
    cyc = _cycle_stats(res, ctx)
    c0, c1 = _cycle_window(ctx)
    rows = [["simulated (reference)",
             num(sim_period, "s") if sim_period else "no cycle", mdeg(cyc["pp_xel"]),
             mdeg(cyc["pp_el"]), f"{100 * cyc['stuck']:.1f} %", "(attracts)"]]
    for name, lc in (("exact stick-slip orbit", ex), ("describing function", df)):
        if _lc_exists(lc):
            rows.append([name, num(lc.period, "s"), mdeg(_pp(lc, XEL)),
                         mdeg(_pp(lc, EL)) if EL in (lc.peak_to_peak or {}) else "—",
                         f"{100 * lc.stuck_fraction:.1f} %"
                         if np.isfinite(getattr(lc, "stuck_fraction", np.nan)) else "—",
                         {True: "yes", False: "*no*"}.get(getattr(lc, "stable", None),
                                                          "undecided")])
        else:
            rows.append([name, "no cycle", "—", "—", "—", esc(_lc_reason(lc))])
    tab = table(["", "period", "p-p cross-elevation", "p-p elevation", "stuck",
                 "stable"], rows,
                caption=f"The limit cycle at {_rate(ctx.rate)} without dither: predicted "
                        f"and simulated (simulation over {c0:g}-{c1:g} s; period from the "
                        "breakaways there).",
                label="tab-lc")
    fig_lc = figs.fig_limit_cycle(res, peak_to_peak=getattr(ex, "peak_to_peak", None),
                                  period=getattr(ex, "period", None), t0=c0, t1=c1,
                                  label="exact")
    body = f"""
Tracking at {_rate(ctx.rate)} from rest without dither, the drives wind up against the
stiction, the wheels break away, slip, and stick again (@fig4, @fig5). Over
{t0:g}-{t1:g} s the wheels are stuck {100 * off['stuck']:.0f} % of the time, the
peak-to-peak cross-elevation error is {mdeg(off['pp_xel'])} (paper: 1.4 mdeg) and the
maximum elevation error {mdeg(off['max_el'])} (paper: 0.19 mdeg).

{_fig('fig4', f'Tracking at {_rate(ctx.rate)} without dither (Fig. 4 of the paper): a) '
      'cross-elevation pointing error, b) pinion torque.')}

{_fig('fig5', 'Tracking without dither (Fig. 5 of the paper): a) pinion angle, b) pinion rate.')}

The stick-slip cycle is predicted without simulation in two ways (@tab-lc, @fig-lc). The
exact method finds the periodic orbit of the piecewise-linear system by shooting on the
return map between stick events (matrix exponentials, no time stepping). The describing
function treats the friction as a relay with the tracking rate as a bias; it ignores
stiction and the stuck phases, so its error is shown as it is. "Stable" is the orbit's
stability: the multipliers of the return map inside the unit circle (exact), the Loeb
criterion (describing function).

{tab}

{_fig('fig-lc', f'Simulated limit cycle over {c0:g}-{c1:g} s, with the peak-to-peak '
      'band and period of the exact prediction.')}
"""
    cmd = ctx.model.commanded_angle(res.t, ctx.rate, "wheel")
    return Section("Without dither", body, {"fig4": figs.fig4_no_dither(res),
                                             "fig5": figs.fig5_pinion_motion(res, commanded=cmd),
                                             "fig-lc": fig_lc})


def _cycle_window(ctx) -> tuple[float, float]:
    """The window over which a limit cycle is measured: the last 20 s (a few cycles of
    the paper's), never the first quarter of the run (the start-up transient)."""
    t1 = ctx.duration
    return max(t1 - 20.0, t1 / 4.0), t1


def _simulated_period(res, ctx):
    """Mean time between breakaways (stuck -> moving) in the cycle window, s; None when
    the wheels break away fewer than twice there (no period to measure)."""
    t0, t1 = _cycle_window(ctx)
    t = np.asarray(res.t)
    s = np.asarray(res.stuck, dtype=bool)
    m = (t >= t0) & (t <= t1)
    tt, ss = t[m], s[m]
    starts = tt[1:][ss[:-1] & ~ss[1:]]
    if starts.size < 2:
        return None
    return float(np.mean(np.diff(starts)))


def _cycle_stats(res, ctx) -> dict:
    t0, t1 = _cycle_window(ctx)
    return {"pp_xel": res.peak_to_peak(XEL, t0, t1), "pp_el": res.peak_to_peak(EL, t0, t1),
            "stuck": res.stuck_fraction(t0, t1)}


# ---------------------------------------------------------------------------------------
# 5. Theory
# ---------------------------------------------------------------------------------------
def _theory_markup() -> dict:
    """The theory section's equations as typst markup, from theory/'s sympy expressions,
    with the proofs the text claims run here (a failed one fails the build)."""
    import sympy as sp

    from reports.typstmath import typst_math

    si = need("theory.smooth_image", "the theory",
              lambda: __import__("theory.smooth_image", fromlist=["x"]))
    li = need("theory.linearisation", "the theory",
              lambda: __import__("theory.linearisation", fromlist=["x"]))
    avg = need("theory.averaged (averaged system, eq. 15)", "the theory",
               lambda: __import__("theory.averaged", fromlist=["x"]))
    if not si.sine_derivations_agree():
        raise ReportError("theory.smooth_image: the time average and the amplitude "
                          "distribution give different smooth images of the sine")
    if not avg.eq15_holds(3):
        raise ReportError("theory.averaged: eq. 15 does not follow from eq. 9 and 13-14")
    from theory.symbols import Tc, d0, v, w

    parts = []
    for wf in si.WAVEFORMS:
        img = si.smooth_image(wf)
        g = li.linear_gain(wf)
        if wf == "gaussian":
            how = ("a Gaussian dither of standard deviation $d_0$ has the amplitude density "
                   f"$p(w) = {typst_math(si.amplitude_density(wf))}$")
            lim = (w, -sp.oo, sp.oo)
        elif wf == "square":
            how = (f"the dither $w = {typst_math(si.dither_waveform(wf))}$ takes the values "
                   "$plus.minus d_0$ half of the time each; averaged over its two half periods")
            lim = None
        else:
            shape = (f"$w = {typst_math(si.dither_waveform(wf))}$, $theta = 2 pi t slash t_0$,"
                     if wf == "sine" else "of amplitude $d_0$ (a symmetric triangle wave)")
            how = (f"the dither {shape} has the amplitude density "
                   f"$p(w) = {typst_math(si.amplitude_density(wf))}$ on $|w| < d_0$")
            lim = (w, -d0, d0)
        integral = ("" if lim is None else typst_math(sp.Integral(
            -Tc * sp.sign(v + w) * si.amplitude_density(wf), lim)) + " = ")
        parts.append(f"*{wf.capitalize()} dither*: {how},\n"
                     + equation(f"hat(T)(v) = {integral}" + typst_math(img), f"eq-si-{wf}",
                                "eq. 12" if wf == "sine" else "derived")
                     + f"Its slope at $v = 0$ is ${typst_math(g)}$.\n\n")
    de = need("theory.describing (describing functions)", "the theory",
              lambda: __import__("theory.describing", fromlist=["x"]))
    n_a, n_b = de.bias_describing_function()
    N, NA, NB = sp.Symbol("N"), sp.Symbol("N_A"), sp.Symbol("N_B")
    df = (equation(typst_math(sp.Eq(N, de.coulomb_describing_function(), evaluate=False)),
                   "eq-df", "relay")
          + "With the tracking rate as a bias $B$ under a sinusoid $A sin theta$ the "
          "friction's fundamental and mean have the gains\n"
          + equation(typst_math(sp.Eq(NA, n_a, evaluate=False)), "eq-df-a", "bias, A")
          + equation(typst_math(sp.Eq(NB, n_b, evaluate=False)), "eq-df-b", "bias, B")
          + "and under a sine dither of amplitude $d_0$ (the smooth image under a sinusoid) "
          "the gain is, in complete elliptic integrals $K$, $E$ and $D = (K - E) \\/ m$,\n"
          + equation(typst_math(sp.Eq(N, de.dithered_describing_function("sine"),
                                      evaluate=False)), "eq-df-sine", "sine dither"))
    A_fb, _ = avg.feedback_form(2)
    eq15 = (equation("dot(x)_a = " + typst_math(avg.averaged_rhs_paper(2)), "eq-15", "eq. 15")
            + "and, keeping the slow rate as $v = C x_a$ instead of $v = k_r r$, the feedback "
            "form the toolkit builds, with system matrix\n"
            + equation("A + g B_f C = " + typst_math(A_fb), "eq-15-fb"))
    return {"parts": "".join(parts), "df": df, "b5": float(li.linear_band("sine", 0.05)),
            "b10": float(li.linear_band("sine", 0.10)), "eq15": eq15,
            "time_avg": typst_math(si.sine_by_time_average().args[0][0]),
            "waveforms": tuple(si.WAVEFORMS)}


def theory(ctx) -> Section:
    figs = _figures()
    # cached: the key holds the digest of theory/'s sources, so an edit there re-derives
    tm = ctx.step("deriving the theory's equations (sympy)",
                  lambda: ctx.cache.get("theory", (), _theory_markup))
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

{_fig('fig7', 'Smooth image of dry friction under dither (Fig. 7 of the paper), for the '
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
    fig7 = figs.fig7_smooth_image(tm["waveforms"], band=b10)
    return Section("Theory", body, {"fig7": fig7})


# ---------------------------------------------------------------------------------------
# 6. Dither design
# ---------------------------------------------------------------------------------------
def dither_design(ctx) -> Section:
    figs = _figures()
    d = ctx.design
    cons = getattr(d, "constraints", None)
    if not cons:
        raise ReportError("the dither design states no constraints")
    rows = []
    for c in cons:
        rows.append([esc(c.name.replace("_", " ")), num(c.value, digits=4, what=c.name),
                     f"{_KIND.get(c.kind, esc(c.kind))} "
                     f"{num(c.bound, digits=4, what=c.name + ' bound')}",
                     "yes" if c.satisfied else "*no*",
                     f"#text(size: 7.5pt)[{esc(c.explanation)}]"])
    ctab = table(["constraint", "value", "required", "met", "meaning and unit"], rows,
                 caption="The constraints that bound the choice of the dither, at the chosen "
                         "point.", label="tab-constraints",
                 align="(left, right, right, center, left)")
    chart = ctx.chart
    val = ctx.validation
    fig_chart = figs.fig_design_chart(chart.amplitudes, chart.frequencies,
                                      chart.cross_elevation_error,
                                      chosen=(d.amplitude, d.frequency),
                                      feasible=getattr(chart, "feasible", None))
    t0, t1 = ctx.window
    fig8 = figs.fig8_amplitude_sweep(val.amplitudes, val.simulated_cross_elevation_error,
                                     predicted=_finite(val.predicted_cross_elevation_error),
                                     predicted_amplitudes=_finite_x(
                                         val.amplitudes, val.predicted_cross_elevation_error),
                                     chosen=d.amplitude,
                                     statistic=f"maximum cross-elevation error, "
                                               f"{t0:g}-{t1:g} s")
    body = f"""
The dither is chosen from linear analysis, without a simulation sweep: the friction is
replaced by its smooth image at the wheel's own dither amplitude (the commanded dither
passes through the rate loop and drives before it reaches the wheels), and the pointing
error is predicted from the averaged system and the dither's leakage through the linear
loop. The chosen dither is *{esc(d.waveform)}, {_amp(d.amplitude)} at
{num(d.frequency, 'Hz')}*; @tab-constraints lists what bounds it.

{ctab}

{_fig('fig-chart', 'Design chart: predicted maximum cross-elevation error over commanded '
      'amplitude and frequency, from linear analysis; hatched where a constraint fails; the '
      'star is the chosen dither.')}

The paper chose its amplitude from a sweep of simulations (its Fig. 8); @fig8 repeats that
sweep with the reference simulator and draws the prediction on it.

{_fig('fig8', f'Maximum cross-elevation error over {t0:g}-{t1:g} s against commanded dither '
      'amplitude (Fig. 8 of the paper): simulated sweep and prediction.')}

{_fig('fig6', 'Pinion torque with the chosen dither (Fig. 6 of the paper): a) the run, '
      'b) its last 0.2 s.')}

{_fig('fig9', 'Tracking with the chosen dither (Fig. 9 of the paper): a) cross-elevation '
      'error, b) pinion angle.')}

{_fig('fig10', f'Elevation and cross-elevation errors over {t0:g}-{t1:g} s without and with '
      'the chosen dither (Fig. 10 of the paper).')}
"""
    return Section("Dither design", body, {
        "fig-chart": fig_chart, "fig8": fig8,
        "fig6": figs.fig6_dither_torque(ctx.run_on),
        "fig9": figs.fig9_with_dither(
            ctx.run_on, commanded=ctx.model.commanded_angle(ctx.run_on.t, ctx.rate, "wheel")),
        "fig10": figs.fig10_window(ctx.run_off, ctx.run_on, t0=t0, t1=t1)})


_KIND = {">=": "≥", "<=": "≤", ">": ">", "<": "<"}


def _finite(y):
    y = np.asarray(y, dtype=float)
    return y[np.isfinite(y)]


def _finite_x(x, y):
    return np.asarray(x, dtype=float)[np.isfinite(np.asarray(y, dtype=float))]


# ---------------------------------------------------------------------------------------
# 7. Validation
# ---------------------------------------------------------------------------------------
def validation(ctx) -> Section:
    figs = _figures()
    on, off = _stats(ctx.run_on, ctx), _stats(ctx.run_off, ctx)
    ex = ctx.predictions["exact"]
    df = ctx.predictions["df"]
    names, pred, sim, rows = [], [], [], []

    def add(name, p, s, unit="mdeg", factor=MDEG):
        err = (p - s) / s
        rows.append([esc(name), num(p, unit, factor=factor, what=f"predicted {name}"),
                     num(s, unit, factor=factor, what=f"simulated {name}"),
                     f"{100 * err:+.1f} %".replace("-", "−")])
        if unit == "mdeg":
            names.append(name)
            pred.append(p)
            sim.append(s)

    sim_period = _simulated_period(ctx.run_off, ctx)
    sim_cycle = off["cycling"] and sim_period is not None
    verdicts = []
    for tag, lc in (("exact", ex), ("DF", df)):
        pc = _lc_exists(lc)
        verdicts.append([f"limit cycle ({tag})", "yes" if pc else "no",
                         "yes" if sim_cycle else "no",
                         "agrees" if pc == sim_cycle else "*disagrees*"])
        if pc and sim_cycle:
            add(f"limit cycle p-p cross-elevation ({tag})", _pp(lc, XEL),
                _cycle_stats(ctx.run_off, ctx)["pp_xel"])
            add(f"limit cycle period ({tag})", lc.period, sim_period, "s", 1.0)
    val = ctx.validation
    for p, key, label in ((val.chosen_predicted_cross_elevation_error, "max_xel",
                           "max cross-elevation, chosen dither"),
                          (val.chosen_predicted_elevation_error, "max_el",
                           "max elevation, chosen dither")):
        if p is None or not np.isfinite(p):
            raise ReportError(f"the validation has no predicted {label}")
        add(label, p, on[key])
    # the validation sweep simulates the chosen point itself: it must agree with ours
    if not math.isclose(val.chosen_simulated_cross_elevation_error, on["max_xel"],
                        rel_tol=1e-9):
        raise ReportError(f"the validation sweep's run at the chosen dither "
                          f"({val.chosen_simulated_cross_elevation_error!r} rad) differs from "
                          f"the document's ({on['max_xel']!r} rad): the two runs are not the "
                          "same protocol")
    if not rows:
        raise ReportError("no prediction to compare with the simulation")
    tab = table(["quantity", "predicted", "simulated", "error"], rows,
                caption="Every prediction of this document against the reference simulator.",
                label="tab-validation")
    vtab = table(["verdict", "predicted", "simulated", ""], verdicts,
                 caption=f"Does the axis limit-cycle at {_rate(ctx.rate)} without dither?",
                 label="tab-verdicts")
    rob, ranges = ctx.robustness
    rsum = rob.summary()
    qf = rob.quenched_fraction
    (r0, r1), (m0, m1), (a0, a1), (v0, v1) = (ranges["rate_range"], ranges["mu_range"],
                                              ranges["a_range"], ranges["vc_range"])
    rob_text = (
        f"Over {rob.n} random cases drawn uniformly (rate {_rate(r0)}-{_rate(r1)}, "
        f"$mu$ {num(m0, digits=4)}-{num(m1, digits=4)}, $a$ {num(a0)}-{num(a1)}, "
        f"$v_c$ {_rate(v0)}-{_rate(v1)}; seed {rob.seed}), {rob.n_cycling} limit-cycle without "
        "dither; the chosen dither quenches "
        + (f"{rsum['n_quenched']} of them ({100 * qf:.0f} %)" if qf is not None else
           "— (no case limit-cycles)")
        + f". The worst maximum cross-elevation error with the dither is "
        f"{mdeg(rob.worst_max_xel)}, the worst elevation error {mdeg(rob.worst_max_el)}.")
    fig_pv = figs.fig_prediction_vs_simulation(names, pred, sim) if names else None
    tb = rob.table
    fig_rob = figs.fig_robustness(tb["rate"], tb["mu"], tb["cycling"], tb["quenched"])
    body = f"""
@tab-validation sets every prediction of the linear and stick-slip analyses beside the
reference simulation at the same conditions; the error is (predicted − simulated) /
simulated. The verdicts come first (@tab-verdicts): a number is compared only where
prediction and simulation agree that there is a cycle.

{vtab}

{tab}

*Without a sweep, how good is the chosen amplitude?* The simulated sweep of @fig8
({len(val.amplitudes)} amplitudes at {num(val.frequency, 'Hz', digits=4)}) has its smallest
maximum cross-elevation error, {mdeg(val.sweep_minimum)}, at
{_amp(val.sweep_best_amplitude)}; at the chosen {_amp(val.chosen_amplitude)} the simulated
error is {mdeg(val.chosen_simulated_cross_elevation_error)},
{num(val.ratio_to_sweep_minimum, digits=3)} times the sweep's minimum (the design target:
at most 1.5 times). The predicted error at the chosen point is
{num(val.prediction_ratio, digits=3)} times the simulated one. The predictions for the
chosen dither are made for this document's protocol: the dither ramped in over
{num(RAMP, 's')} from rest, statistics over {ctx.window[0]:g}-{ctx.window[1]:g} s.

{_fig('fig-pv', 'Predicted against simulated pointing errors.') if fig_pv else ''}

*Robustness over friction uncertainty.* The friction is known only within the paper's
ranges. {rob_text} A case counts as limit-cycling when without dither its wheels stay
stuck longer than {num(rob.criteria['max_stuck_time'] * 1e3, 'ms')} at a stretch in the
window, and as quenched when with the dither no stuck stretch is that long and the
peak-to-peak cross-elevation error is at most {num(rob.criteria['max_pp_ratio'])} times the
undithered one (@fig-rob).

{_fig('fig-rob', 'Robustness of the chosen dither over friction uncertainty and tracking '
      'rate: every random case, by its verdict.')}
"""
    figures = {"fig-rob": fig_rob}
    if fig_pv:
        figures["fig-pv"] = fig_pv
    return Section("Validation", body, figures)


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
    ("units", "the paper gives no coordinates. Here $v$, $v_c$ = 0.67 mdeg/s and $T_c$ are "
              "wheel quantities; the dither amplitude is an azimuth rate command. Read as an "
              "azimuth rate, $v_c$ would exceed the 0.3 mdeg/s tracking rate and no limit "
              "cycle would appear."),
]


def reproducibility(ctx) -> Section:
    m = ctx.model
    assumed = [(k, p) for k, p in m.params.items() if p.provenance in ("assumed", "calibrated")]
    arows = [[esc(k.replace("_", " ")), esc(p.provenance),
              f"#text(size: 8pt)[{esc(getattr(p, 'note', ''))}]"] for k, p in assumed]
    atab = table(["parameter", "provenance", "reason or target"], arows,
                 caption="Parameters not published for the GBT, with the reason for each.",
                 label="tab-assumed", align="(left, left, left)") if arows else ""
    errata = "\n".join(f"- *{esc(where)}*: {what}" for where, what in ERRATA)
    cfg = ctx.config_path
    sha = file_sha256(cfg)
    commit = git_commit()
    import datetime as _dt

    rows = [
        ["toolkit version", esc(code_identity())],
        ["git commit", esc(commit) if commit else "not in a git checkout"],
        ["parameter file", esc(str(cfg.name) if cfg else "—")],
        ["parameter file SHA-256", f"#text(size: 7.5pt)[{esc(sha) if sha else '—'}]"],
        ["date", esc(_dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M:%S UTC"))],
        ["simulation", f"step {num(ctx.dt * 1e3, 'ms')}, duration {num(ctx.duration, 's')}, "
                       f"statistics over {ctx.window[0]:g}-{ctx.window[1]:g} s"],
        ["rebuild with", f"`{ctx.opts.command}`"],
    ]
    rtab = table(["", ""], rows, caption="How this document was made.", label="tab-repro",
                 align="(left, left)")
    body = f"""
*Errata of the paper* and how the toolkit reads them:

{errata}

*Assumptions.* Beyond the parameters in @tab-assumed: the structure has no significant
dynamics above 10 Hz (the paper); the friction of all wheels is lumped into one law at
the wheel rate; the dither is added to the rate command of every drive alike; the
simulations start from rest on the commanded angle.

{atab}

*Reproducibility.* Every number in this document was computed by the build that wrote
it; the simulations are cached on disk by a hash of their inputs and of the code.

{rtab}
"""
    return Section("Errata, assumptions and reproducibility", body)
