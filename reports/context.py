"""The computed context of the design document: the model and every result computed from
it, each once, on first use, cached on disk (:class:`Context`), and the build's options.

Imports the toolkit and :mod:`reports.markup` (for :class:`~reports.markup.ReportError`);
the sections (:mod:`reports.sections`) read their numbers from here, and the build
(:mod:`reports.build`) runs them.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import subprocess
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from reports.cache import ROOT, Cache, fingerprint
from reports.markup import ReportError
from reports.snippets import window_stats
from toolkit.analysis.limitcycle import compare_with_simulation, predict_limit_cycle
from toolkit.core.checks import ParameterError
from toolkit.core.units import MDEG
from toolkit.design.selection import design_chart, select_dither
from toolkit.design.validation import validate
from toolkit.models import elevation, telescope
from toolkit.models.ranges import friction_ranges
from toolkit.simulation import steps
from toolkit.simulation.protocol import PAPER_RUN
from toolkit.studies import sweeps as sweep

__all__ = ["HERE", "DEFAULT_OUT", "RAMP", "LC_SAMPLES", "PAPER", "Options", "Context",
           "plant_of", "model_key", "dither_key", "design_key", "git_commit", "file_sha256"]

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "out"

#: Ramp-in of every dither, s: the paper's protocol's (toolkit.simulation.protocol.PAPER_RUN, the
#: dither switched on at t = 0), which leaves the window nearest its stationary result.
RAMP = PAPER_RUN.ramp

#: Samples of the exact limit-cycle orbit (see Context.predictions).
LC_SAMPLES = 40000

#: The paper's headline numbers (section IV, tracking at 0.3 mdeg/s), SI.
PAPER = {
    "rate": PAPER_RUN.rate,
    "frequency": PAPER_RUN.frequency,
    "amplitude": PAPER_RUN.amplitude,
    "pp_xel_off": 1.4 * MDEG,
    "max_el_off": 0.19 * MDEG,
    "max_el_on": 0.014 * MDEG,
    "max_xel_off": 1.4 * MDEG,
    "max_xel_on": 0.08 * MDEG,
    "friction_bound": 5642.0,
}


@dataclass
class Options:
    """The options of a build of the design document.

    Parameters
    ----------
    config : pathlib.Path, optional
        The model's parameter file (default: the built-in GBT-like model).
    out : pathlib.Path
        The output folder.
    rate : float
        The azimuth tracking rate, rad/s.
    quick : bool
        Shortened runs and sweeps (a draft, marked in the document).
    cache : bool
        Reuse the results cached on disk.
    allow_missing : bool
        Write unavailable sections as notices instead of failing (development only).
    cache_dir : pathlib.Path, optional
        The cache folder (default ``<out>/cache``).
    max_memory : float, optional
        The memory the build may take, bytes (default half of what is available).
    max_time : float, optional
        The wall time the build may take, s (default
        :data:`toolkit.models.size.DEFAULT_MAX_TIME`): a document estimated longer is
        refused before its first run (:mod:`reports.estimate`).
    """

    config: Path | None = None
    out: Path = DEFAULT_OUT
    rate: float = PAPER["rate"]
    quick: bool = False
    cache: bool = True
    allow_missing: bool = False
    cache_dir: Path | None = None  # default: <out>/cache
    max_memory: float | None = None  # bytes; default half of the memory available
    max_time: float | None = None  # s; default toolkit.models.size.DEFAULT_MAX_TIME

    @property
    def command(self) -> str:
        """The command that rebuilds this document."""
        default_rate = abs(self.rate - PAPER["rate"]) <= 1e-12 * PAPER["rate"]
        if default_rate and not self.quick and Path(self.out) == DEFAULT_OUT:
            return "make report" + (f" CONFIG={self.config}" if self.config else "")
        parts = ["python -m reports.build"]
        if self.config:
            parts.append(f"--config {self.config}")
        if not default_rate:
            parts.append(f"--rate {self.rate / MDEG:.6g}mdeg/s")
        if Path(self.out) != DEFAULT_OUT:
            parts.append(f"--out {self.out}")
        if self.quick:
            parts.append("--quick")
        return " ".join(parts)


class Context:
    """The model and everything computed from it, each item once, on first use."""

    def __init__(self, opts: Options, progress: Callable[[str], None] = print):
        self.opts = opts
        self.progress = progress
        self.cache_dir = Path(opts.cache_dir) if opts.cache_dir else Path(opts.out) / "cache"
        self.cache = Cache(self.cache_dir, enabled=opts.cache)
        # runs: the paper's protocol (toolkit.simulation.protocol.PAPER_RUN), shortened with --quick
        # (tests, drafts) to 16 s with a window of the same length at its end
        P = PAPER_RUN
        self.duration = 16.0 if opts.quick else P.duration
        self.window = (self.duration - (P.window[1] - P.window[0]), self.duration)
        #: step of every run without dither, s: the protocol's 1 ms resolves the
        #: stick-slip (halving it moves the peak-to-peak error by 0.03 %, toolkit.models.telescope)
        self.dt = P.dt
        self.timings: list[tuple[str, float]] = []

    def step(self, label: str, fn: Callable):
        t0 = time.perf_counter()
        self.progress(f"  {label} ...")
        value = fn()
        dt = time.perf_counter() - t0
        self.timings.append((label, dt))
        self.progress(f"  {label}: {dt:.2f} s")
        return value

    # -- the model ---------------------------------------------------------------------
    @property
    def axis(self) -> str:
        """The model's axis kind, ``"azimuth"`` or ``"elevation"``, for the text."""
        return getattr(self.model, "kind", "azimuth")

    @cached_property
    def model(self):
        if self.opts.config is None:
            return self.step("building the built-in GBT model", telescope.gbt)
        path = self.opts.config
        try:
            # an axis file of either kind (azimuth, or kind = "elevation")
            return self.step(f"loading the model {path}", lambda: elevation.load_axis(path))
        except (ParameterError, OSError) as exc:  # bad input; anything else is a bug
            raise ReportError(f"configuration {path}: {exc}") from None

    #: runs the document holds at once at its peak: the validation sweep and the
    #: robustness study each run two cases at a time, one study after the other
    CONCURRENT_RUNS = 2

    def check_memory(self) -> None:
        """Refuse, before any simulation, a document whose analyses and largest runs
        would exceed the memory limit (``Options.max_memory``, ``--max-memory``).

        The largest run is one of ``duration`` at the finest step the document uses:
        1 ms without dither, and the step resolving the chosen dither
        (:func:`toolkit.simulation.steps.resolving_step`) at the document's rate and at the
        slowest rate of the robustness study (``toolkit.studies.sweeps.RATE_RANGE``), where the
        dither needs the most steps; :data:`CONCURRENT_RUNS` of them at once, plus the
        exact orbit of :data:`LC_SAMPLES` samples
        (:func:`toolkit.core.resources.analysis_memory`).
        """
        from toolkit.core.resources import analysis_memory, check_memory
        from toolkit.simulation.simulator import discretize, n_steps_for, run_memory

        m = self.model
        dt = self.dt
        if self.feasible:
            d = self.chosen_dither
            for rate in (self.rate, sweep.RATE_RANGE[0]):
                inputs = {"rate": rate, "dither": d}
                dt = min(dt, steps.resolving_step(plant_of(m), m.friction, inputs=inputs)[0])
        runs = self.CONCURRENT_RUNS
        need = (analysis_memory(plant_of(m).n, samples=LC_SAMPLES)
                + runs * run_memory(discretize(plant_of(m), dt), n_steps_for(self.duration, dt)))
        check_memory(need, max_memory=self.opts.max_memory,
                     what=f"the design document ({runs} runs at once of {self.duration:g} s "
                          f"at dt={dt:.4g} s, and its analyses)", parameter="max_memory")

    @cached_property
    def config_path(self) -> Path | None:
        """The parameter file the model came from (the package's own for the built-in)."""
        if self.opts.config is not None:
            return Path(self.opts.config)
        data = ROOT / "toolkit" / "models" / "data" / "gbt.toml"
        return data if data.exists() else None

    @property
    def rate(self) -> float:
        return self.opts.rate

    # -- simulations (cached) ----------------------------------------------------------
    def dither_dt(self, dither, model=None) -> float:
        """Step of a run with ``dither``, s: the one that resolves it
        (:func:`toolkit.simulation.steps.resolving_step`, also the validation's default; at least
        ``STEPS_PER_PERIOD`` steps per dither period, at most 1 ms, finer where the
        wheel's dither amplitude is large against its slow rate): at a coarser step the
        wheel held for one step at each reversal adds a slow error that is an artefact
        of the step (section 8 prints it for the chosen dither)."""
        if dither is None:
            return self.dt
        m = self.model if model is None else model
        return steps.resolving_step(plant_of(m), m.friction,
                                    inputs={"rate": self.rate, "dither": dither})[0]

    def track(self, label: str, dither=None, dt=None, model=None):
        """A run of ``model`` (the document's by default) from rest at the document's
        rate and duration, at ``dt`` or the step resolving ``dither``; cached."""
        m = self.model if model is None else model
        deliberate = dt is not None  # a step chosen by the caller: the step check
        dt = self.dither_dt(dither, m) if dt is None else dt
        key = self.track_key(dither, dt, m)

        def run():
            with warnings.catch_warnings():
                if deliberate:  # the 1 ms step check is coarse on purpose: no warning
                    warnings.simplefilter("ignore", UserWarning)
                return m.track(self.rate, dither=dither, duration=self.duration, dt=dt)

        return self.step(f"simulating {label}",
                         lambda: self.cache.get("track", key, run))

    def track_key(self, dither, dt: float, model=None) -> tuple:
        """The cache key's parts of :meth:`track`'s run with ``dither`` at step ``dt``."""
        m = self.model if model is None else model
        return (plant_of(m), m.friction, self.rate, dither_key(dither), self.duration, dt)

    @cached_property
    def run_off(self):
        return self.track("tracking without dither")

    @cached_property
    def design(self):
        m = self.model
        if getattr(m, "drive_arrangement", None) is not None:  # capped by the drives
            return self.drives_design.design
        return self.step("selecting the dither (linear analysis, no simulation)",
                         lambda: select_dither(m, m.friction, rate=self.rate))

    @cached_property
    def drives_design(self):
        """The design of an axis file with ``[[drives]]``, its amplitude capped by their
        backlash and torque limits (:func:`toolkit.design.drives.select_for_drives`)."""
        from toolkit.design.drives import select_for_drives

        return self.step("selecting the dither within the drives' limits (linear analysis)",
                         lambda: select_for_drives(self.model, rate=self.rate))

    @property
    def feasible(self) -> bool:
        """Whether a dither meets every constraint; the document is written either way
        (an infeasible design says which constraints conflict and what relaxes them)."""
        return bool(self.design.feasible)

    @property
    def needed(self) -> bool:
        """Whether the document designs, runs and validates a dither: not when the exact
        analysis finds that the axis slides steadily without one (``design.needed`` is
        False) and the simulation agrees (no stuck stretch in the window longer than
        :attr:`stuck_threshold`). Where they disagree the dither is designed and the
        disagreement shown (section 7)."""
        if self.design.needed is not False:
            return True
        return bool(window_stats(self.run_off, self)["cycling"])

    @property
    def dithered(self) -> bool:
        """Whether the document has dithered runs: a dither is needed (:attr:`needed`)
        and one is feasible (:attr:`feasible`)."""
        return self.feasible and self.needed

    @cached_property
    def error_budget(self):
        """The pointing error of the document's run split by source
        (:func:`toolkit.models.budget.error_budget`): with the chosen dither when the
        document has dithered runs (:attr:`dithered`), else without dither; once per
        build."""
        from toolkit.models.budget import error_budget

        dither, dt, own, key = self.error_budget_key()

        def run():
            return error_budget(self.model, rate=self.rate, dither=dither,
                                duration=self.duration, dt=dt, window=self.window, **own)

        try:
            fingerprint(*key)
        except TypeError:  # a model the key cannot name (drives' arrangement): computed
            return self.step("splitting the pointing error by source", run)
        return self.step("splitting the pointing error by source",
                         lambda: self.cache.get("error_budget", key, run))

    def error_budget_key(self) -> tuple:
        """The dither, step and output of :attr:`error_budget`'s runs, and its cache key's
        parts."""
        dither = self.chosen_dither if self.dithered else None
        # an elevation axis's own error, the elevation error
        own = ({"output": "elevation_error"} if self.axis == "elevation" else {})
        dt = self.dither_dt(dither)
        return dither, dt, own, (model_key(self.model), self.rate, dither_key(dither),
                                 self.duration, dt, self.window, sorted(own.items()))

    @property
    def paper_case(self) -> bool:
        """Whether the document is the paper's case, the built-in GBT-like model at the
        paper's 0.3 mdeg/s: only then does it set the paper's numbers beside the model's."""
        return self.opts.config is None and math.isclose(self.rate, PAPER["rate"],
                                                          rel_tol=1e-9)

    @property
    def calibrated(self) -> list:
        """Names of the model's parameters whose provenance is calibrated."""
        return [k for k, p in getattr(self.model, "params", {}).items()
                if getattr(p, "provenance", "") == "calibrated"]

    @cached_property
    def stuck_threshold(self) -> float:
        """Longest stuck stretch still counted as continuous motion, s: a quarter period
        of the chosen dither, as in toolkit.studies.sweeps.robustness (of the paper's 30 Hz
        when no dither is feasible)."""
        f = self.design.frequency if self.feasible else PAPER["frequency"]
        return 0.25 / f

    @cached_property
    def chosen_dither(self):
        if not self.feasible:
            raise ReportError(f"no feasible dither ({self.design.reason})")
        return self.design.dither(ramp=RAMP)

    @cached_property
    def run_on(self):
        return self.track("tracking with the chosen dither", self.chosen_dither)

    @cached_property
    def run_on_coarse(self):
        """The chosen dither at the undithered step (1 ms), to show what the step does."""
        return self.track("tracking with the chosen dither at 1 ms (step check)",
                          self.chosen_dither, dt=self.dt)

    @cached_property
    def run_paper_dither(self):
        return PAPER_RUN.dither()

    @cached_property
    def run_paper(self):
        return self.track("tracking with the paper's dither (0.18 deg/s, 30 Hz)",
                          self.run_paper_dither)

    @cached_property
    def predictions(self):
        m = self.model
        out = {}
        # the exact orbit sampled at 40000 points: the pinion torque rings during each slip
        # and the default 4000 points miss 3 % of its peak-to-peak (the pointing outputs
        # are the same to 1e-5 either way)
        opts = {"exact": {"samples": LC_SAMPLES}, "df": {}}
        # a sampled controller's describing function is the sampled loop's: the model
        # itself is analysed, its sampling part of the cache's key
        sampled = getattr(m, "controller", "continuous") == "sampled"
        for method in ("exact", "df"):
            whole = sampled and method == "df"
            extra = (("sampled", m.sample_rate, m.delay_samples),) if whole else ()
            out[method] = self.step(
                f"predicting the limit cycle ({method})",
                lambda method=method, whole=whole, extra=extra: self.cache.get(
                    "limitcycle", (plant_of(m), m.friction, self.rate, method,
                                   sorted(opts[method].items()), *extra),
                    lambda: _storable(predict_limit_cycle(
                        m if whole else m.plant, None if whole else m.friction,
                        rate=self.rate, method=method, **opts[method]))))
        return out

    @cached_property
    def settled(self):
        """The settled simulated cycle beside the exact one
        (:func:`toolkit.analysis.limitcycle.compare_with_simulation`, its default run of at least
        200 s and 5 periods, at the undithered step), or the reason there is none."""
        ex = self.predictions["exact"]
        if not getattr(ex, "exists", False):
            return None, f"no exact cycle to compare ({getattr(ex, 'reason', '')})"
        m = self.model
        key = (plant_of(m), m.friction, self.rate, self.dt, float(ex.period),
               int(ex.events_per_period), LC_SAMPLES)
        # a sampled controller's settled cycle is the sampled simulator's: the exact
        # orbit (of the continuous loop) is measured against the loop as it runs
        sampled = getattr(m, "controller", "continuous") == "sampled"
        if sampled:
            key = (*key, ("sampled", m.sample_rate, m.delay_samples))

        def run():
            try:
                if sampled:
                    return compare_with_simulation(m, prediction=ex, rate=self.rate,
                                                   dt=self.dt), ""
                return compare_with_simulation(m.plant, m.friction, prediction=ex, rate=self.rate,
                                               dt=self.dt), ""
            except ValueError as exc:
                return None, str(exc)

        return self.step("simulating the settled limit cycle (several orbits)",
                         lambda: self.cache.get("settled", key, run))

    @cached_property
    def chart(self):
        m = self.model
        return self.step("design chart (linear analysis)",
                         lambda: design_chart(m, m.friction, rate=self.rate))

    def validation_key(self) -> tuple:
        """The keyword arguments of :attr:`validation`'s sweep and its cache key's parts."""
        m, d = self.model, self.design
        # dt not given: the validation's own step (STEPS_PER_PERIOD per dither period)
        kwargs = {"duration": self.duration, "window": self.window, "ramp": RAMP}
        if self.opts.quick:
            kwargs["amplitudes"] = d.amplitude * np.geomspace(0.25, 4.0, 7)
        return kwargs, (plant_of(m), m.friction, self.rate, design_key(d),
                        sorted((k, v) for k, v in kwargs.items()))

    @cached_property
    def validation(self):
        m, d = self.model, self.design
        kwargs, key = self.validation_key()
        label = "validating the design: simulated amplitude sweep (Fig. 8)"
        return self.step(label, lambda: self.cache.get("validation", key,
                                                       lambda: validate(d, m, **kwargs)))

    def robustness_key(self) -> tuple:
        """The cases, ranges and cache key's parts of :attr:`robustness`'s study."""
        sw = sweep
        n = 8 if self.opts.quick else 48
        m, d = self.model, self.chosen_dither
        # the published ranges (paper eq. 2-3, the low rates of its introduction) and
        # +-50 % of the model's vc, passed explicitly so the document prints what ran
        given = friction_ranges(m)  # an axis file's own ranges first
        ranges = {"rate_range": sw.RATE_RANGE, "mu_range": given.get("mu", sw.MU_RANGE),
                  "a_range": given.get("a", sw.A_RANGE),
                  "vc_range": tuple(f * m.friction.vc for f in sw.VC_SCALE)}
        # dt unset: each case at the step resolving the dither at its own rate and
        # friction (toolkit.simulation.steps), with and without the dither alike
        key = (plant_of(m), m.friction, dither_key(d), n, 1, self.duration, "resolving",
               self.window,
               sorted(ranges.items()))
        return n, ranges, key

    @cached_property
    def robustness(self):
        sw = sweep
        m, d = self.model, self.chosen_dither
        n, ranges, key = self.robustness_key()
        dt = None
        result = self.step(
            f"robustness over friction uncertainty ({n} cases, {2 * n} runs)",
            lambda: self.cache.get("robustness", key, lambda: sw.robustness(
                m, design_or_dither=d, n=n, seed=1, cache_dir=self.cache_dir / "sweep",
                duration=self.duration, dt=dt, window=self.window, progress=False,
                **ranges)))
        return result, ranges


