"""The averaged linear system with dither (paper eq. 9, 14-15), as symbolic statements.

The continuous plant with friction and dither is (paper eq. 9)

    x' = A x + B_r (r + d) + B_f T(v),   v = C x.

Averaged over one dither period, ``T`` becomes the smooth image ``T_hat(v)``
(:mod:`theory.smooth_image`), and for ``|v|`` well inside the linear band
(:mod:`theory.linearisation`) ``T_hat(v) ~ g v`` with ``g = -2 Tc/(pi d0)`` (eq. 13).
The paper then writes the slow rate as proportional to the command, ``v = k_r r``
(eq. 14, ``k_o = g k_r``), which gives (eq. 15)

    x_a' = A x_a + B_ro r + B_r d,   B_ro = B_r + k_o B_f.

Keeping instead ``v = C x_a`` gives the feedback form ``x_a' = (A + g B_f C) x_a + B_r r
+ B_r d``: the dithered friction acts as viscous damping ``g``. The two have the same
steady state when ``k_r`` is the self-consistent rate gain
``k_r = -C A^-1 B_r / (1 + g C A^-1 B_f)`` (:func:`steady_states_agree`, a
Sherman-Morrison identity), and differ in their transients: the feedback form is the
one the toolkit's numerics build.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 9 (plant), eq. 10 (average), eq. 13-14 (gain), eq. 15a-b.

Notes
-----
Eq. 15b of the paper writes ``B_ro = B_r + k_o B_n``; ``B_n`` is the friction input
matrix ``B_f`` of eq. 9 (a typo). In eq. 15a the term ``B_r d`` survives although ``d``
averages to zero over a period: the paper keeps it to show the (small) response
``y_ad`` to the dither itself.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from theory.symbols import state_space

__all__ = ["averaged_rhs_from_eq9", "averaged_rhs_paper", "continuous_plant", "eq15_holds",
           "feedback_form", "steady_states_agree"]


@lru_cache
def continuous_plant(n: int = 3):
    """All-symbolic continuous plant of state dimension ``n`` (paper eq. 9).

    Parameters
    ----------
    n : int
        The state dimension.
    """
    Am, Br, Bf, C, x = state_space(n, ("A", "Br", "Bf", "C", "x"))
    r, d = sp.symbols("r d", real=True)
    g = sp.Symbol("g", negative=True)  # dT_hat/dv at 0 (eq. 13), N m s/rad
    k_r = sp.Symbol("k_r", real=True)
    return {"A": Am, "B_r": Br, "B_f": Bf, "C": C, "x": x, "r": r, "d": d, "g": g, "k_r": k_r}


def averaged_rhs_paper(n: int = 3) -> sp.Matrix:
    """``x_a'`` of eq. 15a with ``B_ro = B_r + k_o B_f`` (eq. 15b), ``k_o = g k_r``.

    Parameters
    ----------
    n : int
        The state dimension.
    """
    p = continuous_plant(n)
    k_o = p["g"] * p["k_r"]
    B_ro = p["B_r"] + k_o * p["B_f"]
    return p["A"] * p["x"] + B_ro * p["r"] + p["B_r"] * p["d"]


def averaged_rhs_from_eq9(n: int = 3) -> sp.Matrix:
    """Eq. 9 with ``T`` replaced by its linearised smooth image ``g v``, ``v = k_r r``.

    Parameters
    ----------
    n : int
        The state dimension.
    """
    p = continuous_plant(n)
    T_hat = p["g"] * p["k_r"] * p["r"]
    return p["A"] * p["x"] + p["B_r"] * (p["r"] + p["d"]) + p["B_f"] * T_hat


def eq15_holds(n: int = 3) -> bool:
    """Eq. 15 follows from eq. 9, 13 and 14 (with ``B_n`` read as ``B_f``).

    Parameters
    ----------
    n : int
        The state dimension.
    """
    diff = (averaged_rhs_paper(n) - averaged_rhs_from_eq9(n)).applyfunc(sp.expand)
    return diff == sp.zeros(n, 1)


def feedback_form(n: int = 3) -> tuple[sp.Matrix, sp.Matrix]:
    """``(A + g B_f C, B_r)``: the averaged system with ``T_hat = g C x_a``.

    Parameters
    ----------
    n : int
        The state dimension.
    """
    p = continuous_plant(n)
    return p["A"] + p["g"] * p["B_f"] * p["C"], p["B_r"]


def steady_states_agree(n: int = 2) -> sp.Expr:
    """Steady rate per unit command of the feedback form minus the paper form's (== 0).

    The paper form is evaluated with the self-consistent
    ``k_r = -C A^-1 B_r / (1 + g C A^-1 B_f)``; both give ``v/r = k_r``.

    Parameters
    ----------
    n : int
        The state dimension.
    """
    p = continuous_plant(n)
    Am, Br, Bf, C, g = p["A"], p["B_r"], p["B_f"], p["C"], p["g"]
    Ainv = Am.inv()
    k_r = -(C * Ainv * Br)[0] / (1 + g * (C * Ainv * Bf)[0])
    A_fb, _ = feedback_form(n)
    v_feedback = -(C * A_fb.inv() * Br)[0]
    v_paper = -(C * Ainv * (Br + g * k_r * Bf))[0]
    return sp.simplify(sp.together(v_feedback - v_paper))
