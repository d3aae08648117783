"""The dither's constraints on an axis with counter-torqued drives: keep every mesh closed,
stay within the motors' torque limits.

A counter-torque pair keeps its two pinions on opposite flanks of the bull gear by the
bias torques ``+Tb`` and ``-Tb``; a mesh opens (its pinion crosses the play: the gears
clatter) once the torque through it changes sign. With every mesh closed the loop is
linear (:meth:`toolkit.analysis.backlash.GearedAxis.linear_plant`), and the torque
through mesh ``i`` under the dither ``d0 sin(2 pi f t)`` (rad/s, added to the rate
command) is bounded by::

    |tau_i - bias_i| <= d0 |H_d,i(j w)| + sum_k (4 Ts / (pi k)) |H_f,i(j k w)| + Tc |H_f,i(0)|,

``w = 2 pi f``, ``k`` odd up to :data:`HARMONICS`: the dither's own torque, the friction
that the dither reverses every half period (a square wave of height at most ``Ts``,
bounded by the sum of its harmonics' magnitudes) and the friction of the tracking (at
most ``Tc``, through the steady gain). The mesh stays closed while that bound is below
``|bias_i|``: the *backlash margin* ``|bias_i| / bound`` must exceed 1, and the largest
dither amplitude at frequency ``f`` is ``d0_max = (|bias_i| - friction terms) /
|H_d,i(j w)|``. The same bound on the motor torque, plus ``|bias_i|``, must stay within
the drive's ``torque_limit`` (the *torque margin*). The bound is an upper bound
(triangle inequality over the harmonics; the friction taken at its stiction level
throughout): a design that meets it keeps the meshes closed, one above ``d0_max`` may
still keep them closed by the bound's slack; :func:`toolkit.analysis.backlash.simulate_backlash`
decides.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass

import numpy as np

from toolkit.analysis.backlash import GearedAxis
from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.errors import ParameterError

__all__ = ["HARMONICS", "DriveMargins", "GearedDesign", "drive_margins",
           "select_geared_dither"]

#: odd harmonics of the reversing friction summed in the bound (up to the 31st; the
#: loop's torque transfers fall off beyond the mesh modes, so the sum has converged to
#: well within the margins' precision)
HARMONICS = 31


@keywords
@dataclass(frozen=True, repr=False)
class DriveMargins(_summary.Summary):
    """The backlash and torque margins of one drive under a dither.

    Parameters
    ----------
    drive : int
        The drive's index.
    bias : float
        Its bias torque, N m.
    mesh_demand : float
        Bound on the mesh torque's excursion from the bias, N m.
    backlash_margin : float
        ``|bias| / mesh_demand`` (> 1: the mesh stays closed; 0 for a drive without
        bias, whose mesh the dither reverses).
    amplitude_limit : float
        The largest dither amplitude at this frequency that keeps the mesh closed, rad/s
        (0 where the friction alone opens it).
    motor_peak : float
        Bound on the motor torque's magnitude, bias included, N m.
    torque_limit : float
        The drive's torque limit, N m (inf: none).
    torque_margin : float
        ``torque_limit / motor_peak`` (> 1: within the limit).
    torque_amplitude_limit : float
        The largest dither amplitude at this frequency within the torque limit, rad/s
        (inf without a limit).
    """

    drive: int
    bias: float
    _: KW_ONLY
    mesh_demand: float
    backlash_margin: float
    amplitude_limit: float
    motor_peak: float
    torque_limit: float
    torque_margin: float
    torque_amplitude_limit: float = math.inf

    @property
    def closed(self) -> bool:
        """Whether the bound keeps the mesh closed."""
        return self.backlash_margin > 1.0

    @property
    def within_limit(self) -> bool:
        """Whether the bound keeps the motor within its torque limit."""
        return self.torque_margin > 1.0

    def _summary(self):
        mesh = "mesh stays closed" if self.closed else "mesh may open"
        motor = "within its torque limit" if self.within_limit else "over its torque limit"
        return (f"DriveMargins drive {self.drive}: {mesh}, {motor}", [
            ("bias", self.bias, "N m"),
            ("mesh torque excursion bound", self.mesh_demand, "N m"),
            ("backlash margin", self.backlash_margin, "1"),
            ("amplitude limit (mesh closed)", self.amplitude_limit, "deg/s"),
            ("motor torque bound", self.motor_peak, "N m"),
            ("torque limit", self.torque_limit, "N m"),
            ("torque margin", self.torque_margin, "1"),
            ("amplitude limit (torque)", self.torque_amplitude_limit, "deg/s")])


def _gain(plant, out, inp, w):
    """``|H(j w)|`` from input ``inp`` to output ``out`` of a StateSpace."""
    i = plant.input_labels.index(inp)
    o = plant.output_labels.index(out)
    A, B, C, D = plant.A, plant.B[:, i], plant.C[o], plant.D[o, i]
    if w == 0.0:  # the steady gain; the invariant translation of the axis has no input
        x = np.linalg.lstsq(-A, B, rcond=None)[0]
        return abs(float(C @ x + D))
    n = A.shape[0]
    x = np.linalg.solve(1j * w * np.eye(n) - A, B)
    return abs(complex(C @ x + D))


@keywords
def drive_margins(axis, *, amplitude, frequency, coulomb=None, stiction=None):
    """The backlash and torque margins of every drive under a sine dither (module text).

    Parameters
    ----------
    axis : GearedAxis
        The axis, its drives (biases, torque limits) and its rate loop.
    amplitude : float
        Dither amplitude at the rate command, rad/s, >= 0.
    frequency : float
        Dither frequency, Hz, > 0.
    coulomb, stiction : float, optional
        The friction levels, N m (default the axis'; a corner of a friction range).

    Returns
    -------
    list of DriveMargins
        One per drive.
    """
    if not isinstance(axis, GearedAxis):
        raise ParameterError("axis", f"axis must be a GearedAxis, got {axis!r}")
    d0 = check.nonnegative("amplitude", amplitude)
    f = check.positive("frequency", frequency)
    Tc = axis.coulomb if coulomb is None else check.nonnegative("coulomb", coulomb)
    Ts = axis.stiction if stiction is None else check.nonnegative("stiction", stiction)
    if Ts < Tc:
        raise ParameterError("stiction", f"stiction must be >= coulomb ({Tc!r} N m), got "
                                         f"{Ts!r}")
    plant = axis.linear_plant()
    w = 2 * math.pi * f
    out = []
    for i, d in enumerate(axis.drives):
        terms = {}
        for name in (f"mesh_torque{i}", f"motor_torque{i}"):
            fric = sum(4 * Ts / (math.pi * k) * _gain(plant, name, "friction", k * w)
                       for k in range(1, HARMONICS + 1, 2))
            fric += Tc * _gain(plant, name, "friction", 0.0)
            terms[name] = (_gain(plant, name, "dither", w), fric)
        hd, fric = terms[f"mesh_torque{i}"]
        demand = d0 * hd + fric
        bias = abs(d.bias)
        margin = bias / demand if demand > 0 else math.inf
        limit = max(0.0, (bias - fric) / hd) if hd > 0 else math.inf
        ud, ufric = terms[f"motor_torque{i}"]
        peak = bias + d0 * ud + ufric
        tlim = (max(0.0, (d.torque_limit - bias - ufric) / ud)
                if ud > 0 and math.isfinite(d.torque_limit) else math.inf)
        out.append(DriveMargins(drive=i, bias=d.bias, mesh_demand=demand,
                                backlash_margin=margin, amplitude_limit=limit,
                                motor_peak=peak, torque_limit=d.torque_limit,
                                torque_margin=d.torque_limit / peak if peak > 0 else math.inf,
                                torque_amplitude_limit=tlim))
    return out


@keywords
@dataclass(frozen=True, repr=False)
class GearedDesign(_summary.Summary):
    """A dither designed for an axis with counter-torqued drives (:func:`select_geared_dither`).

    Parameters
    ----------
    design : toolkit.design.results.DitherDesign
        The design of the loop with every mesh closed, under the amplitude cap below.
    margins : tuple of tuple of DriveMargins
        The drives' margins at each friction corner, in the order of ``corners`` (empty
        when the design is infeasible).
    corners : tuple of tuple of float
        The friction corners ``(Tc, Ts)``, N m.
    max_amplitude : float
        The amplitude cap the design ran with, rad/s (the backlash and torque limits at
        the design's frequency, divided by ``margin``, where they bind).
    bound_by : str
        ``"backlash"``, ``"torque"`` or ``""``: what lowered the cap, if anything.
    margin : float
        The backlash and torque margins required, > 1.
    """

    design: object
    margins: tuple
    _: KW_ONLY
    corners: tuple
    max_amplitude: float
    bound_by: str
    margin: float = 1.0

    @property
    def closed(self) -> bool:
        """Whether every mesh stays closed at every corner with the required margin;
        False without a feasible design."""
        return bool(self.margins) and all(m.backlash_margin >= self.margin
                                          for ms in self.margins for m in ms)

    @property
    def within_limits(self) -> bool:
        """Whether every motor stays within its torque limit at every corner with the
        required margin."""
        return bool(self.margins) and all(m.torque_margin >= self.margin
                                          for ms in self.margins for m in ms)

    @property
    def feasible(self) -> bool:
        """A feasible design that keeps the meshes closed and the motors within limits."""
        return bool(self.design.feasible) and self.closed and self.within_limits

    def _summary(self):
        flat = [m for ms in self.margins for m in ms]
        d = self.design
        return (f"GearedDesign: {'feasible' if self.feasible else 'NOT feasible'}", [
            ("amplitude", getattr(d, "amplitude", None), "deg/s"),
            ("frequency", getattr(d, "frequency", None), "Hz"),
            ("amplitude cap", self.max_amplitude, "deg/s"),
            ("cap lowered by", self.bound_by or "nothing", ""),
            ("margin required", self.margin, "1"),
            ("friction corners", len(self.corners), ""),
            ("smallest backlash margin", min((m.backlash_margin for m in flat),
                                             default=None), "1"),
            ("smallest torque margin", min((m.torque_margin for m in flat), default=None),
             "1"),
            ("meshes stay closed", self.closed, ""),
            ("motors within limits", self.within_limits, "")])


@keywords
def select_geared_dither(axis, friction, *, rate, corners=None, margin=1.1, rounds=6,
                         **options):
    """Choose the dither of an axis with counter-torqued drives: the design of its loop
    with every mesh closed, its amplitude capped so that no mesh opens and no motor
    exceeds its limit at any friction corner.

    :func:`~toolkit.design.choice.select_dither` runs on
    :meth:`~toolkit.analysis.backlash.GearedAxis.linear_plant`; where the chosen dither
    breaks the bound of :func:`drive_margins` at a corner (a margin below ``margin``),
    the amplitude cap is lowered
    to the smallest limit at the chosen frequency divided by ``margin`` and the design
    is run again (the design may then move to another frequency), ``rounds`` times at
    most.

    Parameters
    ----------
    axis : GearedAxis
        The axis, its drives and its rate loop.
    friction : toolkit.friction.karnopp.Karnopp
        The friction law the design uses (the nominal one).
    rate : float
        Tracking rate, rad/s, > 0.
    corners : sequence of (float, float), optional
        Friction corners ``(Tc, Ts)``, N m, at which the margins must hold (default the
        axis' own friction).
    margin : float
        The backlash and torque margins required at every corner, > 1; the amplitude
        cap is a limit divided by it.
    rounds : int
        Designs run at most, >= 1.
    **options
        Further options of :func:`~toolkit.design.choice.select_dither` (an option
        ``max_amplitude`` is the starting cap).

    Returns
    -------
    GearedDesign
        The design, its margins at every corner and the cap it ran with.
    """
    from toolkit.design.choice import select_dither
    from toolkit.design.settings import MAX_AMPLITUDE

    if not isinstance(axis, GearedAxis):
        raise ParameterError("axis", f"axis must be a GearedAxis, got {axis!r}")
    margin = check.positive("margin", margin)
    if margin <= 1.0:
        raise ParameterError("margin", f"margin must be > 1, got {margin!r}")
    rounds = check.integer("rounds", rounds, minimum=1)
    if corners is None:
        corners = [(axis.coulomb, axis.stiction)]
    corners = tuple((check.nonnegative("corners", c), check.nonnegative("corners", s))
                    for c, s in corners)
    cap = options.pop("max_amplitude", MAX_AMPLITUDE)
    plant = axis.linear_plant()
    bound_by = ""
    for _ in range(rounds):
        design = select_dither(plant, friction, rate=rate, max_amplitude=cap, **options)
        if not design.feasible:
            break
        margins = tuple(tuple(drive_margins(axis, amplitude=design.amplitude,
                                            frequency=design.frequency, coulomb=c,
                                            stiction=s)) for c, s in corners)
        result = GearedDesign(design=design, margins=margins, corners=corners,
                              max_amplitude=cap, bound_by=bound_by, margin=margin)
        if result.closed and result.within_limits:
            return result
        flat = [m for ms in margins for m in ms]
        lash = min(m.amplitude_limit for m in flat)
        torque = min(m.torque_amplitude_limit for m in flat)
        bound_by = "backlash" if lash <= torque else "torque"
        cap = min(lash, torque) / margin
        if cap <= 0.0:
            break
    margins = () if not design.feasible else tuple(
        tuple(drive_margins(axis, amplitude=design.amplitude, frequency=design.frequency,
                            coulomb=c, stiction=s)) for c, s in corners)
    return GearedDesign(design=design, margins=margins, corners=corners, max_amplitude=cap,
                        bound_by=bound_by, margin=margin)
