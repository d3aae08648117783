"""Sympy expressions to typst math markup.

The design document prints the formulas of ``theory/`` straight from their sympy
expressions, so that the text cannot drift from the code that computes with them.
:func:`typst_math` turns an expression into the body of a typst math block
(``$ ... $``); :class:`TypstPrinter` is the printer behind it.

Covered: symbols with subscripts and Greek names, numbers, sums, products, powers,
fractions, roots, the elementary and inverse trigonometric functions, ``sign``,
``Abs``, ``Min``/``Max``, ``Piecewise``, ``erf``, complete and incomplete elliptic
integrals K and E, modified Bessel functions I, ``Integral``, ``Derivative``,
relations (``Eq``, ``<``, ...), boolean ``And``/``Or``/``Not``, matrix symbols, matrix
products, sums, transposes and inverses, and explicit matrices. Anything else raises
``TypeError`` naming the expression's type, rather than printing something typst cannot
read.
"""

from __future__ import annotations

import re

import sympy as sp
from sympy.printing.precedence import PRECEDENCE, precedence
from sympy.printing.printer import Printer

__all__ = ["TypstPrinter", "typst_math"]

_GREEK = {
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
    "lambda", "mu", "nu", "xi", "omicron", "pi", "rho", "sigma", "tau", "upsilon", "phi",
    "chi", "psi", "omega", "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma",
    "Upsilon", "Phi", "Psi", "Omega",
}
_GREEK_ALIASES = {"lamda": "lambda", "Lamda": "Lambda", "varphi": "phi.alt",
                  "vartheta": "theta.alt", "varepsilon": "epsilon.alt"}

#: sympy function name -> typst math operator (builtin ones typst typesets upright)
_BUILTIN_OPS = {
    "sin": "sin", "cos": "cos", "tan": "tan", "cot": "cot", "sec": "sec", "csc": "csc",
    "asin": "arcsin", "acos": "arccos", "atan": "arctan",
    "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "coth": "coth",
    "log": "ln", "Min": "min", "Max": "max", "arg": "arg", "re": "Re", "im": "Im",
}
#: sympy function name -> upright operator name printed with op("...")
_NAMED_OPS = {"sign": "sgn", "erf": "erf", "erfc": "erfc", "asinh": "arsinh",
              "acosh": "arcosh", "atanh": "artanh", "atan2": "atan2"}

#: name suffix -> typst accent, as in sympy's LaTeX printer (``That`` is T with a hat)
_ACCENTS = {"hat": "hat", "bar": "overline", "ddot": "dot.double", "dot": "dot",
            "tilde": "tilde", "vec": "arrow"}

_NUMERIC_SUB = re.compile(r"^\d+$")


