"""The Stribeck and LuGre laws identified from an axis's own logs
(:mod:`toolkit.friction.laws`): their parameters fitted by replaying each log through the
axis's closed loop, as :mod:`toolkit.identification.fit` does for the Karnopp law.

The method
----------
The replays are those of :mod:`toolkit.identification.search` (the axis file's closed
loop, the logged rate command as input, the same start and weights), run by the
reference simulator with the law (:func:`toolkit.simulation.simulator.simulate`, which
runs LuGre with its reversals located, :mod:`toolkit.simulation.kernel_lugre`, and the
Stribeck law with its events located, :mod:`toolkit.simulation.kernel_stribeck`, at
:data:`REPLAY_STEP`). The
parameters fitted, all in the wheel coordinate and in total over the wheels:

- Stribeck: ``Ts``, ``Tc`` (N m), the Stribeck speed ``vs`` (rad/s of the wheels) and
  the viscous coefficient ``sigma2`` (N m s/rad); the exponent ``delta`` is kept at 2
  and the stick band ``vc`` at the axis file's (assumed);
- LuGre: the same and the bristle stiffness ``sigma0`` (N m/rad) and damping
  ``sigma1`` (N m s/rad).

The Stribeck search (``stage="curve"``, the default) is staged as a servo engineer
reads a Stribeck curve: ``Tc`` (and ``sigma2``, where it stands out) from the logs'
steady slides and ``Ts`` from their first breakaways, without simulation
(:mod:`toolkit.identification.stribeck_curve`); then a grid of ``Ts`` and ``vs`` about
them on the first ``horizon`` s, and compass searches of ``Ts``, ``Tc`` and ``vs`` on
horizons from half that, growing by 1.5, up to the whole logs (``sigma2`` held).

With ``stage="karnopp"``, and for LuGre, the search starts from the Karnopp fit's
``Ts`` and ``Tc``
(:func:`toolkit.identification.fit.identify`) and the law's assumed values of the
others (:func:`toolkit.friction.laws.stribeck_gbt_like`, :func:`lugre_gbt_like`, on the
axis file unless ``initial`` gives them), scans ``vs`` over two decades and ``Tc`` from
30 % below to 10 % above the Karnopp fit's (a Karnopp law fitted to Stribeck friction
puts its Coulomb level between the two levels) on the first ``horizon`` seconds, then
runs Levenberg-Marquardt searches (every parameter positive, ``Tc <= Ts``) with a
central-difference (secant) Jacobian of :data:`JACOBIAN_STEP` on horizons doubled up
to the whole logs: as for the Karnopp law, a long stick-slip replay's cost is too rough
to be searched from afar, and a short one's is not. The positive
parameters are searched in logarithm; ``sigma2`` as the viscous torque at the largest
wheel speed of the replays relative to ``Tc`` (the scale of its effect).

Uncertainty
-----------
- Jacobian: ``s^2 (J^T J)^-1`` with ``s^2`` the mean squared weighted residual per
  degree of freedom times the residuals' integrated autocorrelation time (in samples;
  1 for white residuals): the sample count the residuals are worth is the count over
  that time (an *effective* sample count), since a misfit that lasts a stick phase is
  one piece of evidence, not one per sample.
- Bootstrap over log segments: the linearised moving-block bootstrap of
  :mod:`toolkit.identification.fit` (``segments`` pieces a log, ``bootstrap``
  replicates).

The 95 % interval is ``1.96 max(Jacobian, bootstrap)`` about the value, in logarithm for
the positive parameters (in the viscous torque's scale for ``sigma2``, cut at 0).

Convergence: the fitted law is replayed at half the step too; where the replays move by
more than one noise level (rms of the weighted residuals' change), no parameter is
given a number and the note says why. The Stribeck law's replays at the step
boundaries converge slowly (its curve is read at the start of each step, an explicit
step on the negative damping of the curve): on the 45-m axis of the tests, logs made
at 0.125 ms with ``vs = 2e-4`` rad/s (events located) are missed by the replays of the
true law at 1, 0.5 and 0.25 ms by mean squared torque residuals of 1333, 1605 and 948
noise variances (a rate-step log); located, by 7.9, 1.07 and 1.03, hence the replays
at 0.5 ms; LuGre's, whose bristle step is implicit, by 1.01 at every step.

A fit whose replays still miss the logs by more than :data:`MISS_LIMIT` noise levels
(rms, the worst signal of any log) gives no number either: its search ended in a local
minimum of the stick-slip cost. On the tests' 45-m logs (rate steps of 0.2 to 1.6
mdeg/s and a breakaway test, made at 0.125 ms with the events located) the Stribeck
search, started from the Karnopp fit (``Ts`` 25 % above the truth), ends at ``Ts`` +21
%, ``Tc`` -20 %, ``vs`` -29 % and a misfit of 42 noise levels, where the true law's
replays miss the same logs by 1.04; a change of 15 to 20 % in ``vs`` or 5 % in ``Tc``
about the truth multiplies the cost by 280 to 450 on the first 4 s, too narrow a basin
for the search's grid.

A parameter is *not excited*, and given no number, when moving it by its whole value
(by ``Tc`` of viscous torque at the top speed for ``sigma2``) moves the weighted
residuals by less than one noise level (``|J_j| < 1``), or when the bootstrap cannot
place it (its standard error, in logarithm, above 1: the value unknown to a factor
e). The fit keeps the starting value for it, says so in :attr:`LawIdentification.notes`
and as an :class:`~toolkit.errors.IdentificationWarning`, and the interval and
correlations of the others are those of the fit without it.

Assumptions: the axis file is right about everything but the friction; ``delta = 2``;
the logs' noise is white (its level from the second differences,
:func:`toolkit.identification.search.noise_level`); the rate command is held between
samples.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.errors import IdentificationWarning
from toolkit.friction.laws import LuGre, Stribeck, lugre_gbt_like, stribeck_gbt_like
from toolkit.identification.search import autocorrelation_time, replays
from toolkit.identification.stribeck_curve import curve_start, polish, start_grid
from toolkit.identification.traces import plot_traces, residual_lines
from toolkit.simulation.engine import run_threaded
from toolkit.simulation.simulator import simulate

__all__ = ["LawIdentification", "identify_law", "LAW_PARAMETERS", "UNITS"]

#: the parameters fitted of each law, in the order of the fit
LAW_PARAMETERS = {"stribeck": ("Ts", "Tc", "vs", "sigma2"),
                  "lugre": ("Ts", "Tc", "vs", "sigma0", "sigma1", "sigma2")}
#: their units (wheel coordinate, total over the wheels)
UNITS = {"Ts": "N m", "Tc": "N m", "vs": "rad/s", "sigma0": "N m/rad",
         "sigma1": "N m s/rad", "sigma2": "N m s/rad"}

_Z95 = 1.959964
#: the laws' names in text
_NAMES = {"stribeck": "Stribeck", "lugre": "LuGre"}


@keywords
@dataclass(frozen=True, repr=False)
class LawIdentification(_summary.Summary):
    """A Stribeck or LuGre law identified from logs (:func:`identify_law`).

    Parameters
    ----------
    model, logs, kind, law, values, intervals, errors, correlation, identified
        The attributes of the same names.
    notes, residuals, traces, runs, dt, start, mu, a, levels
        The attributes of the same names.

    Attributes
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis the logs were replayed on.
    logs : tuple of AxisLog
    kind : str
        ``"stribeck"`` or ``"lugre"``.
    law : Stribeck or LuGre
        The identified law (the starting value of each parameter not identified).
    values : dict
        Each parameter of :data:`LAW_PARAMETERS` identified, SI (None: not excited).
    intervals : dict
        Their 95 % intervals ``(low, high)``, SI (None: not excited).
    errors : dict
        Per parameter: ``"jacobian"`` and ``"bootstrap"`` standard errors (in ln of the
        value; for ``sigma2`` relative to ``Tc`` at the top wheel speed) and ``"tau"``,
        the residuals' autocorrelation time in samples (None: not excited).
    correlation : dict
        ``(p, q) -> correlation`` of the estimates of every pair identified (Jacobian).
    identified : dict
        Whether each parameter is identified.
    notes : tuple of str
        What the fit has to say (a parameter not excited, a poor fit).
    residuals, traces : list of dict
        As :class:`toolkit.identification.fit.Identification`'s.
    runs : int
        Simulations run (the Karnopp start's not counted).
    dt : float
        The simulation step, s.
    start : str
        The initial state of the replays.
    mu, a : float or None
        ``Tc`` as a rolling-friction coefficient and ``Ts / Tc`` (None unless ``Tc`` and
        ``Ts`` are identified).
    levels : dict
        ``"mu"`` and ``"a"`` -> ``(value, (low, high), standard error in ln)``, their
        95 % intervals from the covariance (Jacobian or bootstrap, the larger) of ``Ts``
        and ``Tc`` (empty unless both are identified): the axis file's Karnopp levels.
    """

    model: object
    logs: tuple
    kind: str
    law: object
    values: dict
    intervals: dict
    errors: dict
    correlation: dict
    identified: dict
    notes: tuple = ()
    residuals: list = field(default_factory=list)
    traces: list = field(default_factory=list)
    runs: int = 0
    dt: float = math.nan
    start: str = "rest"
    mu: float | None = None
    a: float | None = None
    levels: dict = field(default_factory=dict)

    def _summary(self):
        rows = []
        for k in LAW_PARAMETERS[self.kind]:
            if self.identified[k]:
                lo, hi = self.intervals[k]
                rows.append((k, self.values[k], UNITS[k]))
                rows.append((f"{k} 95 % interval", f"{lo:.5g} - {hi:.5g}", UNITS[k]))
            else:
                rows.append((k, "not excited", ""))
        rows.append(("simulation step", self.dt, "ms"))
        rows.append(("logs", ", ".join(lg.name for lg in self.logs), ""))
        return (f"LawIdentification: {_NAMES[self.kind]} law of "
                f"{getattr(self.model, 'name', 'the axis')}", rows)

    def lines(self) -> list[str]:
        """The result as text lines, every number with its unit."""
        out = [f"{_NAMES[self.kind]} law (wheel coordinate, all wheels):"]
        for k in LAW_PARAMETERS[self.kind]:
            u = UNITS[k]
            if not self.identified[k]:
                if any(n.startswith("no parameter identified") for n in self.notes):
                    why = ("the search ended where the replays miss the logs"
                           if any("local minimum" in n for n in self.notes) else
                           "the replays do not converge in the step")
                    out.append(f"{k:6s} not identified (no number: {why}, see the note)")
                else:
                    out.append(f"{k:6s} not excited by the logs (no number; kept at "
                               f"{getattr(self.law, k):.4g} {u} in the replays)")
                continue
            lo, hi = self.intervals[k]
            e = self.errors[k]
            scale = "of Tc at top speed" if k == "sigma2" else "in ln"
            out.append(f"{k:6s} {self.values[k]:.6g} {u}  95 % interval {lo:.6g} - "
                       f"{hi:.6g} {u}  (standard error {e['jacobian']:.3g} Jacobian, "
                       f"{e['bootstrap']:.3g} bootstrap, {scale})")
        if self.levels:
            out.append("from Tc and Ts: " + "; ".join(
                f"{k} {v:.6g}  95 % interval {lo:.6g} - {hi:.6g}"
                for k, (v, (lo, hi), _) in self.levels.items()))
        pairs = [f"{p}-{q} {c:+.3f}" for (p, q), c in self.correlation.items()]
        if pairs:
            out.append("correlations: " + ", ".join(pairs))
        tau = max((e["tau"] for e in self.errors.values() if e), default=1.0)
        out.append(f"simulation step {self.dt * 1e3:.4g} ms, {self.runs} runs; residual "
                   f"autocorrelation time {tau:.3g} samples")
        out += residual_lines(self.logs, self.residuals)
        out += [f"note: {n}" for n in self.notes]
        return out

    def plot(self):
        """Measured against simulated traces, one panel per log and signal.

        Returns
        -------
        matplotlib.figure.Figure
        """
        law = _NAMES[self.kind]
        return plot_traces(self.logs, self.traces, label=f"simulated, identified {law} law",
                           title=f"{self.model.name}: identified {law} law against the logs")


class _Replayer:
    """Weighted residuals of candidate laws over the whole logs, on threads, each law
    run once."""

    def __init__(self, model, reps, kind, names, fixed, vref, workers):
        self.model, self.reps, self.kind, self.names = model, reps, kind, names
        self.fixed, self.vref, self.workers = fixed, vref, workers
        self.cache: dict = {}
        self.runs = 0

    def params(self, x) -> dict:
        """The law's parameters of the search vector ``x``."""
        p = dict(self.fixed)
        for name, xi in zip(self.names, x, strict=True):
            p[name] = xi if name == "sigma2" else math.exp(xi)
        if "sigma2" in self.names:
            p["sigma2"] = max(p["sigma2"], 0.0) * p["Tc"] / self.vref
        p["Ts"] = max(p["Ts"], p["Tc"])
        return p

    def law(self, x):
        p = self.params(x)
        if self.kind == "stribeck":
            return Stribeck(Tc=p["Tc"], Ts=p["Ts"], vs=p["vs"], sigma2=p["sigma2"],
                            vc=p["vc"])
        return LuGre(sigma0=p["sigma0"], sigma1=p["sigma1"], sigma2=p["sigma2"],
                     Tc=p["Tc"], Ts=p["Ts"], vs=p["vs"], vc=p["vc"])

    def samples(self, horizon):
        """Samples of each log within ``horizon`` s (None: all)."""
        return [r.log.t.size if horizon is None else
                max(2, min(r.log.t.size, int(round(horizon / r.log.dt)))) for r in self.reps]

    def run(self, xs, horizon=None, *, keep: bool = False):
        """The weighted residuals (and with ``keep`` the runs) of the search vectors
        ``xs`` over the first ``horizon`` s of every log (None: all of it)."""
        keys = [(tuple(np.round(x, 12)), horizon) for x in xs]
        ns = self.samples(horizon)
        todo = [i for i, k in enumerate(keys) if k not in self.cache or keep]
        jobs = [(i, r) for i in todo for r in range(len(self.reps))]
        out: dict = {}
        laws = {i: self.law(xs[i]) for i in todo}

        def work(indices):
            for j in indices:
                i, r = jobs[j]
                rep = self.reps[r]
                cmd = np.repeat(rep.log.rate_command[:ns[r]], rep.every)
                res = simulate(self.model.plant, laws[i], cmd.size * rep.dt, dt=rep.dt,
                               inputs={"rate": cmd}, x0=rep.x_rest + laws[i].Tc * rep.x_per_tc,
                               events=REPLAY_EVENTS.get(self.kind))
                out[j] = res

        if jobs:
            run_threaded(work, cases=len(jobs), workers=self.workers, compiled=self.runs > 0)
            self.runs += len(todo)
        for i in todo:
            per, kept = [], []
            for r, rep in enumerate(self.reps):
                res = out[jobs.index((i, r))]
                n = ns[r]
                per.append(np.concatenate([(np.asarray(res[s])[::rep.every][:n] - m[:n])
                                           / rep.sigma[s] for s, m in rep.measured.items()]))
                kept.append(res if keep else None)
            self.cache[keys[i]] = (np.concatenate(per), kept)
        return [self.cache[k] for k in keys]


#: the replays' simulation step of a law, s (None: the log's interval, at most
#: :data:`toolkit.identification.search.MAX_SIM_STEP`). The Stribeck law's replays
#: locate their events (second order in the step) at 0.5 ms: on the 45-m axis of the
#: tests its replays at 1 ms move by 2.6 torque-noise levels (rms) against a 0.0625 ms
#: run, at 0.5 ms by 0.20 (rate steps) and 0.35 (a breakaway test)
REPLAY_STEP = {"stribeck": 5e-4}
#: the replays' ``events`` option of :func:`toolkit.simulation.simulator.simulate`, per
#: law (None: the simulator's default for the law)
REPLAY_EVENTS = {"stribeck": True}

#: the growth of the staged Stribeck search's horizons from one compass search to the
#: next
GROWTH = 1.5

#: the starts of the Stribeck search (:func:`identify_law`'s ``stage``)
STAGES = ("curve", "karnopp")

#: the largest rms misfit of the fitted law's replays, in noise levels, above which a
#: law's fit gives no numbers: its search ended in a local minimum of the stick-slip
#: cost (the Stribeck law's, measured on the tests' 45-m logs at 42 noise levels with
#: the truth's replays at 1.04), where a value and an interval would not describe the
#: axis
MISS_LIMIT = {"stribeck": 3.0}
#: a fit of the right law that has converged misses its logs by about one noise level
#: (the true Stribeck law: 1.04 on the 45-m axis's simulated logs); above this the
#: Stribeck fit's note says its intervals may not hold the truth
CONVERGED_MISS = 1.25

#: central-difference step of the Jacobian, in ln of the positive parameters (of ``Tc``
#: at the top wheel speed for ``sigma2``): wide enough that the secant spans many of the
#: stick-slip replay's steps of cost (a step's shift of an event, about 1e-4 in ln)
JACOBIAN_STEP = 5e-3


def _steps(names) -> np.ndarray:
    return np.full(len(names), JACOBIAN_STEP)


#: the largest change of a trial step, in ln of a parameter (a trust region: the
#: replays' cost is not quadratic far from the fit)
MAX_STEP = 0.5


def _feasible(x, names) -> np.ndarray:
    """``x`` with ``sigma2 >= 0`` and ``Tc <= Ts``."""
    x = np.array(x, dtype=float)
    if "sigma2" in names:
        j = names.index("sigma2")
        x[j] = max(x[j], 0.0)
    its, itc = names.index("Ts"), names.index("Tc")
    x[itc] = min(x[itc], x[its])
    return x


def _levenberg_marquardt(rp, x, free, h, names, *, iterations, horizon=None):
    """A Levenberg-Marquardt search with the secant Jacobian: each trial step kept only
    where it lowers the sum of squares (the damping raised until one does, at most 8
    times), no component larger than :data:`MAX_STEP`, at most ``iterations``
    Jacobians."""
    lam = 1e-3
    r = rp.run([x], horizon)[0][0]
    ssr = float(r @ r)
    for _ in range(iterations):
        r, J = _jacobian(rp, x, free, h, horizon)
        H, g = J.T @ J, J.T @ r
        d = np.diag(H).copy()
        d[d <= 0] = 1.0
        moved = False
        for _ in range(8):
            step = -np.linalg.lstsq(H + lam * np.diag(d), g, rcond=None)[0]
            step *= min(1.0, MAX_STEP / max(float(np.max(np.abs(step))), 1e-300))
            trial = _feasible(x + step, names)
            rt = rp.run([trial], horizon)[0][0]
            if float(rt @ rt) < ssr:
                x, ssr, moved = trial, float(rt @ rt), True
                lam = max(lam / 4.0, 1e-9)
                break
            lam *= 8.0
        if not moved or np.max(np.abs(step)) < 1e-5:
            break
    return x


def _jacobian(rp, x, free, h, horizon=None):
    pts = [x]
    for j in free:
        e = np.zeros(x.size)
        e[j] = h[j]
        pts += [x + e, x - e]
    res = [r for r, _ in rp.run(pts, horizon)]
    cols = [(res[1 + 2 * k] - res[2 + 2 * k]) / (2 * h[j]) for k, j in enumerate(free)]
    return res[0], (np.column_stack(cols) if cols else np.zeros((res[0].size, 0)))


def _check_initial(kind, initial) -> None:
    allowed = set(LAW_PARAMETERS[kind])
    if initial is not None and not isinstance(initial, dict):
        raise check.ParameterTypeError(
            "initial", f"initial must be a dict of parameter -> value, got "
                       f"{type(initial).__name__}")
    for k in initial or {}:
        if k not in allowed:
            raise check.ParameterError(
                "initial", f"initial: {k!r} is not a parameter of the {kind} law; allowed: "
                           f"{sorted(allowed)!r}")


def _start(model, kind, karnopp, initial):
    if kind == "stribeck":
        base = stribeck_gbt_like(model)
        p = {"vs": base.vs, "sigma2": 0.0}
    else:
        base = lugre_gbt_like(model)
        p = {"vs": base.vs, "sigma2": 0.0, "sigma0": base.sigma0, "sigma1": base.sigma1}
    p.update({"Ts": karnopp.Ts, "Tc": karnopp.Tc, "vc": model.friction.vc})
    for k, v in (initial or {}).items():
        if k not in p or k == "vc":
            raise check.ParameterError(
                "initial", f"initial: {k!r} is not a parameter of the {kind} law; allowed: "
                           f"{sorted(set(LAW_PARAMETERS[kind]))!r}")
        p[k] = check.nonnegative(f"initial[{k!r}]", v) if k == "sigma2" else \
            check.positive(f"initial[{k!r}]", v)
    return p


def _fit(rp, x0, names, logs, horizon, max_evaluations, grid=None):
    """The search of :func:`identify_law` on growing horizons; ``(x, steps, free)``."""
    # a grid on the first horizon, the best kept (default: vs over two decades and Tc
    # from 30 % below to 10 % above the Karnopp fit's, Ts and the rest held); then
    # Levenberg-Marquardt on horizons doubled up to the whole logs
    j_vs, j_tc = names.index("vs"), names.index("Tc")
    longest = max(lg.duration for lg in logs)
    hz = min(horizon, longest)
    if grid is None:
        grid = [x0 + np.eye(x0.size)[j_vs] * dv + np.eye(x0.size)[j_tc] * dc
                for dv in np.log(10.0) * np.linspace(-1, 1, 9)
                for dc in np.linspace(-0.3, 0.1, 9)]
    costs = [float(r @ r) for r, _ in rp.run(grid, hz)]
    x = _feasible(grid[int(np.argmin(costs))], names)
    h = _steps(names)
    free = list(range(x.size))
    while True:
        full = hz >= longest
        x = _levenberg_marquardt(rp, x, free, h, names, horizon=None if full else hz,
                                 iterations=max_evaluations if full else 4)
        if full:
            break
        hz = min(2.0 * hz, longest)
    return x, h, free


def _staged(model, rp, reps, p0, names, logs, *, horizon, start):
    """The staged Stribeck search of :func:`identify_law`: the curve read off the logs
    (:func:`toolkit.identification.stribeck_curve.curve_start`), a grid about it on the
    first ``horizon`` s, then compass searches on horizons from half that growing by 1.5
    up to the whole logs (``sigma2`` held at the curve's: the replays' oscillations trade it
    against ``Tc``, the steady slides do not); ``(x, steps, free)``."""
    curve = curve_start(model, reps, p0, breakaway=start == "rest")
    p = dict(p0, **curve.values)
    x0 = np.array([p[k] * rp.vref / p["Tc"] if k == "sigma2" else math.log(p[k])
                   for k in names])
    longest = max(lg.duration for lg in logs)
    hz = min(horizon, longest)
    grid = [_feasible(g, names) for g in start_grid(x0, names, curve.read)]
    costs = [float(r @ r) for r, _ in rp.run(grid, hz)]
    x = grid[int(np.argmin(costs))]
    # the compass from half the grid's horizon: on the tests' 45-m logs, from the grid's
    # best, it ends 1.08 noise variances from its logs on the first 2 s, 5.4 on 4 s
    hz /= 2.0
    horizons = []
    while hz < longest:
        horizons.append(hz)
        hz *= GROWTH
    free = [j for j, k in enumerate(names) if k != "sigma2"]
    x = polish(lambda xs, t: [r for r, _ in rp.run(xs, t)], x,
               lambda v: _feasible(v, names), free=free, horizons=[*horizons, None])
    return x, _steps(names), list(range(x.size))


def _errors(rp, x, free, h, reps, *, segments, bootstrap, seed):
    """The Jacobian, the excited parameters and their standard errors (Jacobian with the
    effective sample count, and a bootstrap over log segments) of :func:`identify_law`."""
    from toolkit.identification.fit import _blocks, _bootstrap  # same floor

    r, J = _jacobian(rp, x, free, h)
    norms = np.linalg.norm(J, axis=0)
    excited = [bool(norms[j] >= 1.0) for j in free]
    tau = autocorrelation_time(r, reps)
    blocks = _blocks(reps, segments)
    cov = boot = se_j = se_b = None
    rng = np.random.default_rng(seed)
    # drop what is not excited, then what the bootstrap cannot place, and refit errors
    for _ in range(x.size):
        sel = [j for j in free if excited[j]]
        if not sel:
            break
        Js = J[:, sel]
        s2 = float(r @ r) / max(r.size - len(sel), 1)  # per degree of freedom
        cov = tau * s2 * np.linalg.pinv(Js.T @ Js)  # the effective sample count n / tau
        boot = _bootstrap(Js, r, blocks, bootstrap, rng)
        se_b = np.std(boot, axis=0)
        se_j = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        bad = [sel[k] for k in range(len(sel)) if max(se_j[k], se_b[k]) > 1.0
               and rp.names[sel[k]] != "sigma2"]
        if not bad:
            break
        for j in bad:
            excited[j] = False
    sel = [j for j in free if excited[j]]
    return r, J, norms, sel, tau, cov, boot, se_j, se_b


def _levels(model, params, identified, sel, names, cov, boot, se_j, se_b) -> dict:
    """The axis file's ``mu`` and ``a`` from the fitted Tc and Ts, with their 95 %
    intervals and standard errors; {} when either is not identified."""
    levels = {}
    if identified["Tc"] and identified["Ts"]:
        rn = model.value("wheel_radius") * model.normal_force
        mu, a = params["Tc"] / rn, params["Ts"] / params["Tc"]
        its, itc = sel.index(names.index("Ts")), sel.index(names.index("Tc"))
        d = np.zeros(len(sel))
        d[its], d[itc] = 1.0, -1.0  # ln a = ln Ts - ln Tc
        se_a = max(math.sqrt(max(float(d @ cov @ d), 0.0)), float(np.std(boot @ d)))
        se_mu = max(se_j[itc], se_b[itc])
        levels = {"mu": (mu, (mu * math.exp(-_Z95 * se_mu), mu * math.exp(_Z95 * se_mu)),
                         float(se_mu)),
                  "a": (a, (max(a * math.exp(-_Z95 * se_a), 1.0), a * math.exp(_Z95 * se_a)),
                        float(se_a))}
    return levels


def _correlation(cov, sel, names) -> dict:
    """The correlation of each pair of identified parameters, from their covariance."""
    corr = {}
    if sel:
        d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
        c = cov / np.outer(d, d)
        for a_ in range(len(sel)):
            for b_ in range(a_ + 1, len(sel)):
                corr[(names[sel[a_]], names[sel[b_]])] = float(c[a_, b_])
    return corr


@keywords
def identify_law(model, logs, *, law: str = "stribeck", start: str = "rest",
                 karnopp=None, initial: dict | None = None, horizon: float = 4.0,
                 bootstrap: int = 200,
                 segments: int = 8, seed: int = 0, max_evaluations: int = 15,
                 workers: int = 2, stage: str = "curve") -> LawIdentification:
    """Identify the parameters of a Stribeck or LuGre law of ``model`` from its logs.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (an axis file's model); everything but its friction is taken as right.
    logs : sequence of AxisLog
        The logs (:func:`toolkit.identification.logs.read_log`).
    law : {"stribeck", "lugre"}
        The law fitted.
    start : {"rest", "steady"}
        The state at each log's first sample (:func:`toolkit.identification.search.replays`).
    karnopp : toolkit.identification.fit.Identification, optional
        A Karnopp fit of the same logs whose ``Ts`` and ``Tc`` start the search (default:
        one is made, without the repeat at half the step).
    initial : dict, optional
        Starting values of the law's other parameters, SI (default: those of
        :func:`toolkit.friction.laws.stribeck_gbt_like` or ``lugre_gbt_like`` on the axis
        file, assumed).
    horizon : float
        The first search horizon, s (> 0): long enough for a few breakaways.
    bootstrap : int
        Bootstrap replicates (>= 20).
    segments : int
        Pieces each log is cut into for the bootstrap (>= 2).
    seed : int
        Seed of the bootstrap's resampling.
    max_evaluations : int
        Jacobians of the Levenberg-Marquardt search, at most (>= 1).
    workers : int
        Threads running the simulations.
    stage : {"curve", "karnopp"}
        The Stribeck search's start: the curve read off the logs' steady slides and
        breakaways (:mod:`toolkit.identification.stribeck_curve`), or the Karnopp fit's
        torques and the assumed others (the LuGre search always starts there).

    Returns
    -------
    LawIdentification

    Raises
    ------
    ParameterError
        No logs, a bad option, an ``initial`` that is not a parameter of the law.
    """
    from toolkit.identification.fit import identify  # same floor

    check.choice("law", law, tuple(LAW_PARAMETERS)), check.choice("stage", stage, STAGES)
    logs = tuple(logs) if isinstance(logs, list | tuple) else (logs,)
    if not logs:
        raise check.ParameterError("logs", "logs: at least one log is needed")
    bootstrap = check.integer("bootstrap", bootstrap, minimum=20)
    segments = check.integer("segments", segments, minimum=2)
    horizon = check.positive("horizon", horizon)
    max_evaluations = check.integer("max_evaluations", max_evaluations, minimum=1)
    _check_initial(law, initial)
    if karnopp is None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentificationWarning)
            karnopp = identify(model, logs, start=start, step_check=False, basins=False,
                               bootstrap=20, workers=workers)
    names = LAW_PARAMETERS[law]
    p0 = _start(model, law, karnopp, initial)
    reps = replays(model, logs, start=start, dt=REPLAY_STEP.get(law))
    vmax = max(float(np.max(np.abs(np.asarray(res.velocity))))
               for res in _karnopp_runs(model, reps, karnopp))
    vref = max(vmax, 10.0 * p0["vc"])
    fixed = {"vc": p0["vc"]}
    rp = _Replayer(model, reps, law, names, fixed, vref, workers)
    x0 = np.array([p0[k] * vref / p0["Tc"] if k == "sigma2" else math.log(p0[k])
                   for k in names])
    x, h, free = (_staged(model, rp, reps, p0, names, logs, horizon=horizon, start=start)
                  if law == "stribeck" and stage == "curve" else
                  _fit(rp, x0, names, logs, horizon, max_evaluations))
    # the replays at half the step: a fit whose replays move by more than the noise
    # when the step is halved describes the simulator's step, not the axis
    half = _Replayer(model, replays(model, logs, start=start, dt=reps[0].dt / 2), law,
                     names, fixed, vref, workers)
    moved = float(np.sqrt(np.mean((rp.run([x])[0][0] - half.run([x])[0][0]) ** 2)))
    rp.runs += half.runs
    if moved > 1.0:
        return _unconverged(model, logs, law, rp, x, reps, moved, start)
    r, J, norms, sel, tau, cov, boot, se_j, se_b = _errors(
        rp, x, free, h, reps, segments=segments, bootstrap=bootstrap, seed=seed)
    notes: list[str] = []
    params = rp.params(x)
    values, intervals, errors, identified = {}, {}, {}, {}
    for j, k in enumerate(names):
        identified[k] = j in sel
        if j not in sel:
            values[k] = intervals[k] = errors[k] = None
            why = ("it does not change the replays by a noise level"
                   if norms[j] < 1.0 else "the log segments do not agree on it "
                                          "(bootstrap standard error above a factor e)")
            notes.append(f"{k} not excited by the logs: {why}; no value given (kept at "
                         f"{params[k]:.4g} {UNITS[k]} in the replays)")
            continue
        m = sel.index(j)
        se = max(se_j[m], se_b[m])
        if k == "sigma2":
            unit = params["Tc"] / vref
            val = params["sigma2"]
            lo, hi = max(val - _Z95 * se * unit, 0.0), val + _Z95 * se * unit
        else:
            val = params[k]
            lo, hi = val * math.exp(-_Z95 * se), val * math.exp(_Z95 * se)
        values[k], intervals[k] = val, (lo, hi)
        errors[k] = {"jacobian": float(se_j[m]), "bootstrap": float(se_b[m]), "tau": tau}
    corr = _correlation(cov, sel, names)
    residuals, traces = _traces(rp, x, reps)
    missed = _misfit_notes(logs, residuals, notes)
    if law in MISS_LIMIT and missed > MISS_LIMIT[law]:
        return _unconverged(model, logs, law, rp, x, reps, missed, start, why="missed")
    _warn_notes(law, missed, notes)
    levels = _levels(model, params, identified, sel, names, cov, boot, se_j, se_b)
    return LawIdentification(model=model, logs=logs, kind=law, law=rp.law(x), values=values,
                             levels=levels, intervals=intervals, errors=errors,
                             correlation=corr,
                             identified=identified, notes=tuple(notes), residuals=residuals,
                             traces=traces, runs=rp.runs, dt=reps[0].dt, start=start,
                             mu=levels["mu"][0] if levels else None,
                             a=levels["a"][0] if levels else None)


