"""Parameter sweeps and Monte Carlo robustness studies on the reference simulator.

A sweep runs many 40-second tracking simulations (paper section IV) of one telescope
model, each with its own dither (amplitude, frequency, waveform), tracking rate and
friction parameters (mu, a, vc of paper eq. 1-3), and collects the pointing statistics
of the paper's window 35-40 s into a tidy :class:`Table`: one row per case, one column
per parameter or statistic.

Cases run in parallel on any :class:`concurrent.futures.Executor`: a local process pool
by default, or a ``dask.distributed.Client`` for a cluster (dask is an optional extra,
imported only when such a client is passed). Finished cases are cached on disk, one
small JSON file per case keyed by a hash of the case and the model, so an interrupted
sweep resumes without recomputing. Each record carries its full key, its case and an
HMAC-SHA256 of both with the statistics under the user's cache key
(:mod:`toolkit.core.authkey`); a record that fails any check (unreadable, not JSON,
another key or case, an HMAC that does not verify, a statistic that is not finite or out
of range) is reported once as a :class:`CacheRecordWarning` naming the file and
recomputed, never used.

Everything is SI: rad, rad/s, Hz, s. Friction parameters mu and a are dimensionless.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (friction law), eq. 2 (Tc = mu r F), eq. 3 (Ts = a Tc),
   eq. 8 (dither), section IV (30 Hz, 0.18 deg/s, statistics over 35-40 s, Fig. 8 and 10).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.files import atomic_write
from toolkit.core.resources import check_cases, check_workers
from toolkit.core.signature import keywords
from toolkit.core.units import ANGLE_UNITS, MDEG, SIGNAL_UNITS, UNITS, counted
from toolkit.errors import CacheRecordWarning, NoWorkerError
from toolkit.friction.waveforms import WAVEFORMS
from toolkit.simulation.steps import resolving_step, step_for
from toolkit.studies import runs
from toolkit.studies.cases import (
    AXES,
    CACHE_VERSION,
    CASE_BYTES,
    MAX_CASE_STEPS,
    STATISTICS,
    case_dither,
    case_key,
    check_sweep_memory,
    code_digest,
    complete_case,
    expand_grid,
    friction_for,
    grid_size,
    model_fingerprint,
    nominal_friction,
    run_settings,
    step_key,
)
from toolkit.studies.executors import (
    DASK_CONFIG,
    MAX_CHUNK,
    TICK,
    dask_client_of,
    release_pool,
    resolve_executor,
    run_cases,
)
from toolkit.studies.records import CACHE_SCHEMA, cache_record, read_cache_record
from toolkit.studies.runs import (
    longest_stuck_time,
    run_case,
    window_statistics,
)
from toolkit.studies.table import Table, column_header, split_header
from toolkit.studies.uncertainty import A_RANGE, MU_RANGE, RATE_RANGE, VC_SCALE

__all__ = [
    # the sweep and the Monte Carlo study
    "sweep", "robustness", "Robustness", "Table",
    "MU_RANGE", "A_RANGE", "RATE_RANGE", "VC_SCALE",
    # re-exported from the pieces
    "AXES", "STATISTICS", "CACHE_VERSION", "CACHE_SCHEMA", "CASE_BYTES", "MAX_CASE_STEPS",
    "MAX_CHUNK", "TICK", "DASK_CONFIG", "expand_grid", "grid_size", "model_fingerprint",
    "code_digest", "case_key", "friction_for", "run_case", "window_statistics",
    "longest_stuck_time", "cache_record", "read_cache_record", "column_header",
    "split_header", "atomic_write", "CacheRecordWarning", "NoWorkerError",
]


# ---------------------------------------------------------------------------------------
# the steps
# ---------------------------------------------------------------------------------------

def _dithered_steps(model, cases: list[dict]) -> dict:
    """The resolving step of every distinct :func:`~toolkit.studies.cases.step_key` of
    the dithered ``cases``, each worked out once (from the first case that has it), s.

    The sweep's runs locate their events inside the steps, so each step is rule 1 of
    :mod:`toolkit.simulation.steps` (a division, no analysis): they are worked out here,
    before any case runs.
    """
    first = {}
    for case in cases:
        key = step_key(case)
        if key is not None and key not in first:
            first[key] = case
    # through the module, where a test can watch it
    return {key: runs.dithered_step(model, case=case) for key, case in first.items()}


def _case_steps(model, cases: list[dict], dt, steps: dict) -> None:
    """Fill in each case's step (``dt`` None: the one resolving its dither, from
    ``steps``, those of :func:`_dithered_steps`), or warn once, for the case needing the
    shortest, when a given ``dt`` is too long (under the caller's warning filters: the
    warning points at the line that called :func:`sweep` or :func:`robustness`)."""
    worst = None
    for case in cases:
        key = step_key(case)
        if key is None:
            need = resolving_step()[0]
        else:
            need = steps[key]
            if worst is None or need < worst[0]:
                worst = (need, case)
        if dt is None:
            case["dt"] = need
    if dt is not None and worst is not None:
        case = worst[1]
        law = friction_for(model, mu=case["mu"], a=case["a"], vc=case["vc"])
        # step_for, here, _sweep, sweep or robustness, its keywords check, the caller
        step_for(model.plant, law, dt=dt,
                 inputs={"rate": case["rate"], "dither": case_dither(case)}, stacklevel=6)


# ---------------------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------------------

@keywords
def sweep(model, *, grid, executor=None, cache_dir=None, progress=None,
          duration: float = 40.0, dt: float | None = None, window=(35.0, 40.0),
          ramp: float = 0.0, workers: int = 2, chunksize: int | None = None,
          max_cases: int | None = None, max_memory: float | None = None,
          worker_timeout: float = 30.0, max_time: float | None = None) -> Table:
    """Run the reference simulator over a grid of cases in parallel; a tidy table.

    Parameters
    ----------
    model : TelescopeModel
        The telescope (``toolkit.models.telescope.gbt()`` or ``from_toml``): its ``plant``,
        ``friction`` (a Karnopp law) and ``params`` (which must hold ``mu`` when the grid
        varies ``mu``), and ``track(rate, dither, duration, dt)``.
    grid : dict or list of dict
        Axes (see :data:`AXES`) to values, crossed; or an explicit list of cases. Axes
        left out take defaults: no dither (amplitude 0), 30 Hz sine, rate 0.3 mdeg/s, the
        model's mu, a and vc, seed 0.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Where cases run. Default: a local process pool of ``workers`` processes, created
        and shut down here.
    cache_dir : path, optional
        Folder for finished cases, one JSON file per case named by a hash of the case,
        the run settings, the model (:func:`model_fingerprint`) and the code that
        computes it (:func:`code_digest`). Cases found there are
        not recomputed; each finished case is written as soon as it arrives (atomically),
        so an interrupted sweep resumes where it stopped. A record that fails
        :func:`read_cache_record` is reported (:class:`CacheRecordWarning`, naming the
        file) and recomputed.
    progress : bool, optional
        Show a tqdm progress bar (on stderr). Default (None): shown once the sweep has
        run for more than a second; False: never; True: from the start.
    duration, dt : float
        Length and step of each run, s (paper: 40 s). Default step: per case, the one
        that resolves its dither (:func:`toolkit.simulation.steps.resolving_step` at the case's
        rate and friction; 1 ms without dither). A step given applies to every case;
        one :class:`toolkit.simulation.steps.StepWarning` names the step needed when it is too
        long for a dithered case. The step used is the ``dt`` column and part of each
        case's cache key.
    window : (float, float)
        Window of the statistics, s (paper Fig. 10: 35-40 s, after the transient).
    ramp : float
        Ramp-in of the dither, s (0 = switched on at t = 0 as in the paper).
    workers : int
        Size of the default process pool (ignored when ``executor`` is given); 1 runs
        the cases in this process; at most
        :func:`toolkit.core.resources.max_workers` (4 per CPU).
    chunksize : int, optional
        Cases per task; default about 4 tasks per worker, at most 8 cases per task.
    max_cases : int, optional
        Largest number of cases (default :data:`toolkit.core.resources.MAX_CASES`, 100 000);
        a larger grid is refused before any case is built.
    max_memory : float, optional
        Bytes that the runs in flight at once (one per worker) may take; default half
        the memory available (:func:`toolkit.core.resources.memory_limit`).
    worker_timeout : float
        Seconds the sweep waits on workers that cannot run before it fails with
        :class:`NoWorkerError` (default 30 s): with a dask client, a cluster with no
        live worker; on a local process pool, a worker process that stays stopped
        (``SIGSTOP``).
    max_time : float, optional
        Seconds the runs may take: the sweep measures a run's cost here first
        (:func:`toolkit.studies.executors.estimate_time`) and refuses a larger estimate
        before running any case (:class:`~toolkit.core.resources.ResourceLimitError`).
        Default: no bound; an estimate over
        :data:`~toolkit.studies.executors.ANNOUNCE_SECONDS` is printed on stderr when the
        progress bar is shown.

    Returns
    -------
    Table
        Columns: the axes (amplitude, frequency, waveform, rate, mu, a, vc, seed), the
        run settings (duration, dt, t0, t1, ramp), then :data:`STATISTICS` (max_el,
        max_xel, pp_el, pp_xel, stuck_fraction, max_stuck_time), in grid order, SI units.

    See Also
    --------
    robustness : a Monte Carlo study of one dither through a sweep.
    expand_grid : the cases of a grid.
    run_case : one case.

    Notes
    -----
    A case's friction is the model's law with mu, a and vc replaced (:func:`friction_for`):
    Tc = mu r F scales with mu at the model's wheel radius and normal force (eq. 2), Ts =
    a Tc (eq. 3); the loop itself is unchanged. Each run starts at rest on the commanded
    angle (``model.track``), and the statistics cover the samples with t0 <= t < t1.

    The default steps are worked out before any case runs (the cache keys hold them),
    once per distinct dither, rate and friction, in this process (each is rule 1 of
    :mod:`toolkit.simulation.steps`, a division); the executor runs the cases. A given
    ``dt`` still needs them, for its :class:`toolkit.simulation.steps.StepWarning`.

    Results do not depend on the executor or the chunking: each case is one
    deterministic call of the simulator, so a dask cluster and the local pool give
    bitwise equal tables. Cache files hold floats as JSON (shortest repr, exact round
    trip). The default pool forks this process (Linux), so workers start with whatever
    is already compiled and imported here.

    References
    ----------
    .. [1] Gawronski and Parvin 1997, eq. 1-3 (friction law and its parameters), section
       IV (40 s runs, window 35-40 s, 30 Hz dither, the amplitude sweep of Fig. 8).
    """
    return _sweep(model, grid, executor=executor, cache_dir=cache_dir, progress=progress,
                  duration=duration, dt=dt, window=window, ramp=ramp, workers=workers,
                  chunksize=chunksize, max_cases=max_cases, max_memory=max_memory,
                  worker_timeout=worker_timeout, max_time=max_time, pair_steps=False)


def _sweep(model, grid, *, executor, cache_dir, progress, duration, dt, window, ramp, workers,
           chunksize, max_cases, max_memory, worker_timeout, max_time,
           pair_steps: bool) -> Table:
    """:func:`sweep`; with ``pair_steps`` (:func:`robustness`) each undithered case runs
    at the step of the dithered case before it."""
    settings = run_settings(duration=duration, dt=dt, window=window, ramp=ramp)
    workers = check_workers(workers)
    if chunksize is not None:
        chunksize = check.integer("chunksize", chunksize, minimum=1)
    size = grid_size(grid)
    check_cases(size, max_cases=max_cases, what="the grid", parameter="grid")
    worker_timeout = check.positive("worker_timeout", worker_timeout)
    if max_time is not None:
        max_time = check.positive("max_time", max_time)
    concurrent = workers if executor is None else 1
    check_sweep_memory(model, settings=settings, concurrent=concurrent, n_cases=size,
                       max_memory=max_memory)
    nominal = nominal_friction(model)
    cases = [complete_case(c, nominal=nominal, settings=settings) for c in expand_grid(grid)]
    fingerprint = model_fingerprint(model)
    # an owned pool is shut down once, here
    pool, owned = resolve_executor(executor, workers=workers)
    client = dask_client_of(executor)
    try:
        steps = _dithered_steps(model, cases)
        _case_steps(model, cases, dt, steps)
        if pair_steps:  # robustness: each undithered run at its dithered partner's step
            for k in range(0, len(cases) - 1, 2):
                cases[k + 1]["dt"] = cases[k]["dt"]
        if dt is None:
            check_sweep_memory(model, settings=settings, concurrent=concurrent, n_cases=size,
                               max_memory=max_memory, dt=min(c["dt"] for c in cases))
        keys = [case_key(c, fingerprint=fingerprint) for c in cases]
        cache = _cache_folder(cache_dir)
        stats = _cached_stats(cache, keys, cases)
        todo = [i for i, s in enumerate(stats) if s is None]
        if todo:
            show = True if progress is None else bool(progress)
            run_cases(model, fingerprint=fingerprint, cases=cases, keys=keys, todo=todo,
                      stats=stats, cache=cache, pool=pool, client=client, workers=workers,
                      chunksize=chunksize, show=show, progress=progress,
                      worker_timeout=worker_timeout, max_time=max_time)
    finally:
        if owned:
            release_pool(pool)

    columns = tuple(cases[0]) + tuple(STATISTICS)
    rows = [{**case, **st} for case, st in zip(cases, stats, strict=True)]
    return Table(rows=rows, columns=columns, units={c: SIGNAL_UNITS.get(c, "") for c in columns})


def _cache_folder(cache_dir) -> Path | None:
    """The sweep's cache folder, created (None without one)."""
    if cache_dir is None:
        return None
    cache = Path(cache_dir)
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise check.ParameterError(
            "cache_dir", f"cache_dir: cannot create {str(cache)!r}: {exc.strerror}") from None
    return cache


