"""The markup the document prints from theory/'s sympy derivations, with the checks the
text claims (a failed one fails the build): imported by :mod:`reports.sections` only when
the report cache does not hold that markup, so a build served by the cache imports
neither sympy nor the derivations.
"""

from __future__ import annotations

import sympy as sp

from reports.markup import ReportError, equation
from reports.typstmath import typst_math
from theory import averaged, describing, linearisation, smooth_image, stick
from theory.symbols import Tc, d0, v, w

__all__ = ["stick_equations", "theory_markup"]


def stick_equations() -> str:
    """Eq. 6-7 as theory/ derives them (a two-state plant written out), checked here."""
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


def theory_markup() -> dict:
    """The theory section's equations as typst markup, from theory/'s sympy expressions,
    with the proofs the text claims run here (a failed one fails the build)."""
    si, li, avg = smooth_image, linearisation, averaged
    if not si.sine_derivations_agree():
        raise ReportError("theory.smooth_image: the time average and the amplitude "
                          "distribution give different smooth images of the sine")
    if not avg.eq15_holds(3):
        raise ReportError("theory.averaged: eq. 15 does not follow from eq. 9 and 13-14")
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
    de = describing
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
