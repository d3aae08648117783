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
sweep resumes without recomputing. Each record carries its full key, its case and a
SHA-256 of both with the statistics; a record that fails any check (unreadable, not
JSON, another key or case, a wrong checksum, a statistic that is not finite or out of
range) is reported once as a :class:`CacheRecordWarning` naming the file and
recomputed, never used.

Everything is SI: rad, rad/s, Hz, s. Friction parameters mu and a are dimensionless.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (friction law), eq. 2 (Tc = mu r F), eq. 3 (Ts = a Tc),
   eq. 8 (dither), section IV (30 Hz, 0.18 deg/s, statistics over 35-40 s, Fig. 8 and 10).
"""

from __future__ import annotations

import csv
import ctypes
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import (
    FIRST_COMPLETED,
    Executor,
    Future,
    ProcessPoolExecutor,
    as_completed,
    wait,
)
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from toolkit.core import checks as check
from toolkit.core import summary as _summary
from toolkit.core.files import atomic_write, code_identity
from toolkit.core.units import MDEG, SIGNAL_UNITS, counted
from toolkit.errors import CacheRecordWarning, NoWorkerError  # noqa: F401 (re-exported)
from toolkit.friction.waveforms import WAVEFORMS

#: bump when the meaning of a cached row changes, so that old cache files are not reused
CACHE_VERSION = 3

#: grid axes and what they hold (SI)
AXES: dict[str, str] = {
    "amplitude": "commanded dither amplitude, azimuth rate, rad/s (0 = no dither)",
    "frequency": "dither frequency, Hz",
    "waveform": "dither waveform: sine, triangle, square or gaussian",
    "rate": "tracking rate, azimuth, rad/s",
    "mu": "rolling friction coefficient, dimensionless (paper eq. 2)",
    "a": "stiction ratio Ts/Tc, dimensionless (paper eq. 3)",
    "vc": "wheel-rate threshold of the friction law, rad/s (paper eq. 1)",
    "seed": "seed of the gaussian dither, integer",
}

#: statistics recorded per case (all over the window ``t0 <= t <= t1``)
STATISTICS: dict[str, str] = {
    "max_el": "maximum |elevation error|, rad",
    "max_xel": "maximum |cross-elevation error|, rad",
    "pp_el": "peak-to-peak elevation error, rad",
    "pp_xel": "peak-to-peak cross-elevation error, rad",
    "stuck_fraction": "fraction of steps with the wheels stuck, 0-1",
    "max_stuck_time": "longest uninterrupted stuck interval, s",
}




# ---------------------------------------------------------------------------------------
# the table
# ---------------------------------------------------------------------------------------

@dataclass(repr=False)
class Table(_summary.Summary):
    """A tidy table: one row per case, one column per parameter or statistic.

    Parameters
    ----------
    rows : list of dict
        The rows; every row has the same keys, in the order of ``columns``.
    columns : tuple of str
        Column names, in order.
    units : dict
        Column name -> unit (SI; ``"1"`` for dimensionless, ``""`` for text).

    Notes
    -----
    ``table["max_xel"]`` returns a column as a numpy array (text columns as an object
    array); ``table[i]`` returns row ``i`` as a dict. pandas is deliberately not needed.
    """

    rows: list[dict]
    columns: tuple[str, ...]
    units: dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, key):
        if isinstance(key, str):
            if key not in self.columns:
                raise KeyError(f"column must be one of {', '.join(self.columns)}, got {key!r}")
            values = [row[key] for row in self.rows]
            if all(isinstance(v, bool | np.bool_) for v in values) and values:
                return np.asarray(values, dtype=bool)
            if all(isinstance(v, int | float | np.integer | np.floating) for v in values):
                return np.asarray(values, dtype=float)
            return np.asarray(values, dtype=object)
        return self.rows[key]

    def __iter__(self):
        return iter(self.rows)

    def _summary(self):
        rows = []
        for c in self.columns:
            col = self[c]
            si = self.units.get(c, "")
            if col.dtype == bool:
                rows.append((c, f"{int(col.sum())} of {col.size} true", ""))
            elif col.dtype == object:
                rows.append((c, tuple(dict.fromkeys(str(v) for v in col)), ""))
            else:
                unit = "deg/s" if c == "amplitude" else _summary.display_unit(si)
                rows.append((c, col, unit))
        return f"Table: {len(self)} rows x {len(self.columns)} columns", rows

    def to_csv(self, path=None) -> str:
        """Write the table as CSV (header = column names with their SI unit, as
        ``max_xel [rad]``; text and boolean columns without; see ``units``).

        Floats are written with ``repr`` so that reading them back gives the same
        bits. The file is written atomically (temporary file, then ``os.replace``).
        Returns the CSV text.
        """
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow([column_header(c, self.units.get(c, "")) for c in self.columns])
        for row in self.rows:
            writer.writerow([_cell(row[c]) for c in self.columns])
        text = buf.getvalue()
        if path is not None:
            atomic_write(Path(path), text)
        return text

    @classmethod
    def from_csv(cls, path) -> Table:
        """Read a table written by :meth:`to_csv` (numbers come back as floats).

        Headers with a unit (``max_xel [rad]``) and without (files of earlier versions,
        SI by the column's documented unit) both read; ``units`` comes from the header
        when it has one."""
        with open(path, newline="") as fh:
            reader = csv.reader(fh)
            parsed = [split_header(h) for h in next(reader)]
            header = tuple(name for name, _ in parsed)
            rows = [{c: _parse_cell(v) for c, v in zip(header, line, strict=True)}
                    for line in reader]
        units = {c: (u if u is not None else SIGNAL_UNITS.get(c, "")) for c, u in parsed}
        return cls(rows=rows, columns=header, units=units)

    def plot(self, x: str, y: str, *, hue: str | None = None, ax=None, scale: float = 1.0,
             ylabel: str | None = None, unit: str | None = None):
        """Plot column ``y`` against ``x``, one line per value of ``hue``; returns a
        ``matplotlib.figure.Figure``.

        ``unit`` draws ``y`` in that unit of :data:`toolkit.core.units.UNITS` (``"mdeg"`` for
        ``max_xel``); else ``y`` is multiplied by ``scale`` and labelled ``ylabel`` (by
        default with the column's SI unit). ``ax``: an axes to draw on.
        """
        from toolkit.core.units import UNITS
        from toolkit.plotting import figures

        for c in (x, y) + (() if hue is None else (hue,)):
            if c not in self.columns:
                raise check.ParameterError(
                    "x" if c == x else "y" if c == y else "hue",
                    f"columns are {', '.join(self.columns)}; got {c!r}")
        if unit is not None:
            check.choice("unit", unit, tuple(UNITS))
            scale, ylabel = 1.0 / UNITS[unit][1], ylabel or f"{y} [{unit}]"
        fig, (a,) = figures.result_axes(ax, 1, height=3.2)
        groups = {None: list(range(len(self)))} if hue is None else {}
        if hue is not None:
            for i, row in enumerate(self.rows):
                groups.setdefault(row[hue], []).append(i)
        xs, ys = self[x], self[y] * scale
        for key, idx in groups.items():
            order = sorted(idx, key=lambda i: xs[i])
            label = None if key is None else f"{hue} = {key:g}" if isinstance(key, float) \
                else f"{hue} = {key}"
            a.plot(xs[order], ys[order], marker="o", label=label)
        a.set_xlabel(f"{x} [{self.units.get(x, '') or '1'}]")
        a.set_ylabel(ylabel or f"{y} [{self.units.get(y, '') or '1'}]")
        if hue is not None:
            a.legend()
        by = "" if hue is None else f", by {hue}"
        return figures.titled(fig, f"{y} against {x}{by} ({len(self)} cases)", ax)


def column_header(name: str, unit: str) -> str:
    """A CSV column header with its unit: ``"max_xel [rad]"`` (``name`` alone for text
    or boolean columns, whose unit is "")."""
    return f"{name} [{unit}]" if unit else name


def split_header(text: str) -> tuple[str, str | None]:
    """``"max_xel [rad]"`` -> ``("max_xel", "rad")``; a header without a unit gives
    ``(name, None)``."""
    text = text.strip()
    if text.endswith("]") and " [" in text:
        name, _, unit = text[:-1].rpartition(" [")
        return name.strip(), unit
    return text, None


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool | np.bool_):
        return "true" if v else "false"
    if isinstance(v, float | np.floating):
        return repr(float(v))
    return v


def _parse_cell(text: str):
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return float(text)
    except ValueError:
        return text


# ---------------------------------------------------------------------------------------
# cases
# ---------------------------------------------------------------------------------------

def _nominal(model) -> dict:
    """The model's own friction parameters mu, a, vc (the defaults of a sweep).

    mu is read from ``model.params`` (None when the model does not state it; a grid
    cannot then vary mu)."""
    fr = model.friction
    params = getattr(model, "params", None) or {}
    return {"mu": _param_value(params, "mu"), "a": fr.Ts / fr.Tc, "vc": fr.vc}


def _param_value(params, key):
    value = params.get(key) if isinstance(params, Mapping) else getattr(params, key, None)
    if isinstance(value, Mapping):
        value = value.get("value")
    elif value is not None and hasattr(value, "value"):
        value = value.value
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        return None


def expand_grid(grid) -> list[dict]:
    """The list of cases of a grid.

    Parameters
    ----------
    grid : dict or sequence of dict
        A dict maps axis names (see :data:`AXES`) to a value or a sequence of values; the
        cases are the Cartesian product, last axis varying fastest. A sequence of dicts
        lists the cases explicitly (as a Monte Carlo study does).

    Returns
    -------
    list of dict
        One dict per case, holding only the axes given.
    """
    if isinstance(grid, Mapping):
        names = list(grid)
        for name in names:
            _check_axis(name)
        values = []
        for name in names:
            v = grid[name]
            if isinstance(v, str) or not isinstance(v, Iterable):
                v = [v]
            v = list(np.asarray(v).tolist()) if not isinstance(v, list | tuple) else list(v)
            if not v:
                raise check.ParameterError(
                    f"grid[{name!r}]",
                    f"grid[{name!r}] must hold at least one value, got {grid[name]!r}")
            values.append(v)
        cases = [dict(zip(names, combo, strict=True)) for combo in itertools.product(*values)]
    elif isinstance(grid, Sequence) and not isinstance(grid, str):
        cases = []
        for i, case in enumerate(grid):
            if not isinstance(case, Mapping):
                raise check.ParameterTypeError(
                    f"grid[{i}]", f"grid[{i}] must be a dict of axis -> value, got {case!r}")
            for name in case:
                _check_axis(name)
            cases.append(dict(case))
    else:
        raise check.ParameterTypeError(
            "grid", f"grid must be a dict of axis -> values or a list of dicts, got {grid!r}")
    if not cases:
        raise check.ParameterError("grid", "grid must hold at least one case, got none")
    return cases


def grid_size(grid) -> int:
    """Number of cases of a grid (see :func:`expand_grid`), computed without building
    them."""
    if isinstance(grid, Mapping):
        size = 1
        for v in grid.values():
            size *= 1 if isinstance(v, str) or not isinstance(v, Iterable) else len(v)
        return size
    return len(grid) if isinstance(grid, Sequence) and not isinstance(grid, str) else 1


#: bytes a case takes in the sweep's own lists (case, key, statistics, row): 1.54 KB
#: measured with tracemalloc over 20 000 cases, rounded up
CASE_BYTES = 2048


def _check_sweep_memory(model, settings, concurrent: int, n_cases: int, max_memory,
                        dt=None) -> None:
    """Memory of the sweep's case lists (:data:`CASE_BYTES` per case) and of the runs in
    flight at once (one per local worker), from the model's plant at the sweep's step
    (``dt``, else the settings', else the undithered default), and the steps of a case
    (at most :data:`MAX_CASE_STEPS`); refused before any case is built, and again at
    the shortest per-case step once the steps are known."""
    from toolkit.simulation.resources import ResourceLimitError, check_memory
    from toolkit.simulation.simulator import discretize, n_steps_for, run_memory
    from toolkit.simulation.steps import UNDITHERED_STEP

    if dt is None:
        dt = settings["dt"] if settings["dt"] is not None else UNDITHERED_STEP
    dplant = discretize(model.plant, dt)
    n = n_steps_for(settings["duration"], dt)
    what = (f"a sweep of {counted(n_cases, 'case')}, {counted(concurrent, 'run')} at once of "
            f"duration "
            f"{settings['duration']!r} s at dt={dt!r} s ({n} steps each),")
    # a case runs through the window statistics of the compiled loop: no stored trace,
    # the rate and the dither generated inside it
    needed = concurrent * run_memory(dplant, n, stored=False, array_inputs=0) \
        + n_cases * CASE_BYTES
    check_memory(needed, max_memory, what, "duration")
    if n > MAX_CASE_STEPS:
        raise ResourceLimitError(
            "duration", f"a sweep case of duration {settings['duration']!r} s at dt={dt!r} s "
                        f"has {n:.3g} steps per case, more than the {MAX_CASE_STEPS:.0e} a "
                        f"sweep case may have (about half a minute of computing each); "
                        f"shorten the runs (--duration) or lengthen the step (--dt)")


#: most steps of one sweep case (about 25 s of computing for the GBT-like model on this
#: project's test machine): a case keeps no trace, so only its time bounds it
MAX_CASE_STEPS = 10**8


def _check_axis(name):
    if name not in AXES:
        raise check.ParameterError(
            "grid", f"grid axis must be one of {', '.join(AXES)}, got {name!r}")


def _complete(case: dict, nominal: dict, settings: dict) -> dict:
    """Fill in the defaults and check every value; returns the full case."""
    full = {"amplitude": 0.0, "frequency": 30.0, "waveform": "sine",
            "rate": 0.3 * MDEG, **nominal, "seed": 0}
    full.update(case)
    full["amplitude"] = check.nonnegative("amplitude", _num(full["amplitude"]))
    full["frequency"] = check.positive("frequency", _num(full["frequency"]))
    full["waveform"] = check.choice("waveform", full["waveform"], WAVEFORMS)
    full["rate"] = check.positive("rate", _num(full["rate"]))
    if full["mu"] is None:
        if "mu" in case:
            raise check.ParameterError(
                "mu", f"mu: the model states no friction coefficient mu in its params, "
                      f"so mu cannot be varied (got mu={case['mu']!r})")
    else:
        full["mu"] = check.positive("mu", _num(full["mu"]))
    full["a"] = check.real_scalar("a", _num(full["a"]))
    if full["a"] < 1.0:
        raise check.ParameterError(
            "a", f"a must be >= 1 (stiction at least Coulomb), got {full['a']!r}")
    full["vc"] = check.positive("vc", _num(full["vc"]))
    seed = full["seed"]
    if isinstance(seed, float) and seed.is_integer():
        seed = int(seed)
    seed = check.integer("seed", seed, 0, what="a non-negative integer")
    full["seed"] = int(seed)
    full.update(settings)
    return full


def _case_dither(case: dict):
    from toolkit.friction.dither import Dither
    if case["amplitude"] <= 0.0:
        return None
    return Dither(case["amplitude"], case["frequency"], waveform=case["waveform"],
                  ramp=case["ramp"], seed=case["seed"])


def _step_key(case: dict):
    """What the resolving step of a case depends on (its dither's amplitude, frequency
    and waveform, its rate and friction), or None for a case without dither."""
    if case["amplitude"] <= 0.0:
        return None
    return (case["amplitude"], case["frequency"], case["waveform"], case["rate"],
            case["mu"], case["a"], case["vc"])


def _dithered_step(model, case: dict) -> float:
    """The step that resolves a dithered case's dither, s
    (:func:`toolkit.simulation.steps.resolving_step` at its rate and friction)."""
    from toolkit.simulation.steps import resolving_step

    law = friction_for(model, case["mu"], case["a"], case["vc"])
    return resolving_step(model.plant, law, {"rate": case["rate"],
                                             "dither": _case_dither(case)})[0]


def _steps_chunk(parcel, cases: list[dict]) -> list[float]:
    """The resolving steps of dithered cases (:func:`_dithered_step`) on the parcel's
    model: the task of a worker in the sweep's step pass."""
    model = _unparcel(parcel)
    return [_dithered_step(model, case) for case in cases]


#: distinct dithered steps above which a sweep works them out on its executor's workers
#: (about 6 ms each on the GBT model; fewer are not worth the round trips)
PARALLEL_STEPS = 8


def _dithered_steps(model, fingerprint: str, cases: list[dict], pool, client, workers: int,
                    worker_timeout: float) -> dict:
    """The resolving step of every distinct :func:`_step_key` of the dithered ``cases``,
    each worked out once (from the first case that has it).

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model.
    fingerprint : str
        Its :func:`model_fingerprint`.
    cases : list of dict
        The completed cases.
    pool : concurrent.futures.Executor
        The sweep's executor (:func:`_resolve_executor`).
    client : dask.distributed.Client or None
        The dask client behind ``pool``, if any.
    workers : int
        Size of the default pool, for an executor that does not tell its own.
    worker_timeout : float
        As for :func:`sweep`.

    Returns
    -------
    dict
        Step key to step, s. More than :data:`PARALLEL_STEPS` keys on an executor of
        several workers (a dask cluster: several live worker threads now) are sent to
        the workers, about 3 chunks per worker, with the model as a parcel
        (:func:`_parcel`), and collected as the runs are (:func:`_collect`); otherwise
        (the one-worker :class:`_InlineExecutor`, a model that cannot travel) they are
        worked out here. The steps are the same either way: the same deterministic
        function of the same case.
    """
    first = {}
    for case in cases:
        key = _step_key(case)
        if key is not None and key not in first:
            first[key] = case
    # a dask cluster's live threads; the pool's size (1 for the in-process executor)
    n_workers = _live_threads(client) if client is not None \
        else getattr(pool, "_max_workers", None) or workers
    parcel = None
    if len(first) > PARALLEL_STEPS and n_workers >= 2:
        try:
            parcel = _parcel(model, fingerprint)
        except check.ParameterTypeError:  # a model that cannot travel: its runs say so
            pass
    if parcel is None:
        return {key: _dithered_step(model, case) for key, case in first.items()}
    keys = list(first)
    size = -(-len(keys) // (3 * n_workers))  # ceiling: about 3 chunks per worker
    chunks = [keys[k:k + size] for k in range(0, len(keys), size)]
    steps = {}

    def finished(chunk, results):
        steps.update(zip(chunk, results, strict=True))

    if client is not None:
        _wait_for_workers(client, worker_timeout)
    _collect(pool, client, _steps_chunk, parcel,
             [(chunk, [first[key] for key in chunk]) for chunk in chunks], finished,
             worker_timeout)
    return steps


def _case_steps(model, cases: list[dict], dt, steps: dict) -> None:
    """Fill in each case's step (``dt`` None: the one resolving its dither, from
    ``steps``, those of :func:`_dithered_steps`), or warn once, for the case needing the
    shortest, when a given ``dt`` is too long (under the caller's warning filters: the
    warning points at the line that called :func:`sweep`)."""
    from toolkit.simulation.steps import resolving_step, step_for

    worst = None
    for case in cases:
        key = _step_key(case)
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
        law = friction_for(model, case["mu"], case["a"], case["vc"])
        step_for(dt, model.plant, law, {"rate": case["rate"], "dither": _case_dither(case)},
                 stacklevel=4)


def _num(v):
    return float(v) if isinstance(v, np.floating | np.integer) else v


def _settings(duration, dt, window, ramp) -> dict:
    duration = check.positive("duration", duration)
    dt = None if dt is None else check.positive("dt", dt)
    if dt is not None and dt >= duration:
        raise check.ParameterError("dt", f"dt must be < duration = {duration!r} s, got {dt!r}")
    try:
        t0, t1 = (float(w) for w in window)
    except (TypeError, ValueError):
        raise check.ParameterTypeError(
            "window", f"window must be a pair (t0, t1) in s, got {window!r}") from None
    if not (0.0 <= t0 < t1 <= duration):
        raise check.ParameterError(
            "window", f"window must satisfy 0 <= t0 < t1 <= duration = {duration!r} s, "
                      f"got {window!r}")
    ramp = check.nonnegative("ramp", ramp)
    return {"duration": duration, "dt": dt, "t0": t0, "t1": t1, "ramp": ramp}


def model_fingerprint(model) -> str:
    """A hash of what determines a simulation: plant matrices and signal names, the
    friction law, and the model's parameters. Stable across processes and runs."""
    h = hashlib.sha256()
    plant = model.plant
    for m in (plant.A, plant.B, plant.C, plant.D):
        arr = np.ascontiguousarray(np.asarray(m, dtype=float))
        h.update(repr(arr.shape).encode())
        h.update(arr.tobytes())
    h.update(json.dumps([list(plant.input_labels), list(plant.output_labels)]).encode())
    fr = model.friction
    h.update(json.dumps([type(fr).__name__, float(fr.Tc), float(fr.Ts), float(fr.vc)]).encode())
    params = getattr(model, "params", None)
    h.update(json.dumps(params, sort_keys=True, default=repr).encode())
    h.update(type(model).__qualname__.encode())
    return h.hexdigest()


def code_digest() -> str:
    """The identity of the code that computes a case, so that a cache written by other
    code (a fixed bug, a changed law or model) is never reused: the version and every
    source of ``toolkit/`` and ``theory/`` (:func:`toolkit.core.files.code_identity`, the
    report's cache adds ``reports/``)."""
    return code_identity(("toolkit", "theory"))


def case_key(case: dict, fingerprint: str) -> str:
    """The cache key of a completed case on a model of the given fingerprint, by the
    code of this checkout (:func:`code_digest`)."""
    text = json.dumps({"v": CACHE_VERSION, "code": code_digest(), "model": fingerprint,
                       "case": case}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


# ---------------------------------------------------------------------------------------
# running one case (in a worker)
# ---------------------------------------------------------------------------------------

def friction_for(model, mu: float, a: float, vc: float):
    """The model's friction law with mu, a and vc replaced (paper eq. 2-3).

    Tc = mu r F scales linearly with mu at fixed wheel radius r and normal force F, so
    ``Tc' = Tc mu' / mu``; ``Ts' = a' Tc'``.
    """
    from toolkit.friction.karnopp import Karnopp

    fr = model.friction
    nominal = _nominal(model)
    if mu == nominal["mu"] and a == nominal["a"] and vc == nominal["vc"]:
        return fr  # exactly the model's law, not a rounded copy
    Tc = fr.Tc if mu is None or mu == nominal["mu"] else fr.Tc * (mu / nominal["mu"])
    Ts = fr.Ts if Tc == fr.Tc and a == nominal["a"] else a * Tc
    return Karnopp(Tc=Tc, Ts=Ts, vc=vc)


def run_case(model, case: dict) -> dict:
    """Simulate one completed case and return its window statistics (SI).

    The friction law is the model's with mu, a, vc of the case; the run is the model's
    own tracking run (``model.track``) at the case's rate and dither, with
    ``record="window"``: the statistics are computed inside the compiled loop
    (:class:`toolkit.simulation.simulator.WindowSummary`), which stores no time series and
    generates the rate and the dither itself, so a case allocates nothing that grows
    with its length. They equal those of the full trace (:func:`window_statistics` of
    it) bit for bit.
    """
    friction = friction_for(model, case["mu"], case["a"], case["vc"])
    run_model = dataclasses.replace(model, friction=friction) \
        if dataclasses.is_dataclass(model) else _with_friction(model, friction)
    import warnings

    from toolkit.simulation.steps import StepWarning, given_steps
    dither = _case_dither(case)
    # the sweep worked the case's step out (or warned once of a given one) before running
    # any case: the run takes it as it is
    with warnings.catch_warnings(), given_steps():
        warnings.simplefilter("ignore", StepWarning)
        res = run_model.track(case["rate"], dither=dither, duration=case["duration"],
                              dt=case["dt"], record="window", window=(case["t0"], case["t1"]))
    return window_statistics(res, case["t0"], case["t1"])


def window_statistics(res, t0: float, t1: float) -> dict:
    """The :data:`STATISTICS` of a tracking run over the window ``t0 <= t < t1``.

    Parameters
    ----------
    res : toolkit.simulation.simulator.SimulationResult or
    toolkit.simulation.simulator.WindowSummary
        A run with outputs ``elevation_error`` and ``cross_elevation_error`` (rad): its
        trace, or its window statistics over the same window (``simulate(...,
        record="window", window=(t0, t1))``), which give the same numbers.
    t0, t1 : float
        Window, s: half-open, as every window of the simulator (a sample at ``t1``
        belongs to the next window; both ends are matched within 1e-9 of a step).

    Returns
    -------
    dict
        ``max_el``, ``max_xel``, ``pp_el``, ``pp_xel`` (rad), ``stuck_fraction`` (0-1),
        ``max_stuck_time`` (s), as floats, in the order of :data:`STATISTICS`.
    """
    from toolkit.simulation.simulator import WindowSummary, _window_steps

    if isinstance(res, WindowSummary):
        w = _window_steps(res.n_steps, res.dt, t0, t1)
        if (w.start * res.dt, (w.stop - 1) * res.dt + res.dt) != (res.t_start, res.t_end):
            raise check.ParameterError(
                "window", f"the summary covers [{res.t_start!r}, {res.t_end!r}) s, not the "
                          f"window [t0={t0!r}, t1={t1!r}) asked for")
        return {"max_el": res.max_abs("elevation_error"),
                "max_xel": res.max_abs("cross_elevation_error"),
                "pp_el": res.peak_to_peak("elevation_error"),
                "pp_xel": res.peak_to_peak("cross_elevation_error"),
                "stuck_fraction": res.stuck_fraction, "max_stuck_time": res.longest_stuck}
    return {
        "max_el": float(res.max_abs("elevation_error", t0, t1)),
        "max_xel": float(res.max_abs("cross_elevation_error", t0, t1)),
        "pp_el": float(res.peak_to_peak("elevation_error", t0, t1)),
        "pp_xel": float(res.peak_to_peak("cross_elevation_error", t0, t1)),
        "stuck_fraction": float(res.stuck_fraction(t0, t1)),
        "max_stuck_time": longest_stuck_time(res, t0, t1),
    }


def longest_stuck_time(res, t0: float, t1: float) -> float:
    """The longest run of consecutive stuck steps in the window ``t0 <= t < t1``, s (of a
    decimated trace, at its samples' spacing).

    Under dither the wheel velocity passes through zero twice per dither period and the
    law holds it for a step or so at each crossing; stick-slip instead holds it for a
    large part of the limit cycle. The longest stuck run tells the two apart where the
    stuck fraction cannot.
    """
    t = np.asarray(res.t)
    dt = float(res.dt)
    spacing = dt * res.decimate  # of a decimated trace, its samples'
    sel = (t >= t0 - 1e-9 * dt) & (t < t1 - 1e-9 * dt)
    stuck = np.asarray(res.stuck)[sel].astype(np.int8)
    if not stuck.any():
        return 0.0
    edges = np.diff(np.concatenate(([0], stuck, [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return float((ends - starts).max() * spacing)


def _with_friction(model, friction):
    """A shallow copy of a (non-dataclass) ``model`` with its ``friction`` replaced.

    The instance dictionary is copied directly rather than through the copy protocol, so a
    class's ``__reduce__`` (how it pickles) plays no part; objects without one fall back
    to ``copy.copy``.
    """
    if hasattr(model, "__dict__"):
        cls = type(model)
        new = cls.__new__(cls)
        new.__dict__.update(model.__dict__)
    else:
        import copy

        new = copy.copy(model)
    new.friction = friction
    return new


def _run_chunk(parcel, cases: list[dict]) -> list[dict]:
    model = _unparcel(parcel)
    return [run_case(model, case) for case in cases]


# A model travels to the workers as a "parcel": as its class and parameter mapping when
# rebuilding it from them gives the same model (a TelescopeModel), else pickled as it is;
# so whether a model class pickles matters only for models without such a mapping. The
# model is rebuilt once per worker process and must have the caller's fingerprint, or
# the worker refuses to run it.
_WORKER_MODELS: dict[str, object] = {}


def _parcel(model, fingerprint: str):
    import pickle

    params = getattr(model, "params", None)
    if isinstance(params, Mapping):
        try:
            same = model_fingerprint(type(model)(dict(params))) == fingerprint
        except (TypeError, ValueError):  # the class is not built from its params alone
            same = False
        if same:
            return ("params", fingerprint, type(model), dict(params))
    try:
        return ("pickle", fingerprint, pickle.dumps(model))
    except (TypeError, AttributeError, pickle.PicklingError):
        raise check.ParameterTypeError(
            "model", f"model must be picklable or rebuildable from its params, got "
                     f"{model!r}") from None


def _unparcel(parcel):
    import pickle

    kind, fingerprint = parcel[0], parcel[1]
    model = _WORKER_MODELS.get(fingerprint)
    if model is None:
        model = pickle.loads(parcel[2]) if kind == "pickle" else parcel[2](parcel[3])
        if model_fingerprint(model) != fingerprint:
            raise RuntimeError("the model rebuilt in a worker differs from the caller's "
                               "(fingerprint mismatch); refusing to run it")
        if len(_WORKER_MODELS) >= 4:
            _WORKER_MODELS.clear()
        _WORKER_MODELS[fingerprint] = model
    return model


# ---------------------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------------------

class _InlineExecutor(Executor):
    """Runs the cases in this process (one worker: no pool to start); the sweep calls
    its chunks one after the other and never submits to it."""

    _max_workers = 1

    def submit(self, fn, /, *args, **kwargs):
        fut = Future()
        fut.set_result(fn(*args, **kwargs))
        return fut


#: PR_SET_PDEATHSIG of <linux/prctl.h>: the signal a process gets when its parent dies
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """Initializer of the local pool's worker processes: never outlive the sweep.

    On Linux the kernel sends the worker SIGKILL when its parent dies (``prctl
    PR_SET_PDEATHSIG``), so ``kill -9`` of ``dither sweep`` leaves no worker blocked on
    its pipe; elsewhere (or if prctl fails) a daemon thread polls ``os.getppid()``
    every 0.5 s. A parent that died before this ran is caught by the first check.
    Workers hold nothing worth saving: the parent writes every cache record.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                parent_watched = True
            else:
                parent_watched = False
        except (OSError, AttributeError):
            parent_watched = False
    else:
        parent_watched = False
    if os.getppid() != parent:
        os._exit(1)
    if not parent_watched:
        def watch():
            while os.getppid() == parent:
                time.sleep(0.5)
            os._exit(1)

        threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _resolve_executor(executor, workers: int):
    """(executor, owned): a ClientExecutor for a dask Client, a new pool for None (or
    this process itself for one worker). The pool's workers die with this process
    (:func:`_die_with_parent`)."""
    if executor is None:
        if workers == 1:
            return _InlineExecutor(), True
        return ProcessPoolExecutor(max_workers=workers, initializer=_die_with_parent,
                                   initargs=(os.getpid(),)), True
    if isinstance(executor, Executor):
        return executor, False
    mod = type(executor).__module__ or ""
    if mod.startswith("distributed") and hasattr(executor, "get_executor"):
        # dask.distributed.Client: its concurrent.futures view (dask imported by the caller)
        return executor.get_executor(pure=False), False
    raise check.ParameterTypeError(
        "executor", "executor must be None, a concurrent.futures.Executor or a "
                    f"dask.distributed.Client, got {executor!r}")


def sweep(model, grid, executor=None, cache_dir=None, progress=None, *,
          duration: float = 40.0, dt: float | None = None, window=(35.0, 40.0),
          ramp: float = 0.0, workers: int = 2, chunksize: int | None = None,
          max_cases: int | None = None, max_memory: float | None = None,
          worker_timeout: float = 30.0, _pair_steps: bool = False) -> Table:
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
        the cases in this process.
    chunksize : int, optional
        Cases per task; default about 4 tasks per worker, at most 8 cases per task.
    max_cases : int, optional
        Largest number of cases (default :data:`toolkit.simulation.resources.MAX_CASES`, 100 000);
        a larger grid is refused before any case is built.
    max_memory : float, optional
        Bytes that the runs in flight at once (one per worker) may take; default half
        the memory available (:func:`toolkit.simulation.resources.memory_limit`).
    worker_timeout : float
        With a dask client: seconds the cluster may have no live worker before the
        sweep fails with :class:`NoWorkerError` (default 30 s).

    Returns
    -------
    Table
        Columns: the axes (amplitude, frequency, waveform, rate, mu, a, vc, seed), the
        run settings (duration, dt, t0, t1, ramp), then :data:`STATISTICS` (max_el,
        max_xel, pp_el, pp_xel, stuck_fraction, max_stuck_time), in grid order, SI units.

    Notes
    -----
    A case's friction is the model's law with mu, a and vc replaced (:func:`friction_for`):
    Tc = mu r F scales with mu at the model's wheel radius and normal force (eq. 2), Ts =
    a Tc (eq. 3); the loop itself is unchanged. Each run starts at rest on the commanded
    angle (``model.track``), and the statistics cover the samples with t0 <= t < t1.

    The default steps are worked out before any case runs (the cache keys hold them),
    once per distinct dither, rate and friction, and on the executor's workers, in
    parallel, when there are more than :data:`PARALLEL_STEPS` of them and more than one
    worker; the same executor then runs the cases. A given ``dt`` still needs them, for
    its :class:`toolkit.simulation.steps.StepWarning`.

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
    settings = _settings(duration, dt, window, ramp)
    workers = check.integer("workers", workers, 1)
    if chunksize is not None:
        chunksize = check.integer("chunksize", chunksize, 1)
    from toolkit.simulation.resources import check_cases

    size = grid_size(grid)
    check_cases(size, max_cases, "the grid", "grid")
    worker_timeout = check.positive("worker_timeout", worker_timeout)
    _check_sweep_memory(model, settings, workers if executor is None else 1, size, max_memory)
    nominal = _nominal(model)
    cases = [_complete(c, nominal, settings) for c in expand_grid(grid)]
    fingerprint = model_fingerprint(model)
    # one executor for the step pass and the runs; an owned pool is shut down once, here
    pool, owned = _resolve_executor(executor, workers)
    client = _dask_client_of(executor)
    try:
        steps = _dithered_steps(model, fingerprint, cases, pool, client, workers,
                                worker_timeout)
        _case_steps(model, cases, dt, steps)
        if _pair_steps:  # robustness: each undithered run at its dithered partner's step
            for k in range(0, len(cases) - 1, 2):
                cases[k + 1]["dt"] = cases[k]["dt"]
        if dt is None:
            _check_sweep_memory(model, settings, workers if executor is None else 1, size,
                                max_memory, dt=min(c["dt"] for c in cases))
        keys = [case_key(c, fingerprint) for c in cases]
        cache = None
        if cache_dir is not None:
            cache = Path(cache_dir)
            try:
                cache.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise check.ParameterError(
                    "cache_dir",
                    f"cache_dir: cannot create {str(cache)!r}: {exc.strerror}") from None

        stats: list[dict | None] = [None] * len(cases)
        if cache is not None:
            for i, key in enumerate(keys):
                path = cache / f"{key}.json"
                stats[i], reason = read_cache_record(path, key, cases[i])
                if reason is not None:
                    warnings.warn(CacheRecordWarning(f"cache record {str(path)!r} not used: "
                                                     f"{reason}; the case is recomputed"),
                                  stacklevel=2)
        todo = [i for i, s in enumerate(stats) if s is None]

        if todo:
            show = True if progress is None else bool(progress)
            _run_todo(model, fingerprint, cases, keys, todo, stats, cache, pool, client,
                      workers, chunksize, show, progress, worker_timeout)
    finally:
        if owned:
            pool.shutdown(wait=True, cancel_futures=True)

    columns = tuple(cases[0]) + tuple(STATISTICS)
    rows = [{**case, **st} for case, st in zip(cases, stats, strict=True)]
    return Table(rows=rows, columns=columns, units={c: SIGNAL_UNITS.get(c, "") for c in columns})


#: what every sweep cache record declares itself to be
CACHE_SCHEMA = "dither-toolkit sweep case"


def _payload_digest(key: str, case: dict, stats: dict) -> str:
    """SHA-256 of the canonical JSON of a record's payload (its key, case and statistics)."""
    text = json.dumps({"key": key, "case": case, "stats": stats}, sort_keys=True,
                      allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def cache_record(key: str, case: dict, stats: dict) -> str:
    """The JSON text of the cache record of a finished case: the schema and version, the
    full key, the full case, the statistics and the SHA-256 of key, case and statistics
    (:func:`read_cache_record` checks all of them)."""
    return json.dumps({"schema": CACHE_SCHEMA, "v": CACHE_VERSION, "key": key, "case": case,
                       "stats": stats, "sha256": _payload_digest(key, case, stats),
                       "written": time.time()}, allow_nan=False)


def read_cache_record(path: Path, key: str, case: dict) -> tuple[dict | None, str | None]:
    """Read and validate the cache record of ``case`` (cache key ``key``) at ``path``.

    Returns
    -------
    (stats, reason)
        ``(stats, None)`` for a record that passes every check; ``(None, None)`` when
        there is no record; ``(None, reason)`` for a record that must not be used: not
        a regular readable file, not UTF-8 JSON, another schema or version, another key
        or case, a checksum that does not match the payload, or statistics that are
        missing, not finite or out of their range (negative, a fraction above 1).
    """
    path = Path(path)
    try:
        if not path.exists():
            return None, None
        if not path.is_file():
            return None, "not a regular file"
        data = json.loads(path.read_bytes().decode("utf-8"))
    except PermissionError:
        return None, "cannot be read (permission denied)"
    except OSError as exc:
        return None, f"cannot be read ({exc.strerror or exc})"
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        return None, "not a JSON record"
    if not isinstance(data, dict):
        return None, f"not a JSON object (got {type(data).__name__})"
    if data.get("schema") != CACHE_SCHEMA or data.get("v") != CACHE_VERSION:
        return None, "of another schema or version"
    if data.get("key") != key:
        return None, "holds another key"
    if data.get("case") != case:
        return None, "holds another case"
    st = data.get("stats")
    if not isinstance(st, dict) or set(st) != set(STATISTICS):
        return None, "statistics missing or incomplete"
    for k in STATISTICS:
        v = st[k]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return None, f"statistic {k} is not a finite number (got {v!r})"
        if v < 0 or (k == "stuck_fraction" and v > 1):
            return None, f"statistic {k} is out of range (got {v!r})"
    try:
        digest = _payload_digest(key, case, st)
    except (TypeError, ValueError):
        return None, "payload cannot be checked"
    if data.get("sha256") != digest:
        return None, "checksum does not match its contents"
    return {k: float(st[k]) for k in STATISTICS}, None


def _write_record(path: Path, key: str, case: dict, stats: dict) -> None:
    """Store a finished case atomically; a failure to store is reported, never fatal."""
    try:
        atomic_write(path, cache_record(key, case, stats))
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        warnings.warn(CacheRecordWarning(f"cache record {str(path)!r} could not be "
                                         f"written ({reason}); the case is not cached"),
                      stacklevel=3)


def _dask_client_of(executor):
    mod = type(executor).__module__ or ""
    return executor if mod.startswith("distributed") and hasattr(executor, "nthreads") \
        else None


def _wait_for_workers(client, timeout: float) -> None:
    """Return once the cluster has a live worker; raise :class:`NoWorkerError` when it
    has none for ``timeout`` seconds (a cluster whose workers all died would otherwise
    hold the sweep's tasks forever)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            if client.nthreads():
                return
        except Exception as exc:  # the scheduler itself is gone
            raise NoWorkerError(f"the dask scheduler does not answer "
                                f"({type(exc).__name__}); cannot run the sweep") from None
        if time.monotonic() >= deadline:
            raise NoWorkerError(f"the dask cluster has had no live worker for "
                                f"{timeout:g} s (worker_timeout); the sweep cannot run")
        time.sleep(min(0.5, max(0.0, deadline - time.monotonic())))


#: seconds between redraws of a sweep's progress bar while no case finishes
TICK = 0.5


def _tick(bar, delay: float):
    """Redraw ``bar`` every :data:`TICK` s from ``delay`` on, so that its elapsed time
    runs while the first cases (or one slow case) compute: tqdm itself draws only when
    a case finishes. Returns the function that stops the redraws."""
    import threading

    stop = threading.Event()

    def run():
        if stop.wait(delay):
            return
        while True:
            bar.refresh()
            if stop.wait(TICK):
                return

    thread = threading.Thread(target=run, name="sweep-progress", daemon=True)
    thread.start()

    def halt():
        stop.set()
        thread.join()

    return halt


#: dask settings for a cluster that runs sweeps, CPU-bound cases of a fraction of a
#: second each: ``with dask.config.set(DASK_CONFIG): cluster = LocalCluster(...)`` (or
#: the same keys in the cluster's dask configuration file). dask's housekeeping by
#: default wakes each server 50 times a second (its event-loop health tick), samples the
#: worker's stack every 10 ms (its statistical profiler), polls each worker's memory
#: every 100 ms and its system figures every 500 ms; on a 2-core machine that took
#: about 0.1 of a core from the 2 workers of a sweep (the client process, which holds a
#: LocalCluster's scheduler and nannies, used 0.26 s of CPU per 2.6 s sweep; 0.13 s with
#: these settings). Nothing here changes a result.
DASK_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.gil.enabled": False,
}

#: most cases in a chunk (a fraction of a second each, so that an interrupted sweep has
#: cached nearly everything it computed)
MAX_CHUNK = 8


def _chunks(cases, todo, n_workers: int, chunksize: int | None) -> list[list[int]]:
    """The cases ``todo`` (indices into ``cases``) in the chunks sent to ``n_workers``
    workers, the longest first.

    A given ``chunksize`` cuts them in order. Otherwise a chunk holds at most
    :data:`MAX_CHUNK` cases and about a quarter of a worker's share of the steps (a
    case's ``duration / dt``, what it costs), so that about 4 chunks go to each worker
    and the long cases of a grid (a dither's resolving step can be 1/10260 of its
    period) stand alone instead of holding back a chunk of others. The chunks go out
    longest first, so that the last ones to finish are short and no worker idles while
    another still has a long chunk to run.
    """
    steps = {i: cases[i]["duration"] / cases[i]["dt"] for i in todo}
    if chunksize is not None:
        chunks = [todo[k:k + chunksize] for k in range(0, len(todo), chunksize)]
    else:
        share = sum(steps.values()) / (4 * n_workers)
        chunks, chunk, acc = [], [], 0.0
        for i in todo:
            if chunk and (len(chunk) == MAX_CHUNK or acc + steps[i] > share * (1 + 1e-9)):
                chunks.append(chunk)
                chunk, acc = [], 0.0
            chunk.append(i)
            acc += steps[i]
        chunks.append(chunk)
    return sorted(chunks, key=lambda ch: -sum(steps[i] for i in ch))


def _live_threads(client) -> int:
    """The worker threads a dask cluster has now (0 when its scheduler does not answer);
    no waiting."""
    try:
        return sum(client.nthreads().values())
    except Exception:  # the scheduler is gone: nothing to send work to
        return 0


def _collect(pool, client, fn, parcel, tasks, finished, worker_timeout: float) -> None:
    """Submit ``fn(parcel, payload)`` for each ``(tag, payload)`` of ``tasks`` to
    ``pool`` and call ``finished(tag, result)`` as each ends, in the order they end.

    With a dask ``client``, whenever no task ended for a second the cluster is checked
    for a live worker (:func:`_wait_for_workers`, :class:`NoWorkerError` after
    ``worker_timeout`` without one). A failed task raises its error here; on any error
    or interrupt the tasks not yet begun are cancelled. The caller shuts an owned
    ``pool`` down.
    """
    futures = {}
    try:
        for tag, payload in tasks:
            futures[pool.submit(fn, parcel, payload)] = tag
        if client is None:
            for fut in as_completed(futures):
                finished(futures[fut], fut.result())
            return
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
            for fut in done:
                finished(futures[fut], fut.result())
            if not done and pending:
                _wait_for_workers(client, worker_timeout)
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise


def _run_todo(model, fingerprint, cases, keys, todo, stats, cache, pool, client, workers,
              chunksize, show, progress, worker_timeout=30.0):
    """Run the cases ``todo`` on ``pool`` (the sweep's executor, shut down by the
    sweep), filling in ``stats`` and writing each finished case to ``cache``."""
    parcel = _parcel(model, fingerprint)
    if client is not None:  # the cluster's own size decides the chunks
        _wait_for_workers(client, worker_timeout)
    n_workers = (sum(client.nthreads().values()) if client is not None else 0) \
        or getattr(pool, "_max_workers", None) or workers
    chunks = _chunks(cases, todo, n_workers, chunksize)
    bar = stop_ticks = None
    if show:
        from tqdm import tqdm

        # delay: the bar appears only once the sweep has run for a second
        delay = 1.0 if progress is None else 0.0
        bar = tqdm(total=len(todo), unit="case", desc="sweep", leave=False, delay=delay)
        stop_ticks = _tick(bar, delay)

    def finished(chunk, results):
        for i, st in zip(chunk, results, strict=True):
            stats[i] = st
            if cache is not None:
                _write_record(cache / f"{keys[i]}.json", keys[i], cases[i], st)
        if bar is not None:
            bar.update(len(chunk))

    try:
        if isinstance(pool, _InlineExecutor):  # one chunk after the other, cached as it ends
            for chunk in chunks:
                finished(chunk, _run_chunk(parcel, [cases[i] for i in chunk]))
            return
        _collect(pool, client, _run_chunk, parcel,
                 [(chunk, [cases[i] for i in chunk]) for chunk in chunks], finished,
                 worker_timeout)
    finally:
        if bar is not None:
            stop_ticks()
            bar.close()


# ---------------------------------------------------------------------------------------
# Monte Carlo robustness
# ---------------------------------------------------------------------------------------

#: default uncertainty of the Monte Carlo study (paper eq. 2-3 and section IV)
MU_RANGE = (0.0012, 0.002)  #: hard steel on steel, paper eq. 2 (published range)
A_RANGE = (1.2, 1.3)  #: stiction ratio, paper eq. 3 (published range)
RATE_RANGE = (0.06 * MDEG, 0.4 * MDEG)  #: low tracking rates, rad/s (paper section I, IV)
VC_SCALE = (0.5, 1.5)  #: vc range as multiples of the model's vc (assumed; not published)


@dataclass(repr=False)
class Robustness(_summary.Summary):
    """Outcome of :func:`robustness`: how often a dither quenches the limit cycle.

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
        cases, rad; ``worst_case`` is the row of the worst cross-elevation error.
    criteria : dict
        The thresholds used: ``max_stuck_time`` (s), ``max_pp_ratio``.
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
    sticking) **and** the peak-to-peak cross-elevation error is at most
    ``max_pp_ratio`` times that without dither.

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
        (``"mdeg"`` or ``"arcsec"``), rates in mdeg/s, the dither in deg/s."""
        from toolkit.core.units import ANGLE_UNITS, UNITS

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
        ``matplotlib.figure.Figure`` (``ax``: an axes to draw on)."""
        from toolkit.plotting import figures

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


def robustness(model, design_or_dither, n: int = 100, seed: int = 0, *,
               rate_range=RATE_RANGE, mu_range=MU_RANGE, a_range=A_RANGE, vc_range=None,
               max_stuck_time: float | None = None, max_pp_ratio: float = 0.1,
               executor=None, cache_dir=None, progress=None, duration: float = 40.0,
               dt: float | None = None, window=(35.0, 40.0), workers: int = 2,
               max_cases: int | None = None, max_memory: float | None = None,
               worker_timeout: float = 30.0) -> Robustness:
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
        cache).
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
    executor, cache_dir, progress, duration, window, workers
        As for :func:`sweep`.
    max_cases, max_memory, worker_timeout
        As for :func:`sweep`; the study has ``2 n`` runs (with and without the dither),
        checked against ``max_cases`` before any case is drawn.
    dt : float, optional
        Step, s. Default: per case, the step resolving the dither at that case's rate
        and friction (:func:`toolkit.simulation.steps.resolving_step`), used for both of its runs,
        with and without the dither, so that the two compare at one step. The step of
        each case is the table's ``dt`` column.

    Returns
    -------
    Robustness
        See its Notes for the precise definitions of "limit-cycles" and "quenched".

    References
    ----------
    .. [1] Gawronski and Parvin 1997, eq. 2-3 (ranges of mu and a), section IV (window
       35-40 s; 14 x and 18 x reduction of the maximum errors at 0.3 mdeg/s).
    """
    n = check.integer("n", n, 1)
    seed = check.integer("seed", seed, 0, what="a non-negative integer")
    from toolkit.simulation.resources import check_cases

    check_cases(2 * int(n), max_cases, f"a Monte Carlo study of n={counted(int(n), 'case')}",
                "n")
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
    if _nominal(model)["mu"] is None:
        raise check.ParameterError(
            "model", "model: its params state no friction coefficient mu, so mu_range "
                     "cannot be applied")

    samples = []
    for i in range(int(n)):
        rng = np.random.default_rng([int(seed), i])
        u = rng.random(4)
        samples.append({"rate": rate_lo + (rate_hi - rate_lo) * u[0],
                        "mu": mu_lo + (mu_hi - mu_lo) * u[1],
                        "a": a_lo + (a_hi - a_lo) * u[2],
                        "vc": vc_lo + (vc_hi - vc_lo) * u[3]})
    on = {"amplitude": spec["amplitude"], "frequency": spec["frequency"],
          "waveform": spec["waveform"], "seed": spec["seed"]}
    cases = []
    for s in samples:
        cases.append({**s, **on})
        cases.append({**s, "amplitude": 0.0, "frequency": spec["frequency"]})
    table = sweep(model, cases, executor=executor, cache_dir=cache_dir, progress=progress,
                  duration=duration, dt=dt, window=window, ramp=spec["ramp"], workers=workers,
                  max_cases=max_cases, max_memory=max_memory, worker_timeout=worker_timeout,
                  _pair_steps=dt is None)
    rows = []
    for i, s in enumerate(samples):
        with_d, without = table.rows[2 * i], table.rows[2 * i + 1]
        row = {**s, "dt": with_d["dt"], "t0": with_d["t0"], "t1": with_d["t1"]}
        row.update({k: with_d[k] for k in STATISTICS})
        row.update({f"{k}_off": without[k] for k in STATISTICS})
        cycling = without["max_stuck_time"] > max_stuck_time
        quenched = bool(cycling and with_d["max_stuck_time"] <= max_stuck_time
                        and with_d["pp_xel"] <= max_pp_ratio * without["pp_xel"])
        row["cycling"] = bool(cycling)
        row["quenched"] = quenched
        rows.append(row)
    columns = tuple(rows[0])
    units = {c: SIGNAL_UNITS.get(c.removesuffix("_off"), "") for c in columns}
    units.update({"cycling": "", "quenched": ""})
    out = Table(rows=rows, columns=columns, units=units)
    n_cycling = int(np.sum(out["cycling"]))
    n_quenched = int(np.sum(out["quenched"]))
    worst = int(np.argmax(out["max_xel"]))
    return Robustness(
        table=out,
        quenched_fraction=None if n_cycling == 0 else n_quenched / n_cycling,
        n_cycling=n_cycling, worst_max_el=float(np.max(out["max_el"])),
        worst_max_xel=float(out["max_xel"][worst]), worst_case=dict(rows[worst]),
        criteria={"max_stuck_time": max_stuck_time, "max_pp_ratio": max_pp_ratio},
        dither={k: spec[k] for k in ("amplitude", "frequency", "waveform", "ramp")},
        n=int(n), seed=int(seed))
