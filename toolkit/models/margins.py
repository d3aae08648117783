"""Stability verdict and margins of an axis's friction-free loops.

A margin (gain, phase) and a crossover describe how far a *stable* closed loop is from
instability; for a loop whose closure is unstable they are numbers of no meaning (a gain
margin of 2 and a phase margin of 70 deg say nothing of a loop that diverges). So
:class:`Margins` carries the verdict first: the closed-loop poles with a non-negative
real part and the loop whose closure makes them. The margins, crossovers and lowest
damping ratio are given only when the whole closed loop is stable (None otherwise, for
both loops); the margins of a loop that is unstable closed on its own (the rate loop
with the position loop open) are None even then.

Which loop: the rate loop is closed alone (position loop open; the common angle of the
bodies, which no rate feedback holds, taken out as the one structural zero pole), then
the position loop around it (the whole closed loop). The first closure that has a pole
with a non-negative real part names the unstable loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from toolkit.core import summary as _summary
from toolkit.core.signature import keywords

__all__ = ["Margins", "LOOPS", "loop_margins", "closure_poles", "describe_poles"]

#: the loops whose margins :class:`Margins` gives, inner first
LOOPS = ("rate", "position")


@keywords
@dataclass(frozen=True, repr=False)
class Margins(_summary.Summary):
    """Stability verdict and margins of the friction-free loops.

    Parameters
    ----------
    rate_gain_margin, rate_phase_margin, rate_crossover, position_gain_margin
        The attributes of the same names.
    position_phase_margin, position_crossover, min_damping, poles, stable
        The attributes of the same names.
    unstable_poles, unstable_loop
        The attributes of the same names.

    Attributes
    ----------
    rate_gain_margin, position_gain_margin : float or None
        Gain margins (factor; inf when the phase never crosses -180 deg); None unless the
        whole closed loop is stable and so is the rate loop closed alone.
    rate_phase_margin, position_phase_margin : float or None
        Phase margins, deg; None as the gain margins.
    rate_crossover, position_crossover : float or None
        Gain-crossover frequencies, Hz; None as the gain margins.
    min_damping : float or None
        Smallest damping ratio among the closed-loop poles; None when the closed loop is
        unstable.
    poles : numpy.ndarray
        Closed-loop poles, rad/s.
    stable : bool
        True when every closed-loop pole has a negative real part.
    unstable_poles : numpy.ndarray
        The closed-loop poles with a non-negative real part, rad/s (real part: growth
        rate, 1/s; imaginary part: angular frequency, rad/s); empty when stable.
    unstable_loop : str or None
        ``"rate"`` when the rate loop closed alone (position loop open) is unstable,
        ``"position"`` when the rate loop is stable and closing the position loop around
        it is not; None when both close stably.
    """

    rate_gain_margin: float | None
    rate_phase_margin: float | None
    rate_crossover: float | None
    position_gain_margin: float | None
    position_phase_margin: float | None
    position_crossover: float | None
    min_damping: float | None
    poles: np.ndarray = field(repr=False)
    stable: bool = True
    unstable_poles: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, complex))
    unstable_loop: str | None = None

    @property
    def instability(self) -> str | None:
        """What makes the loop unstable, as text: the loop whose closure goes unstable
        and the unstable closed-loop poles; None when both loops close stably."""
        if self.unstable_loop is None:
            return None
        if self.stable:
            return ("the rate loop closed alone (position loop open) is unstable, so the "
                    "margins of both loops are undefined")
        inner = (" (the rate loop alone is stable)" if self.unstable_loop == "position"
                 else " (position loop open)")
        return (f"closing the {self.unstable_loop} loop{inner}: unstable poles "
                f"{describe_poles(self.unstable_poles)}")

    def _summary(self):
        if not self.stable:
            return (f"Margins of the friction-free loops: UNSTABLE ({self.unstable_loop} "
                    f"loop)", [("unstable: poles", describe_poles(self.unstable_poles), ""),
                               ("closed-loop poles", len(self.poles), "")])
        rows = []
        for loop in LOOPS:
            if getattr(self, f"{loop}_gain_margin") is None:
                rows.append((f"{loop} loop", "unstable when closed alone" if loop == "rate"
                             else "no margins: the rate loop inside is unstable alone", ""))
                continue
            rows += [(f"{loop} loop gain margin", getattr(self, f"{loop}_gain_margin"), "1"),
                     (f"{loop} loop phase margin",  # stored in deg, shown from SI
                      math.radians(getattr(self, f"{loop}_phase_margin")), "deg"),
                     (f"{loop} loop crossover", getattr(self, f"{loop}_crossover"), "Hz")]
        rows += [("lowest damping ratio", self.min_damping, "1"),
                 ("closed-loop poles", len(self.poles), "")]
        return "Margins of the friction-free loops: stable", rows


@keywords
def describe_poles(poles) -> str:
    """Unstable poles as text: one entry per real pole or conjugate pair, its frequency
    (Hz) and growth rate (1/s), e.g. ``"9.2 +- 30.5j rad/s (4.85 Hz, growing 9.2 1/s)"``.

    Parameters
    ----------
    poles : array_like
        Complex poles, rad/s.

    Returns
    -------
    str
        The text ("none" for no pole).
    """
    poles = np.asarray(poles, dtype=complex).reshape(-1)
    shown = sorted((p for p in poles if p.imag >= 0.0), key=lambda p: -p.real)
    if not shown:
        return "none"
    parts = []
    for p in shown:
        head = f"{p.real:.3g} +- {p.imag:.3g}j" if p.imag > 0 else f"{p.real:.3g}"
        parts.append(f"{head} rad/s ({p.imag / (2 * math.pi):.3g} Hz, growing "
                     f"{p.real:.3g} 1/s)")
    return "; ".join(parts)


@keywords
def closure_poles(A: np.ndarray, *, free: np.ndarray | None = None) -> np.ndarray:
    """Eigenvalues of a closed loop's state matrix ``A``; with ``free`` (a vector with
    ``A free = 0``: a mode no feedback holds), that one zero pole taken out exactly by
    deflation, the rest returned.

    Parameters
    ----------
    A : numpy.ndarray
        The state matrix, square.
    free : numpy.ndarray, optional
        The null vector to take out.

    Returns
    -------
    numpy.ndarray
        The poles, complex, rad/s.
    """
    if free is None:
        return np.linalg.eigvals(A)
    Q = np.linalg.qr(np.asarray(free, float).reshape(-1, 1), mode="complete")[0]
    M = Q.T @ A @ Q  # first column ~ 0: block triangular, the rest holds the other poles
    return np.linalg.eigvals(M[1:, 1:])


@keywords
def loop_margins(f: np.ndarray, L_rate: np.ndarray, L_pos: np.ndarray, poles: np.ndarray,
                 rate_alone: np.ndarray) -> Margins:
    """The :class:`Margins` of a two-loop axis.

    Parameters
    ----------
    f : numpy.ndarray
        The increasing frequency grid, Hz.
    L_rate, L_pos : numpy.ndarray
        The open rate-loop and position-loop responses on ``f``.
    poles : numpy.ndarray
        The poles of the whole closed loop, rad/s.
    rate_alone : numpy.ndarray
        The poles of the rate loop closed alone (position loop open), rad/s.

    Returns
    -------
    Margins
    """
    stable = bool(np.all(poles.real < 0))
    rate_ok = bool(np.all(rate_alone.real < 0))
    unstable_loop = None if stable and rate_ok else ("rate" if not rate_ok else "position")
    rate = _margins(f, L_rate) if rate_ok and stable else (None, None, None)
    pos = _margins(f, L_pos) if rate_ok and stable else (None, None, None)
    min_damping = float((-poles.real / np.abs(poles)).min()) if stable else None
    return Margins(*rate, *pos, min_damping, poles, stable, poles[poles.real >= 0],
                   unstable_loop)


def _margins(f: np.ndarray, H: np.ndarray):
    """Worst gain margin, phase margin (deg) and the gain crossover (Hz) of a loop.

    ``H`` is the loop's frequency response on the increasing grid ``f`` (Hz). The loops
    hold integrators, so the phase tends to -180 deg as f -> 0 where the gain is
    unbounded; only phase crossings with ``|L| < 1`` count for the gain margin (the ones
    a gain increase reaches), and the phase margin is the smallest angle between ``L``
    and -1 over all gain crossovers. The crossover reported is the lowest one (the loop
    bandwidth).
    """
    mag = np.abs(H)
    ph = np.unwrap(np.angle(H))
    # phase crossings of -180 deg (mod 360)
    k = (ph + math.pi) / (2 * math.pi)
    cross_p = np.nonzero(np.floor(k[:-1]) != np.floor(k[1:]))[0]
    gms = [1.0 / mag[i] for i in cross_p if mag[i] < 1.0]
    gm = float(min(gms)) if gms else math.inf
    cross_g = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0) | (mag[:-1] < 1.0)
                         & (mag[1:] >= 1.0))[0]
    if cross_g.size == 0:
        return gm, math.inf, math.nan
    # phase margin: the angle between L(j w_c) and -1 (closed-loop stability itself is
    # checked on the poles)
    pm = min(abs(math.degrees((ph[i] + 2 * math.pi) % (2 * math.pi) - math.pi))
             for i in cross_g)
    return gm, float(pm), float(f[cross_g[0]])
