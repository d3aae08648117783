"""Generate ``toolkit/friction/generated.py`` from the sympy derivations.

The toolkit must not import sympy (a cold ``import toolkit.friction.formulas`` stays cheap), and
must not carry hand-typed copies of the formulas either. This module prints every
closed form of the theory package as plain numpy / scipy.special code; the result is
committed, and a test regenerates it and asserts byte-identical content, so the numeric
code cannot drift from the derivations.

Special functions map to scipy.special with the same conventions as sympy:
``elliptic_k(m)``, ``elliptic_e(m)`` -> ``ellipk(m)``, ``ellipe(m)`` (parameter
``m = k**2``); :class:`theory.special.elliptic_d` -> ``elliprd(0, 1 - m, 1)/3``;
:class:`theory.special.besseli_scaled` -> ``i0e``, ``i1e``; ``erf`` -> ``erf``;
:class:`theory.stribeck.dawsn` -> ``dawsn``.

Usage: ``python -m theory.codegen`` (writes the file), or :func:`generate` for the text.
"""

from __future__ import annotations

from pathlib import Path

import sympy as sp
from sympy.printing.numpy import SciPyPrinter

__all__ = ["generate", "registry", "write"]

TARGET = Path(__file__).resolve().parent.parent / "toolkit" / "friction" / "generated.py"


class _Printer(SciPyPrinter):
    """SciPy printer with the project's special functions and no scipy.constants.

    ``_print_elliptic_d`` and ``_print_besseli_scaled`` are found by the class names of
    :class:`theory.special.elliptic_d` and :class:`theory.special.besseli_scaled`.
    """

    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "inline": True,
                          "allow_unknown_functions": False, "strict": True})

    def _print_Pi(self, expr):
        return "numpy.pi"

    def _print_elliptic_k(self, expr):
        return f"scipy.special.ellipk({self._print(expr.args[0])})"

    def _print_elliptic_e(self, expr):
        if len(expr.args) != 1:
            raise ValueError("only the complete elliptic integral E(m) is supported")
        return f"scipy.special.ellipe({self._print(expr.args[0])})"

    def _print_elliptic_d(self, expr):
        m = self._print(expr.args[0])
        return f"(scipy.special.elliprd(0, 1 - ({m}), 1)/3)"

    def _print_besseli_scaled(self, expr):
        n, z = expr.args
        if n == 0:
            return f"scipy.special.i0e({self._print(z)})"
        if n == 1:
            return f"scipy.special.i1e({self._print(z)})"
        return f"scipy.special.ive({self._print(n)}, {self._print(z)})"

    def _print_dawsn(self, expr):
        return f"scipy.special.dawsn({self._print(expr.args[0])})"

    def _print_Exp1(self, expr):
        return "numpy.e"

    def _print_Piecewise(self, expr):
        """Nested ``numpy.where``, first condition outermost (the branch of the first
        true condition, as ``numpy.select`` picks; NaN where none holds). ``where`` costs
        a few microseconds against ``select``'s tens, and the design's inner loops
        evaluate these formulas thousands of times."""
        def leaf(e):  # whole numbers as floats: the result is float, as select's is
            return repr(float(e)) if e.is_Integer else self._print(e)

        *rest, (last, cond) = expr.args
        if cond == sp.true:
            out = leaf(last)
        else:
            rest.append((last, cond))
            out = "numpy.nan"
        for e, c in reversed(rest):
            out = f"numpy.where({self._print(c)}, {leaf(e)}, {out})"
        return out


def _function_source(name: str, args: tuple[sp.Symbol, ...], expr: sp.Expr,
                     doc: str) -> str:
    printer = _Printer()
    body = printer.doprint(expr)
    params = ", ".join(str(a) for a in args)
    used = {str(s) for s in expr.free_symbols}
    unknown = used - {str(a) for a in args}
    if unknown:
        raise ValueError(f"{name}: expression uses symbols {sorted(unknown)} not in {params}")
    lines = [f"def {name}({params}):", f'    """{doc}"""']
    if all(str(a) not in used for a in args):
        # a constant: still broadcast against the first argument
        body = f"numpy.zeros(numpy.broadcast({params}).shape) + ({body})"
    lines += ['    with numpy.errstate(invalid="ignore", divide="ignore", over="ignore"):',
              f"        return {body}"]
    return "\n".join(lines) + "\n"


def registry() -> list[tuple[str, tuple[sp.Symbol, ...], sp.Expr, str]]:
    """Every generated function: ``(name, arguments, sympy expression, docstring)``."""
    from theory import linearisation as lin
    from theory import smooth_image as si
    from theory.symbols import Tc, d0, v, xp

    out = []
    for wf in si.WAVEFORMS:
        out.append((f"smooth_image_{wf}", (v, Tc, d0), si.smooth_image(wf),
                    f"Friction torque T_hat(v), N m: theory.smooth_image.smooth_image({wf!r})."))
    for wf in si.WAVEFORMS:
        out.append((f"linear_gain_{wf}", (Tc, d0), lin.linear_gain(wf),
                    f"dT_hat/dv at 0, N m s/rad: theory.linearisation.linear_gain({wf!r})."))
    for wf in si.WAVEFORMS:
        out.append((f"linearisation_error_{wf}", (xp,), lin.relative_error(wf),
                    f"Relative error of the tangent at ``x = |v|/d0 > 0``: "
                    f"theory.linearisation.relative_error({wf!r})."))
    from theory import describing

    out.extend(describing.registry())
    from theory import breakaway

    out.extend(breakaway.registry())
    from theory import backlash

    out.extend(backlash.registry())
    from theory import stribeck

    out.extend(stribeck.registry())
    return out


HEADER = '''"""Numeric friction formulas, generated from the sympy derivations in ``theory/``.

Do not edit: this file is written by ``python -m theory.codegen`` and a test checks that
regenerating it gives identical bytes. Each function is vectorised (numpy broadcasting)
and returns a numpy array; out-of-branch evaluations inside ``numpy.where`` are
discarded, so their floating-point warnings are silenced.
"""
# ruff: noqa: E501

import numpy
import scipy.special
'''


def generate() -> str:
    """Source text of ``toolkit/friction/generated.py``."""
    from theory.smooth_image import WAVEFORMS

    chunks = [HEADER, f"\nWAVEFORMS = {tuple(WAVEFORMS)!r}\n"]
    names = []
    for name, args, expr, doc in registry():
        chunks.append("\n\n" + _function_source(name, args, expr, doc))
        names.append(name)
    chunks.append("\n\n__all__ = [\n    \"WAVEFORMS\",\n"
                  + "".join(f'    "{n}",\n' for n in names) + "]\n")
    return "".join(chunks)


def write(path: Path = TARGET) -> Path:
    """Write the generated module to ``path`` (the toolkit's copy by default).

    Parameters
    ----------
    path : pathlib.Path
        The file written.
    """
    path.write_text(generate())
    return path


if __name__ == "__main__":
    print(write())
