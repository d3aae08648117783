"""Whether the meshes of an axis file's drives stay closed in a simulated run.

The axis model of a file with ``[[drives]]`` (:mod:`toolkit.models.drives`) has one lumped
drive whose meshes are always closed: it simulates the backlash exactly only while every
mesh keeps its torque on one flank. This module reads that from the run itself. Each
drive of group ``i`` carries ``tau_i(t) = b_i + s_i Tg(t)`` (the module text of
:mod:`toolkit.design.drives`: ``b_i`` its static torque, the bias plus an elevation
axis's gravity preload, ``s_i`` its share of the gear torque, ``Tg`` the simulated total
gear torque, ``pinion_torque`` times the number of drives); its mesh opens when
``tau_i`` reaches zero against the sign of ``b_i``. A drive without a static torque
(``b_i = 0``) has no flank to keep: its mesh crosses the play whenever ``Tg`` reverses.
A bias on a linear schedule falls with the servo torque, which the run does not record
per drive: such a group is not checked (said so), rather than checked at a bias it may
not have. Where a mesh opens, the run after that instant is not the axis's motion with
backlash; the geared-axis simulator (:mod:`toolkit.analysis.backlash_stepped`) treats the
play exactly, and :mod:`toolkit.analysis.gap_run` runs an axis file with it (``dither
simulate --backlash exact``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.core import summary as _summary
from toolkit.core.checks import ParameterError
from toolkit.core.signature import keywords

__all__ = ["MeshContact", "simulated_contacts"]


@keywords
@dataclass(frozen=True, repr=False)
class MeshContact(_summary.Summary):
    """One drive group's mesh in a simulated run.

    Parameters
    ----------
    name : str
        The group (its ``[[drives]]`` name).
    static : float
        The mesh's static torque per drive (bias plus gravity preload), N m, signed.
    margin : float
        The smallest ``sign(static) tau(t) / |static|`` over the run (1: the load never
        moves the mesh's torque; 0: it touches zero; < 0: the mesh opened); nan when
        not checked.
    first_open : float or None
        The first time the mesh's torque reached zero, s (None: closed throughout).
    openings : int
        How many times it reached zero from its flank over the run.
    checked : bool
        False for a group on a linear bias schedule (not checked: see the module text).
    last_open : float or None
        The last time it did, s (an opening only in a run's start-up, e.g. of a dither
        switched on abruptly, ends early; one the steady dither causes lasts to the end).
    """

    name: str
    static: float
    margin: float
    first_open: float | None
    openings: int
    checked: bool = True
    last_open: float | None = None

    @property
    def closed(self) -> bool:
        """True when the mesh stayed on its flank throughout (False also if unchecked)."""
        return self.checked and self.first_open is None

    def _summary(self):
        state = ("not checked (linear bias schedule)" if not self.checked else
                 "closed throughout" if self.first_open is None else
                 f"opened {self.openings} time(s), first at {self.first_open:.6g} s")
        return f"MeshContact of drive group {self.name}: {state}", [
            ("static torque", self.static, "N m"), ("margin", self.margin, "1"),
            ("openings", self.openings, "")]

    def text(self) -> str:
        """One line: the group, its static torque and what its mesh did (units named)."""
        if not self.checked:
            return (f"{self.name}: not checked (a linear bias schedule falls with the servo "
                    "torque, which the run does not record per drive)")
        if self.first_open is None:
            return (f"{self.name}: mesh closed throughout (static {self.static:.4g} N m, "
                    f"smallest torque on its flank {self.margin:.3g} of it)")
        return (f"{self.name}: mesh OPENS {self.openings} time(s), first at "
                f"{self.first_open:.6g} s, last at {self.last_open:.6g} s (static "
                f"{self.static:.4g} N m): there the run is not the motion with backlash")


@keywords
def simulated_contacts(model, *, t, pinion_torque) -> list[MeshContact] | None:
    """The meshes of ``model``'s drives over a simulated run (module text).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel or toolkit.models.elevation.ElevationModel
        The axis (its ``drive_arrangement``; None gives None).
    t : array_like
        The run's times, s, increasing.
    pinion_torque : array_like
        The run's ``pinion_torque`` output (per drive, N m), one value per time.

    Returns
    -------
    list of MeshContact or None
        One per group, in file order; None when the axis has one lumped drive.
    """
    arr = getattr(model, "drive_arrangement", None)
    if arr is None:
        return None
    t = np.asarray(t, dtype=float)
    tg = np.asarray(pinion_torque, dtype=float) * float(model.drives)
    if t.ndim != 1 or tg.shape != t.shape or t.size < 2:
        raise ParameterError("pinion_torque", f"pinion_torque must hold one value per "
                                              f"time of the run ({t.size}), got shape "
                                              f"{tg.shape}")
    if not np.all(np.isfinite(tg)):
        raise ParameterError("pinion_torque", "pinion_torque holds non-finite values: "
                                              "the run diverged")
    preload = float(getattr(model, "gravity_bias", 0.0))
    out = []
    for i, grp in enumerate(arr.groups):
        if grp.schedule != "constant":
            out.append(MeshContact(name=grp.name, static=math.nan, margin=math.nan,
                                   first_open=None, openings=0, checked=False))
            continue
        static = float(grp.bias.value) + preload
        s = arr.share(i)
        if static == 0.0:  # no flank to keep: the play is crossed at every reversal
            side = np.sign(tg)
            flips = np.flatnonzero(side[1:] * side[:-1] < 0)
            first = None if flips.size == 0 else float(t[flips[0] + 1])
            last = None if flips.size == 0 else float(t[flips[-1] + 1])
            out.append(MeshContact(name=grp.name, static=0.0,
                                   margin=0.0 if flips.size else math.nan,
                                   first_open=first, openings=int(flips.size),
                                   last_open=last))
            continue
        on_flank = math.copysign(1.0, static) * (static + s * tg)
        margin = float(np.min(on_flank)) / abs(static)
        off = on_flank <= 0.0
        starts = np.flatnonzero(off & ~np.concatenate(([False], off[:-1])))
        first = None if starts.size == 0 else float(t[starts[0]])
        last = None if starts.size == 0 else float(t[starts[-1]])
        out.append(MeshContact(name=grp.name, static=static, margin=margin,
                               first_open=first, openings=int(starts.size),
                               last_open=last))
    return out