def _storable(result):
    """The result without its plotting handle (a python-control response holding
    closures, which the cache cannot store); the document reads numbers, not that handle."""
    if dataclasses.is_dataclass(result) and any(f.name == "_df" for f in
                                                dataclasses.fields(result)):
        return dataclasses.replace(result, _df=None)
    return result


def plant_of(m):
    """A model's plant as its matrices and labels
    (:class:`toolkit.linear.plant.PlantMatrices`, which the step rules, the memory
    estimate and the cache keys read without importing python-control), or its
    ``plant`` when it keeps no matrices.

    Parameters
    ----------
    m : toolkit.models.telescope.TelescopeModel
        The model.

    Returns
    -------
    toolkit.linear.plant.PlantMatrices or control.StateSpace
        The plant.
    """
    pm = getattr(m, "plant_matrices", None)
    return pm if pm is not None else m.plant


def model_key(m) -> tuple:
    """What determines a model's runs beyond its plant and friction law (the servo's
    sampling, quantisation, noise and wind of :func:`toolkit.models.budget.error_budget`),
    as a cache key: the plant, the law, every parameter's value, the controller's kind,
    rate and delay, and the SHA-256 of the files it was read from (its axis file and a
    wind series named in it).

    Parameters
    ----------
    m : toolkit.models.telescope.TelescopeModel
        The model.

    Returns
    -------
    tuple
        The key's parts.
    """
    params = getattr(m, "all_params", None) or getattr(m, "params", {})
    values = sorted((k, getattr(p, "value", p)) for k, p in params.items())
    files = []
    for name in (getattr(m, "path", None), dict(values).get("wind_series")):
        if isinstance(name, str | Path) and str(name) and Path(name).is_file():
            files.append(file_sha256(Path(name)))
    drives = getattr(m, "drive_arrangement", None)
    return (plant_of(m), m.friction, values, str(getattr(m, "controller", "continuous")),
            getattr(m, "sample_rate", None), getattr(m, "delay_samples", None),
            str(getattr(m, "kind", "azimuth")), files, drives)


