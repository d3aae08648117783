"""Friction laws beyond the paper's: a Stribeck curve with viscous friction, and LuGre.

The paper's law (:class:`toolkit.friction.karnopp.Karnopp`, eq. 1a-1b) is Coulomb friction with
stiction: the friction drops from Ts to Tc the instant motion starts. Real rolling and
gear friction of a telescope axis also has

- a *Stribeck* curve: the sliding friction falls continuously from the stiction level
  at zero speed to the Coulomb level over a characteristic speed ``vs`` (negative
  damping at low speed), plus viscous friction ``sigma2 v``;
- a *pre-sliding* regime: below breakaway the contact deflects elastically (micro-slip)
  instead of sticking rigidly, so that a small dither only wiggles the contact.

:class:`Stribeck` is the Karnopp law with the Stribeck curve and viscous friction
(stick and breakaway as in eq. 1a); :class:`LuGre` is the dynamic bristle model of
Canudas de Wit, Olsson, Astrom and Lischinsky [1]_, which has both effects. Both are
simulated by :func:`toolkit.simulation.simulator.simulate` on any plant of the convention
(:mod:`toolkit.simulation.simulate_laws`).

Conventions: SI in the coordinate of the plant's ``friction`` input and ``velocity``
output: for a rotary axis torques in N m, rates in rad/s, bristle deflection in rad,
``sigma0`` in N m/rad, ``sigma1`` and ``sigma2`` in N m s/rad; for a translating mass N,
m/s, m, N/m and N s/m. The friction *torque* is ``T = -F`` where ``F`` is the friction
force of [1]_ (it opposes the motion).

References
----------
.. [1] C. Canudas de Wit, H. Olsson, K. J. Astrom and P. Lischinsky, "A new model for
   control of systems with friction", IEEE Trans. Automatic Control 40(3), 1995,
   419-425: eq. (1)-(3) (bristle state, friction force), eq. (4) (Stribeck curve
   g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)), eq. (5) (steady-state characteristic),
   section IV (parameters of the examples: sigma0 = 1e5 N/m, sigma1 = sqrt(1e5) N s/m,
   sigma2 = 0.4 N s/m, Fc = 1 N, Fs = 1.5 N, vs = 0.001 m/s, unit mass).
.. [2] B. Armstrong-Helouvry, P. Dupont and C. Canudas de Wit, "A survey of models,
   analysis tools and compensation methods for the control of machines with friction",
   Automatica 30(7), 1994, 1083-1138: the Stribeck curve with exponent delta, section 2
   (pre-sliding displacement of steel contacts of the order of micrometres).
.. [3] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997, eq. 1a-1b (the Karnopp law these laws extend), eq. 2-3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp

__all__ = ["Stribeck", "LuGre", "stribeck_curve", "lugre_canudas1995", "lugre_gbt_like",
           "stribeck_gbt_like", "GBT_MICROSLIP", "GBT_STRIBECK_SPEED", "as_karnopp"]

#: assumed micro-slip (pre-sliding) distance of the steel wheels on the steel track at the
#: wheel rim, m: the steady bristle deflection Fc / sigma0 of the LuGre preset (see
#: :func:`lugre_gbt_like`)
GBT_MICROSLIP = 5e-6
#: assumed Stribeck speed of the wheel-rail contact at the wheel rim, m/s
GBT_STRIBECK_SPEED = 1e-3


def _common(Tc, Ts, vs, delta, sigma2):
    Tc = check.magnitude("Tc", Tc)
    Ts = check.magnitude("Ts", Ts)
    if Ts < Tc:
        raise check.ParameterError("Ts", f"Ts must be >= Tc (stiction at least Coulomb), got "
                                         f"Ts={Ts!r} < Tc={Tc!r}")
    vs = check.positive("vs", vs)
    delta = check.positive("delta", delta)
    sigma2 = check.nonnegative("sigma2", sigma2)
    return Tc, Ts, vs, delta, sigma2


@keywords
def stribeck_curve(v, Tc, Ts, vs, *, delta=2.0):
    """Stribeck curve ``g(v) = Tc + (Ts - Tc) exp(-(|v| / vs)^delta)`` ([1]_ eq. 4, [2]_).

    Parameters
    ----------
    v : float or array_like
        Velocity (rad/s or m/s).
    Tc, Ts : float
        Coulomb and stiction levels (N m or N), ``0 < Tc <= Ts``.
    vs : float
        Stribeck speed (unit of v), > 0.
    delta : float
        Exponent, > 0 (2 in [1]_; 0.5-2 are used in the literature [2]_).

    Returns
    -------
    float or ndarray
        The curve ``g(v) >= Tc`` (unit of Tc): even in v, ``g(0) = Ts``.

    See Also
    --------
    Stribeck.curve, LuGre.curve : the curve of a law.
    """
    Tc, Ts, vs, delta, _ = _common(Tc, Ts, vs, delta, 0.0)
    v = check.finite_array("v", v)
    out = Tc + (Ts - Tc) * np.exp(-((np.abs(v) / vs) ** delta))
    return out[()] if out.ndim == 0 else out


@keywords
@dataclass(frozen=True)
class Stribeck:
    """Karnopp law with a Stribeck curve and viscous friction.

    Sliding (``|v| > vc``)::

        T = -(g(v) sgn(v) + sigma2 v),   g(v) = Tc + (Ts - Tc) exp(-(|v|/vs)^delta)

    and at zero velocity (``|v| <= vc``, the numerical zero band of the paper's eq. 1a)
    ``T = -min(|Td|, Ts) sgn(Td)`` with ``Td`` the applied torque: stuck while the
    applied torque stays within the stiction level ``g(0) = Ts``.

    Parameters
    ----------
    Tc : float
        Coulomb level (N m or N), > 0.
    Ts : float
        Stiction level, ``>= Tc`` (N m or N): the friction at zero speed.
    vs : float
        Stribeck speed (rad/s or m/s), > 0: the speed over which the friction falls from
        Ts towards Tc.
    delta : float
        Stribeck exponent, > 0 (default 2, as in the LuGre paper [1]_).
    sigma2 : float
        Viscous coefficient (N m s/rad or N s/m), >= 0.
    vc : float
        Zero-velocity band of the stick test (rad/s or m/s), > 0; the paper's numerical
        zero. Choose it well below ``vs``: the curve is read only outside the band.

    Notes
    -----
    Assumption made here: after breakaway the friction over the step that leaves the
    band is ``-Ts sgn(Td)``, the curve's value at zero speed (continuous in v, unlike
    the paper's drop to Tc). With ``Ts == Tc`` and ``sigma2 == 0`` the law is the paper's
    Karnopp law exactly (tests/friction/test_laws.py checks the simulator agrees bit for bit).
    """

    Tc: float
    Ts: float
    vs: float
    delta: float = 2.0
    sigma2: float = 0.0
    vc: float = 0.67e-3 * math.pi / 180.0

    def __post_init__(self):
        Tc, Ts, vs, delta, sigma2 = _common(self.Tc, self.Ts, self.vs, self.delta, self.sigma2)
        vc = check.positive("vc", self.vc)
        for nm, val in (("Tc", Tc), ("Ts", Ts), ("vs", vs), ("delta", delta),
                        ("sigma2", sigma2), ("vc", vc)):
            object.__setattr__(self, nm, val)

    @classmethod
    def from_karnopp(cls, law: Karnopp, vs: float, *, delta: float = 2.0,
                     sigma2: float = 0.0) -> Stribeck:
        """The Stribeck variant of a Karnopp law: same Tc, Ts and band vc.

        Parameters
        ----------
        law : toolkit.friction.karnopp.Karnopp
            The law whose Tc, Ts and vc are kept.
        vs, delta, sigma2 : float
            Stribeck speed, exponent and viscous coefficient (as for the class).
        """
        if not isinstance(law, Karnopp):
            raise check.ParameterTypeError(
                "law", f"law must be a toolkit.friction.karnopp.Karnopp, got {type(law).__name__}")
        return cls(Tc=law.Tc, Ts=law.Ts, vs=vs, delta=delta, sigma2=sigma2, vc=law.vc)

    @property
    def karnopp(self) -> Karnopp:
        """The paper's law with the same Tc, Ts and vc (no Stribeck curve, no viscous)."""
        return Karnopp(self.Tc, self.Ts, self.vc)

    def curve(self, v):
        """Stribeck curve g(v) (N m or N), even in v.

        Parameters
        ----------
        v : float or array_like
            Velocity, rad/s or m/s.

        See Also
        --------
        toolkit.friction.laws.stribeck_curve : the same curve, of any levels.
        """
        return stribeck_curve(v, self.Tc, self.Ts, self.vs, delta=self.delta)

    def steady(self, v):
        """Steady sliding friction force ``F(v) = g(v) sgn(v) + sigma2 v`` (T = -F).

        Parameters
        ----------
        v : float or array_like
            Velocity, rad/s or m/s.
        """
        v = check.finite_array("v", v)
        out = self.curve(v) * np.sign(v) + self.sigma2 * v
        return out[()] if np.ndim(out) == 0 else out

    def __call__(self, v, Td=0.0):
        """Friction torque for velocity ``v`` and applied torque ``Td`` (N m or N)."""
        v = check.finite_array("v", v)
        Td = check.finite_array("Td", Td)
        sliding = -self.steady(v)
        stuck = -np.minimum(np.abs(Td), self.Ts) * np.sign(Td)
        out = np.where(np.abs(v) > self.vc, sliding, stuck)
        return out[()] if out.ndim == 0 else out


@keywords
@dataclass(frozen=True)
class LuGre:
    """LuGre dynamic friction: a bristle deflection z in series with the sliding ([1]_).

    ::

        dz/dt = v - sigma0 |v| z / g(v)                          [1] eq. (1)-(2)
        F     = sigma0 z + sigma1 dz/dt + sigma2 v,   T = -F     [1] eq. (3)
        g(v)  = Tc + (Ts - Tc) exp(-(|v| / vs)^delta)            [1] eq. (4), delta = 2

    In steady sliding ``z = g(v) sgn(v) / sigma0`` and ``F = g(v) sgn(v) + sigma2 v``
    ([1]_ eq. 5, the Stribeck law of :class:`Stribeck`); at small displacement the
    contact is a spring ``sigma0`` with damping ``sigma1 + sigma2`` (pre-sliding).

    Parameters
    ----------
    sigma0 : float
        Bristle (pre-sliding) stiffness (N m/rad or N/m), > 0.
    sigma1 : float
        Bristle damping (N m s/rad or N s/m), >= 0.
    sigma2 : float
        Viscous coefficient (N m s/rad or N s/m), >= 0.
    Tc : float
        Coulomb level Fc of [1]_ (N m or N), > 0.
    Ts : float
        Stiction level Fs of [1]_, >= Tc.
    vs : float
        Stribeck speed (rad/s or m/s), > 0.
    delta : float
        Stribeck exponent, > 0 (2 in [1]_).
    vc : float or None
        Reporting threshold only (rad/s or m/s): a step whose end velocity is within
        ``vc`` of zero is counted as *stuck* in simulation results (the law itself has no
        band). Default ``vs / 100``.

    Notes
    -----
    The names follow [1]_ (Fc, Fs are Tc, Ts here, as in the paper's law).
    """

    sigma0: float
    sigma1: float
    sigma2: float
    Tc: float
    Ts: float
    vs: float
    delta: float = 2.0
    vc: float | None = None

    def __post_init__(self):
        s0 = check.positive("sigma0", self.sigma0)
        s1 = check.nonnegative("sigma1", self.sigma1)
        Tc, Ts, vs, delta, s2 = _common(self.Tc, self.Ts, self.vs, self.delta, self.sigma2)
        vc = vs / 100.0 if self.vc is None else check.positive("vc", self.vc)
        for nm, val in (("sigma0", s0), ("sigma1", s1), ("sigma2", s2), ("Tc", Tc),
                        ("Ts", Ts), ("vs", vs), ("delta", delta), ("vc", vc)):
            object.__setattr__(self, nm, val)

    @property
    def karnopp(self) -> Karnopp:
        """The paper's law with the same Tc and Ts (band vc)."""
        return Karnopp(self.Tc, self.Ts, self.vc)

    @property
    def stribeck(self) -> Stribeck:
        """The steady-state characteristic as a static law (same curve and viscous)."""
        return Stribeck(self.Tc, self.Ts, self.vs, self.delta, self.sigma2, self.vc)

    @property
    def breakaway_deflection(self) -> float:
        """Largest steady bristle deflection, ``Ts / sigma0`` (rad or m)."""
        return self.Ts / self.sigma0

    @property
    def sliding_deflection(self) -> float:
        """Bristle deflection in fast steady sliding, ``Tc / sigma0`` (rad or m)."""
        return self.Tc / self.sigma0

    def curve(self, v):
        """Stribeck curve g(v) (N m or N).

        Parameters
        ----------
        v : float or array_like
            Velocity, rad/s or m/s.

        See Also
        --------
        toolkit.friction.laws.stribeck_curve : the same curve, of any levels.
        """
        return stribeck_curve(v, self.Tc, self.Ts, self.vs, delta=self.delta)

    def bristle_rate(self, v, z):
        """dz/dt of [1]_ eq. (1) (rad/s or m/s).

        Parameters
        ----------
        v : float or array_like
            Velocity, rad/s or m/s.
        z : float or array_like
            Bristle deflection, rad or m.
        """
        v = check.finite_array("v", v)
        z = check.finite_array("z", z)
        return v - self.sigma0 * np.abs(v) * z / self.curve(v)

    def force(self, v, z):
        """Friction force F = sigma0 z + sigma1 dz/dt + sigma2 v (N m or N); T = -F.

        Parameters
        ----------
        v : float or array_like
            Velocity, rad/s or m/s.
        z : float or array_like
            Bristle deflection, rad or m.
        """
        v = check.finite_array("v", v)
        return self.sigma0 * np.asarray(z) + self.sigma1 * self.bristle_rate(v, z) \
            + self.sigma2 * v

    def steady(self, v):
        """Steady-state friction force ``g(v) sgn(v) + sigma2 v`` ([1]_ eq. 5).

        Parameters
        ----------
        v : float or array_like
            Velocity, rad/s or m/s.
        """
        return self.stribeck.steady(v)

    def contact_frequency(self, inertia: float) -> float:
        """Pre-sliding natural frequency ``sqrt(sigma0 / inertia)`` of an inertia (kg m^2
        or kg) held by the bristles alone, rad/s.

        Parameters
        ----------
        inertia : float
            The inertia, kg m^2 (or the mass, kg), > 0.
        """
        J = check.positive("inertia", inertia)
        return math.sqrt(self.sigma0 / J)


@keywords
def as_karnopp(law) -> Karnopp:
    """The paper's law with the Tc, Ts (and vc) of any law of this module or a Karnopp.

    Parameters
    ----------
    law : Karnopp, Stribeck or LuGre
        The law.

    See Also
    --------
    Stribeck.karnopp, LuGre.karnopp
    """
    if isinstance(law, Karnopp):
        return law
    if isinstance(law, Stribeck | LuGre):
        return law.karnopp
    raise check.ParameterTypeError(
        "law", f"law must be a Karnopp, Stribeck or LuGre law, got {type(law).__name__}")


@keywords
def lugre_canudas1995() -> LuGre:
    """The parameters of the examples of [1]_ (section IV; unit mass, SI).

    sigma0 = 1e5 N/m, sigma1 = sqrt(1e5) N s/m, sigma2 = 0.4 N s/m, Fc = 1 N, Fs = 1.5 N,
    vs = 0.001 m/s, delta = 2. All published.

    See Also
    --------
    lugre_gbt_like : the LuGre law of a telescope axis.
    """
    return LuGre(sigma0=1e5, sigma1=math.sqrt(1e5), sigma2=0.4, Tc=1.0, Ts=1.5, vs=1e-3)


def _wheel_geometry(model):
    """The friction law, wheel radius (m) and wheel inertia (kg m^2) of a telescope model.

    Any object with a Karnopp ``friction`` and a ``value(name)`` giving the parameters
    ``wheel_radius`` and ``wheel_inertia`` will do, as
    :class:`toolkit.models.telescope.TelescopeModel` has them: the friction laws stand
    below the models and do not import them.
    """
    law = getattr(model, "friction", None)
    if not isinstance(law, Karnopp) or not callable(getattr(model, "value", None)):
        raise check.ParameterTypeError(
            "model", f"model must be a toolkit.models.telescope.TelescopeModel, got "
                     f"{type(model).__name__}")
    r = float(model.value("wheel_radius"))
    J = float(model.value("wheel_inertia"))
    return law, r, J


@keywords
def stribeck_gbt_like(model, *, stribeck_speed: float = GBT_STRIBECK_SPEED,
                      delta: float = 2.0, viscous: float = 0.0) -> Stribeck:
    """Stribeck variant of a telescope model's friction (wheel coordinate).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        Supplies Tc, Ts, vc (wheel coordinate, total over the wheels) and the wheel
        radius.
    stribeck_speed : float
        Stribeck speed at the wheel rim, m/s (assumed; default 1 mm/s, the middle of
        the 0.1-10 mm/s range of lubricated and dry steel contacts in [2]_); converted
        to a wheel rate by the wheel radius.
    delta : float
        Stribeck exponent (assumed 2).
    viscous : float
        Viscous coefficient, N m s/rad (wheel coordinate, assumed 0: rolling friction
        of the paper's eq. 2 has no speed term at tracking rates).

    See Also
    --------
    lugre_gbt_like : the LuGre variant, with pre-sliding.
    """
    law, r, _ = _wheel_geometry(model)
    vs = check.positive("stribeck_speed", stribeck_speed) / r
    return Stribeck(law.Tc, law.Ts, vs, delta=delta, sigma2=viscous, vc=law.vc)


@keywords
def lugre_gbt_like(model, *, microslip: float = GBT_MICROSLIP,
                   stribeck_speed: float = GBT_STRIBECK_SPEED, damping_ratio: float = 0.5,
                   delta: float = 2.0, viscous: float = 0.0) -> LuGre:
    """LuGre variant of a telescope model's friction (wheel coordinate).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        Supplies Tc, Ts (total over the wheels, wheel coordinate), the wheel radius r
        and the wheel inertia J (wheel coordinate).
    microslip : float
        Micro-slip (pre-sliding) distance of the steel wheels on the steel track at the
        wheel rim, m: the steady bristle deflection in sliding, ``Tc / sigma0``, so that
        ``sigma0 = Tc r / microslip`` (N m/rad). Assumed 5 um: pre-sliding
        displacements of steel-on-steel contacts are of the order of 1-10 um before
        gross sliding (survey [2]_, section 2), and the LuGre paper's own example has
        Fc / sigma0 = 10 um; no measurement exists for the GBT wheels in the sources
        used. With the GBT-like model this puts the wheels' pre-sliding mode (wheel
        inertia on sigma0) near 28 Hz.
    stribeck_speed : float
        Stribeck speed at the wheel rim, m/s (assumed, see :func:`stribeck_gbt_like`).
    damping_ratio : float
        Bristle damping as a ratio of critical for the wheel inertia on the bristle
        stiffness, ``sigma1 = 2 zeta sqrt(sigma0 J)`` (assumed 0.5, the ratio of the
        LuGre paper's example: sigma1 = sqrt(sigma0) with a unit mass).
    delta : float
        Stribeck exponent (assumed 2).
    viscous : float
        The viscous coefficient sigma2, N m s/rad (assumed 0).

    See Also
    --------
    stribeck_gbt_like : the static Stribeck variant.
    lugre_canudas1995 : the LuGre paper's own parameters.
    """
    law, r, J = _wheel_geometry(model)
    zb = check.positive("microslip", microslip)
    zeta = check.nonnegative("damping_ratio", damping_ratio)
    sigma0 = law.Tc * r / zb
    sigma1 = 2.0 * zeta * math.sqrt(sigma0 * J)
    vs = check.positive("stribeck_speed", stribeck_speed) / r
    return LuGre(sigma0=sigma0, sigma1=sigma1, sigma2=viscous, Tc=law.Tc, Ts=law.Ts, vs=vs,
                 delta=delta, vc=law.vc)
