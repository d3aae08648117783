"""The sympy -> typst math printer: markup typst accepts, rendering the expected symbols."""

from __future__ import annotations

import unicodedata
from functools import cache

import pytest
import typst

from tests.lazy import LazyModule, deferred

# sympy and the printer (a sympy Printer): imported when a test first uses them, not at
# collection; the expressions below are built then too
sp = LazyModule("sympy")
typst_math = deferred("reports.typstmath", "typst_math")


@cache
def _symbols():
    """The symbols v, T_c and d_0, as the cases name them (real)."""
    v, Tc, d0 = sp.symbols("v T_c d_0", real=True)
    return v, Tc, d0


@cache
def _cases():
    """Expressions of the shapes theory/ produces (eq. 11-15, describing functions), each
    with fragments its rendering must contain once the PDF text is NFKC-normalised (typst
    writes math italics as Unicode mathematical letters, which NFKC maps back to ASCII)."""
    v, Tc, d0, A, sigma, t, t0, tau = sp.symbols("v T_c d_0 A sigma t t_0 tau", real=True)
    Ad = sp.MatrixSymbol("A_d", 3, 3)
    Bdr = sp.MatrixSymbol("B_dr", 3, 1)
    Bdf = sp.MatrixSymbol("B_df", 3, 1)
    Cd = sp.MatrixSymbol("C_d", 1, 3)
    x = sp.MatrixSymbol("x", 3, 1)
    r = sp.Symbol("r")
    return [
        (-2 * Tc / sp.pi * sp.asin(v / d0), ["2Tc", "arcsin", "π"]),
        (sp.Piecewise((-2 * Tc / sp.pi * sp.asin(v / d0), sp.Abs(v) < d0),
                      (-Tc * sp.sign(v), True)), ["arcsin", "sgn(v)", "otherwise", "|v|"]),
        (sp.Eq(sp.Symbol("N"), 4 * Tc / (sp.pi * A)), ["N =", "4Tc", "πA"]),
        (sp.elliptic_k(A**2 / d0**2) + sp.elliptic_e(A**2 / d0**2), ["K(", "E("]),
        (sp.elliptic_e(sp.Symbol("phi"), A / d0), ["E(φ|"]),
        (sp.besseli(1, A**2 / (4 * sigma**2)) * sp.exp(-A**2 / (4 * sigma**2)), ["I1", "e−", "σ"]),
        (sp.erf(v / (sp.sqrt(2) * sigma)), ["erf(", "√"]),
        (sp.Integral(sp.sign(v + d0 * sp.sin(2 * sp.pi * tau / t0)), (tau, t, t + t0)) / t0,
         ["∫", "sgn", "sin", "dτ"]),
        (sp.Derivative(-2 * Tc / sp.pi * sp.asin(v / d0), v), ["d", "dv", "arcsin"]),
        (sp.Eq(sp.MatrixSymbol("T_d", 1, 1), Cd * (Ad * x + Bdr * r) / sp.Symbol("k"),
               evaluate=False), ["Td =", "Cd", "Bdr"]),
        (-Cd * Ad * x * (Cd * Bdf).inv(), ["CdAdx", "−1"]),
        (sp.Eq(sp.Symbol("B_ro"), sp.Symbol("B_r") + sp.Symbol("k_o") * sp.Symbol("B_f")),
         ["Bro =", "ko", "Bf"]),
        (sp.Matrix([[0, 1], [-sp.Symbol("omega")**2, -2 * sp.Symbol("zeta")]]), ["ω2", "ζ"]),
        (Cd * Ad * x + Cd * Bdf, ["CdAdx", "CdBdf"]),
        (sp.Transpose(Cd) + sp.Inverse(Ad) * Bdf, ["CT", "−1"]),
        (sp.Min(sp.Abs(sp.Symbol("T_d")), sp.Symbol("T_s")), ["min(", "Ts"]),
        (sp.And(v > 0, v <= d0), ["v > 0", "≤"]),
        (sp.sqrt(1 - v**2 / d0**2) + sp.Rational(-3, 7) + 2.5e-7 * v, ["√", "3", "7", "10−7"]),
        (sp.Subs(sp.Derivative(sp.Function("That")(v), v), v, 0), ["v=0"]),
    ]


def _render(markups: list[str], tmp_path) -> str:
    import pypdf

    src = "#set page(width: 16cm, height: auto, margin: 1cm)\n" + "\n".join(
        f"$ {m} $ #parbreak()" for m in markups)
    (tmp_path / "m.typ").write_text(src)
    typst.compile(str(tmp_path / "m.typ"), output=str(tmp_path / "m.pdf"))
    text = "".join(p.extract_text() for p in pypdf.PdfReader(tmp_path / "m.pdf").pages)
    return unicodedata.normalize("NFKC", text)


