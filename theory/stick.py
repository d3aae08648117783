"""The torque that holds a stuck wheel (paper eq. 5-7), solved symbolically.

The discrete plant (paper eq. 4) is ``x(i+1) = Ad x(i) + Bdr r(i) + Bdf T(i)``,
``v(i+1) = Cd x(i+1)``. While the wheel rate is inside the zero band the friction law
makes the next rate zero; solving ``v(i+1) = 0`` for the friction torque ``T(i)`` gives

    T(i) = -Cd (Ad x(i) + Bdr r(i)) / (Cd Bdf)          (eq. 6)
    Td(i) = -T(i)                                        (eq. 7, the applied torque)

where ``Cd Bdf`` is a scalar (one friction input, one rate output): the rate response
of one step to a unit friction torque. The friction law then caps ``|T|`` at the
stiction torque (eq. 1a).

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 4a-4b (plant), eq. 5 (next rate), eq. 6-7 (stick torque).

Notes
-----
The paper's band test "for ``|v(i+1)| <= v``" means ``<= vc``. Eq. 6 divides by the
scalar ``Cd Bdf``; it is not a matrix inverse. The derivation requires
``Cd Bdf != 0`` (the friction must act on the rate within one step, true for a
zero-order-hold discretisation of a plant whose rate responds to torque).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from theory.symbols import state_space

__all__ = ["discrete_plant", "general_dimension_check", "next_rate", "stick_torque"]


@lru_cache
def discrete_plant(n: int = 3):
    """All-symbolic discrete plant of state dimension ``n`` (paper eq. 4).

    Parameters
    ----------
    n : int
        The state dimension.

    Returns
    -------
    dict
        ``Ad`` (n x n), ``Bdr``, ``Bdf`` (n x 1), ``Cd`` (1 x n), state ``x`` (n x 1),
        rate command ``r`` (rad/s) and friction torque ``T`` (N m), all sympy, entries
        real.
    """
    Ad, Bdr, Bdf, Cd, x = state_space(n, ("a", "br", "bf", "c", "x"))
    r = sp.Symbol("r", real=True)
    T = sp.Symbol("T", real=True)
    return {"Ad": Ad, "Bdr": Bdr, "Bdf": Bdf, "Cd": Cd, "x": x, "r": r, "T": T}


def next_rate(n: int = 3) -> sp.Expr:
    """``v(i+1) = Cd Ad x + Cd Bdr r + Cd Bdf T`` (paper eq. 5), rad/s.

    Parameters
    ----------
    n : int
        The state dimension.
    """
    p = discrete_plant(n)
    return sp.expand((p["Cd"] * (p["Ad"] * p["x"] + p["Bdr"] * p["r"] + p["Bdf"] * p["T"]))[0])


@lru_cache
def stick_torque(n: int = 3) -> dict[str, sp.Expr]:
    """Solve ``v(i+1) = 0`` for ``T(i)`` (paper eq. 6) and give ``Td = -T`` (eq. 7).

    Parameters
    ----------
    n : int
        The state dimension.

    Returns
    -------
    dict
        ``T``: the solution sympy finds; ``paper``: eq. 6 as written (with the scalar
        divisor); ``divisor``: ``Cd Bdf``; ``Td``: the applied torque of eq. 7.
    """
    p = discrete_plant(n)
    sol = sp.solve(sp.Eq(next_rate(n), 0), p["T"], dict=True)
    if len(sol) != 1:  # pragma: no cover
        raise RuntimeError("v(i+1) = 0 has no unique solution for T")
    divisor = (p["Cd"] * p["Bdf"])[0]
    paper = -(p["Cd"] * (p["Ad"] * p["x"] + p["Bdr"] * p["r"]))[0] / divisor
    T = sol[0][p["T"]]
    return {"T": T, "paper": paper, "divisor": sp.expand(divisor), "Td": -T}


def general_dimension_check(n: int = 4) -> sp.Expr:
    """With matrix symbols of size ``n``: ``v(i+1)`` after substituting eq. 6 (== 0).

    Uses ``sympy.MatrixSymbol`` so that nothing depends on the entries; ``(Cd Bdf)`` is
    a 1 x 1 matrix, inverted as a scalar.

    Parameters
    ----------
    n : int
        The state dimension.
    """
    Ad = sp.MatrixSymbol("A_d", n, n)
    Bdr = sp.MatrixSymbol("B_dr", n, 1)
    Bdf = sp.MatrixSymbol("B_df", n, 1)
    Cd = sp.MatrixSymbol("C_d", 1, n)
    x = sp.MatrixSymbol("x", n, 1)
    r = sp.Symbol("r", real=True)
    scalar = (Cd * Bdf).as_explicit()[0, 0]
    T = -(Cd * (Ad * x + Bdr * r)).as_explicit()[0, 0] / scalar
    v_next = (Cd * (Ad * x + Bdr * r)).as_explicit()[0, 0] + scalar * T
    return sp.simplify(v_next)