def _quote(text: str) -> str:
    """A typst string literal (upright text in math)."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _word(word: str, *, italic_single: bool = True) -> str:
    """One name or subscript fragment as typst math."""
    if word in _GREEK:
        return word
    if word in _GREEK_ALIASES:
        return _GREEK_ALIASES[word]
    if _NUMERIC_SUB.match(word):
        return word
    if len(word) == 1 and word.isalpha() and word.isascii() and italic_single:
        return word
    return _quote(word)


class TypstPrinter(Printer):
    """Print sympy expressions as typst math (the inside of ``$ ... $``).

    Notes
    -----
    Symbol names follow sympy's convention for subscripts, superscripts and accents
    (``T_c``, ``d0``, ``B_ro``, ``x^*``, ``That``): the base is one letter or a Greek name, printed
    in italics; a one-letter or numeric subscript is italic or numeric; a longer one is
    printed upright, as a label. A two-letter base (``Bf_1``, ``Tc``) is read as a letter
    with a label (B with subscript f1). Names typst would not know are printed as upright text,
    never as a bare identifier (which typst would reject as an unknown variable).
    """

    printmethod = "_typst"
    _default_settings = {"order": None, "float_digits": 6}

    def __init__(self, settings=None):
        super().__init__(settings)
        self._inline = 0  # > 0 inside function arguments: fractions as a / b

    def _inner(self, expr) -> str:
        """Print ``expr`` as a function argument, where stacked fractions get too small."""
        self._inline += 1
        try:
            return self._print(expr)
        finally:
            self._inline -= 1

    # -- atoms ---------------------------------------------------------------------------
    def _print_Symbol(self, expr):
        return self._symbol_name(expr.name)

    _print_Dummy = _print_Symbol

    def _print_MatrixSymbol(self, expr):
        return self._symbol_name(expr.name)

    def _symbol_name(self, name: str) -> str:
        from sympy.printing.conventions import split_super_sub

        base, sups, subs = split_super_sub(name)
        if not base:
            return _quote(name)
        accent = None
        for mod in _ACCENTS:
            if base.endswith(mod) and len(base) > len(mod):
                accent, base = _ACCENTS[mod], base[: -len(mod)]
                break
        if (len(base) == 2 and base.isascii() and base.isalpha() and base not in _GREEK
                and base[1].islower()):
            # a two-letter base such as ``Bf`` or ``br`` is a letter with a label
            subs = [base[1], *subs]
            base = base[0]
        head = _word(base)
        if accent:
            head = f"{accent}({head})"
        if subs:
            head += "_(" + " ".join(_word(s) for s in subs) + ")"
        if sups:
            head += "^(" + " ".join(self._sup_word(s) for s in sups) + ")"
        return head

    @staticmethod
    def _sup_word(s: str) -> str:
        if s in ("*", "prime", "'"):
            return {"*": "*", "prime": "prime", "'": "prime"}[s]
        return _word(s)

    def _print_Integer(self, expr):
        return str(int(expr))

    def _print_int(self, expr):
        return str(expr)

    def _print_Rational(self, expr):
        p, q = int(expr.p), int(expr.q)
        if q == 1:
            return str(p)
        sign = "-" if p < 0 else ""
        return f"{sign}frac({abs(p)}, {q})"

    def _print_Float(self, expr):
        return self._float_text(float(expr))

    def _print_float(self, expr):
        return self._float_text(float(expr))

    def _float_text(self, x: float) -> str:
        digits = self._settings["float_digits"]
        text = f"{x:.{digits}g}"
        if "e" in text:
            mant, exp = text.split("e")
            return f"{mant} dot 10^({int(exp)})"
        return text

    def _print_Pi(self, expr):
        return "pi"

    def _print_Exp1(self, expr):
        return "e"

    def _print_ImaginaryUnit(self, expr):
        return "i"

    def _print_Infinity(self, expr):
        return "infinity"

    def _print_NegativeInfinity(self, expr):
        return "-infinity"

    def _print_ComplexInfinity(self, expr):
        return "tilde(infinity)"

    def _print_NaN(self, expr):
        return '"NaN"'

    def _print_BooleanTrue(self, expr):
        return '"true"'

    def _print_BooleanFalse(self, expr):
        return '"false"'

    def _print_str(self, expr):
        return _quote(expr)

    # -- helpers -------------------------------------------------------------------------
    def parens(self, text: str) -> str:
        return f"lr(( {text} ))"

    def _wrap(self, expr, level: int, strict: bool = False) -> str:
        text = self._print(expr)
        prec = precedence(expr)
        if prec < level or (strict and prec <= level):
            return self.parens(text)
        return text

    @staticmethod
    def _is_negative(expr) -> bool:
        return expr.could_extract_minus_sign()

    # -- arithmetic ----------------------------------------------------------------------
    def _print_Add(self, expr, order=None):
        terms = list(expr.as_ordered_terms()) if order is None else list(expr.args)
        if self._is_negative(terms[0]):  # read "K - D", not "- D + K"
            first = next((i for i, t in enumerate(terms) if not self._is_negative(t)), None)
            if first is not None:
                terms.insert(0, terms.pop(first))
        out = []
        for i, term in enumerate(terms):
            if self._is_negative(term):
                text = self._wrap(-term, PRECEDENCE["Add"], strict=True)
                out.append(("- " if i == 0 else " - ") + text)
            else:
                text = self._wrap(term, PRECEDENCE["Add"], strict=True)
                out.append(text if i == 0 else " + " + text)
        return "".join(out)

    def _print_Mul(self, expr):
        if self._is_negative(expr):
            return "-" + self._wrap(-expr, PRECEDENCE["Mul"], strict=False)
        num, den = [], []

        def flat(e):  # unevaluated products nest; print them as one
            for f in e.as_ordered_factors():
                yield from (flat(f) if f.is_Mul else (f,))

        for f in flat(expr):
            if f.is_Rational and f.q != 1:
                if f.p != 1:
                    num.append(sp.Integer(f.p))
                den.append(sp.Integer(f.q))
            elif f.is_Pow and f.exp.is_Rational and f.exp.is_negative:
                den.append(f.base ** (-f.exp) if f.exp != -1 else f.base)
            else:
                num.append(f)
        if den:
            n = self._product(num) if num else "1"
            d = self._product(den)
            if self._inline:
                if len(num) > 1 or (num and num[0].is_Add):
                    n = self.parens(n)
                if len(den) > 1 or den[0].is_Add:
                    d = self.parens(d)
                return f"{n} slash {d}"
            return f"frac({n}, {d})"
        return self._product(num)

    def _product(self, factors) -> str:
        if len(factors) == 1:
            return self._print(factors[0])
        parts = []
        prev_numeric = False
        for f in factors:
            text = self._wrap(f, PRECEDENCE["Mul"], strict=False)
            numeric = f.is_Number or (text[:1].isdigit())
            if parts and (numeric or prev_numeric and text[:1].isdigit()):
                parts.append("dot")
            parts.append(text)
            prev_numeric = numeric
        return " ".join(parts)

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e == sp.S.Half:
            return f"sqrt({self._print(b)})"
        if e.is_Rational and e.p == 1 and e.q > 2:
            return f"root({e.q}, {self._print(b)})"
        if e.is_Rational and e.is_negative:
            return f"frac(1, {self._print(b ** (-e))})"
        if b == sp.E:
            return f"e^({self._inner(e)})"
        base = self._print(b)
        if not (b.is_Symbol or b.is_NumberSymbol or isinstance(b, sp.MatrixSymbol)
                or (b.is_Integer and b >= 0)):
            base = self.parens(base)
        return f"{base}^({self._inner(e)})"

    def _print_exp(self, expr):
        return f"e^({self._inner(expr.args[0])})"

    # -- functions -----------------------------------------------------------------------
    def _args(self, expr) -> str:
        return ", ".join(self._inner(a) for a in expr.args)

    def _print_Function(self, expr):
        name = type(expr).__name__
        if name in _BUILTIN_OPS:
            return f"{_BUILTIN_OPS[name]} {self.parens(self._args(expr))}"
        if name in _NAMED_OPS:
            return f"op({_quote(_NAMED_OPS[name])}) {self.parens(self._args(expr))}"
        return f"{self._symbol_name(name)} {self.parens(self._args(expr))}"

    def _print_Min(self, expr):
        return f"min {self.parens(self._args(expr))}"

    def _print_Max(self, expr):
        return f"max {self.parens(self._args(expr))}"

    def _print_Abs(self, expr):
        return f"abs({self._inner(expr.args[0])})"

    def _print_elliptic_k(self, expr):
        return f"K {self.parens(self._inner(expr.args[0]))}"

    def _print_elliptic_e(self, expr):
        if len(expr.args) == 1:
            return f"E {self.parens(self._inner(expr.args[0]))}"
        phi, m = expr.args
        return f"E {self.parens(self._inner(phi) + ' | ' + self._inner(m))}"

    def _print_elliptic_f(self, expr):
        phi, m = expr.args
        return f"F {self.parens(self._inner(phi) + ' | ' + self._inner(m))}"

    def _print_elliptic_d(self, expr):
        # theory.special.elliptic_d: D(m) = (K(m) - E(m)) / m
        return f"D {self.parens(self._inner(expr.args[0]))}"

    def _print_besseli_scaled(self, expr):
        # theory.special.besseli_scaled: exp(-z) I_n(z), printed as its definition
        n, z = expr.args
        self._inline += 1
        try:
            return (f"e^(-{self._wrap(z, PRECEDENCE['Mul'])}) I_({self._print(n)}) "
                    f"{self.parens(self._print(z))}")
        finally:
            self._inline -= 1

    def _print_besseli(self, expr):
        nu, z = expr.args
        return f"I_({self._print(nu)}) {self.parens(self._inner(z))}"

    def _print_besselj(self, expr):
        nu, z = expr.args
        return f"J_({self._print(nu)}) {self.parens(self._inner(z))}"

    def _print_Heaviside(self, expr):
        return f"H {self.parens(self._print(expr.args[0]))}"

    def _print_DiracDelta(self, expr):
        return f"delta {self.parens(self._print(expr.args[0]))}"

    def _print_Lambda(self, expr):
        sig = ", ".join(self._print(a) for a in expr.signature)
        return f"{self.parens(sig)} arrow.bar {self._print(expr.expr)}"

    # -- piecewise, relations, logic -----------------------------------------------------
    def _print_Piecewise(self, expr):
        rows = []
        args = list(expr.args)
        # a piecewise in the last ("otherwise") branch continues this one: its branches
        # are spliced in, so that nested cases never read "otherwise otherwise"
        while args and args[-1][1] == sp.true and isinstance(args[-1][0], sp.Piecewise):
            args = args[:-1] + list(args[-1][0].args)
        for e, c in args:
            cond = '"otherwise"' if c == sp.true else f'"if" {self._print(c)}'
            rows.append(f"display({self._print(e)}) & {cond}")
        return "cases(" + ", ".join(rows) + ")"

    _REL = {"==": "=", "!=": "!=", "<": "<", "<=": "<=", ">": ">", ">=": ">="}

    def _print_Relational(self, expr):
        op = self._REL[expr.rel_op]
        return f"{self._print(expr.lhs)} {op} {self._print(expr.rhs)}"

    def _print_And(self, expr):
        return ' "and" '.join(self._wrap(a, PRECEDENCE["And"], True) for a in expr.args)

    def _print_Or(self, expr):
        return ' "or" '.join(self._wrap(a, PRECEDENCE["Or"], True) for a in expr.args)

    def _print_Not(self, expr):
        return f"not {self._wrap(expr.args[0], PRECEDENCE['Not'])}"

    # -- calculus ------------------------------------------------------------------------
    def _print_Integral(self, expr):
        body = self._wrap(expr.function, PRECEDENCE["Mul"])
        head, tail = [], []
        for lim in reversed(expr.limits):
            var = self._print(lim[0])
            if len(lim) == 3:
                head.append(f"integral_({self._print(lim[1])})^({self._print(lim[2])})")
            else:
                head.append("integral")
            tail.append(f"dif {var}")
        return " ".join(head) + " " + body + " " + " ".join(reversed(tail))

    def _print_Derivative(self, expr):
        partial = len(expr.variable_count) > 1
        d = "diff" if partial else "dif"
        total = sum(int(n) for _, n in expr.variable_count)
        top = d if total == 1 else f"{d}^({total})"
        bottom = " ".join(f"{d} {self._print(v)}" + (f"^({n})" if n != 1 else "")
                          for v, n in expr.variable_count)
        return f"frac({top}, {bottom}) {self._wrap(expr.expr, PRECEDENCE['Mul'])}"

    def _print_Subs(self, expr):
        body, old, new = expr.args
        at = ", ".join(f"{self._print(o)} = {self._print(n)}" for o, n in zip(old, new,
                                                                             strict=True))
        return f"lr({self._print(body)} |)_({at})"

    # -- matrices ------------------------------------------------------------------------
    def _print_MatrixBase(self, expr):
        rows = [", ".join(self._print(expr[i, j]) for j in range(expr.cols))
                for i in range(expr.rows)]
        return "mat(" + "; ".join(rows) + ")"

    _print_ImmutableMatrix = _print_MatrixBase
    _print_MutableDenseMatrix = _print_MatrixBase
    _print_ImmutableDenseMatrix = _print_MatrixBase
    _print_Matrix = _print_MatrixBase

    def _print_MatMul(self, expr):
        coeff, mats = expr.as_coeff_matrices()
        sign = ""
        if self._is_negative(coeff):
            sign, coeff = "-", -coeff
        body = " ".join(self._wrap(m, PRECEDENCE["Mul"]) for m in mats)
        num, den = sp.fraction(coeff)
        if num != 1:
            body = self._wrap(num, PRECEDENCE["Mul"]) + " " + body
        if den != 1:
            return f"{sign}frac({body}, {self._print(den)})"
        return sign + body

    def _print_MatAdd(self, expr):
        out = []
        for i, term in enumerate(expr.args):
            text = self._print(term)
            if i and text.startswith("-"):
                out.append(" - " + text[1:])
            else:
                out.append(text if i == 0 else " + " + text)
        return "".join(out)

    def _print_MatPow(self, expr):
        return f"{self._wrap(expr.base, PRECEDENCE['Pow'], True)}^({self._print(expr.exp)})"

    def _print_Transpose(self, expr):
        return f"{self._wrap(expr.arg, PRECEDENCE['Pow'], True)}^(T)"

    def _print_Inverse(self, expr):
        return f"{self._wrap(expr.arg, PRECEDENCE['Pow'], True)}^(-1)"

    def _print_MatrixElement(self, expr):
        return (f"{self._print(expr.parent)}_({self._print(expr.i)}, "
                f"{self._print(expr.j)})")

    def _print_Identity(self, expr):
        return "I"

    def _print_ZeroMatrix(self, expr):
        return "0"

    def _print_Tuple(self, expr):
        return self.parens(", ".join(self._print(a) for a in expr.args))

    def emptyPrinter(self, expr):
        raise TypeError(f"typst_math cannot print an expression of type "
                        f"{type(expr).__name__}: {expr!r}")


def typst_math(expr, **settings) -> str:
    """Return ``expr`` (a sympy expression, relation or matrix) as typst math markup.

    Parameters
    ----------
    expr : sympy.Basic or number
        The expression to print.
    **settings
        ``float_digits`` (int, default 6): significant digits of floats.

    Returns
    -------
    str
        Markup for the inside of a typst math block, ``$ ... $``.

    Raises
    ------
    TypeError
        When ``expr`` contains a type the printer does not know.
    """
    return TypstPrinter(settings).doprint(sp.sympify(expr, strict=False)
                                          if not isinstance(expr, str) else expr)
