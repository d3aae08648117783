"""Build the dither design document: ``python -m reports.build`` (``make report``).

The document reproduces what Gawronski and Parvin (1997) showed for the Green Bank
Telescope and adds what the paper could not: the predicted limit cycle, the dither chosen
without a sweep, and every prediction checked against the reference simulator. Each of
its eight sections is a function of a :class:`Context` (the model and the results
computed from it, lazily and cached on disk) returning typst markup and figures; the
equations come from the sympy expressions of ``theory/`` through
:mod:`reports.typstmath`.

A section whose inputs are unavailable raises :class:`ReportError`; the build then fails
with a message naming the section and what is missing, and leaves no PDF. Only with
``--allow-missing`` (for development) does it replace such sections by a notice and
mark every page of the document as incomplete.

The PDF is written atomically: the stale file of the same name is removed when a build
starts (so that a failed build never leaves an older document looking current), the new
one is compiled to a temporary file and renamed into place only when every section and
figure succeeded.

Usage::

    python -m reports.build [--config model.toml] [--out DIR] [--rate 0.3mdeg/s]
                            [--quick] [--no-cache] [--allow-missing]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import importlib
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from reports.cache import ROOT, Cache, code_identity

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "out"
#: The document of the built-in GBT-like model keeps this stable name; a model of the
#: user's is written to ``<slug of its name>.pdf`` beside it (:func:`document_stem`).
PDF_NAME = "dither-design.pdf"
BUILT_IN_STEM = "dither-design"


def slug(text: str) -> str:
    """``"70-m Azimuth (site B)"`` -> ``"70-m-azimuth-site-b"``: lower case, runs of
    anything but letters, digits, ``.`` and ``-`` as one ``-``."""
    import re

    s = re.sub(r"[^a-z0-9.\-]+", "-", str(text).lower()).strip("-.")
    return s or "axis"


def _toml_name(path) -> str | None:
    """The ``name`` of an axis file, read without building the model (None when the
    file cannot be read or names nothing)."""
    import tomllib

    try:
        with open(path, "rb") as fh:
            name = tomllib.load(fh).get("name")
    except (OSError, ValueError):
        return None
    return name if isinstance(name, str) and name.strip() else None


def document_stem(config, model=None) -> str:
    """The file name (without suffix) of the document: ``dither-design`` for the
    built-in model, else the slug of the model's name (its ``name``, which defaults to
    the file's stem); a configuration that cannot be loaded is named by its file's
    ``name`` entry or stem, so that a failed build removes only its own document."""
    if config is None:
        return BUILT_IN_STEM
    name = getattr(model, "name", None) if model is not None else None
    stem = slug(name or _toml_name(config) or Path(config).stem)
    return f"axis-{stem}" if stem == BUILT_IN_STEM else stem


def remove_outputs(out: Path, stem: str) -> None:
    """Remove the PDF and typst sources of an earlier build under the final names, so
    that a failed build never leaves an older document looking current."""
    for name in (f"{stem}.pdf", f"{stem}.typ", f"{stem}.failed.typ"):
        (Path(out) / name).unlink(missing_ok=True)

MDEG = math.pi / 180.0 * 1e-3
DEG = math.pi / 180.0

#: Raised-cosine ramp-in of every dither, s: switching a dither on abruptly rings the
#: lightly damped structure (docs/paper.md, pitfalls); 5 s ends well before the 35-40 s window.
RAMP = 5.0

#: Samples of the exact limit-cycle orbit (see Context.predictions).
LC_SAMPLES = 40000

#: The paper's headline numbers (section IV, tracking at 0.3 mdeg/s), SI.
PAPER = {
    "rate": 0.3 * MDEG,
    "frequency": 30.0,
    "amplitude": 0.18 * DEG,
    "pp_xel_off": 1.4 * MDEG,
    "max_el_off": 0.19 * MDEG,
    "max_el_on": 0.014 * MDEG,
    "max_xel_off": 1.4 * MDEG,
    "max_xel_on": 0.08 * MDEG,
    "friction_bound": 5642.0,
}


class ReportError(RuntimeError):
    """A section cannot be written: its inputs are missing or not trustworthy."""


# ---------------------------------------------------------------------------------------
# typst markup helpers
# ---------------------------------------------------------------------------------------
_ESCAPE = str.maketrans({c: "\\" + c for c in "\\#$*_@<>`[]~="})


def esc(text) -> str:
    """Plain text as typst markup (special characters escaped; ``//`` would open a
    comment)."""
    return str(text).translate(_ESCAPE).replace("//", "/\\/")


def num(value, unit: str = "", *, digits: int = 3, what: str = "a number",
        factor: float = 1.0) -> str:
    """A finite number in ``unit`` (``value`` in SI divided by ``factor``), as markup.

    Raises :class:`ReportError` for a missing or non-finite value: a report never prints
    "nan" where a number belongs.
    """
    if value is None:
        raise ReportError(f"{what} is missing")
    try:
        x = float(value) / factor
    except (TypeError, ValueError):
        raise ReportError(f"{what} is not a number: {value!r}") from None
    if not math.isfinite(x):
        raise ReportError(f"{what} is not finite: {value!r}")
    text = fmt(x, digits)
    return f"{text} {esc(pretty_unit(unit))}".strip() if unit else text


def fmt(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits: fixed point from 1e-4 to 1e6, else
    ``m × 10^e``; trailing zeros dropped; a true minus sign."""
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)))
    if -4 <= e < 6:
        text = f"{x:.{max(digits - 1 - e, 0)}f}"
        if "." in text:
            text = text.rstrip("0").rstrip(".")
    else:
        mant = f"{x / 10**e:.{digits - 1}f}"
        if "." in mant:
            mant = mant.rstrip("0").rstrip(".")
        text = f"{mant} × 10#super[{e}]"
    return text.replace("-", "−")


