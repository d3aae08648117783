"""The magnitudes a physical size may have, in a module of its own that imports nothing
(so that the command line's option types read it without loading numpy)."""

__all__ = ["MAGNITUDES"]

#: the magnitudes (SI) a physical size of the model may have (a torque, a force, a
#: friction coefficient, an axis file's values): beyond them the products the numerics
#: form (Tc = mu r F, Ts^2 + (pi Tc / 2)^2, the loop's gains against the friction)
#: under- or overflow float64, or lose the friction in rounding, so that no analysis
#: could give a meaningful number; far wider than any real axis or test rig
MAGNITUDES = (1e-30, 1e30)
