"""The sympy symbols shared by the derivations, with their assumptions and units.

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
#: normalised rate magnitude |v| / d0 > 0, dimensionless (the relative error is even in v)
xp = sp.Symbol("x", positive=True)
#: stiction (breakaway) torque (paper eq. 1a, 3: Ts = a Tc, a >= 1), N m
Ts = sp.Symbol("T_s", positive=True)
