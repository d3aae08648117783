"""The backlash and torque margins of an azimuth axis file's drives under its dither.

The axis' drives (:mod:`toolkit.models.drives`) share the lumped model's gear torque
``Tg`` (all wheels, wheel coordinate) by their stiffness, ``tau_i = bias_i + s_i Tg``
with ``s_i = k_i / sum k`` (every mesh deflects as the lumped one: assumed, the motors
move together), and its motor torque ``Tm`` equally, ``u_i = bias_i + Tm / n``. With
every mesh closed the model is linear and the bound of :mod:`toolkit.design.backlash`
applies to the model's own loop: under the dither ``d0 sin(2 pi f t)`` (rad/s, azimuth,
at the rate command)::

    |tau_i - bias_i| <= s_i (d0 |H_d(j w)| + sum_k (4 Ts / (pi k)) |H_f(j k w)| + Tc |H_f(0)|),

``H_d``, ``H_f`` the transfers from the dither and the (total wheel) friction to
``Tg``, ``k`` odd up to :data:`toolkit.design.backlash.HARMONICS`; the mesh stays closed
while the bound is below ``|bias_i|`` (backlash margin ``|bias_i| / bound > 1``), and
the motor's ``|bias_i| + |Tm| / n`` bound stays within its ``torque_limit`` (torque
margin). A bias on a linear schedule is taken at the largest servo torque of the bound
(the smallest bias it falls to). On an elevation axis the torques are at the pinions and
every mesh also carries the gravity unbalance's preload
(:attr:`toolkit.models.elevation.ElevationModel.gravity_bias`, per drive): the static
torque of a mesh, ``bias_i`` above, is its bias plus that preload. The loop is the
model's continuous one (its :attr:`~toolkit.models.telescope.TelescopeModel.plant`); the
bound is an upper bound
(triangle inequality over the harmonics, friction at stiction throughout).
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.design.backlash import HARMONICS, DriveMargins
from toolkit.errors import ParameterError

__all__ = ["axis_drive_margins", "friction_corners", "DriveReport", "drive_report",
           "DrivesDesign", "select_for_drives"]


def _gain(A, B, c, d, w):
    """``|c (j w - A)^-1 B + d|`` for one input column ``B`` (w = 0: the steady gain)."""
    if w == 0.0:
        x = np.linalg.lstsq(-A, B, rcond=None)[0]
        return abs(float(c @ x + d))
    x = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B.astype(complex))
    return abs(complex(c @ x + d))


def _transfers(model):
    """The rows of the total gear torque and of the total motor torque, with the
    plant's ``A`` and its friction and dither columns."""
    P = model.plant
    A, B = np.asarray(P.A), np.asarray(P.B)
    i_f, i_d = P.input_labels.index("friction"), P.input_labels.index("dither")
    o_t = P.output_labels.index("pinion_torque")
    gear = (np.asarray(P.C)[o_t] * model.drives, np.asarray(P.D)[o_t] * model.drives)
    motor = model.motor_torque_output()
    return A, B[:, i_f], B[:, i_d], (i_f, i_d), gear, motor


def _bound(A, bf, bd, idx, row, w, d0, Tc, Ts):
    c, d = row
    dith = _gain(A, bd, c, d[idx[1]], w)
    fric = sum(4 * Ts / (math.pi * k) * _gain(A, bf, c, d[idx[0]], k * w)
               for k in range(1, HARMONICS + 1, 2))
    fric += Tc * _gain(A, bf, c, d[idx[0]], 0.0)
    return d0 * dith, fric, dith


