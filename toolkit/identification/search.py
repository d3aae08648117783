"""The simulation side of an identification: each log replayed through the axis's
closed loop (the reference simulator, the logged rate command as its input) for a set of
candidate friction laws, the weighted residuals, and the searches that move the law.

Parameters of the search are ``theta = (ln Ts, ln Tc)``, the total stiction and
Coulomb torques at the wheels (wheel coordinate, N m): stick-slip constrains ``Ts``
through the breakaways and ``Tc`` through the sliding, so the two are nearly independent,
where ``mu`` and ``a = Ts / Tc`` are strongly correlated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp
from toolkit.identification.logs import AxisLog
from toolkit.simulation.batch import simulate_batch

__all__ = ["Replay", "replays", "noise_level", "autocorrelation_time", "MAX_SIM_STEP"]

#: the longest simulation step of a replay, s: the toolkit's converged step without
#: dither (:func:`toolkit.simulation.steps.resolving_step`); a log sampled more slowly
#: is simulated at an integer fraction of its interval
MAX_SIM_STEP = 1e-3


@keywords
def noise_level(x: np.ndarray) -> float:
    """The white-noise level of a sampled signal, from its second differences.

    ``x[i+1] - 2 x[i] + x[i-1]`` of white noise of standard deviation ``s`` has
    variance ``6 s^2``, and of a signal smooth over three samples almost nothing; the
    median absolute value (robust to the kinks of stick-slip) gives ``s``. A signal
    without noise gets a floor of 1e-6 of its range (1 where the range is 0).

    Parameters
    ----------
    x : ndarray
        The samples, SI.

    Returns
    -------
    float
        The standard deviation of the noise, in the signal's unit.
    """
    d2 = x[2:] - 2.0 * x[1:-1] + x[:-2]
    s = float(np.median(np.abs(d2))) / 0.6745 / math.sqrt(6.0)
    floor = 1e-6 * float(np.ptp(x)) or 1.0
    return max(s, floor)


@keywords
@dataclass(frozen=True, repr=False)
class Replay:
    """One log as the fit replays it: the command at the simulation step, the measured
    signals at the log's samples and their noise levels.

    Parameters
    ----------
    log, dt, every, command, measured, sigma, x_rest, x_per_tc
        The attributes of the same names.

    Attributes
    ----------
    log : AxisLog
    dt : float
        The simulation step, s (the log's interval or an integer fraction of it).
    every : int
        Simulation steps per log sample.
    command : ndarray
        The rate command held over each simulation step, rad/s.
    measured : dict of str -> ndarray
        The signals compared, SI.
    sigma : dict of str -> float
        Their noise levels (:func:`noise_level`), the weights of the residuals.
    x_rest, x_per_tc : ndarray
        The initial state is ``x_rest + Tc x_per_tc`` (zeros for a start from rest).
    """

    log: AxisLog
    dt: float
    every: int
    command: np.ndarray
    measured: dict
    sigma: dict
    x_rest: np.ndarray
    x_per_tc: np.ndarray

    def traces(self, result, *, every: int | None = None) -> dict:
        """The simulated signals at the log's samples, SI, by name.

        Parameters
        ----------
        result : toolkit.simulation.simulator.SimulationResult
            A run of the replay.
        every : int, optional
            Simulation steps per log sample of the run (default :attr:`every`; twice
            that for a run at half the step).
        """
        k = self.every if every is None else every
        return {s: np.asarray(result[s])[::k] for s in self.measured}


@keywords
def replays(model, logs, *, start: str = "rest", dt: float | None = None) -> list[Replay]:
    """The replays of ``logs`` on ``model``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (its plant; its friction law is what the fit replaces).
    logs : sequence of AxisLog
        The logs.
    start : {"rest", "steady"}
        The state at each log's first sample: at rest on the command, every state zero
        (a track or a breakaway test started from standstill), or sliding steadily at
        the first commanded rate (a log cut from a steady track).
    dt : float, optional
        The simulation step, s (default the log's interval, divided until it is at
        most :data:`MAX_SIM_STEP`).

    Returns
    -------
    list of Replay
    """
    check.choice("start", start, ("rest", "steady"))
    pm = model.plant_matrices
    out = []
    for log in logs:
        if not isinstance(log, AxisLog):
            raise check.ParameterTypeError("logs", f"logs must be AxisLog objects "
                                                   f"(read_log), got {type(log).__name__}")
        limit = MAX_SIM_STEP if dt is None else check.positive("dt", dt)
        every = max(1, math.ceil(log.dt / limit - 1e-9))
        step = log.dt / every
        measured = {s: x for s, x in log.signals.items() if s in pm.outputs}
        sigma = {s: noise_level(x) for s, x in measured.items()}
        x_rest = np.zeros(pm.n)
        x_tc = np.zeros(pm.n)
        if start == "steady":
            r0 = float(log.rate_command[0])
            B = pm.B[:, [pm.friction, *pm.exogenous]]
            x_rest = np.linalg.solve(pm.A, -B[:, 1] * r0)
            x_tc = np.linalg.solve(pm.A, B[:, 0] * math.copysign(1.0, r0))
        out.append(Replay(log=log, dt=step, every=every,
                          command=np.repeat(log.rate_command, every), measured=measured,
                          sigma=sigma, x_rest=x_rest, x_per_tc=x_tc))
    return out


def law(theta, vc: float) -> Karnopp:
    """The Karnopp law of ``theta = (ln Ts, ln Tc)`` (Ts raised to Tc if below it)."""
    ts, tc = math.exp(theta[0]), math.exp(theta[1])
    return Karnopp(Tc=tc, Ts=max(ts, tc), vc=vc)


class Evaluator:
    """Residuals of candidate laws over a horizon, the runs batched on threads and each
    (law, horizon, step) computed once."""

    def __init__(self, model, reps: list[Replay], *, workers: int = 2):
        self.model, self.reps, self.workers = model, reps, workers
        self.vc = model.friction.vc
        self.cache: dict = {}
        self.runs = 0

    def samples(self, horizon: float | None) -> list[int]:
        """Samples of each log within ``horizon`` s (None: all)."""
        return [r.log.t.size if horizon is None else
                max(2, min(r.log.t.size, int(round(horizon / r.log.dt)))) for r in self.reps]

    def run(self, thetas, horizon: float | None, *, half: bool = False, keep: bool = False):
        """The residual vectors (and with ``keep`` the runs) of ``thetas``."""
        keys = [(tuple(np.round(th, 12)), horizon, half) for th in thetas]
        todo = [i for i, k in enumerate(keys) if k not in self.cache or keep]
        if todo:
            ns = self.samples(horizon)
            per_case = [[] for _ in todo]
            runs_kept = [[] for _ in todo]
            for rep, n in zip(self.reps, ns, strict=True):
                every = rep.every * (2 if half else 1)
                cmd = np.repeat(rep.log.rate_command, every)[:n * every]
                cases = []
                for i in todo:
                    lw = law(thetas[i], self.vc)
                    cases.append({"friction": lw, "inputs": {"rate": cmd},
                                  "x0": rep.x_rest + lw.Tc * rep.x_per_tc})
                results = simulate_batch(self.model.plant, cases, n * every * (
                    rep.dt / (2 if half else 1)), dt=rep.dt / (2 if half else 1),
                    workers=self.workers)
                self.runs += len(cases)
                for j, res in enumerate(results):
                    per_case[j].append(_residuals(rep, res, n, every))
                    if keep:
                        runs_kept[j].append(res)
            for j, i in enumerate(todo):
                self.cache[keys[i]] = (np.concatenate(per_case[j]), runs_kept[j])
        return [self.cache[k] for k in keys]

    def cost(self, thetas, horizon, *, half: bool = False) -> np.ndarray:
        """The mean squared weighted residual of each of ``thetas``."""
        return np.array([float(np.mean(r ** 2)) for r, _ in self.run(thetas, horizon,
                                                                       half=half)])


def _residuals(rep: Replay, res, n: int, every: int) -> np.ndarray:
    parts = [(np.asarray(res[s])[::every][:n] - m[:n]) / rep.sigma[s]
             for s, m in rep.measured.items()]
    return np.concatenate(parts)


@keywords
def autocorrelation_time(r, reps, *, horizon: int = 200) -> float:
    """The integrated autocorrelation time of weighted residuals, in samples.

    ``1 + 2 sum rho_k`` over the lags k up to the first non-positive autocorrelation
    (at most ``horizon``), the autocorrelation pooled over the logs' signals: 1 for
    white residuals, and the factor by which correlated residuals are worth fewer
    samples (the effective sample count is the count over it).

    Parameters
    ----------
    r : ndarray
        The weighted residuals of the replays, concatenated as
        :meth:`Evaluator.run` gives them (per log, per signal, every sample).
    reps : sequence of Replay
        The replays.
    horizon : int
        The largest lag, samples.

    Returns
    -------
    float
        At least 1.
    """
    num = np.zeros(horizon + 1)
    den = 0.0
    k0 = 0
    for rep in reps:
        n = rep.log.t.size
        for _ in rep.measured:
            x = r[k0:k0 + n] - np.mean(r[k0:k0 + n])
            k0 += n
            m = min(horizon, n - 1)
            f = np.fft.rfft(x, 2 * n)
            ac = np.fft.irfft(f * np.conj(f))[:m + 1]
            num[:m + 1] += ac
            den += ac[0]
    rho = num / den if den > 0 else np.zeros_like(num)
    tau = 1.0
    for k in range(1, horizon + 1):
        if rho[k] <= 0:
            break
        tau += 2.0 * rho[k]
    return float(tau)


def grid_start(ev: Evaluator, theta0, free, horizon) -> np.ndarray:
    """The best point of a coarse grid about ``theta0`` over the first ``horizon`` s:
    ln Ts within +-8 % in 0.5 % steps, ln Tc within +-40 % in 5 % steps (Tc <= Ts); and
    the spread of the grid's costs (0: the horizon does not tell the laws apart)."""
    axes = [np.linspace(-0.08, 0.08, 33) if free[0] else [0.0],
            np.linspace(-0.4, 0.4, 17) if free[1] else [0.0]]
    pts = [np.array(theta0) + [a, b] for a in axes[0] for b in axes[1]]
    pts = [p for p in pts if p[1] <= p[0] + 1e-12] or [np.array(theta0)]
    costs = ev.cost(pts, horizon)
    return pts[int(np.argmin(costs))], float(np.ptp(costs))


def compass(ev: Evaluator, theta, free, horizon, *, step: float = 0.01,
            smallest: float = 2e-5, half: bool = False) -> tuple[np.ndarray, float]:
    """A compass search of the free parameters about ``theta``: the 3 x 3 pattern (the
    8 neighbours at ``step`` in ln, diagonals included to follow a valley) in one
    batch; move to the best, else halve the step, down to ``smallest``. The cost of a
    stick-slip replay is piecewise constant on the scale of a step's shift of an event,
    which defeats gradients; comparing costs does not need them."""
    theta = np.array(theta, dtype=float)
    best = float(ev.cost([theta], horizon, half=half)[0])
    dirs = [np.array([i, j], dtype=float) for i in (-1, 0, 1) for j in (-1, 0, 1)
            if (i, j) != (0, 0) and (free[0] or i == 0) and (free[1] or j == 0)]
    while step >= smallest and dirs:
        pts = [theta + step * d for d in dirs]
        pts = [p for p in pts if p[1] <= p[0] + 1e-12]
        if not pts:
            break
        costs = ev.cost(pts, horizon, half=half)
        k = int(np.argmin(costs))
        if costs[k] < best:
            theta, best = pts[k], float(costs[k])
        else:
            step /= 2.0
    return theta, best
