"""The cases of a sweep: the grid's axes, each case completed and checked, its friction
law, and the cache key that names it.

A case is a dict of the axes of :data:`AXES` (the dither, the tracking rate, the
friction parameters mu, a, vc of paper eq. 1-3, the seed) and the run settings
(:func:`run_settings`); :func:`case_key` hashes it with the model
(:func:`model_fingerprint`) and the code (:func:`code_digest`). SI throughout.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from toolkit.core import checks as check
from toolkit.core.files import code_identity
from toolkit.core.resources import check_memory
from toolkit.core.signature import keywords
from toolkit.core.units import MDEG, counted
from toolkit.errors import ResourceLimitError
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.waveforms import WAVEFORMS
from toolkit.models.servo import uses_servo
from toolkit.simulation.discrete import discretize, n_steps_for, run_memory
from toolkit.simulation.steps import UNDITHERED_STEP

__all__ = ["CACHE_VERSION", "AXES", "STATISTICS", "CASE_BYTES", "MAX_CASE_STEPS",
           "expand_grid", "grid_size", "nominal_friction", "complete_case", "case_dither",
           "step_key", "run_settings", "check_sweep_memory", "model_fingerprint",
           "code_digest", "case_key", "friction_for"]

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
    "seed": "seed of the gaussian dither and of a servo's rate noise and wind, integer",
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

#: bytes a case takes in the sweep's own lists (case, key, statistics, row): 1.54 KB
#: measured with tracemalloc over 20 000 cases, rounded up
CASE_BYTES = 2048

#: most steps of one sweep case (about 25 s of computing for the GBT-like model on this
#: project's test machine): a case keeps no trace, so only its time bounds it
MAX_CASE_STEPS = 10**8


@keywords
def nominal_friction(model) -> dict:
    """The model's own friction parameters mu, a, vc (the defaults of a sweep).

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model; mu is read from ``model.params`` (None when the model does
        not state it; a grid cannot then vary mu).

    Returns
    -------
    dict
        ``mu``, ``a`` (Ts / Tc) and ``vc`` (rad/s).

    See Also
    --------
    friction_for : the law with other values of them.
    """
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


@keywords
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

    See Also
    --------
    grid_size : their number, without building them.
    complete_case : a case with its defaults, checked.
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


@keywords
def grid_size(grid) -> int:
    """Number of cases of a grid, computed without building them.

    Parameters
    ----------
    grid : dict or sequence of dict
        As for :func:`expand_grid`.

    See Also
    --------
    expand_grid
    """
    if isinstance(grid, Mapping):
        size = 1
        for v in grid.values():
            size *= 1 if isinstance(v, str) or not isinstance(v, Iterable) else len(v)
        return size
    return len(grid) if isinstance(grid, Sequence) and not isinstance(grid, str) else 1


@keywords
def check_sweep_memory(model, *, settings: dict, concurrent: int, n_cases: int, max_memory,
                       dt=None) -> None:
    """Refuse a sweep whose memory or steps per case exceed the limits, before any case
    is built (and again at the shortest per-case step once the steps are known).

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model (its plant sets the memory of a run).
    settings : dict
        The run settings (:func:`run_settings`).
    concurrent : int
        Runs in flight at once (one per local worker).
    n_cases : int
        Cases of the sweep (:data:`CASE_BYTES` each in the sweep's own lists).
    max_memory : float or None
        Bytes allowed (None: half the memory available).
    dt : float, optional
        The step, s; default the settings', else the undithered default.

    Raises
    ------
    toolkit.errors.ResourceLimitError
        Too much memory, or more than :data:`MAX_CASE_STEPS` steps in a case.
    """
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
    check_memory(needed, max_memory=max_memory, what=what, parameter="duration")
    if n > MAX_CASE_STEPS:
        raise ResourceLimitError(
            "duration", f"a sweep case of duration {settings['duration']!r} s at dt={dt!r} s "
                        f"has {n:.3g} steps per case, more than the {MAX_CASE_STEPS:.0e} a "
                        f"sweep case may have (about half a minute of computing each); "
                        f"shorten the runs (--duration) or lengthen the step (--dt)")


def _check_axis(name):
    if name not in AXES:
        raise check.ParameterError(
            "grid", f"grid axis must be one of {', '.join(AXES)}, got {name!r}")


@keywords
def complete_case(case: dict, *, nominal: dict, settings: dict) -> dict:
    """Fill in the defaults and check every value; returns the full case.

    Parameters
    ----------
    case : dict
        One case of :func:`expand_grid`.
    nominal : dict
        The model's mu, a, vc (:func:`nominal_friction`), the defaults of those axes.
    settings : dict
        The run settings (:func:`run_settings`), added to the case.

    Returns
    -------
    dict
        Every axis of :data:`AXES` (defaults: no dither, 30 Hz sine, 0.3 mdeg/s, the
        model's friction, seed 0), then the settings.
    """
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
    seed = check.integer("seed", seed, minimum=0, what="a non-negative integer")
    full["seed"] = int(seed)
    full.update(settings)
    return full


@keywords
def case_dither(case: dict):
    """The dither of a completed case (None for amplitude 0).

    Parameters
    ----------
    case : dict
        A case of :func:`complete_case`.

    Returns
    -------
    toolkit.friction.dither.Dither or None
    """
    if case["amplitude"] <= 0.0:
        return None
    return Dither(case["amplitude"], case["frequency"], waveform=case["waveform"],
                  ramp=case["ramp"], seed=case["seed"])


@keywords
def step_key(case: dict):
    """What the resolving step of a case depends on (its dither's amplitude, frequency
    and waveform, its rate and friction), or None for a case without dither.

    Parameters
    ----------
    case : dict
        A case of :func:`complete_case`.
    """
    if case["amplitude"] <= 0.0:
        return None
    return (case["amplitude"], case["frequency"], case["waveform"], case["rate"],
            case["mu"], case["a"], case["vc"])


def _num(v):
    return float(v) if isinstance(v, np.floating | np.integer) else v


@keywords
def run_settings(*, duration, dt, window, ramp) -> dict:
    """The run settings of every case of a sweep, checked.

    Parameters
    ----------
    duration : float
        Length of each run, s.
    dt : float or None
        Step, s (< duration); None: each case's own.
    window : (float, float)
        Window of the statistics, s, with ``0 <= t0 < t1 <= duration``.
    ramp : float
        Ramp-in of the dither, s.

    Returns
    -------
    dict
        ``duration``, ``dt``, ``t0``, ``t1``, ``ramp``.
    """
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


@keywords
def model_fingerprint(model) -> str:
    """A hash of what determines a simulation: plant matrices and signal names, the
    friction law, and the model's parameters (with its servo's, when it has a sampled
    controller, sensor errors or wind). Stable across processes and runs.

    Parameters
    ----------
    model : TelescopeModel
        Any model with ``plant``, ``friction`` and (optionally) ``params``.

    See Also
    --------
    case_key
    """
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
    servo = getattr(model, "servo_params", None)
    if servo is not None and uses_servo(model):  # a sampled controller, sensors, wind
        h.update(json.dumps(servo, sort_keys=True, default=repr).encode())
    h.update(type(model).__qualname__.encode())
    return h.hexdigest()


@keywords
def code_digest() -> str:
    """The identity of the code that computes a case, so that a cache written by other
    code (a fixed bug, a changed law or model) is never reused: the version and every
    source of ``toolkit/`` and ``theory/`` (:func:`toolkit.core.files.code_identity`, the
    report's cache adds ``reports/``).

    See Also
    --------
    case_key
    """
    return code_identity(packages=("toolkit", "theory"))


@keywords
def case_key(case: dict, *, fingerprint: str) -> str:
    """The cache key of a completed case on a model of the given fingerprint, by the
    code of this checkout (:func:`code_digest`).

    Parameters
    ----------
    case : dict
        A case of :func:`complete_case`, with its step ``dt``.
    fingerprint : str
        The model's :func:`model_fingerprint`.

    See Also
    --------
    model_fingerprint, code_digest
    """
    text = json.dumps({"v": CACHE_VERSION, "code": code_digest(), "model": fingerprint,
                       "case": case}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


@keywords
def friction_for(model, *, mu: float, a: float, vc: float):
    """The model's friction law with mu, a and vc replaced (paper eq. 2-3).

    Tc = mu r F scales linearly with mu at fixed wheel radius r and normal force F, so
    ``Tc' = Tc mu' / mu``; ``Ts' = a' Tc'``.

    Parameters
    ----------
    model : TelescopeModel
        The model whose law is changed.
    mu : float or None
        Friction coefficient (None: the model's Tc).
    a : float
        Stiction ratio Ts / Tc.
    vc : float
        Wheel-rate threshold, rad/s.

    Returns
    -------
    toolkit.friction.karnopp.Karnopp
        The model's own law (the same object) when mu, a and vc are its own.

    See Also
    --------
    nominal_friction
    """
    fr = model.friction
    nominal = nominal_friction(model)
    if mu == nominal["mu"] and a == nominal["a"] and vc == nominal["vc"]:
        return fr  # exactly the model's law, not a rounded copy
    Tc = fr.Tc if mu is None or mu == nominal["mu"] else fr.Tc * (mu / nominal["mu"])
    Ts = fr.Ts if Tc == fr.Tc and a == nominal["a"] else a * Tc
    return Karnopp(Tc=Tc, Ts=Ts, vc=vc)
