"""The Stribeck curve read off an axis's logs without simulation: the start of the
Stribeck law's replay fit (:mod:`toolkit.identification.laws_fit`).

The method, as a servo engineer reads a Stribeck curve off a drive's logs
-------------------------------------------------------------------------
- *Steady sliding points.* Where the rate command is held, after :data:`SETTLE` s, each
  :data:`WINDOW` s of log whose total wheel torque (``drives`` times the pinion torque)
  varies about its straight line by at most :data:`STEADY_LIMIT` times the torque's
  noise level (:func:`toolkit.identification.search.noise_level`) is a steady slide:
  every acceleration is nil, so the friction equals the gear torque, its mean over the
  window, at the wheel rate ``wheel_ratio (command + d encoder_error / dt)`` (the
  error's slope over the window, by least squares). A held command's point is the mean
  of its steady windows (two at least), its standard error their scatter's (the loop's
  slow swing of the torque about the friction, the inertia's, averages out over
  windows; the noise alone would claim far less). A window whose wheels move slower
  than ten times the stick band ``vc`` is a stick, not a slide, and is dropped; so is a
  window whose torque oscillates (the negative slope of the curve below ``vs`` drives
  the axis's loop into an oscillation there, whose mean torque is not the curve's).
- *Breakaway.* The total wheel torque (a moving mean over 20 samples against the
  noise) at the first breakaway of each log started from rest is the stiction torque
  ``Ts`` (the median over the logs): the wheels stick until the gear torque reaches
  it, then the torque falls as they slide (:func:`breakaway_torque`).
- *The curve.* ``T(v) = Tc + (Ts - Tc) exp(-(|v| / vs)^2) + sigma2 |v|`` fitted to the
  points by least squares, ``Ts`` held at the breakaway's: for each ``vs`` of a grid
  of :data:`VS_GRID` points over three decades, ``Tc`` and ``sigma2`` are linear, so the
  fit is a one-dimensional scan of a smooth cost and a linear solve. ``vs`` is *read*
  off the curve only where the scan's cost rises by more than 4 (in noise variances of
  the points' means) from its least on both sides of it; otherwise the points do
  not see it (no point slides near ``vs``: they are all on the Coulomb level, and
  ``Tc`` is fitted so) and the replay fit must find it. ``sigma2``
  needs two speeds of steady sliding at least and a slope above twice its standard
  error (roughly, the points' errors over their speed span), else it starts at 0;
  ``Tc`` needs one point.

Assumptions: ``delta = 2`` (as the replay fit); the torque noise is white (a window's
mean has the noise level over the square root of its samples); the axis file's wheel
ratio and drive count are right.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.core import summary as _summary
from toolkit.core.signature import keywords

__all__ = ["CurveStart", "steady_points", "breakaway_torque", "curve_start", "start_grid",
           "polish"]

#: seconds after a change of the held rate command before a window may count as steady
SETTLE = 1.0
#: the length of a steady window, s
WINDOW = 0.5
#: the largest rms torque about a window's straight line, in torque noise levels, of a
#: steady window (white noise alone: 1, within 5 % over a window of 500 samples; an
#: oscillation of the loop: several)
STEADY_LIMIT = 1.25
#: the fall of the torque from its peak, relative to the log's largest torque, that marks
#: a breakaway (the noise of a 20-sample mean is 1e-3 of it in the tests' logs, the
#: ringing of the loop while the wheels stick 1e-3 to 1e-2)
BREAKAWAY_DROP = 0.03
#: the Stribeck speeds scanned, relative to the scan's centre (three decades)
VS_GRID = 61


@keywords
@dataclass(frozen=True, repr=False)
class CurveStart(_summary.Summary):
    """The Stribeck curve read off logs (:func:`curve_start`).

    Parameters
    ----------
    values : dict
        ``Ts``, ``Tc`` (N m), ``vs`` (rad/s of the wheels), ``sigma2`` (N m s/rad), SI.
    read : dict
        Whether each value was read off the logs (False: the starting value kept).
    points : ndarray
        The steady points, rows ``(wheel rate rad/s, torque N m, standard error N m)``.
    """

    values: dict
    read: dict
    points: np.ndarray

    def _summary(self):
        units = {"Ts": "N m", "Tc": "N m", "vs": "rad/s", "sigma2": "N m s/rad"}
        rows = [(k, v, units[k]) if self.read[k] else (k, f"{v:.5g} (kept)", units[k])
                for k, v in self.values.items()]
        rows.append(("steady points", self.points.shape[0], ""))
        return "CurveStart: the Stribeck curve read off the logs", rows


@keywords
def steady_points(model, reps) -> np.ndarray:
    """The steady sliding points of the logs of ``reps``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (its wheel ratio, drive count and stick band).
    reps : sequence of toolkit.identification.search.Replay
        The logs as the fit replays them.

    Returns
    -------
    ndarray
        Rows ``(|wheel rate| rad/s, total wheel torque N m, its standard error N m)``,
        one a held command with two steady windows or more, torque signed as the rate
        (shape ``(n, 3)``, n may be 0).
    """
    rows = []
    for rep in reps:
        m = rep.measured
        if "pinion_torque" not in m or "encoder_error" not in m:
            continue
        lg = rep.log
        tq = model.drives * m["pinion_torque"]
        sigma = model.drives * rep.sigma["pinion_torque"]
        cmd = lg.rate_command
        change = np.flatnonzero(np.diff(cmd) != 0.0) + 1
        starts = np.concatenate([[0], change])
        ends = np.concatenate([change, [cmd.size]])
        w = max(3, int(round(WINDOW / lg.dt)))
        for s0, e0 in zip(starts, ends, strict=True):
            first = s0 + int(round(SETTLE / lg.dt))
            wins = [_window(model, lg.t[a:a + w], tq[a:a + w], m["encoder_error"][a:a + w],
                            float(cmd[a]), sigma) for a in range(first, e0 - w + 1, w)]
            wins = np.array([x for x in wins if x is not None]).reshape(-1, 2)
            if wins.shape[0] >= 2:
                # the segment's mean over its steady windows: the loop's slow swing of
                # the torque (the wheels' and structure's inertia) averages out over
                # windows, so their scatter is the mean's error, not the noise's
                se = max(float(np.std(wins[:, 1], ddof=1)) / math.sqrt(wins.shape[0]),
                         sigma / math.sqrt(w * wins.shape[0]))
                rows.append((float(np.mean(wins[:, 0])), float(np.mean(wins[:, 1])), se))
    return np.array(rows, dtype=float).reshape(-1, 3)


def _window(model, t, tq, err, cmd, sigma):
    """``(|wheel rate|, torque signed as the rate)`` of one window, None unless it is a
    steady slide."""
    tt = t - t.mean()
    fit_t = np.polyfit(tt, tq, 1)
    if float(np.std(tq - np.polyval(fit_t, tt))) > STEADY_LIMIT * sigma:
        return None
    v = model.wheel_ratio * (cmd + float(np.polyfit(tt, err, 1)[0]))
    if abs(v) < 10.0 * model.friction.vc:
        return None
    return (abs(v), math.copysign(1.0, v) * float(np.mean(tq)))


@keywords
def breakaway_torque(model, reps) -> float | None:
    """The stiction torque of the logs: the total wheel torque at each log's first
    breakaway (a moving mean over 20 samples against the noise), the median over the
    logs (None without a torque signal or a breakaway).

    The first breakaway of a log started from rest is the first peak of the torque
    that the torque then falls from by more than :data:`BREAKAWAY_DROP` of the log's
    largest torque (a smaller dip is the loop's ringing while the wheels stick): before
    it the wheels stick and the gear torque rises with the command's integral; after
    it they slide and the friction falls towards ``Tc``. Later peaks (a rate step's
    transient) are the loop's, not the friction's, and are not read.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (its drive count).
    reps : sequence of toolkit.identification.search.Replay
        The logs, each started from rest.

    Returns
    -------
    float or None
        N m, total over the wheels.
    """
    peaks = []
    for rep in reps:
        if "pinion_torque" not in rep.measured:
            continue
        x = np.abs(rep.measured["pinion_torque"])
        w = min(20, x.size)
        s = np.convolve(x, np.ones(w) / w, "valid")
        top = np.maximum.accumulate(s)
        fell = np.flatnonzero(s < top - BREAKAWAY_DROP * top[-1])
        if fell.size:
            peaks.append(float(top[fell[0]]))
    return model.drives * float(np.median(peaks)) if peaks else None


def _linear(points, ts, vs, viscous=True):
    """Least squares ``Tc``, ``sigma2`` of the points at ``(Ts, vs)``, and the cost (sum
    of squared weighted residuals); ``sigma2`` only from two speeds or more and with
    ``viscous``."""
    v, T, se = points.T
    g = np.exp(-(v / vs) ** 2)
    y = (T - ts * g) / se
    distinct = np.unique(np.round(np.log(v), 2)).size
    cols = [(1.0 - g) / se] + ([v / se] if distinct >= 2 and viscous else [])
    A = np.column_stack(cols)
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    r = y - A @ coef
    return float(coef[0]), float(coef[1]) if len(coef) > 1 else 0.0, float(r @ r)


@keywords
def curve_start(model, reps, start: dict, *, breakaway: bool = True) -> CurveStart:
    """The Stribeck law's parameters read off the logs, the others kept at ``start``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    reps : sequence of toolkit.identification.search.Replay
        The logs as the fit replays them.
    start : dict
        Starting values of ``Ts``, ``Tc``, ``vs`` and ``sigma2``, SI (kept for what the
        logs do not give).
    breakaway : bool
        Whether the logs start from rest, so that their first breakaway gives ``Ts``.

    Returns
    -------
    CurveStart
    """
    values = {k: float(start[k]) for k in ("Ts", "Tc", "vs", "sigma2")}
    read = dict.fromkeys(values, False)
    ts = breakaway_torque(model, reps) if breakaway else None
    if ts is not None:
        values["Ts"], read["Ts"] = ts, True
    pts = steady_points(model, reps)
    if pts.shape[0] == 0:
        return CurveStart(values=values, read=read, points=pts)
    grid = float(np.median(pts[:, 0])) * np.logspace(-2, 1, VS_GRID)
    fits = [_linear(pts, values["Ts"], vs) for vs in grid]
    costs = np.array([c for _, _, c in fits])
    best = int(np.argmin(costs))
    # vs is bounded by the points only where the cost rises on both sides of its
    # least (slower vs: the points all on the Coulomb level; faster: all on Ts)
    bounded = 0 < best < grid.size - 1 and min(
        float(np.max(costs[:best])), float(np.max(costs[best + 1:]))) - costs[best] > 4.0
    # unbounded: the points slide far above vs, on the Coulomb level (the slowest vs)
    tc, s2, _ = fits[best if bounded else 0]
    if 0.0 < tc <= values["Ts"]:
        values["Tc"], read["Tc"] = tc, True
        if np.unique(np.round(np.log(pts[:, 0]), 2)).size >= 2:
            # read only where the points' slope stands out of their scatter
            v, _, se = pts.T
            se_s2 = float(np.sqrt(np.sum(se ** 2)) / np.ptp(v))
            if s2 > 2.0 * se_s2:
                values["sigma2"], read["sigma2"] = s2, True
            else:  # no slope: Tc without it
                values["Tc"] = _linear(pts, values["Ts"], grid[best if bounded else 0],
                                       viscous=False)[0]
        if bounded:
            values["vs"], read["vs"] = float(grid[best]), True
    return CurveStart(values=values, read=read, points=pts)


#: the first search's grid about the curve's values: ``Ts`` from 15 % below to 3 % above
#: the breakaway peak (the gear torque overshoots the stiction torque as the wheels start
#: to slide, by 7 to 8 % on the tests' 45-m logs), ``vs`` over two decades where the
#: points do not give it (a factor 1.26 apart), ``Tc`` from 30 % below to 10 % above the
#: start where they do not give it
GRID_TS = np.linspace(-0.15, 0.03, 19)
GRID_VS = np.log(10.0) * np.linspace(-1.0, 1.0, 21)
GRID_TC = np.linspace(-0.3, 0.1, 5)


@keywords
def start_grid(x0, names, read) -> list:
    """The search vectors of the first, coarse search about the curve's values.

    Parameters
    ----------
    x0 : ndarray
        The search vector of the curve's values (ln of the positive parameters).
    names : sequence of str
        The parameters of ``x0``.
    read : dict
        Whether each was read off the logs (:attr:`CurveStart.read`).

    Returns
    -------
    list of ndarray
    """
    e = np.eye(len(names))
    j_ts, j_tc, j_vs = names.index("Ts"), names.index("Tc"), names.index("vs")
    dts = np.log1p(GRID_TS) if read["Ts"] else np.log1p(np.linspace(-0.3, 0.3, 13))
    dvs = np.log(np.linspace(0.8, 1.25, 5)) if read["vs"] else GRID_VS
    dtc = np.zeros(1) if read["Tc"] else np.log1p(GRID_TC)
    return [x0 + a * e[j_ts] + b * e[j_vs] + c * e[j_tc]
            for a in dts for b in dvs for c in dtc]


@keywords
def polish(run, x, feasible, *, free, horizons, step: float = 0.02,
           smallest: float = 1e-4):
    """Compass searches of the free parameters about ``x`` on growing horizons.

    The pattern is the free parameters' axes and the diagonals of each pair (to follow
    a valley: ``Ts`` and ``vs`` trade against each other at a breakaway), at ``step``
    (in ln of the positive parameters, of ``Tc`` at the top wheel speed for
    ``sigma2``), in one batch; the search moves to the best, else halves the step,
    down to ``smallest``; then again on the next horizon, from a quarter of ``step``.
    The Stribeck replays' cost is quadratic only within a few tenths of a percent of
    its least and rough beyond, the more so the longer the replay (an oscillation's
    phase drifts with every parameter), which a secant Jacobian of the same width does
    not follow; comparing costs does not need one, and a short horizon's least is
    within the next one's basin.

    Parameters
    ----------
    run : callable
        ``run(xs, horizon) -> list of residual vectors`` of the search vectors ``xs``
        over the first ``horizon`` s of the logs (None: all of them).
    x : ndarray
        The start.
    feasible : callable
        ``feasible(x) -> x`` within the law's bounds.
    free : sequence of int
        The indices of ``x`` searched.
    horizons : sequence
        The horizons, s, the last None (the whole logs).
    step, smallest : float
        The first and the smallest step.

    Returns
    -------
    ndarray
        The best search vector found on the whole logs.
    """
    x = np.array(x, dtype=float)
    e = np.eye(x.size)
    dirs = [s * e[i] for i in free for s in (-1.0, 1.0)]
    dirs += [(a * e[i] + b * e[j]) for m, i in enumerate(free) for j in free[m + 1:]
             for a in (-1.0, 1.0) for b in (-1.0, 1.0)]
    h = step
    for hz in horizons:
        r = run([x], hz)[0]
        best = float(r @ r)
        while h >= smallest:
            pts = [feasible(x + h * d) for d in dirs]
            costs = [float(r @ r) for r in run(pts, hz)]
            k = int(np.argmin(costs))
            if costs[k] < best:
                x, best = pts[k], costs[k]
            else:
                h /= 2.0
        h = step / 4.0
    return x