def test_expressions_compile_and_render_their_symbols(tmp_path):
    cases = _cases()
    markups = [typst_math(e) for e, _ in cases]
    text = _render(markups, tmp_path).replace("\n", " ")
    squeezed = text.replace(" ", "")
    for (expr, fragments), markup in zip(cases, markups, strict=True):
        for frag in fragments:
            assert frag.replace(" ", "") in squeezed, (frag, markup, expr)


def test_each_expression_compiles_on_its_own(tmp_path):
    # Compiling one by one pins a failure to the expression that caused it.
    for expr, _ in _cases():
        src = f"$ {typst_math(expr)} $"
        typst.compile(src.encode(), format="pdf")


def test_subscripts_and_greek_names():
    Tc = _symbols()[1]
    assert typst_math(Tc) == "T_(c)"
    assert typst_math(sp.Symbol("d0")) == "d_(0)"
    assert typst_math(sp.Symbol("B_ro")) == 'B_("ro")'
    assert typst_math(sp.Symbol("mu")) == "mu"
    assert typst_math(sp.Symbol("omega_n")) == "omega_(n)"
    assert typst_math(sp.Symbol("That")) == "hat(T)"
    # an unknown multi-letter name is upright text, never a bare identifier
    assert typst_math(sp.Symbol("gain")) == '"gain"'


def test_arithmetic_structure():
    v, _, d0 = _symbols()
    assert typst_math(v / d0) == "frac(v, d_(0))"
    assert typst_math(sp.sqrt(v)) == "sqrt(v)"
    assert typst_math(v - d0) in ("v - d_(0)", "- d_(0) + v")
    assert typst_math((v + 1) ** 2) == "lr(( v + 1 ))^(2)"
    assert typst_math(sp.Rational(2, 3)) == "frac(2, 3)"


def test_unknown_type_is_rejected_by_name():
    with pytest.raises(TypeError, match="cannot print an expression of type"):
        typst_math(sp.FiniteSet(1, 2))


def _theory_cases():
    """The expressions of theory/ that the design document prints, with the fragments
    each must render (NFKC-normalised PDF text)."""
    from theory import averaged, describing, linearisation, smooth_image, stick

    cases = []
    fragments = {"sine": ["arcsin", "otherwise"], "triangle": ["otherwise"],
                 "square": ["otherwise"], "gaussian": ["erf("]}
    for wf in smooth_image.WAVEFORMS:
        cases.append((smooth_image.smooth_image(wf), ["Tc", *fragments[wf]]))
        cases.append((linearisation.linear_gain(wf), []))
        cases.append((linearisation.relative_error(wf), []))
    cases.append((describing.coulomb_describing_function(), ["4Tc", "πA"]))
    for n in describing.bias_describing_function():
        cases.append((n, ["Tc", "otherwise"]))
    dfrag = {"sine": ["K(", "D(", "E("], "triangle": ["arcsin"], "square": ["√"],
             "gaussian": ["I0(", "I1(", "e−"]}
    for wf in smooth_image.WAVEFORMS:
        cases.append((describing.dithered_describing_function(wf), dfrag[wf]))
    st = stick.stick_torque(2)
    cases.append((sp.Eq(sp.Symbol("T"), st["paper"], evaluate=False), ["T =", "a11", "bf1"]))
    cases.append((averaged.averaged_rhs_paper(2), ["A11x1", "gkr"]))
    cases.append((averaged.feedback_form(2)[0], ["Bf1C1g"]))
    return cases


@pytest.mark.slow
def test_theory_expressions_compile_and_render(tmp_path):
    cases = _theory_cases()
    markups = [typst_math(e) for e, _ in cases]
    squeezed = _render(markups, tmp_path).replace("\n", "").replace(" ", "")
    for (expr, fragments), markup in zip(cases, markups, strict=True):
        assert '"elliptic' not in markup and '"besseli' not in markup, markup
        for frag in fragments:
            assert frag.replace(" ", "") in squeezed, (frag, markup, expr)


def test_nested_piecewise_reads_otherwise_once():
    x = sp.Symbol("x")
    inner = sp.Piecewise((1, x < 1), (2, True))
    outer = sp.Piecewise((x, x < 0), (inner, True), evaluate=False)
    out = typst_math(outer)
    assert out.count('"otherwise"') == 1 and out.count('"if"') == 2
    assert "cases(" in out and out.count("cases(") == 1