def pretty_unit(unit: str) -> str:
    """``kg m^2`` -> ``kg m²`` and the like."""
    for a, b in (("^-1", "⁻¹"), ("^2", "²"), ("^3", "³")):
        unit = unit.replace(a, b)
    return unit


def mdeg(value, what="an angle", digits=3) -> str:
    return num(value, "mdeg", factor=MDEG, what=what, digits=digits)


def table(header: list[str], rows: list[list[str]], *, caption: str, label: str = "",
          align: str | None = None, columns: str | None = None) -> str:
    """A typst table in a figure (cells are markup; ``columns`` a typst column spec).

    A table of more than 12 rows may break across pages (its header repeats); a shorter
    one stays in one piece."""
    cols = len(header)
    for r in rows:
        if len(r) != cols:
            raise ValueError(f"table row {r!r} has {len(r)} cells, header has {cols}")
    al = align or "(" + ", ".join(["left"] + ["right"] * (cols - 1)) + ")"
    lab = f" <{label}>" if label else ""
    fig = (f"#figure(table(columns: {columns or cols}, align: {al}, "
           f"table.header(..({', '.join(f'[{c}]' for c in header)},)), "
           f"{', '.join(f'[{c}]' for r in rows for c in r)}),\n"
           f"  caption: [{caption}], kind: table){lab}\n")
    if len(rows) > 12:
        return "#[#show figure: set block(breakable: true)\n" + fig + "]\n"
    return fig


def equation(markup: str, label: str = "", tag: str | None = None) -> str:
    """A display equation; ``tag`` (for example "eq. 6") is printed at the right, so
    the document's equations carry the paper's numbers."""
    lab = f" <{label}>" if label else ""
    if tag is None:
        return f"$ {markup} ${lab}\n"
    return (f'#math.equation(block: true, numbering: _ => "({esc(tag)})", '
            f"$ {markup} $){lab}\n")


# ---------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------
@dataclass
class Section:
    """One section of the document: its heading, markup and figures (name -> Figure)."""

    title: str
    body: str
    figures: dict = field(default_factory=dict)


