"""Friction identified from an axis's own logs: the Karnopp law's ``mu`` and ``a``
fitted by replaying each log through the axis's closed loop.

The method
----------
Each log's rate command drives the closed loop of the axis file (the reference
simulator, :mod:`toolkit.simulation.simulator`; every parameter but the friction as the
file gives it), from the log's first sample (``start``: at rest on the command, every
state zero, or sliding steadily), and the simulated ``encoder_error`` and
``pinion_torque`` are compared with the logged ones, sample by sample, each weighted by
its noise level (:func:`toolkit.identification.search.noise_level`). The parameters
moved are the total stiction and Coulomb torques at the wheels, ``Ts`` and ``Tc``
(searched in logarithm); ``mu = Tc / (wheel_radius moving_mass gravity)`` and
``a = Ts / Tc`` (paper eq. 2-3) are reported.

A stick-slip replay's cost is sharp and, on the scale of one step's shift of an event,
piecewise constant: over a long log a 0.1 % change of ``Ts`` moves hundreds of
breakaways. The search therefore grows its horizon: a grid over the first ``horizon``
seconds (``Ts`` within +-8 % of the breakaway torque read off the log's peak pinion
torque, ``Tc`` within +-40 % of the file's), then a compass search (cost comparisons
only) on horizons doubled up to the whole logs, and a Levenberg-Marquardt least-squares
step (``scipy.optimize.least_squares``) from its result with the secant Jacobian.

Uncertainty
-----------
- Jacobian: ``s^2 (J^T J)^-1`` with the secant Jacobian (central differences of
  ``jacobian_step`` in ln) and ``s^2`` the mean squared weighted residual per degree of
  freedom times the residuals' integrated autocorrelation time in samples
  (:func:`toolkit.identification.search.autocorrelation_time`; 1 for white residuals):
  the residuals are worth the effective sample count, the count over that time. The
  likelihood-ratio bound below uses the same ``s^2``.
- Bootstrap over log segments: each log cut into ``segments`` consecutive pieces,
  resampled with replacement ``bootstrap`` times; each replicate is one Gauss-Newton
  step from the fit with the pieces weighted by their counts (a linearised moving-block
  bootstrap, which keeps the residuals' correlation within a piece).
- Step: with ``step_check`` the search is repeated at half the simulation step (with
  ``basins``, by the basin search's grid and compass descents at the half step, about
  the fit at the full step); the fit at the half step is the one reported and the
  shift between the two estimates the error of the simulator's first-order resolution
  of the stick-slip events (an estimate that can fall short: see Limits below).
- Likelihood ratio: along each torque, the other held, the smallest change whose rise
  of the sum of squares reaches 3.84 times the residual variance (the chi-square of one
  degree of freedom at 95 %); it holds where the cost is a staircase.
- Resolution: a stick-slip event is resolved to one simulation step, so a breakaway
  resolves the stiction only to the torque the load adds in one step, and the cost is
  a staircase on that scale (its minimum is found only to it). The resolution is
  measured on the fitted replays: the median, over their breakaways, of the change of
  the applied torque over the last stuck step, relative to ``Ts``; it is added to every
  half-width (0 for logs without a breakaway, whose replays are smooth). With noise as
  small as the test logs', the statistical terms alone are smaller than it.

- Basins: the cost of a stick-slip replay is not only a staircase but rippled, with
  basins a few event resolutions apart whose depths differ by many times the noise
  (on the 70-m axis of the tests, along a line of 1e-3 in ln Tc, five basins with
  mean squared residuals from 1.07 to 1.25 and ridges up to 2.4 between them). A
  local search stays in its basin: a fit that ends one or two basins from the deepest
  lands 0.1 % off, outside the statistical terms. The search therefore ends with a
  grid of the neighbouring basins (:data:`BASIN_GRID`) and descends the lowest; the
  offset of the second deepest minimum found from the deepest is the *basin spacing*,
  the scale to which the replays at this step place the torques (the truth's basin
  at a finer step can be the neighbour), and it is added to the half-width.

The 95 % interval of each parameter is, in logarithm around the value,
``max(1.96 max(Jacobian, bootstrap), likelihood-ratio bound) + |step shift| +
resolution + basin spacing``.

A parameter is *not identified*, and given no value, when the logs do not excite it:
its Jacobian column is zero (the stiction never acts in a log without a stick phase) or
so small that changing the parameter by its whole value moves the weighted residuals by
less than one noise level (``|J_j| < 1``). The fit then keeps the axis file's value for
it and says so in :attr:`Identification.notes` (and as an
:class:`~toolkit.errors.IdentificationWarning`). A fit whose rms residual on some log
exceeds 3 times that log's noise level is noted the same way: the axis file's servo or
the log's start is then likely wrong, and the intervals mean little.

Assumptions: the axis file is right about everything but the friction; the friction is
the Karnopp law (its band ``vc`` kept); the logs' noise is white on the scale of three
samples; the rate command is held between samples.

Limits: the interval describes the replays at the fit's step and the basins searched
(+-4 grid spacings of 2.5e-4 in ln about the first fit); a first fit farther from the
deepest basin than that is not corrected. docs/guide/identify.md ("Limits") gives the
coverage measured on two axes.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.errors import IdentificationWarning
from toolkit.identification.search import (
    Evaluator,
    autocorrelation_time,
    compass,
    grid_start,
    replays,
)
from toolkit.identification.traces import plot_traces, residual_lines

__all__ = ["Identification", "identify", "PARAMETERS"]

#: the parameters identified (axis-file names)
PARAMETERS = ("mu", "a")

_Z95 = 1.959964


def summary_rows(result, names, *, unit: str, torques: tuple) -> list:
    """The rows of an identification's summary: each fitted parameter with its 95 %
    interval (or "not identified"), the friction torques, the step, the logs and the
    number of simulations.

    Parameters
    ----------
    result : Identification or toolkit.identification.servo_fit.ServoIdentification
        The fit (its ``identified``, ``values``, ``intervals``, torques, ``dt``,
        ``logs`` and ``runs``).
    names : sequence of str
        The fitted parameters, in order.
    unit : str
        Their unit in the summary ("1" for a dimensionless one).
    torques : tuple of str
        The torque attributes shown ("Tc", "Ts"), all wheels, N m.

    Returns
    -------
    list of tuple
        ``(label, value, unit)`` rows for :class:`toolkit.core.summary.Summary`.
    """
    shown = "" if unit == "1" else f" {unit}"
    rows = []
    for k in names:
        if result.identified[k]:
            lo, hi = result.intervals[k]
            rows.append((k, result.values[k], unit))
            rows.append((f"{k} 95 % interval", f"{lo:.5g} - {hi:.5g}{shown}", ""))
        else:
            rows.append((k, "not identified", ""))
    rows.extend((f"{t}, all wheels", getattr(result, t), "N m") for t in torques)
    rows.append(("simulation step", result.dt, "ms"))
    rows.append(("logs", ", ".join(lg.name for lg in result.logs), ""))
    rows.append(("simulations", result.runs, ""))
    return rows


@keywords
@dataclass(frozen=True, repr=False)
class Identification(_summary.Summary):
    """The friction identified from logs (:func:`identify`).

    Parameters
    ----------
    model, logs, values, intervals, errors, correlation, identified, notes
        The attributes of the same names.
    residuals, traces, Ts, Tc, runs, dt, start
        The attributes of the same names.

    Attributes
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis the logs were replayed on (its friction the file's, not the fit's).
    logs : tuple of AxisLog
    values : dict
        ``mu`` and ``a`` identified (None: not identified).
    intervals : dict
        Their 95 % intervals ``(low, high)`` (None: not identified).
    errors : dict
        Per parameter: ``"jacobian"``, ``"bootstrap"`` (standard errors, relative),
        ``"ratio"`` (the likelihood-ratio bound), ``"step"`` (relative shift at half the
        step), ``"resolution"`` (the event resolution) and ``"basins"`` (the spacing of
        the cost's basins), the terms of the interval (module docstring).
    correlation : float or None
        The correlation of the estimates of ``mu`` and ``a`` (Jacobian), None unless
        both are identified.
    identified : dict
        Whether each parameter is identified.
    notes : tuple of str
        What the fit has to say (a parameter not excited, a poor fit).
    residuals : list of dict
        Per log, per signal: ``rms`` (simulated minus measured, SI) and ``noise`` (the
        log's noise level, SI).
    traces : list of dict
        Per log, per signal: ``(measured, simulated)`` arrays at the log's samples.
    Ts, Tc : float
        The identified total stiction and Coulomb torques at the wheels, N m.
    runs : int
        Simulations run.
    dt : float
        The simulation step of the reported fit, s (the first log's).
    start : str
        The initial state of the replays.
    """

    model: object
    logs: tuple
    values: dict
    intervals: dict
    errors: dict
    correlation: float | None
    identified: dict
    notes: tuple = ()
    residuals: list = field(default_factory=list)
    traces: list = field(default_factory=list)
    Ts: float = math.nan
    Tc: float = math.nan
    runs: int = 0
    dt: float = math.nan
    start: str = "rest"

    def _summary(self):
        return (f"Identification of {getattr(self.model, 'name', 'the axis')}",
                summary_rows(self, PARAMETERS, unit="1", torques=("Tc", "Ts")))

    def lines(self) -> list[str]:
        """The result as text lines, every number with its unit."""
        out = []
        for k in PARAMETERS:
            if not self.identified[k]:
                out.append(f"{k:3s} not identified (kept from the axis file: "
                           f"{self.model.value(k):.6g})")
                continue
            e = self.errors[k]
            lo, hi = self.intervals[k]
            out.append(f"{k:3s} {self.values[k]:.6g}  95 % interval {lo:.6g} - {hi:.6g}  "
                       f"(standard error {100 * e['jacobian']:.3g} % Jacobian, "
                       f"{100 * e['bootstrap']:.3g} % bootstrap; likelihood-ratio bound "
                       f"{100 * e['ratio']:.3g} %; step shift {100 * e['step']:.3g} %; "
                       f"event resolution {100 * e['resolution']:.3g} %; basin spacing "
                       f"{100 * e['basins']:.3g} %)")
        if self.correlation is not None:
            out.append(f"correlation of mu and a: {self.correlation:+.3f}")
        out.append(f"Tc {self.Tc:.6g} N m, Ts {self.Ts:.6g} N m (all wheels, wheel "
                   f"coordinate); simulation step {self.dt * 1e3:.4g} ms, {self.runs} runs")
        out += residual_lines(self.logs, self.residuals)
        out += [f"note: {n}" for n in self.notes]
        return out

    def plot(self):
        """Measured against simulated traces, one panel per log and signal.

        Returns
        -------
        matplotlib.figure.Figure
        """
        return plot_traces(self.logs, self.traces, label="simulated, identified law",
                           title=f"{self.model.name}: identified friction against the logs")


def _breakaway_guess(model, reps) -> float:
    """Total stiction torque read off the logs: the drives times the largest pinion
    torque, averaged over 20 samples against the noise (the model's Ts without one)."""
    peaks = []
    for rep in reps:
        if "pinion_torque" in rep.measured:
            x = np.abs(rep.measured["pinion_torque"])
            w = min(20, x.size)
            peaks.append(float(np.max(np.convolve(x, np.ones(w) / w, "valid"))))
    return model.drives * max(peaks) if peaks else model.friction.Ts


def _jacobian(ev, theta, free, h, half):
    """Central-difference (secant) Jacobian of the free parameters, and the residuals."""
    pts = [theta]
    for j in range(2):
        if free[j]:
            e = np.zeros(2)
            e[j] = h
            pts += [theta + e, theta - e]
    res = [r for r, _ in ev.run(pts, None, half=half)]
    cols, k = [], 1
    for j in range(2):
        if free[j]:
            cols.append((res[k] - res[k + 1]) / (2 * h))
            k += 2
    return res[0], np.column_stack(cols) if cols else np.zeros((res[0].size, 0))


def _excited(ev, theta, h=0.05) -> list[bool]:
    """Whether each parameter changes the replays: Ts 5 % up or down, Tc 5 % down or up
    (a change that would put Tc above Ts is left out) moves the noise-weighted residuals
    by at least :data:`EXCITED` in norm. A smaller change is rounding (the simulator's
    located events put a parameter that never acts into the last bits of a run), not
    information."""
    moves = ([[h, 0.0], [-h, 0.0]], [[0.0, -h], [0.0, h]])
    pts = [theta] + [theta + m for ms in moves for m in ms]
    res = [r for r, _ in ev.run(pts, None)]
    ok = [p[1] <= p[0] + 1e-12 for p in pts]

    def moved(k):
        return ok[k] and float(np.linalg.norm(res[k] - res[0])) >= EXCITED

    return [bool(moved(1) or moved(2)), bool(moved(3) or moved(4))]


#: the least change of the noise-weighted residuals (their norm, in noise levels) that a
#: 5 % change of a parameter must make for the logs to excite it
EXCITED = 1e-2


def _polish(ev, theta, free, h, half):
    """One Levenberg-Marquardt least-squares step from ``theta`` with the secant
    Jacobian; kept only where it lowers the cost."""
    idx = [j for j in range(2) if free[j]]

    def full(x):
        th = np.array(theta, dtype=float)
        th[idx] = x
        return th

    sol = least_squares(lambda x: ev.run([full(x)], None, half=half)[0][0], theta[idx],
                        jac=lambda x: _jacobian(ev, full(x), free, h, half)[1],
                        method="lm", max_nfev=4)
    new = full(sol.x)
    if ev.cost([new], None, half=half)[0] < ev.cost([theta], None, half=half)[0]:
        return new
    return np.array(theta, dtype=float)


#: the basin search: a square grid of (2 k + 1)^2 points ``spacing`` apart in ln Ts and
#: ln Tc about the fit, then compass searches from the ``best`` lowest of them
BASIN_GRID = {"k": 4, "spacing": 2.5e-4, "best": 3}


def _basins(ev, theta, free, half):
    """The deepest minimum among the basins about ``theta``, and the basins' spacing.

    A stick-slip replay's cost is rippled on the scale of a step's shift of an event (a
    few 1e-4 in ln of a torque, of depth many times the noise), so that a local search
    stays in the basin it starts in; the grid of :data:`BASIN_GRID` samples the
    neighbouring ones and compass searches descend the lowest. The spacing, per
    torque, is the offset of the second deepest distinct minimum from the deepest (0
    if they all agree): the replays at this step place the torques only to about it."""
    k, g = BASIN_GRID["k"], BASIN_GRID["spacing"]
    ax = [np.arange(-k, k + 1) * g if free[j] else np.zeros(1) for j in range(2)]
    pts = [np.asarray(theta) + [a, b] for a in ax[0] for b in ax[1]]
    pts = [p for p in pts if p[1] <= p[0] + 1e-12]
    costs = ev.cost(pts, None, half=half)
    found = [(float(ev.cost([theta], None, half=half)[0]), np.array(theta, dtype=float))]
    for i in np.argsort(costs)[:BASIN_GRID["best"]]:
        th, c = compass(ev, pts[i], free, None, step=g / 2, smallest=2e-5, half=half)
        found.append((c, th))
    found.sort(key=lambda f: f[0])
    best = found[0][1]
    others = [th for _, th in found[1:] if np.max(np.abs(th - best)) > 2e-5]
    spacing = np.abs(others[0] - best) if others else np.zeros(2)
    return best, spacing


def _search(ev, theta0, free, horizon, longest):
    """Grid on the first horizon (doubled until the grid's costs differ), then compass
    searches on doubling horizons (to 1e-4 in ln, the whole logs' to 2e-5)."""
    h = min(horizon, longest)
    theta, spread = grid_start(ev, theta0, free, h)
    while spread < 1e-3 and h < longest:  # no breakaway yet: a longer first horizon
        h = min(2.0 * h, longest)
        theta, spread = grid_start(ev, theta0, free, h)
    first = h
    while True:
        full = h >= longest
        # a horizon short of the whole logs only starts the next one's search (whose
        # step starts at 1e-3 again): it is searched to 1e-4
        theta, _ = compass(ev, theta, free, None if full else h,
                           step=0.004 if h <= first else 0.001,
                           smallest=2e-5 if full else 1e-4)
        if full:
            return theta
        h *= 2.0


#: the changes in ln of the torques the likelihood-ratio bound tries, smallest first
_LR_STEPS = (2e-5, 5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2)
#: chi-square of one degree of freedom at 95 %
_CHI2_95 = 3.841459


def _ratio_bounds(ev, theta, free, half, s2) -> np.ndarray:
    """Half-widths in ln Ts and ln Tc of the likelihood-ratio 95 % bound, the other
    torque held: the smallest change either way whose rise of the sum of squares, per
    ``s2``, reaches 3.84. Unlike the Jacobian's, it holds on the staircase cost of a
    stick-slip replay (whose flat steps it includes)."""
    base = ev.run([theta], None, half=half)[0][0]
    ssr0 = float(base @ base)
    out = np.full(2, np.inf)
    for j in range(2):
        if not free[j]:
            continue
        for pair in range(0, len(_LR_STEPS), 2):  # two changes a batch, smallest first
            ds = _LR_STEPS[pair:pair + 2]
            pts = [theta + sgn * d * np.eye(2)[j] for d in ds for sgn in (1, -1)]
            pts = [p if p[1] <= p[0] else theta for p in pts]  # Tc above Ts: not a law
            res = [r for r, _ in ev.run(pts, None, half=half)]
            hit = [d for k, d in enumerate(ds)
                   if min((float(r @ r) - ssr0) / s2 for r in res[2 * k:2 * k + 2])
                   >= _CHI2_95]
            if hit:
                out[j] = hit[0]
                break
    return out


def _bootstrap(J, r, blocks, count, rng) -> np.ndarray:
    """Linearised moving-block bootstrap: one Gauss-Newton step per replicate."""
    K = int(blocks.max()) + 1
    G = np.zeros((K, J.shape[1], J.shape[1]))
    g = np.zeros((K, J.shape[1]))
    for b in range(K):
        sel = blocks == b
        G[b] = J[sel].T @ J[sel]
        g[b] = J[sel].T @ r[sel]
    out = np.empty((count, J.shape[1]))
    for i in range(count):
        c = rng.multinomial(K, np.full(K, 1.0 / K)).astype(float)
        # least squares: a replicate whose pieces hold no breakaway leaves Ts free
        out[i] = -np.linalg.lstsq(np.tensordot(c, G, 1), c @ g, rcond=None)[0]
    return out


def _blocks(reps, segments: int) -> np.ndarray:
    """The segment of every weighted residual (a log's signals share its segments)."""
    ids, base = [], 0
    for rep in reps:
        n = rep.log.t.size
        seg = np.minimum((np.arange(n) * segments) // n, segments - 1) + base
        ids += [seg] * len(rep.measured)
        base += segments
    return np.concatenate(ids)


@keywords
def identify(model, logs, *, start: str = "rest", horizon: float = 4.0,
             step_check: bool = True, bootstrap: int = 200, segments: int = 8,
             jacobian_step: float = 2e-4, resolution: float | None = None, seed: int = 0,
             basins: bool = True, workers: int = 2) -> Identification:
    """Identify the friction ``mu`` and ``a`` of ``model`` from logs of the axis.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (an axis file's model); everything but its friction is taken as right.
    logs : sequence of AxisLog
        The logs (:func:`toolkit.identification.logs.read_log`).
    start : {"rest", "steady"}
        The state at each log's first sample (:func:`toolkit.identification.search.replays`).
    horizon : float
        The first search horizon, s (> 0): long enough for a few breakaways.
    step_check : bool
        Repeat the search at half the simulation step and report that fit, with the
        shift as the step's share of the interval (with ``basins``, the basin search
        is that repeat).
    bootstrap : int
        Bootstrap replicates (>= 20).
    segments : int
        Pieces each log is cut into for the bootstrap (>= 2).
    jacobian_step : float
        Central-difference step of the Jacobian, in ln of the torques (> 0).
    resolution : float, optional
        The relative difference the replays resolve, added to each half-width (>= 0;
        default: measured on the fitted replays, see the module docstring).
    seed : int
        Seed of the bootstrap's resampling.
    basins : bool
        Search the neighbouring basins of the cost at the reported step
        (:data:`BASIN_GRID`) and keep the deepest minimum found.
    workers : int
        Threads running the simulations.

    Returns
    -------
    Identification

    Raises
    ------
    ParameterError
        No logs, a log that is not an :class:`AxisLog`, a bad option.
    """
    logs = tuple(logs) if isinstance(logs, list | tuple) else (logs,)
    if not logs:
        raise check.ParameterError("logs", "logs: at least one log is needed")
    check.positive("horizon", horizon)
    check.positive("jacobian_step", jacobian_step)
    if resolution is not None:
        resolution = check.nonnegative("resolution", resolution)
    bootstrap = check.integer("bootstrap", bootstrap, minimum=20)
    segments = check.integer("segments", segments, minimum=2)
    reps = replays(model, logs, start=start)
    if not any(rep.measured for rep in reps):
        raise check.ParameterError("logs", "logs: none has encoder_error (or encoder_angle) "
                                           "or pinion_torque to compare with")
    ev = Evaluator(model, reps, workers=workers)
    Tc0 = model.friction.Tc
    Ts0 = max(_breakaway_guess(model, reps), Tc0)
    theta0 = np.log([Ts0, Tc0])
    free = _excited(ev, theta0)
    longest = max(lg.duration for lg in logs)
    theta = _search(ev, theta0, free, horizon, longest)
    theta_step = theta
    if step_check and not basins:  # with basins, their compass searches descend at half
        theta, _ = compass(ev, theta, free, None, step=5e-4, half=True)
    spacing = np.zeros(2)
    if basins:
        theta, spacing = _basins(ev, theta, free, step_check)
    theta = _polish(ev, theta, free, jacobian_step, step_check) if any(free) else theta
    r, J = _jacobian(ev, theta, free, jacobian_step, step_check)
    return _result(model, logs, reps, ev, theta, theta_step if step_check else theta,
                   free, r, J, bootstrap=bootstrap, segments=segments, seed=seed,
                   start=start, half=step_check, resolution=resolution, spacing=spacing)


def _derived(cov2) -> np.ndarray:
    """Covariance of (ln mu, ln a) from that of (ln Ts, ln Tc)."""
    A = np.array([[0.0, 1.0], [1.0, -1.0]])
    return A @ cov2 @ A.T


def _result(model, logs, reps, ev, theta, theta_step, free, r, J, *, bootstrap, segments,
            seed, start, half, resolution, spacing) -> Identification:
    idx = [j for j in range(2) if free[j]]
    norms = np.zeros(2)
    norms[idx] = np.linalg.norm(J, axis=0)
    ident_t = [bool(free[j] and norms[j] >= 1.0) for j in range(2)]  # Ts, Tc
    keep = [k for k, j in enumerate(idx) if ident_t[j]]
    J = J[:, keep]
    sel = [j for j in range(2) if ident_t[j]]
    cov = np.zeros((2, 2))
    boot = np.zeros((bootstrap, 2))
    s2 = 1.0
    if sel:
        dof = max(r.size - len(sel), 1)
        tau = autocorrelation_time(r, reps)  # the effective sample count is n / tau
        s2 = tau * float(r @ r) / dof
        cov[np.ix_(sel, sel)] = s2 * np.linalg.pinv(J.T @ J)
        rng = np.random.default_rng(seed)
        boot[:, sel] = _bootstrap(J, r, _blocks(reps, segments), bootstrap, rng)
    residuals, traces, runs = _fit_traces(ev, theta, reps, half)
    if resolution is None:
        resolution = _event_resolution(runs, math.exp(theta[0]))
    lr = _ratio_bounds(ev, theta, ident_t, half, s2) if sel else np.full(2, np.inf)
    lr_d = np.array([lr[1], lr[0] + lr[1]])  # ln mu = ln Tc, ln a = ln Ts - ln Tc
    cov_d = _derived(cov)
    boot_d = boot @ np.array([[0.0, 1.0], [1.0, -1.0]]).T
    shift = np.asarray(theta) - np.asarray(theta_step)
    shift_d = np.array([shift[1], shift[0] - shift[1]])
    spacing_d = np.array([spacing[1], spacing[0] + spacing[1]])  # the bound of a difference
    Ts, Tc = math.exp(theta[0]), math.exp(theta[1])
    rn = model.value("wheel_radius") * model.normal_force
    point = {"mu": Tc / rn, "a": max(Ts / Tc, 1.0)}
    identified = {"mu": ident_t[1], "a": ident_t[0] and ident_t[1]}
    values, intervals, errors, notes = {}, {}, {}, []
    for i, k in enumerate(PARAMETERS):
        if not identified[k]:
            values[k] = intervals[k] = None
            errors[k] = None
            why = ("the logs have no stick phase, so the stiction never acts"
                   if k == "a" and not ident_t[0] else "the logs do not excite it")
            notes.append(f"{k} not identified: {why}; the axis file's value "
                         f"{model.value(k):.6g} is kept")
            continue
        se_j, se_b = math.sqrt(cov_d[i, i]), float(np.std(boot_d[:, i]))
        half_w = (max(_Z95 * max(se_j, se_b), lr_d[i]) + abs(shift_d[i]) + resolution
                  + spacing_d[i])
        if k == "a" and not (math.isfinite(half_w) and max(se_j, se_b) <= 1.0):
            # the stiction acts on too little of the logs (e.g. only the first breakaway
            # of a log that starts at rest): no number rather than 1 to infinity
            identified[k] = False
            values[k] = intervals[k] = errors[k] = None
            notes.append(f"{k} not identified: the logs barely excite it (standard error "
                         f"{100 * max(se_j, se_b):.3g} %, above a factor e), so the "
                         f"stiction acts too little in them; the axis file's value "
                         f"{model.value(k):.6g} is kept")
            continue
        lo = point[k] * math.exp(-half_w)
        hi = point[k] * math.exp(half_w)
        if k == "a":
            lo = max(lo, 1.0)
        values[k], intervals[k] = point[k], (lo, hi)
        errors[k] = {"jacobian": se_j, "bootstrap": se_b, "ratio": float(lr_d[i]),
                     "step": float(abs(shift_d[i])), "resolution": float(resolution),
                     "basins": float(spacing_d[i])}
    corr = None
    if identified["mu"] and identified["a"] and cov_d[0, 0] > 0 and cov_d[1, 1] > 0:
        corr = float(cov_d[0, 1] / math.sqrt(cov_d[0, 0] * cov_d[1, 1]))
    for lg, res in zip(logs, residuals, strict=True):
        worst = max(v["rms"] / v["noise"] for v in res.values())
        if worst > 3.0:
            notes.append(f"{lg.name}: the identified law misses the log by {worst:.3g} noise "
                         f"levels (rms); check the axis file's servo and the log's start")
    for n in notes:
        warnings.warn(n, IdentificationWarning, stacklevel=3)
    return Identification(model=model, logs=logs, values=values, intervals=intervals,
                          errors=errors, correlation=corr, identified=identified,
                          notes=tuple(notes), residuals=residuals, traces=traces, Ts=Ts,
                          Tc=Tc, runs=ev.runs, dt=reps[0].dt / (2 if half else 1),
                          start=start)


def _fit_traces(ev, theta, reps, half):
    """Per log: the rms residual and noise of each signal, and the traces."""
    _, runs = ev.run([theta], None, half=half, keep=True)[0]
    residuals, traces = [], []
    for rep, res in zip(reps, runs, strict=True):
        every = rep.every * (2 if half else 1)
        sims = rep.traces(res, every=every)
        residuals.append({s: {"rms": float(np.sqrt(np.mean((sims[s] - m) ** 2))),
                              "noise": rep.sigma[s]} for s, m in rep.measured.items()})
        traces.append({s: (m, sims[s]) for s, m in rep.measured.items()})
    return residuals, traces, runs


def _event_resolution(runs, Ts: float) -> float:
    """The median change of the applied torque over the last stuck step before each
    breakaway of the runs, relative to ``Ts`` (0 without a breakaway)."""
    steps = []
    for res in runs:
        stuck = np.asarray(res.stuck, dtype=bool)
        applied = np.asarray(res.applied)
        i = np.flatnonzero(stuck[1:-1] & ~stuck[2:]) + 1  # the last stuck step
        i = i[i >= 1]
        i = i[stuck[i - 1]]  # stuck over the step before too
        steps.append(np.abs(applied[i] - applied[i - 1]))
    steps = np.concatenate(steps) if steps else np.zeros(0)
    return float(np.median(steps)) / Ts if steps.size else 0.0
