"""The servo's gains or bandwidths identified from an axis's own logs, beside its
friction: the axis file's loop corners (``rate_bandwidth``, ``rate_integral``,
``position_bandwidth``, ``position_integral``) fitted by replaying each log through
the closed loop of the axis with the candidate values.

The method
----------
Each candidate is the axis file with the fitted parameters replaced
(:meth:`~toolkit.models.telescope.TelescopeModel.with_values`: the plant is rebuilt,
so every candidate is its own simulation), driven by the log's rate command from the
log's first sample (``start`` as in :func:`toolkit.identification.search.replays`),
and compared with the logged ``encoder_error`` and ``pinion_torque`` sample by sample,
each weighted by its noise level (:func:`toolkit.identification.search.noise_level`).
The parameters moved are the logarithms of the servo parameters named and of the
Coulomb torque ``Tc`` at the wheels; the stiction ratio ``a = Ts / Tc`` is held at the
starting friction's (``Ts`` moves with ``Tc``). A sliding replay is smooth in these
parameters, so a Levenberg-Marquardt least-squares search
(``scipy.optimize.least_squares``) with the central-difference Jacobian finds the
fit; logs that slide (rate steps above the stick-slip rate, ``start="steady"``)
are the ones to fit a servo on. The friction of a stick-slip log is fitted by
:func:`toolkit.identification.fit.identify`, whose search handles its staircase
cost; ``dither identify --fit`` runs that fit again on the axis with the servo
identified here.

Uncertainty
-----------
As the friction fit's (:mod:`toolkit.identification.fit`): the Jacobian's ``s^2
(J^T J)^-1`` with ``s^2`` the mean squared weighted residual per degree of freedom
times the residuals' integrated autocorrelation time in samples, and a linearised
moving-block bootstrap over log segments; with ``step_check`` the search is repeated
at half the simulation step, the half-step fit reported and the shift added. The 95 %
interval of each parameter is, in logarithm around the value, ``1.96 max(Jacobian,
bootstrap) + |step shift|``.

A parameter is *not identified*, and given no value, when the logs do not excite it:
changing it by its whole value moves the weighted residuals by less than one noise
level (its Jacobian column's norm below 1). The axis file's value is then kept and
the fit says so in :attr:`ServoIdentification.notes`.

Assumptions: the axis file is right about everything but the parameters fitted and
the Coulomb torque; the friction is the Karnopp law with the starting friction's
stiction ratio and band ``vc``; the logs' noise is white on the scale of three samples;
the rate command is held between samples.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp
from toolkit.identification.fit import _blocks, _bootstrap, summary_rows
from toolkit.identification.search import _residuals, autocorrelation_time, replays
from toolkit.identification.traces import plot_traces, residual_lines
from toolkit.simulation.batch import simulate_batch

__all__ = ["ServoIdentification", "identify_servo", "SERVO_PARAMETERS", "parse_servo_names"]

#: the axis-file parameters the servo fit can move (all in Hz)
SERVO_PARAMETERS = ("rate_bandwidth", "rate_integral", "position_bandwidth",
                    "position_integral")

_Z95 = 1.959964


@keywords
def parse_servo_names(text: str) -> tuple[str, ...]:
    """The servo parameters named in a comma-separated list.

    Parameters
    ----------
    text : str
        E.g. ``"position_bandwidth,rate_integral"``.

    Returns
    -------
    tuple of str
        The names, each once, in the order given.

    Raises
    ------
    ParameterError
        An empty list or a name not in :data:`SERVO_PARAMETERS`.
    """
    names = [s.strip() for s in str(text).split(",") if s.strip()]
    if not names:
        raise check.ParameterError("fit", f"fit: name at least one of "
                                          f"{', '.join(SERVO_PARAMETERS)}, got {text!r}")
    for n in names:
        if n not in SERVO_PARAMETERS:
            raise check.ParameterError("fit", f"fit: {n!r} is not a servo parameter the "
                                              f"fit can move; allowed: "
                                              f"{', '.join(SERVO_PARAMETERS)}")
    return tuple(dict.fromkeys(names))


@keywords
@dataclass(frozen=True, repr=False)
class ServoIdentification(_summary.Summary):
    """The servo parameters identified from logs (:func:`identify_servo`).

    Parameters
    ----------
    model, logs, parameters, values, intervals, errors, correlation, identified
        The attributes of the same names.
    notes, residuals, traces, Tc, Ts, runs, dt, start
        The attributes of the same names.

    Attributes
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis the logs were replayed on, with its file's servo.
    logs : tuple of AxisLog
    parameters : tuple of str
        The servo parameters fitted (axis-file names).
    values : dict
        Each parameter identified, Hz (None: not identified).
    intervals : dict
        Their 95 % intervals ``(low, high)``, Hz (None: not identified).
    errors : dict
        Per parameter: ``"jacobian"``, ``"bootstrap"`` (standard errors, relative) and
        ``"step"`` (relative shift at half the step), the terms of the interval.
    correlation : dict
        ``(p, q) -> float``: the correlations of the identified parameters' estimates
        (Jacobian), ``Tc`` included.
    identified : dict
        Whether each parameter is identified.
    notes : tuple of str
        What the fit has to say (a parameter not excited, a poor fit).
    residuals : list of dict
        Per log, per signal: ``rms`` and ``noise``, SI.
    traces : list of dict
        Per log, per signal: ``(measured, simulated)`` arrays at the log's samples.
    Tc, Ts : float
        The Coulomb and stiction torques of the fit, at the wheels, N m.
    runs : int
        Simulations run.
    dt : float
        The simulation step of the reported fit, s (the first log's).
    start : str
        The initial state of the replays.
    """

    model: object
    logs: tuple
    parameters: tuple
    values: dict
    intervals: dict
    errors: dict
    correlation: dict
    identified: dict
    notes: tuple = ()
    residuals: list = field(default_factory=list)
    traces: list = field(default_factory=list)
    Tc: float = math.nan
    Ts: float = math.nan
    runs: int = 0
    dt: float = math.nan
    start: str = "rest"

    def _summary(self):
        return (f"ServoIdentification: the servo of {getattr(self.model, 'name', 'the axis')}",
                summary_rows(self, self.parameters, unit="Hz", torques=("Tc",)))

    def lines(self) -> list[str]:
        """The result as text lines, every number with its unit."""
        out = []
        for k in self.parameters:
            if not self.identified[k]:
                out.append(f"{k} not identified (kept from the axis file: "
                           f"{self.model.value(k):.6g} Hz)")
                continue
            e = self.errors[k]
            lo, hi = self.intervals[k]
            out.append(f"{k} {self.values[k]:.6g} Hz  95 % interval {lo:.6g} - {hi:.6g} Hz"
                       f"  (standard error {100 * e['jacobian']:.3g} % Jacobian, "
                       f"{100 * e['bootstrap']:.3g} % bootstrap; step shift "
                       f"{100 * e['step']:.3g} %)")
        for (p, q), c in self.correlation.items():
            out.append(f"correlation of {p} and {q}: {c:+.3f}")
        out.append(f"Tc {self.Tc:.6g} N m, Ts {self.Ts:.6g} N m (all wheels, wheel "
                   f"coordinate; a held) in the servo fit; simulation step "
                   f"{self.dt * 1e3:.4g} ms, {self.runs} runs")
        out += residual_lines(self.logs, self.residuals)
        out += [f"note: {n}" for n in self.notes]
        return out

    def fitted_model(self):
        """The axis with the identified servo values (the file's where not identified).

        Returns
        -------
        toolkit.models.telescope.TelescopeModel
        """
        vals = {k: v for k, v in self.values.items() if v is not None}
        return self.model.with_values(**vals) if vals else self.model

    def plot(self):
        """Measured against simulated traces, one panel per log and signal.

        Returns
        -------
        matplotlib.figure.Figure
        """
        return plot_traces(self.logs, self.traces, label="simulated, identified servo",
                           title=f"{self.model.name}: identified servo against the logs")


class _Replayer:
    """Weighted residuals of candidates ``x = (ln servo values..., ln Tc)``, each a
    rebuilt axis, on threads; each (candidate, step) computed once."""

    def __init__(self, model, logs, names, *, start, ratio, vc, workers):
        self.model, self.logs, self.names, self.start = model, logs, names, start
        self.ratio, self.vc, self.workers = ratio, vc, workers
        self.reps = replays(model, logs, start=start)  # the noise levels, once
        self.cache: dict = {}
        self.runs = 0

    def _one(self, x, half):
        m = self.model.with_values(**{n: math.exp(v) for n, v in zip(self.names, x[:-1],
                                                                      strict=True)})
        tc = math.exp(x[-1])
        law = Karnopp(Tc=tc, Ts=self.ratio * tc, vc=self.vc)
        parts, runs = [], []
        for rep, own in zip(self.reps, replays(m, self.logs, start=self.start), strict=True):
            k = 2 if half else 1
            every, dt = rep.every * k, rep.dt / k
            n = rep.log.t.size
            cmd = np.repeat(rep.log.rate_command, every)
            res = simulate_batch(m.plant, [{"friction": law, "inputs": {"rate": cmd},
                                            "x0": own.x_rest + tc * own.x_per_tc}],
                                 n * every * dt, dt=dt, workers=1)[0]
            parts.append(_residuals(rep, res, n, every))
            runs.append(res)
        return np.concatenate(parts), runs

    def run(self, xs, *, half=False, keep=False):
        """The residual vectors (and with ``keep`` the runs) of the candidates ``xs``."""
        keys = [(tuple(np.round(x, 12)), half) for x in xs]
        todo = [i for i, k in enumerate(keys) if k not in self.cache or keep]
        if todo:
            with ThreadPoolExecutor(max_workers=max(1, min(self.workers, len(todo)))) as ex:
                outs = list(ex.map(lambda i: self._one(np.asarray(xs[i]), half), todo))
            self.runs += len(todo) * len(self.reps)
            for i, out in zip(todo, outs, strict=True):
                self.cache[keys[i]] = out
        return [self.cache[k] for k in keys]


def _jac(rp, x, h, half):
    """Central-difference Jacobian in the log parameters, and the residuals at ``x``."""
    pts = [x]
    for j in range(x.size):
        e = np.zeros(x.size)
        e[j] = h
        pts += [x + e, x - e]
    res = [r for r, _ in rp.run(pts, half=half)]
    J = np.column_stack([(res[2 * j + 1] - res[2 * j + 2]) / (2 * h) for j in range(x.size)])
    return res[0], J


def _lm(rp, x0, free, h, half):
    """Levenberg-Marquardt on the free coordinates of ``x0``."""
    idx = np.flatnonzero(free)

    def full(z):
        x = np.array(x0, dtype=float)
        x[idx] = z
        return x

    sol = least_squares(lambda z: rp.run([full(z)], half=half)[0][0], x0[idx],
                        jac=lambda z: _jac(rp, full(z), h, half)[1][:, idx],
                        method="lm", xtol=1e-7, ftol=1e-10, max_nfev=40)
    return full(sol.x)


@keywords
def identify_servo(model, logs, *, parameters, friction=None, start: str = "rest",
                   step_check: bool = True, bootstrap: int = 200, segments: int = 8,
                   jacobian_step: float = 1e-3, seed: int = 0,
                   workers: int = 2) -> ServoIdentification:
    """Identify servo parameters of ``model`` (and its Coulomb torque) from logs.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis (an axis file's model); its values of ``parameters`` are the start.
    logs : sequence of AxisLog
        The logs (:func:`toolkit.identification.logs.read_log`).
    parameters : sequence of str
        The servo parameters to fit (:data:`SERVO_PARAMETERS`), each > 0 in the file.
    friction : Identification or Karnopp, optional
        The starting friction (its ``Tc``, and ``Ts / Tc`` held): a friction fit of the
        same logs or a law; default the axis file's.
    start : {"rest", "steady"}
        The state at each log's first sample (:func:`toolkit.identification.search.replays`).
    step_check : bool
        Repeat the search at half the simulation step and report that fit, with the
        shift in the interval.
    bootstrap : int
        Bootstrap replicates (>= 20).
    segments : int
        Pieces each log is cut into for the bootstrap (>= 2).
    jacobian_step : float
        Central-difference step of the Jacobian, in ln of the parameters (> 0).
    seed : int
        Seed of the bootstrap's resampling.
    workers : int
        Threads running the simulations (>= 1).

    Returns
    -------
    ServoIdentification

    Raises
    ------
    ParameterError
        No logs, an unknown parameter or one that is 0 in the file, a bad option.
    """
    logs = tuple(logs) if isinstance(logs, list | tuple) else (logs,)
    if not logs:
        raise check.ParameterError("logs", "logs: at least one log is needed")
    names = parse_servo_names(",".join(parameters) if not isinstance(parameters, str)
                              else parameters)
    for n in names:
        if not model.value(n) > 0:
            raise check.ParameterError(
                "parameters", f"parameters: {n} is {model.value(n):g} Hz in the axis file; "
                              f"the fit starts from the file's value, which must be > 0")
    check.positive("jacobian_step", jacobian_step)
    bootstrap = check.integer("bootstrap", bootstrap, minimum=20)
    segments = check.integer("segments", segments, minimum=2)
    workers = check.integer("workers", workers, minimum=1)
    Tc0, Ts0 = ((friction.Tc, friction.Ts) if friction is not None
                else (model.friction.Tc, model.friction.Ts))
    rp = _Replayer(model, logs, names, start=start, ratio=max(Ts0 / Tc0, 1.0),
                   vc=model.friction.vc, workers=workers)
    if not any(rep.measured for rep in rp.reps):
        raise check.ParameterError("logs", "logs: none has encoder_error (or encoder_angle) "
                                           "or pinion_torque to compare with")
    x0 = np.log([*(model.value(n) for n in names), Tc0])
    _, J0 = _jac(rp, x0, jacobian_step, False)
    free = np.linalg.norm(J0, axis=0) >= 1.0
    x_step = _lm(rp, x0, free, jacobian_step, False) if free.any() else x0
    x = _lm(rp, x_step, free, jacobian_step, True) if step_check and free.any() else x_step
    return _servo_result(rp, x, x_step, free, names=names, half=step_check,
                         bootstrap=bootstrap, segments=segments, seed=seed,
                         h=jacobian_step)


def _servo_result(rp, x, x_step, free, *, names, half, bootstrap, segments, seed, h):
    """The intervals, correlations, notes and traces of the fit at ``x``."""
    r, J = _jac(rp, x, h, half)
    free = free & (np.linalg.norm(J, axis=0) >= 1.0)
    sel = np.flatnonzero(free)
    cov = np.zeros((x.size, x.size))
    boot = np.zeros((bootstrap, x.size))
    if sel.size:
        tau = autocorrelation_time(r, rp.reps)
        s2 = tau * float(r @ r) / max(r.size - sel.size, 1)
        cov[np.ix_(sel, sel)] = s2 * np.linalg.pinv(J[:, sel].T @ J[:, sel])
        boot[:, sel] = _bootstrap(J[:, sel], r, _blocks(rp.reps, segments), bootstrap,
                                  np.random.default_rng(seed))
    labels = [*names, "Tc"]
    values, intervals, errors, identified, notes = {}, {}, {}, {}, []
    for j, k in enumerate(names):
        identified[k] = bool(free[j])
        if not free[j]:
            values[k] = intervals[k] = errors[k] = None
            notes.append(f"{k} not identified: the logs do not excite it; the axis file's "
                         f"value {rp.model.value(k):.6g} Hz is kept")
            continue
        se_j, se_b = math.sqrt(cov[j, j]), float(np.std(boot[:, j]))
        shift = abs(float(x[j] - x_step[j]))
        half_w = _Z95 * max(se_j, se_b) + shift
        v = math.exp(x[j])
        values[k], intervals[k] = v, (v * math.exp(-half_w), v * math.exp(half_w))
        errors[k] = {"jacobian": se_j, "bootstrap": se_b, "step": shift}
    corr = {}
    for a_, b_ in [(p, q) for p in sel for q in sel if p < q]:
        if cov[a_, a_] > 0 and cov[b_, b_] > 0:
            corr[(labels[a_], labels[b_])] = float(cov[a_, b_]
                                                   / math.sqrt(cov[a_, a_] * cov[b_, b_]))
    _, runs = rp.run([x], half=half, keep=True)[0]
    residuals, traces = [], []
    for rep, res in zip(rp.reps, runs, strict=True):
        sims = rep.traces(res, every=rep.every * (2 if half else 1))
        residuals.append({s: {"rms": float(np.sqrt(np.mean((sims[s] - m) ** 2))),
                              "noise": rep.sigma[s]} for s, m in rep.measured.items()})
        traces.append({s: (m, sims[s]) for s, m in rep.measured.items()})
    for lg, res in zip(rp.logs, residuals, strict=True):
        worst = max(v["rms"] / v["noise"] for v in res.values())
        if worst > 3.0:
            notes.append(f"{lg.name}: the identified servo misses the log by {worst:.3g} "
                         f"noise levels (rms); check the axis file and the log's start")
    tc = math.exp(x[-1])
    return ServoIdentification(
        model=rp.model, logs=rp.logs, parameters=names, values=values,
        intervals=intervals, errors=errors, correlation=corr, identified=identified,
        notes=tuple(notes), residuals=residuals, traces=traces, Tc=tc, Ts=rp.ratio * tc,
        runs=rp.runs, dt=rp.reps[0].dt / (2 if half else 1), start=rp.start)