def _cached_stats(cache: Path | None, keys: list[str], cases: list[dict]) -> list:
    """The statistics of each case found in ``cache`` (None for the others); a record
    not used is reported (a :class:`CacheRecordWarning` at the caller's line)."""
    stats: list[dict | None] = [None] * len(cases)
    if cache is None:
        return stats
    for i, key in enumerate(keys):
        path = cache / f"{key}.json"
        stats[i], reason = read_cache_record(path, key=key, case=cases[i])
        if reason is not None:
            # here, _sweep, sweep or robustness, its keywords check, the caller
            warnings.warn(CacheRecordWarning(f"cache record {str(path)!r} not used: "
                                             f"{reason}; the case is recomputed"),
                          stacklevel=5)
    return stats


# ---------------------------------------------------------------------------------------
# Monte Carlo robustness
# ---------------------------------------------------------------------------------------

# the default uncertainty of the Monte Carlo study (paper eq. 2-3 and section IV):
# MU_RANGE, A_RANGE, RATE_RANGE, VC_SCALE of toolkit.studies.uncertainty (imported above)


@keywords
@dataclass(repr=False)
class Robustness(_summary.Summary):
    """Outcome of :func:`robustness`: how often a dither quenches the limit cycle.

    Parameters
    ----------
    table, quenched_fraction, n_cycling, worst_max_el, worst_max_xel
        The attributes of the same names.
    worst_case
        The table's row of the case with the worst cross-elevation error under the
        dither (``worst_max_xel``).
    criteria, dither, n, seed
        The attributes of the same names.

    Attributes
    ----------
    table : Table
        One row per random case: ``rate``, ``mu``, ``a``, ``vc``, the statistics of the
        dithered run (``max_el``, ``max_xel``, ``pp_el``, ``pp_xel``, ``stuck_fraction``,
        ``max_stuck_time``),
        the same of the undithered run with suffix ``_off``, and the verdicts
        ``cycling`` and ``quenched`` (bool). SI units.
    quenched_fraction : float or None
        Quenched cases / limit-cycling cases (None when no case limit-cycles).
    n_cycling : int
        Cases in which the undithered axis limit-cycles (see Notes).
    worst_max_el, worst_max_xel : float
        Largest max ``|elevation|`` and ``|cross-elevation|`` error with the dither over all
        cases, rad; ``worst_case`` is the row of the worst cross-elevation error. For an
        elevation axis (``error_output`` ``"elevation_error"``) the judged error is the
        elevation error: ``worst_case`` is its worst case and ``worst_max_xel`` that
        case's cross-elevation error (its cross-coupling).
    criteria : dict
        The thresholds used: ``max_stuck_time`` (s), ``max_pp_ratio``; ``error``:
        ``"elevation_error"`` where the elevation error is judged.
    dither : dict
        amplitude (rad/s), frequency (Hz), waveform, ramp (s) of the dither tested.
    n, seed : int
        Number of cases and the seed of the draw.

    Notes
    -----
    A case *limit-cycles* when, without dither, the wheels stay stuck for longer than
    ``max_stuck_time`` at a stretch somewhere in the window (stick-slip after the
    transient). It is *quenched* when, with the dither, no stuck stretch in the window
    is longer than ``max_stuck_time`` (the wheels reverse with the dither instead of
    sticking) **and** the peak-to-peak cross-elevation error (an elevation axis's
    elevation error) is at most ``max_pp_ratio`` times that without dither.

    The stuck *fraction* does not serve here: at every reversal under dither the law
    holds the wheel for about a step, so a 30 Hz dither at dt = 1 ms gives a stuck
    fraction near 0.04 even when the motion is continuous, while stick-slip holds the
    wheels for seconds.
    """

    table: Table
    quenched_fraction: float | None
    n_cycling: int
    worst_max_el: float
    worst_max_xel: float
    worst_case: dict
    criteria: dict
    dither: dict
    n: int
    seed: int

    def _summary(self):
        d = self.dither
        return (f"Robustness: {d['waveform']} dither over {self.n} random cases "
                f"(seed {self.seed})", [
                    ("amplitude", d["amplitude"], "deg/s"), ("frequency", d["frequency"], "Hz"),
                    ("limit-cycling without dither", f"{self.n_cycling} of {self.n}", ""),
                    ("quenched", self.quenched_fraction, "%"),
                    ("worst max |cross-el|", self.worst_max_xel, "mdeg"),
                    ("worst max |elevation|", self.worst_max_el, "mdeg"),
                    ("worst case rate", self.worst_case.get("rate"), "mdeg/s"),
                    ("worst case mu", self.worst_case.get("mu"), "1"),
                    ("max stuck stretch allowed", self.criteria.get("max_stuck_time"), "ms"),
                    ("max p-p ratio allowed", self.criteria.get("max_pp_ratio"), "1")])

    def summary(self) -> dict:
        """The headline figures as a JSON-ready dict (SI, with a ``units`` map)."""
        return {"n": self.n, "seed": self.seed, "dither": self.dither,
                "criteria": self.criteria, "n_cycling": self.n_cycling,
                "n_quenched": int(np.sum(self.table["quenched"])),
                "quenched_fraction": self.quenched_fraction,
                "worst_max_el": self.worst_max_el, "worst_max_xel": self.worst_max_xel,
                "worst_case": self.worst_case,
                "units": {"amplitude": "rad/s", "frequency": "Hz", "rate": "rad/s",
                          "vc": "rad/s", "worst_max_el": "rad", "worst_max_xel": "rad",
                          "max_stuck_time": "s"}}

    def describe(self, angle_unit: str = "mdeg") -> str:
        """A few lines of text for a terminal: pointing errors in ``angle_unit``
        (``"mdeg"`` or ``"arcsec"``), rates in mdeg/s, the dither in deg/s.

        Parameters
        ----------
        angle_unit : str
            ``"mdeg"`` or ``"arcsec"``.
        """
        check.choice("angle_unit", angle_unit, ANGLE_UNITS)
        af = UNITS[angle_unit][1]
        d, c = self.dither, self.criteria
        w = self.worst_case
        frac = ("no case limit-cycles without dither" if self.quenched_fraction is None else
                f"{int(np.sum(self.table['quenched']))} of {self.n_cycling} limit-cycling "
                f"cases quenched ({100 * self.quenched_fraction:.1f} %)")
        lines = [
            f"robustness of a {d['waveform']} dither {d['amplitude'] / (MDEG * 1e3):.4g} deg/s "
            f"at {d['frequency']:g} Hz over {counted(self.n, 'random case')} (seed "
            f"{self.seed}):",
            f"  {self.n_cycling} of {counted(self.n, 'case')} limit-cycle without dither",
            f"  {frac}",
            f"  worst max |cross-elevation error| with dither {self.worst_max_xel / af:.4g} "
            f"{angle_unit} (rate {w['rate'] / MDEG:.3g} mdeg/s, mu {w['mu']:.4g}, "
            f"a {w['a']:.3g})",
            f"  worst max |elevation error| with dither {self.worst_max_el / af:.4g} "
            f"{angle_unit}",
            f"  simulator step {1e3 * min(self.table['dt']):.4g}-"
            f"{1e3 * max(self.table['dt']):.4g} ms (each case's with and without dither)",
            f"  quenched = no stuck stretch over {1e3 * c['max_stuck_time']:.3g} ms and p-p "
            f"cross-elevation <= {c['max_pp_ratio']:g} x undithered, over "
            f"{self.table[0]['t0']:g}-{self.table[0]['t1']:g} s",
        ]
        return "\n".join(lines)

    def plot(self, ax=None):
        """Cases in the (rate, mu) plane, marked by their verdict; returns a
        ``matplotlib.figure.Figure``.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            An axes to draw on.
        """
        from toolkit.plotting import figures  # matplotlib: only when a study is drawn

        fig, (a,) = figures.result_axes(ax, 1, height=3.2)
        rate, mu = self.table["rate"] / MDEG, self.table["mu"]
        q, cyc = self.table["quenched"], self.table["cycling"]
        a.scatter(rate[q], mu[q], marker="o", label=f"quenched ({int(q.sum())})")
        a.scatter(rate[cyc & ~q], mu[cyc & ~q], marker="x",
                  label=f"not quenched ({int((cyc & ~q).sum())})")
        a.scatter(rate[~cyc], mu[~cyc], marker=".",
                  label=f"no cycle without dither ({int((~cyc).sum())})")
        a.set_xlabel("tracking rate [mdeg/s]")
        a.set_ylabel("friction coefficient mu [1]")
        a.legend(fontsize=8)
        d = self.dither
        return figures.titled(fig, f"Robustness of a {d['waveform']} dither "
                                   f"{d['amplitude'] / (1e3 * MDEG):.3g} deg/s at "
                                   f"{d['frequency']:g} Hz over {self.n} cases", ax)