def _warn_notes(law: str, missed: float, notes: list) -> None:
    """Append the note of a fit that ended short of the least cost (see
    :data:`CONVERGED_MISS`), then warn each note (to the caller of ``identify_law``)."""
    if law in MISS_LIMIT and missed > CONVERGED_MISS:
        notes.append(f"the fit misses its logs by {missed:.3g} noise levels (rms), more than "
                     f"the {CONVERGED_MISS:g} a converged fit of the right law stays within: "
                     "the search ended short of the least cost, and the intervals, those of a "
                     "quadratic cost about the point found, may not hold the true values "
                     "(read the values as good to about 0.5 %, vs to 3 %, as measured on "
                     "simulated logs)")
    for n in notes:
        warnings.warn(n, IdentificationWarning, stacklevel=3)


def _misfit_notes(logs, residuals, notes) -> float:
    """Append a note for each log the fitted law misses by more than 3 noise levels;
    return the worst misfit (rms, in noise levels)."""
    worst_all = 0.0
    for lg, res in zip(logs, residuals, strict=True):
        worst = max(v["rms"] / v["noise"] for v in res.values())
        worst_all = max(worst_all, worst)
        if worst > 3.0:
            notes.append(f"{lg.name}: the identified law misses the log by {worst:.3g} noise "
                         f"levels (rms); check the axis file's servo and the log's start")
    return worst_all