@dataclass
class Options:
    config: Path | None = None
    out: Path = DEFAULT_OUT
    rate: float = PAPER["rate"]
    quick: bool = False
    cache: bool = True
    allow_missing: bool = False
    cache_dir: Path | None = None  # default: <out>/cache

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


def need(what: str, section: str, loader: Callable):
    """Return ``loader()``, or raise :class:`ReportError` naming what is lacking.

    ``section`` names the part of the document the item belongs to (the build adds the
    section being written when it reports the error).
    """
    try:
        return loader()
    except ReportError:
        raise
    except (ImportError, AttributeError) as exc:
        raise ReportError(f"needs {what} (for {section}), which is not available "
                          f"({type(exc).__name__}: {exc})") from None


class Context:
    """The model and everything computed from it, each item once, on first use."""

    def __init__(self, opts: Options, progress: Callable[[str], None] = print):
        self.opts = opts
        self.progress = progress
        self.cache_dir = Path(opts.cache_dir) if opts.cache_dir else Path(opts.out) / "cache"
        self.cache = Cache(self.cache_dir, enabled=opts.cache)
        # runs: full length as in the paper, shortened with --quick (tests, drafts)
        self.duration = 16.0 if opts.quick else 40.0
        self.window = (self.duration - 5.0, self.duration)
        #: step of every run without dither, s: 1 ms resolves the stick-slip (halving it
        #: moves the peak-to-peak error by 0.03 %, toolkit.telescope)
        self.dt = 1e-3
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
    @cached_property
    def telescope(self):
        return need("toolkit.telescope (gbt, from_toml)", "the model",
                    lambda: __import__("toolkit.telescope", fromlist=["gbt"]))

    @cached_property
    def model(self):
        tel = self.telescope
        if self.opts.config is None:
            return self.step("building the built-in GBT model", tel.gbt)
        path = self.opts.config
        try:
            return self.step(f"loading the model {path}", lambda: tel.from_toml(path))
        except (ValueError, TypeError, OSError) as exc:
            raise ReportError(f"configuration {path}: {exc}") from None

    @cached_property
    def config_path(self) -> Path | None:
        """The parameter file the model came from (the package's own for the built-in)."""
        if self.opts.config is not None:
            return Path(self.opts.config)
        data = ROOT / "toolkit" / "data" / "gbt.toml"
        return data if data.exists() else None

    @property
    def rate(self) -> float:
        return self.opts.rate

    # -- simulations (cached) ----------------------------------------------------------
    def dither_dt(self, dither) -> float:
        """Step of a run with ``dither``, s: the one that resolves it
        (:func:`toolkit.steps.resolving_step`, also the validation's default; at least
        ``STEPS_PER_PERIOD`` steps per dither period, at most 1 ms). At 1 ms a 30 Hz
        dither has 33 steps per period, and the wheel held for one step at each reversal
        adds a slow error that is an artefact of the step."""
        if dither is None:
            return self.dt
        steps = need("toolkit.steps.resolving_step", "the dithered runs",
                     lambda: __import__("toolkit.steps", fromlist=["x"]))
        m = self.model
        return steps.resolving_step(m.plant, m.friction,
                                    {"rate": self.rate, "dither": dither})[0]

    def track(self, label: str, dither=None, dt=None):
        m = self.model
        dt = self.dither_dt(dither) if dt is None else dt
        key = (m.plant, m.friction, self.rate, _dither_key(dither), self.duration, dt)

        def run():
            import warnings

            with warnings.catch_warnings():  # the 1 ms step check is coarse on purpose
                warnings.simplefilter("ignore", UserWarning)
                return m.track(self.rate, dither=dither, duration=self.duration, dt=dt)

        return self.step(f"simulating {label}",
                         lambda: self.cache.get("track", key, run))

    @cached_property
    def run_off(self):
        return self.track("tracking without dither")

    @cached_property
    def design(self):
        select = need("toolkit.design.select_dither", "the dither design",
                      lambda: __import__("toolkit.design", fromlist=["x"]).select_dither)
        m = self.model
        return self.step("selecting the dither (linear analysis, no simulation)",
                         lambda: select(m, m.friction, self.rate))

    @property
    def feasible(self) -> bool:
        """Whether a dither meets every constraint; the document is written either way
        (an infeasible design says which constraints conflict and what relaxes them)."""
        return bool(self.design.feasible)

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
        of the chosen dither, as in toolkit.sweep.robustness (of the paper's 30 Hz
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
        Dither = type(self.chosen_dither)
        return Dither(PAPER["amplitude"], PAPER["frequency"], "sine", ramp=RAMP)

    @cached_property
    def run_paper(self):
        return self.track("tracking with the paper's dither (0.18 deg/s, 30 Hz)",
                          self.run_paper_dither)

    @cached_property
    def predictions(self):
        lc = need("toolkit.limitcycle.predict_limit_cycle", "the limit-cycle prediction",
                  lambda: __import__("toolkit.limitcycle", fromlist=["x"]).predict_limit_cycle)
        m = self.model
        out = {}
        # the exact orbit sampled at 40000 points: the pinion torque rings during each slip
        # and the default 4000 points miss 3 % of its peak-to-peak (the pointing outputs
        # are the same to 1e-5 either way)
        opts = {"exact": {"samples": LC_SAMPLES}, "df": {}}
        for method in ("exact", "df"):
            out[method] = self.step(
                f"predicting the limit cycle ({method})",
                lambda method=method: self.cache.get(
                    "limitcycle", (m.plant, m.friction, self.rate, method,
                                   sorted(opts[method].items())),
                    lambda: _storable(lc(m.plant, m.friction, {"rate": self.rate},
                                         method=method, **opts[method]))))
        return out

    @cached_property
    def settled(self):
        """The settled simulated cycle beside the exact one
        (:func:`toolkit.limitcycle.compare_with_simulation`, its default run of at least
        200 s and 5 periods, at the undithered step), or the reason there is none."""
        ex = self.predictions["exact"]
        if not getattr(ex, "exists", False):
            return None, f"no exact cycle to compare ({getattr(ex, 'reason', '')})"
        cmp = need("toolkit.limitcycle.compare_with_simulation", "the limit-cycle comparison",
                   lambda: __import__("toolkit.limitcycle",
                                      fromlist=["x"]).compare_with_simulation)
        m = self.model
        key = (m.plant, m.friction, self.rate, self.dt, float(ex.period),
               int(ex.events_per_period), LC_SAMPLES)

        def run():
            try:
                return cmp(ex, m.plant, m.friction, {"rate": self.rate}, dt=self.dt), ""
            except ValueError as exc:
                return None, str(exc)

        return self.step("simulating the settled limit cycle (several orbits)",
                         lambda: self.cache.get("settled", key, run))

    @cached_property
    def chart(self):
        dc = need("toolkit.design.design_chart", "the dither design",
                  lambda: __import__("toolkit.design", fromlist=["x"]).design_chart)
        m = self.model
        return self.step("design chart (linear analysis)",
                         lambda: dc(m, m.friction, self.rate))

    @cached_property
    def validation(self):
        validate = need("toolkit.validation.validate", "the validation",
                        lambda: __import__("toolkit.validation", fromlist=["x"]).validate)
        m, d = self.model, self.design
        # dt not given: the validation's own step (STEPS_PER_PERIOD per dither period)
        kwargs = {"duration": self.duration, "window": self.window, "ramp": RAMP}
        if self.opts.quick:
            kwargs["amplitudes"] = d.amplitude * np.geomspace(0.25, 4.0, 7)
        key = (m.plant, m.friction, self.rate, _design_key(d),
               sorted((k, v) for k, v in kwargs.items()))
        label = "validating the design: simulated amplitude sweep (Fig. 8)"
        return self.step(label, lambda: self.cache.get("validation", key,
                                                       lambda: validate(d, m, **kwargs)))

    @cached_property
    def robustness(self):
        rob = need("toolkit.sweep.robustness", "the validation",
                   lambda: __import__("toolkit.sweep", fromlist=["x"]).robustness)
        sw = __import__("toolkit.sweep", fromlist=["x"])
        n = 8 if self.opts.quick else 48
        m, d = self.model, self.chosen_dither
        # the published ranges (paper eq. 2-3, the low rates of its introduction) and
        # +-50 % of the model's vc, passed explicitly so the document prints what ran
        ranges = {"rate_range": sw.RATE_RANGE, "mu_range": sw.MU_RANGE,
                  "a_range": sw.A_RANGE,
                  "vc_range": tuple(f * m.friction.vc for f in sw.VC_SCALE)}
        # dt unset: each case at the step resolving the dither at its own rate and
        # friction (toolkit.steps), with and without the dither alike
        dt = None
        key = (m.plant, m.friction, _dither_key(d), n, 1, self.duration, "resolving",
               self.window,
               sorted(ranges.items()))
        result = self.step(
            f"robustness over friction uncertainty ({n} cases, {2 * n} runs)",
            lambda: self.cache.get("robustness", key, lambda: rob(
                m, d, n=n, seed=1, cache_dir=self.cache_dir / "sweep",
                duration=self.duration, dt=dt, window=self.window, progress=False,
                **ranges)))
        return result, ranges


def _storable(result):
    """The result without its plotting handle (a python-control response holding
    closures, which cannot be pickled); the document reads numbers, not that handle."""
    import dataclasses

    if dataclasses.is_dataclass(result) and any(f.name == "_df" for f in
                                                dataclasses.fields(result)):
        return dataclasses.replace(result, _df=None)
    return result


def _dither_key(d):
    """What determines a dither signal (the seed only for the random waveform)."""
    if d is None:
        return None
    seed = int(getattr(d, "seed", 0) or 0) if d.waveform == "gaussian" else 0
    return (float(d.amplitude), float(d.frequency), str(d.waveform), float(d.ramp), seed,
            float(getattr(d, "phase", 0.0)))


def _design_key(d):
    return (float(d.amplitude), float(d.frequency), str(d.waveform))


#: The sections in order: (number, title, function name in reports/sections.py).
SECTIONS = [
    ("1", "Summary", "summary"),
    ("2", "The model", "model"),
    ("3", "Friction", "friction"),
    ("4", "Without dither", "without_dither"),
    ("5", "Theory", "theory"),
    ("6", "Dither design", "dither_design"),
    ("7", "Validation", "validation"),
    ("8", "Errata, assumptions and reproducibility", "reproducibility"),
    ("9", "Friction model", "reports.friction_model:friction_model"),
]
SECTION_TITLES = [title for _, title, _ in SECTIONS]


def _sections():
    from reports import sections

    def resolve(fn):  # "module:function" for a section kept in its own module
        if ":" in fn:
            mod, name = fn.split(":")
            return getattr(importlib.import_module(mod), name)
        return getattr(sections, fn)

    return [(n, title, resolve(fn)) for n, title, fn in SECTIONS]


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
    if path is None or not Path(path).exists():
        return None
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# ---------------------------------------------------------------------------------------
# the build
# ---------------------------------------------------------------------------------------
def _save_figure(fig, path: Path) -> None:
    fig.savefig(path, format="svg")
    fig.clear()


@dataclass
class BuildResult:
    """What a build wrote: the PDF, its time, the cache use, the sections missing
    (only with ``allow_missing``) and the step timings."""

    path: Path
    seconds: float
    cache_hits: int
    cache_misses: int
    missing: list
    timings: list


def build(opts: Options, progress: Callable[[str], None] = print) -> BuildResult:
    """Build the PDF ``opts.out / (document_stem + ".pdf")``. Raises
    :class:`ReportError` naming what failed; then neither that PDF nor an earlier
    build's typst source exists under the final names (the source of a failed
    typesetting is kept as ``<stem>.failed.typ``). Other axes' documents are left."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams.update({"svg.fonttype": "path", "font.size": 9,
                                "axes.titlesize": 9, "axes.labelsize": 9,
                                "legend.fontsize": 8})
    import typst

    t_start = time.perf_counter()
    out = Path(opts.out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(opts, progress)
    progress("[0/8] model")
    try:
        _ = ctx.model  # a broken configuration fails first, naming the file and key
    except Exception as exc:
        remove_outputs(out, document_stem(opts.config))
        if isinstance(exc, ReportError):
            raise
        raise ReportError(f"model: {type(exc).__name__}: {exc}") from None
    stem = document_stem(opts.config, ctx.model)
    target = out / f"{stem}.pdf"
    remove_outputs(out, stem)  # a failed build must not leave the old one looking current
    figdir = out / ("figures" if stem == BUILT_IN_STEM else f"{stem}.figures")
    shutil.rmtree(figdir, ignore_errors=True)
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=out))
    try:
        bodies, missing = [], []
        for number, title, fn in _sections():
            progress(f"[{number}/{len(SECTIONS)}] {title}")
            try:
                sec = fn(ctx)
            except Exception as exc:  # any failure of a section fails the build, named
                if isinstance(exc, ReportError):
                    msg = f"section {number} ({title}): {exc}"
                else:
                    where = traceback.extract_tb(exc.__traceback__)[-1]
                    msg = (f"section {number} ({title}): {type(exc).__name__}: {exc} "
                           f"(at {Path(where.filename).name}:{where.lineno})")
                if not opts.allow_missing:
                    raise ReportError(msg) from None
                missing.append(msg)
                progress(f"  NOT AVAILABLE: {msg}")
                bodies.append(f"= {title}\n\n#block(fill: red.lighten(85%), inset: 8pt, "
                              f"width: 100%)[*Not yet available.* {esc(msg)}]\n")
                continue
            for name, fig in sec.figures.items():
                if fig is None:
                    raise ReportError(f"section {number} ({title}): figure {name} is missing")
                _save_figure(fig, work / f"{name}.svg")
            # floats of a section are placed before the next section starts
            bodies.append(f"#place.flush()\n= {sec.title}\n\n{sec.body}\n")
        draft = None
        if missing:
            draft = (f"{len(missing)} of 8 sections are missing (built with --allow-missing); "
                     "this is not a design document.")
        elif opts.quick:
            draft = ("Quick build (shortened runs and sweeps, --quick): numbers are not for "
                     "design.")
        shutil.copy(HERE / "template.typ", work / "template.typ")
        meta = [esc(x) for x in _meta(ctx)]
        main = (
            '#import "template.typ": report, keybox\n'
            f'#show: report.with(title: [Dither design for low-rate tracking], '
            f'subtitle: [{esc(_subtitle(ctx))}], '
            f'meta: ({", ".join(f"[{m}]" for m in meta)},), '
            f'draft: {"none" if draft is None else "[" + esc(draft) + "]"}, '
            f'mark: "{"INCOMPLETE" if missing else "QUICK BUILD"}")\n\n'
            + "\n".join(bodies))
        (work / "main.typ").write_text(main)
        progress("typesetting")
        tmp_pdf = work / f"{stem}.pdf"
        try:
            # typst's embedded fonts only, so the document looks the same on every machine
            typst.compile(str(work / "main.typ"), output=str(tmp_pdf), root=str(work),
                          ignore_system_fonts=True)
        except Exception as exc:  # typst.TypstError carries the diagnostic
            detail = getattr(exc, "diagnostic", "") or str(exc)
            shutil.copy(work / "main.typ", out / f"{stem}.failed.typ")
            raise ReportError(f"typesetting failed: {detail} (source kept in "
                              f"{out / (stem + '.failed.typ')})") from None
        if not tmp_pdf.exists() or tmp_pdf.stat().st_size == 0:
            raise ReportError("typesetting produced no PDF")
        # the figures (SVG) and the typst source beside the PDF, for reuse and review
        shutil.rmtree(figdir, ignore_errors=True)
        figdir.mkdir()
        for svg in work.glob("*.svg"):
            shutil.copy(svg, figdir / svg.name)
        shutil.copy(work / "main.typ", out / f"{stem}.typ")
        os.replace(tmp_pdf, target)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    total = time.perf_counter() - t_start
    progress(f"wrote {target} in {total:.1f} s (cache: {ctx.cache.hits} hits, "
             f"{ctx.cache.misses} computed"
             + (f"; not cacheable: {', '.join(ctx.cache.unstorable)})" if ctx.cache.unstorable
                else ")"))
    return BuildResult(target, total, ctx.cache.hits, ctx.cache.misses, missing, ctx.timings)


def _subtitle(ctx) -> str:
    try:
        name = getattr(ctx.model, "name", None) or (
            "built-in GBT model" if ctx.opts.config is None else Path(ctx.opts.config).name)
    except ReportError:
        name = "model not available"
    return f"{name}, azimuth tracking at {ctx.rate / MDEG:.3g} mdeg/s"


def _meta(ctx) -> list[str]:
    commit = git_commit()
    return [f"dither-toolkit {code_identity()}",
            f"commit {commit[:12] + ('-dirty' if commit.endswith('-dirty') else '')}"
            if commit else "not in a git checkout",
            _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")]


def _parse(argv) -> Options:
    from toolkit.units import parse_quantity

    p = argparse.ArgumentParser(prog="python -m reports.build", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", type=Path, default=None,
                   help="model parameter file (TOML); default: the built-in GBT model")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"output folder (default {DEFAULT_OUT.relative_to(ROOT)})")
    p.add_argument("--rate", default="0.3mdeg/s",
                   help="azimuth tracking rate with its unit (default 0.3mdeg/s)")
    p.add_argument("--quick", action="store_true",
                   help="shortened runs and sweeps (tests, drafts); marked in the document")
    p.add_argument("--no-cache", action="store_true", help="recompute every simulation")
    p.add_argument("--allow-missing", action="store_true",
                   help="development only: write unavailable sections as notices and mark "
                        "the document incomplete instead of failing")
    a = p.parse_args(argv)
    if a.out.exists() and not a.out.is_dir():
        _usage(f"--out: {str(a.out)!r} exists and is not a folder")
    base = a.out
    while not base.exists() and base != base.parent:
        base = base.parent
    if not os.access(base, os.W_OK):
        _usage(f"--out: folder {str(base)!r} is not writable")
    if a.config is not None and not a.config.is_file():
        if a.out.is_dir():
            remove_outputs(a.out, document_stem(a.config))
        _usage(f"--config: no such file {str(a.config)!r}")
    try:
        rate = parse_quantity(a.rate, "rate", name="--rate")
    except ValueError as exc:
        _usage(str(exc))
    if rate <= 0:
        _usage(f"--rate must be > 0, got {a.rate!r}")
    return Options(config=a.config, out=a.out, rate=rate, quick=a.quick,
                   cache=not a.no_cache, allow_missing=a.allow_missing)


def _usage(message: str):
    """Bad input: one line on stderr, exit status 2."""
    sys.stderr.write(f"python -m reports.build: error: {' '.join(str(message).split())}\n")
    raise SystemExit(2)


def main(argv=None) -> int:
    opts = _parse(sys.argv[1:] if argv is None else argv)
    print(f"building the dither design document in {opts.out}", flush=True)
    try:
        build(opts, progress=lambda s: print(s, flush=True))
    except ReportError as exc:
        stem = document_stem(opts.config)
        print(f"report build FAILED: {exc}\nno PDF written ({Path(opts.out) / stem}.pdf and "
              "its source removed, if any)", file=sys.stderr)
        return 1
    except OSError as exc:  # the output folder refused a write
        _usage(f"--out {opts.out}: cannot write: {exc.strerror or exc}")
    return 0


if __name__ == "__main__":
    # Run the importable module, not this __main__ copy, so that the sections and this
    # entry share one ReportError class.
    from reports.build import main as _main

    raise SystemExit(_main())