@keywords
def axis_drive_margins(model, *, amplitude, frequency, coulomb=None, stiction=None):
    """The backlash and torque margins of every drive group of ``model`` (module text).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        An azimuth axis with ``[[drives]]`` (:attr:`drive_arrangement`).
    amplitude : float
        Dither amplitude, azimuth rate, rad/s, >= 0.
    frequency : float
        Dither frequency, Hz, > 0.
    coulomb, stiction : float, optional
        Total wheel friction, N m (default the model's; a corner of its range).

    Returns
    -------
    list of toolkit.design.backlash.DriveMargins
        One per group (``drive`` its index), per drive of the group; its ``bias`` is
        the mesh's static torque (the bias, plus an elevation axis's gravity preload).
    """
    arr = getattr(model, "drive_arrangement", None)
    if arr is None:
        raise ParameterError("model", f"model {getattr(model, 'name', model)!r} has no "
                                      f"[[drives]]: one lumped drive, no backlash margins")
    d0 = check.nonnegative("amplitude", amplitude)
    f = check.positive("frequency", frequency)
    Tc = model.friction.Tc if coulomb is None else check.nonnegative("coulomb", coulomb)
    Ts = model.friction.Ts if stiction is None else check.nonnegative("stiction", stiction)
    if Ts < Tc:
        raise ParameterError("stiction", f"stiction must be >= coulomb ({Tc!r} N m), got "
                                         f"{Ts!r}")
    A, bf, bd, idx, gear, motor = _transfers(model)
    w = 2 * math.pi * f
    g_d, g_f, g_unit = _bound(A, bf, bd, idx, gear, w, d0, Tc, Ts)
    m_d, m_f, m_unit = _bound(A, bf, bd, idx, motor, w, d0, Tc, Ts)
    n = model.drives
    # an elevation axis's gravity unbalance loads every pinion alike (its mesh torque at
    # rest, per drive at the pinion), beside the counter-torque bias
    preload = float(getattr(model, "gravity_bias", 0.0))
    out = []
    for i, grp in enumerate(arr.groups):
        s = arr.share(i)
        u_peak = (m_d + m_f) / n  # the drive's share of the servo torque, bound
        static = grp.scheduled_bias(u_peak) + preload
        bias = abs(static)
        demand = s * (g_d + g_f)
        margin = bias / demand if demand > 0 else math.inf
        limit = max(0.0, (bias - s * g_f) / (s * g_unit)) if g_unit > 0 else math.inf
        peak = bias + u_peak
        lim = grp.limit
        tlim = (max(0.0, (n * (lim - bias) - m_f) / m_unit)
                if m_unit > 0 and math.isfinite(lim) else math.inf)
        out.append(DriveMargins(drive=i, bias=static, mesh_demand=demand,
                                backlash_margin=margin, amplitude_limit=limit,
                                motor_peak=peak, torque_limit=lim,
                                torque_margin=lim / peak if peak > 0 else math.inf,
                                torque_amplitude_limit=tlim))
    return out


@keywords
def friction_corners(model) -> list:
    """The friction corners ``(Tc, Ts)`` (N m, all wheels) of the model's ranges: the
    nominal friction alone without ranges, else every corner of ``mu`` x ``a``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    """
    from itertools import product

    from toolkit.models.ranges import friction_at, friction_ranges

    ranges = {k: v for k, v in friction_ranges(model).items() if k in ("mu", "a")}
    if not ranges:
        return [(model.friction.Tc, model.friction.Ts)]
    keys = list(ranges)
    out = []
    for ends in product(*(ranges[k] for k in keys)):
        law = friction_at(model, **dict(zip(keys, ends, strict=True)))
        out.append((law.Tc, law.Ts))
    return out


@keywords
@dataclass(frozen=True, repr=False)
class DriveReport(_summary.Summary):
    """The drives of an axis under its design's dither (:func:`drive_report`).

    Parameters
    ----------
    arrangement : toolkit.models.drives.DriveArrangement
        The drives.
    amplitude, frequency : float
        The dither, rad/s (azimuth) and Hz.
    corners : tuple of tuple of float
        The friction corners ``(Tc, Ts)``, N m, all wheels.
    margins : tuple of tuple of DriveMargins
        Per corner, per group.
    """

    arrangement: object
    amplitude: float
    _: KW_ONLY
    frequency: float
    corners: tuple
    margins: tuple

    def worst(self, i: int) -> tuple:
        """Group ``i``'s smallest backlash and torque margins over the corners.

        Parameters
        ----------
        i : int
            The group.
        """
        ms = [c[i] for c in self.margins]
        return (min(m.backlash_margin for m in ms), min(m.torque_margin for m in ms))

    @property
    def backlash_margin(self) -> float:
        """The smallest backlash margin of the paired (biased) groups (inf: none)."""
        vals = [self.worst(i)[0] for i, g in enumerate(self.arrangement.groups)
                if float(g.bias.value) != 0.0]
        return min(vals, default=math.inf)

    @property
    def torque_margin(self) -> float:
        """The smallest torque margin of every group."""
        return min(self.worst(i)[1] for i in range(len(self.arrangement.groups)))

    @property
    def closed(self) -> bool:
        """Whether the bound keeps every biased mesh closed at every corner."""
        return self.backlash_margin > 1.0

    def _summary(self):
        return (f"DriveReport: {self.arrangement.describe()}", [
            ("dither amplitude", self.amplitude, "deg/s"),
            ("dither frequency", self.frequency, "Hz"),
            ("friction corners", len(self.corners), ""),
            ("smallest backlash margin", self.backlash_margin, "1"),
            ("smallest torque margin", self.torque_margin, "1"),
            ("biased meshes stay closed", self.closed, "")])


@keywords
def drive_report(model, *, amplitude, frequency) -> DriveReport:
    """The drives' margins under a dither at every friction corner of ``model``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        An azimuth axis with ``[[drives]]``.
    amplitude : float
        Dither amplitude, azimuth rate, rad/s.
    frequency : float
        Dither frequency, Hz.

    Returns
    -------
    DriveReport
        The margins per corner and group.
    """
    corners = tuple(friction_corners(model))
    margins = tuple(tuple(axis_drive_margins(model, amplitude=amplitude, frequency=frequency,
                                             coulomb=c, stiction=s)) for c, s in corners)
    return DriveReport(arrangement=model.drive_arrangement, amplitude=float(amplitude),
                       frequency=float(frequency), corners=corners, margins=margins)