def _traces(rp, x, reps):
    _, runs = rp.run([x], keep=True)[0]
    residuals, traces = [], []
    for rep, res in zip(reps, runs, strict=True):
        sims = rep.traces(res)
        residuals.append({s: {"rms": float(np.sqrt(np.mean((sims[s] - m) ** 2))),
                              "noise": rep.sigma[s]} for s, m in rep.measured.items()})
        traces.append({s: (m, sims[s]) for s, m in rep.measured.items()})
    return residuals, traces


def _unconverged(model, logs, kind, rp, x, reps, moved, start,
                 why="step") -> LawIdentification:
    """The result of a fit whose replays do not converge in the step (``why="step"``)
    or whose search ended where its replays miss the logs (``"missed"``): no values."""
    names = LAW_PARAMETERS[kind]
    if why == "step":
        note = (f"no parameter identified: the replays of the {kind} law at "
                f"{reps[0].dt * 1e3:.4g} ms move by {moved:.3g} noise levels (rms) when the "
                f"step is halved, so a fit would describe the simulation step, not the axis")
    else:
        note = (f"no parameter identified: the search for the {kind} law ended where its "
                f"replays miss the logs by {moved:.3g} noise levels (rms), a local minimum "
                f"of the stick-slip cost, so its values and intervals would not describe "
                f"the axis")
    warnings.warn(note, IdentificationWarning, stacklevel=3)
    residuals, traces = _traces(rp, x, reps)
    none = dict.fromkeys(names)
    return LawIdentification(model=model, logs=logs, kind=kind, law=rp.law(x),
                             values=dict(none), intervals=dict(none), errors=dict(none),
                             correlation={}, identified=dict.fromkeys(names, False),
                             notes=(note,), residuals=residuals, traces=traces,
                             runs=rp.runs, dt=reps[0].dt, start=start)


def _karnopp_runs(model, reps, karnopp):
    """The Karnopp fit's replays (for the top wheel speed, the scale of ``sigma2``)."""
    from toolkit.friction.karnopp import Karnopp

    lw = Karnopp(Tc=karnopp.Tc, Ts=max(karnopp.Ts, karnopp.Tc), vc=model.friction.vc)
    out = []
    for rep in reps:
        cmd = np.repeat(rep.log.rate_command, rep.every)
        out.append(simulate(model.plant, lw, cmd.size * rep.dt, dt=rep.dt,
                            inputs={"rate": cmd}, x0=rep.x_rest + lw.Tc * rep.x_per_tc))
    return out
