"""The paper's dry-friction law: Coulomb friction, breakaway stiction, numerical zero band.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 1a-1b (law), eq. 2 (Coulomb torque), eq. 3 (stiction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords

__all__ = ["Karnopp"]


@keywords
@dataclass(frozen=True)
class Karnopp:
    """Coulomb friction with stiction and a numerical zero band (paper eq. 1a-1b).

    ``T = -Tc sgn(v)`` for ``|v| > vc``; ``T = -min(|Td|, Ts) sgn(Td)`` for ``|v| <= vc``,
    where ``Td`` is the total applied torque.

    Parameters
    ----------
    Tc : float
        Coulomb friction torque (N m, in the coordinate of the velocity it reads).
    Ts : float
        Stiction (breakaway) torque, N m, ``Ts >= Tc``.
    vc : float
        Velocity threshold (rad/s), the "numerical zero" of the paper; > 0.

    Notes
    -----
    The paper writes the band test of eq. 5-7 as ``|v(i+1)| <= v``; it means ``<= vc``.

    Examples
    --------
    >>> from toolkit.friction.karnopp import Karnopp
    >>> law = Karnopp(Tc=200.0, Ts=250.0, vc=1e-7)   # N, N, m/s
    >>> law.ratio
    1.25
    >>> try:
    ...     Karnopp(Tc=200.0, Ts=150.0, vc=1e-7)
    ... except ValueError as exc:            # a bad law is refused, naming the parameter
    ...     print(exc)
    Ts must be >= Tc (stiction at least Coulomb), got Ts=150.0 < Tc=200.0
    """

    Tc: float
    Ts: float
    vc: float

    def __post_init__(self):
        Tc = check.magnitude("Tc", self.Tc)
        Ts = check.magnitude("Ts", self.Ts)
        vc = check.magnitude("vc", self.vc)
        if Ts < Tc:
            raise check.ParameterError(
                "Ts", f"Ts must be >= Tc (stiction at least Coulomb), got Ts={self.Ts!r} "
                      f"< Tc={self.Tc!r}")
        object.__setattr__(self, "Tc", Tc)
        object.__setattr__(self, "Ts", Ts)
        object.__setattr__(self, "vc", vc)

    @property
    def ratio(self) -> float:
        """Stiction ratio ``a = Ts / Tc`` (paper eq. 3)."""
        return self.Ts / self.Tc

    @classmethod
    def from_rolling(cls, mu: float, wheel_radius: float, normal_force: float,
                     a: float = 1.25, vc: float = 0.67e-3 * np.pi / 180.0) -> Karnopp:
        """Build the law from rolling friction (paper eq. 2-3).

        Parameters
        ----------
        mu : float
            Friction coefficient, dimensionless; 0.0012-0.002 for hard steel (paper).
        wheel_radius : float
            Wheel radius r, m.
        normal_force : float
            Normal force F on the wheel(s), N.
        a : float
            Stiction ratio Ts/Tc, >= 1; the paper gives 1.2-1.3.
        vc : float
            Wheel-rate threshold, rad/s; the paper's 0.67 mdeg/s by default.
        """
        mu = check.magnitude("mu", mu)
        r = check.magnitude("wheel_radius", wheel_radius)
        F = check.magnitude("normal_force", normal_force)
        a = check.real_scalar("a", a)
        if a < 1.0:
            raise check.ParameterError(
                "a", f"a must be >= 1 (stiction at least Coulomb), got {a!r}")
        Tc = mu * r * F
        return cls(Tc=Tc, Ts=a * Tc, vc=vc)

    def __call__(self, v, Td=0.0):
        """Friction torque for wheel rate ``v`` and applied torque ``Td`` (eq. 1a)."""
        v = np.asarray(v, dtype=float)
        Td = np.asarray(Td, dtype=float)
        sliding = -self.Tc * np.sign(v)
        stuck = -np.minimum(np.abs(Td), self.Ts) * np.sign(Td)
        out = np.where(np.abs(v) > self.vc, sliding, stuck)
        return out[()] if out.ndim == 0 else out
