"""The sympy symbols shared by the derivations, with their assumptions and units, and the
symbolic state-space plant (:func:`state_space`) that the stick and averaging derivations
share.

All quantities are SI, in the coordinate of the rate the friction law reads (the paper's
wheel rate v; see shared notes on coordinates).
"""

from __future__ import annotations

import sympy as sp

#: rate at the friction law's input (wheel rate), rad/s; any real number
v = sp.Symbol("v", real=True)
#: Coulomb friction torque (paper eq. 1-2), N m
Tc = sp.Symbol("T_c", positive=True)
#: dither amplitude at the friction law's input (paper eq. 8), rad/s; for Gaussian dither
#: the standard deviation sigma
d0 = sp.Symbol("d_0", positive=True)
#: value of the dither signal at one instant, rad/s
w = sp.Symbol("w", real=True)
#: dither phase, rad (theta = 2 pi t / t0)
theta = sp.Symbol("theta", real=True)
#: time, s, and dither period t0 (paper eq. 8), s
t = sp.Symbol("t", real=True)
t0 = sp.Symbol("t_0", positive=True)
#: normalised rate x = v / d0, dimensionless
x = sp.Symbol("x", real=True)
#: amplitude of the sinusoid at the friction law's input (describing functions), rad/s
A = sp.Symbol("A", positive=True)
#: bias (steady rate) at the friction law's input, rad/s
B = sp.Symbol("B", real=True)
#: tolerance on the relative error of the linearisation, dimensionless
tol = sp.Symbol("tol", positive=True)
#: normalised rate magnitude ``|v| / d0 > 0``, dimensionless (the relative error is even in v)
xp = sp.Symbol("x", positive=True)
#: stiction (breakaway) torque (paper eq. 1a, 3: Ts = a Tc, a >= 1), N m
Ts = sp.Symbol("T_s", positive=True)


def state_space(n: int, stems: tuple[str, str, str, str, str]):
    """All-symbolic real state-space matrices of state dimension ``n`` (paper eq. 4, 9).

    Parameters
    ----------
    n : int
        State dimension, >= 1.
    stems : (str, str, str, str, str)
        Symbol stems of the state matrix, the rate-command and friction input columns,
        the rate output row and the state, e.g. ``("a", "br", "bf", "c", "x")``.

    Returns
    -------
    A, B_r, B_f, C, x : sympy.Matrix
        ``n x n`` with entries ``A_ij``, ``n x 1`` ``B_i``, ``n x 1``, ``1 x n`` ``C_j``,
        ``n x 1`` ``x_i`` (indices from 1), every entry real.
    """
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    a, br, bf, c, xs = stems
    A_ = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"{a}_{i + 1}{j + 1}", real=True))
    Br = sp.Matrix(n, 1, lambda i, _: sp.Symbol(f"{br}_{i + 1}", real=True))
    Bf = sp.Matrix(n, 1, lambda i, _: sp.Symbol(f"{bf}_{i + 1}", real=True))
    C = sp.Matrix(1, n, lambda _, j: sp.Symbol(f"{c}_{j + 1}", real=True))
    X = sp.Matrix(n, 1, lambda i, _: sp.Symbol(f"{xs}_{i + 1}", real=True))
    return A_, Br, Bf, C, X