def dither_key(d):
    """What determines a dither signal (the seed only for the random waveform), as a
    cache key.

    Parameters
    ----------
    d : toolkit.friction.dither.Dither or None
        The dither.

    Returns
    -------
    tuple or None
        The key.

    See Also
    --------
    design_key : the key of a chosen design.
    """
    if d is None:
        return None
    seed = int(getattr(d, "seed", 0) or 0) if d.waveform == "gaussian" else 0
    return (float(d.amplitude), float(d.frequency), str(d.waveform), float(d.ramp), seed,
            float(getattr(d, "phase", 0.0)))


def design_key(d):
    """What determines a chosen dither of a design, as a cache key.

    Parameters
    ----------
    d : toolkit.design.selection.DitherDesign
        The design.

    Returns
    -------
    tuple
        Its amplitude, frequency and waveform.

    See Also
    --------
    dither_key
    """
    return (float(d.amplitude), float(d.frequency), str(d.waveform))


# ---------------------------------------------------------------------------------------
# reproducibility facts
# ---------------------------------------------------------------------------------------
def git_commit() -> str | None:
    """The checkout's commit, with ``-dirty`` when tracked files differ from it."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=ROOT, capture_output=True, text=True, timeout=10)
        return head.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return None


def file_sha256(path: Path | None) -> str | None:
    """The SHA-256 of a file (the model's parameter file).

    Parameters
    ----------
    path : pathlib.Path or None
        The file.

    Returns
    -------
    str or None
        The hex digest; None without a file.
    """
    if path is None or not Path(path).exists():
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