def _range(name, value, lo_min=None):
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise check.ParameterTypeError(
            name, f"{name} must be a pair (lo, hi), got {value!r}") from None
    for v in (lo, hi):
        if not math.isfinite(v) or (lo_min is not None and v < lo_min):
            raise check.ParameterError(
                name, f"{name} must hold finite values >= {lo_min}, got {value!r}")
    if lo > hi:
        raise check.ParameterError(name, f"{name} must have lo <= hi, got {value!r}")
    return lo, hi


def _draw(n: int, seed: int, ranges, *, seeded: bool) -> list[dict]:
    """The Monte Carlo cases: rate, mu, a, vc of case ``i`` uniform in ``ranges`` from
    ``default_rng([seed, i])``; with ``seeded`` (random sources) its noise and wind
    seed ``seed + i``, for both of its runs."""
    samples = []
    for i in range(n):
        u = np.random.default_rng([seed, i]).random(4)
        samples.append({k: lo + (hi - lo) * x for k, (lo, hi), x
                        in zip(("rate", "mu", "a", "vc"), ranges, u, strict=True)})
        if seeded:
            samples[-1]["seed"] = seed + i
    return samples


def _random_sources(model) -> bool:
    """Whether a model's runs hold random sources a seed draws: a telescope model with
    a rate sensor's noise or a stochastic wind (first-order or Davenport's)."""
    from toolkit.models.servo import davenport_wind, first_order_wind
    from toolkit.models.telescope import TelescopeModel

    if not isinstance(model, TelescopeModel):
        return False
    v = {k: p.value for k, p in model.all_params.items()}
    return v["rate_noise_density"] > 0.0 or first_order_wind(v) or davenport_wind(v)