@keywords
@dataclass(frozen=True, repr=False)
class DrivesDesign(_summary.Summary):
    """A dither designed for an axis file's drives (:func:`select_for_drives`).

    Parameters
    ----------
    design : toolkit.design.results.DitherDesign
        The design of the lumped axis, under the amplitude cap below.
    report : DriveReport or None
        Its drives' margins at every friction corner (None without a feasible design).
    max_amplitude : float
        The amplitude cap the design ran with, rad/s.
    bound_by : str
        ``"backlash"``, ``"torque"`` or ``""``: what lowered the cap, if anything.
    margin : float
        The factor by which the dither's amplitude stays below the backlash and torque
        limits at every corner.
    """

    design: object
    report: object
    _: KW_ONLY
    max_amplitude: float
    bound_by: str
    margin: float

    @property
    def safe(self) -> bool:
        """Whether the design is feasible, its amplitude at most the backlash and torque
        limits over ``margin`` at every corner (every biased mesh closed, every motor
        within its limit, by the bound)."""
        r = self.report
        if not self.design.feasible or r is None:
            return False
        lash, torque = _caps(r, self.margin)
        return self.design.amplitude <= min(lash, torque) * (1 + 1e-12)

    def _summary(self):
        d, r = self.design, self.report
        return (f"DrivesDesign: {'safe on the drives' if self.safe else 'NOT safe'}", [
            ("amplitude", getattr(d, "amplitude", None), "deg/s"),
            ("frequency", getattr(d, "frequency", None), "Hz"),
            ("amplitude cap", self.max_amplitude, "deg/s"),
            ("cap lowered by", self.bound_by or "nothing", ""),
            ("margin required", self.margin, "1"),
            ("smallest backlash margin", None if r is None else r.backlash_margin, "1"),
            ("smallest torque margin", None if r is None else r.torque_margin, "1")])


def _caps(report, margin: float) -> tuple:
    """The amplitude limits over ``margin`` (backlash, torque; rad/s) of a report: the
    backlash limits of the meshes with a static torque (bias or preload) only."""
    lash = [m.amplitude_limit for ms in report.margins for m in ms if m.bias != 0.0]
    torque = [m.torque_amplitude_limit for ms in report.margins for m in ms]
    return min(lash, default=math.inf) / margin, min(torque, default=math.inf) / margin


@keywords
def select_for_drives(model, *, rate, drive_margin=1.1, rounds=6, **options) -> DrivesDesign:
    """Choose the dither of an axis file with drives: the lumped axis' design, its
    amplitude capped so that no biased mesh opens and no motor exceeds its limit at any
    friction corner (the bound of :func:`axis_drive_margins`), ``drive_margin`` times
    below the limits.

    As :func:`toolkit.design.backlash.select_geared_dither` does for a geared axis:
    where the design's dither breaks a margin, the cap is lowered to the smallest
    amplitude limit at the chosen frequency over ``drive_margin`` and the design run again
    (it may then move to another frequency), ``rounds`` times at most. Unbiased meshes
    (no counter-torque, no gravity preload) have no backlash limit to keep: the dither
    reverses them whatever its amplitude, which their margin of 0 says.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        An axis with ``[[drives]]``.
    rate : float
        Tracking rate, rad/s, > 0.
    drive_margin : float
        The factor the amplitude stays below the limits, > 1.
    rounds : int
        Designs run at most, >= 1.
    **options
        Further options of :func:`~toolkit.design.selection.select_dither` (an option
        ``max_amplitude`` is the starting cap).

    Returns
    -------
    DrivesDesign
        The design, its drives' margins and the cap it ran with.
    """
    from toolkit.design.selection import select_dither
    from toolkit.design.settings import MAX_AMPLITUDE

    if getattr(model, "drive_arrangement", None) is None:
        raise ParameterError("model", f"model {getattr(model, 'name', model)!r} has no "
                                      f"[[drives]]: use select_dither")
    margin = check.positive("drive_margin", drive_margin)
    if margin <= 1.0:
        raise ParameterError("drive_margin", f"drive_margin must be > 1, got {margin!r}")
    rounds = check.integer("rounds", rounds, minimum=1)
    cap = options.pop("max_amplitude", MAX_AMPLITUDE)
    bound_by, report = "", None
    for _ in range(rounds):
        design = select_dither(model, rate=rate, max_amplitude=cap, **options)
        if not design.feasible:
            report = None
            break
        report = drive_report(model, amplitude=design.amplitude,
                              frequency=design.frequency)
        lash, torque = _caps(report, margin)
        if design.amplitude <= min(lash, torque) * (1 + 1e-12):
            break
        bound_by = "backlash" if lash <= torque else "torque"
        cap = min(lash, torque)
        if cap <= 0.0:
            break
    return DrivesDesign(design=design, report=report, max_amplitude=cap,
                        bound_by=bound_by, margin=margin)