def _dither_spec(design_or_dither) -> dict:
    d = design_or_dither
    if callable(getattr(d, "dither", None)):  # a DitherDesign: its own Dither (with ramp)
        d = d.dither()
    try:
        spec = {"amplitude": float(d.amplitude), "frequency": float(d.frequency),
                "waveform": str(getattr(d, "waveform", "sine")),
                "ramp": float(getattr(d, "ramp", 0.0) or 0.0)}
    except (AttributeError, TypeError, ValueError):
        raise check.ParameterTypeError(
            "design_or_dither",
            "design_or_dither must be a DitherDesign or a Dither (with amplitude "
            f"and frequency), got {d!r}") from None
    seed = getattr(d, "seed", None)
    spec["seed"] = 0 if seed is None else int(seed)
    check.positive("amplitude", spec["amplitude"])
    check.positive("frequency", spec["frequency"])
    check.choice("waveform", spec["waveform"], WAVEFORMS)
    return spec


@keywords
def robustness(model, *, design_or_dither, n: int = 100, seed: int = 0,
               rate_range=RATE_RANGE, mu_range=MU_RANGE, a_range=A_RANGE, vc_range=None,
               max_stuck_time: float | None = None, max_pp_ratio: float = 0.1,
               executor=None, cache_dir=None, progress=None, duration: float = 40.0,
               dt: float | None = None, window=(35.0, 40.0), workers: int = 2,
               max_cases: int | None = None, max_memory: float | None = None,
               worker_timeout: float = 30.0, max_time: float | None = None) -> Robustness:
    """Monte Carlo robustness of one dither over friction uncertainty and tracking rate.

    Each of ``n`` cases draws, independently and uniformly, a tracking rate, mu, a and vc
    from their ranges, and runs the reference simulator twice (with and without the
    dither) through :func:`sweep`.

    Parameters
    ----------
    model : TelescopeModel
        The telescope; its ``params`` must state ``mu``.
    design_or_dither : DitherDesign or Dither
        The dither under test (its amplitude, rad/s; frequency, Hz; waveform; ramp, s).
    n : int
        Number of random cases, >= 1.
    seed : int
        Seed of the draw (``numpy.random.default_rng``). Case ``i`` depends only on
        ``seed`` and ``i``, so a larger ``n`` extends a smaller study (and reuses its
        cache). On an axis with random sources (a rate sensor's noise or wind,
        :func:`_random_sources`), case ``i`` also runs with the noise and wind of seed
        ``seed + i`` (both of its runs, with and without the dither, the same; the
        table's ``seed`` column), the run ``dither simulate --seed`` gives for that
        seed; a gaussian dither then takes that seed too. Without them every case keeps
        the dither's own seed, as before.
    rate_range : (float, float)
        Azimuth tracking rate, rad/s; default 0.06-0.4 mdeg/s.
    mu_range, a_range : (float, float)
        Friction coefficient (paper eq. 2: 0.0012-0.002) and stiction ratio (paper eq. 3:
        1.2-1.3), both published ranges.
    vc_range : (float, float), optional
        Wheel-rate threshold, rad/s; default 0.5-1.5 x the model's vc (assumed: the paper
        gives a single value, 0.67 mdeg/s).
    max_stuck_time : float, optional
        Longest stuck stretch (s) still counted as continuous motion; default a quarter
        of the dither period (8.3 ms at 30 Hz).
    max_pp_ratio : float
        Largest ratio of dithered to undithered p-p cross-elevation error counted as
        quenched: 0.1, "ten times smaller", the GBT model's calibration target after the
        paper's 14 x and 18 x reductions of the maximum errors.
    executor, cache_dir, progress, duration
        As for :func:`sweep`.
    dt : float, optional
        Step, s. Default: per case, the step resolving the dither at that case's rate
        and friction (:func:`toolkit.simulation.steps.resolving_step`), used for both of its runs,
        with and without the dither, so that the two compare at one step. The step of
        each case is the table's ``dt`` column.
    window, workers
        As for :func:`sweep`.
    max_cases, max_memory, worker_timeout, max_time
        As for :func:`sweep`; the study has ``2 n`` runs (with and without the dither),
        checked against ``max_cases`` before any case is drawn.

    Returns
    -------
    Robustness
        See its Notes for the precise definitions of "limit-cycles" and "quenched".

    See Also
    --------
    sweep : the runs, two per case.
    toolkit.design.law_validation.check_laws : the same verdicts under other friction laws.

    References
    ----------
    .. [1] Gawronski and Parvin 1997, eq. 2-3 (ranges of mu and a), section IV (window
       35-40 s; 14 x and 18 x reduction of the maximum errors at 0.3 mdeg/s).
    """
    n = check.integer("n", n, minimum=1)
    seed = check.integer("seed", seed, minimum=0, what="a non-negative integer")
    check_cases(2 * int(n), max_cases=max_cases,
                what=f"a Monte Carlo study of n={counted(int(n), 'case')}", parameter="n")
    spec = _dither_spec(design_or_dither)
    rate_lo, rate_hi = _range("rate_range", rate_range, 0.0)
    if rate_lo <= 0.0:
        raise check.ParameterError("rate_range", f"rate_range must be > 0, got {rate_range!r}")
    mu_lo, mu_hi = _range("mu_range", mu_range, 0.0)
    if mu_lo <= 0.0:
        raise check.ParameterError("mu_range", f"mu_range must be > 0, got {mu_range!r}")
    a_lo, a_hi = _range("a_range", a_range, 1.0)
    vc0 = model.friction.vc
    if vc_range is None:
        vc_range = (VC_SCALE[0] * vc0, VC_SCALE[1] * vc0)
    vc_lo, vc_hi = _range("vc_range", vc_range, 0.0)
    if vc_lo <= 0.0:
        raise check.ParameterError("vc_range", f"vc_range must be > 0, got {vc_range!r}")
    if max_stuck_time is None:
        max_stuck_time = 0.25 / spec["frequency"]
    max_stuck_time = check.nonnegative("max_stuck_time", max_stuck_time)
    max_pp_ratio = check.positive("max_pp_ratio", max_pp_ratio)
    if nominal_friction(model)["mu"] is None:
        raise check.ParameterError(
            "model", "model: its params state no friction coefficient mu, so mu_range "
                     "cannot be applied")

    random_sources = _random_sources(model)
    samples = _draw(int(n), int(seed), ((rate_lo, rate_hi), (mu_lo, mu_hi), (a_lo, a_hi),
                                        (vc_lo, vc_hi)), seeded=random_sources)
    on = {"amplitude": spec["amplitude"], "frequency": spec["frequency"],
          "waveform": spec["waveform"], "seed": spec["seed"]}
    cases = []
    for s in samples:
        cases.append({**s, **on, **({"seed": s["seed"]} if random_sources else {})})
        cases.append({**s, "amplitude": 0.0, "frequency": spec["frequency"]})
    table = _sweep(model, cases, executor=executor, cache_dir=cache_dir, progress=progress,
                   duration=duration, dt=dt, window=window, ramp=spec["ramp"], workers=workers,
                   chunksize=None, max_cases=max_cases, max_memory=max_memory,
                   worker_timeout=worker_timeout, max_time=max_time,
                   pair_steps=dt is None)
    # the error judged: the axis's own (the elevation error of an elevation axis, whose
    # cross-elevation error is its cross-coupling)
    own = "el" if getattr(model, "error_output", "") == "elevation_error" else "xel"
    rows = []
    for i, s in enumerate(samples):
        with_d, without = table.rows[2 * i], table.rows[2 * i + 1]
        row = {**s, "dt": with_d["dt"], "t0": with_d["t0"], "t1": with_d["t1"]}
        row.update({k: with_d[k] for k in STATISTICS})
        row.update({f"{k}_off": without[k] for k in STATISTICS})
        cycling = without["max_stuck_time"] > max_stuck_time
        quenched = bool(cycling and with_d["max_stuck_time"] <= max_stuck_time
                        and with_d[f"pp_{own}"] <= max_pp_ratio * without[f"pp_{own}"])
        row["cycling"] = bool(cycling)
        row["quenched"] = quenched
        rows.append(row)
    columns = tuple(rows[0])
    units = {c: SIGNAL_UNITS.get(c.removesuffix("_off"), "") for c in columns}
    units.update({"cycling": "", "quenched": ""})
    out = Table(rows=rows, columns=columns, units=units)
    n_cycling = int(np.sum(out["cycling"]))
    n_quenched = int(np.sum(out["quenched"]))
    worst = int(np.argmax(out[f"max_{own}"]))
    return Robustness(
        table=out,
        quenched_fraction=None if n_cycling == 0 else n_quenched / n_cycling,
        n_cycling=n_cycling, worst_max_el=float(np.max(out["max_el"])),
        worst_max_xel=float(out["max_xel"][worst]), worst_case=dict(rows[worst]),
        criteria={"max_stuck_time": max_stuck_time, "max_pp_ratio": max_pp_ratio,
                  **({"error": "elevation_error"} if own == "el" else {})},
        dither={k: spec[k] for k in ("amplitude", "frequency", "waveform", "ramp")},
        n=int(n), seed=int(seed))
