"""Running the cases of a sweep, in a worker: one case's tracking run and its window
statistics, the model as it travels to the workers, and the resolving step of a
dithered case.

A model travels to the workers as a "parcel" (:func:`pack_model`): as its class and
parameter mapping when rebuilding it from them gives the same model (a
TelescopeModel), else pickled as it is; so whether a model class pickles matters only
for models without such a mapping. The model is rebuilt once per worker process
(:func:`unpack_model`) and must have the caller's fingerprint, or the worker refuses
to run it.
"""

from __future__ import annotations

import copy
import dataclasses
import pickle
import warnings
from collections.abc import Mapping

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.errors import StepWarning
from toolkit.simulation.results import WindowSummary, window_steps
from toolkit.simulation.steps import given_steps, resolving_step
from toolkit.studies.cases import case_dither, friction_for, model_fingerprint

__all__ = ["run_case", "window_statistics", "longest_stuck_time", "with_friction",
           "run_chunk", "pack_model", "unpack_model", "dithered_step",
           "run_cost", "PROBE_SECONDS"]

#: wall time the longer of :func:`run_cost`'s two probe runs aims at, s
PROBE_SECONDS = 0.05


@keywords
def run_case(model, *, case: dict) -> dict:
    """Simulate one completed case and return its window statistics (SI).

    The friction law is the model's with mu, a, vc of the case; the run is the model's
    own tracking run (``model.track``) at the case's rate and dither (and, for a
    telescope model with a servo's noise or wind, the case's seed), with
    ``record="window"``: the statistics are computed inside the compiled loop
    (:class:`toolkit.simulation.simulator.WindowSummary`), which stores no time series and
    generates the rate and the dither itself, so a case allocates nothing that grows
    with its length. They equal those of the full trace (:func:`window_statistics` of
    it) bit for bit.

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model.
    case : dict
        A completed case (:func:`toolkit.studies.cases.complete_case`) with its step.

    See Also
    --------
    window_statistics, run_chunk
    """
    friction = friction_for(model, mu=case["mu"], a=case["a"], vc=case["vc"])
    run_model = dataclasses.replace(model, friction=friction) \
        if dataclasses.is_dataclass(model) else with_friction(model, friction=friction)
    dither = case_dither(case)
    # the sweep worked the case's step out (or warned once of a given one) before running
    # any case: the run takes it as it is
    with warnings.catch_warnings(), given_steps():
        warnings.simplefilter("ignore", StepWarning)
        res = run_model.track(case["rate"], dither=dither, duration=case["duration"],
                              dt=case["dt"], record="window", window=(case["t0"], case["t1"]),
                              **_servo_seed(run_model, case))
    return window_statistics(res, t0=case["t0"], t1=case["t1"])


def _servo_seed(model, case: dict) -> dict:
    """The case's seed for a telescope model's rate noise and wind (its ``track`` takes
    it; other models' runs do not)."""
    from toolkit.models.telescope import TelescopeModel

    return {"seed": int(case["seed"])} if isinstance(model, TelescopeModel) else {}


@keywords
def run_cost(model, *, case: dict) -> tuple[float, float]:
    """What a case of ``model`` like ``case`` costs here: the wall time of a run's fixed
    part (the friction law, the exact discretisation of the loop, the run's set-up) and
    of each step, s, measured on this machine now.

    Two short runs of ``case`` at its own step (``case["dt"]``): 64 steps and enough
    more steps for about :data:`PROBE_SECONDS`; the fixed part is what the line through
    the two leaves at zero steps (never below 0), the step's cost its slope. A first
    run of 16 steps loads the compiled loop, so neither figure holds a compilation. The
    cost of a run of ``N`` steps is then about ``fixed + N * per_step``; the figures
    change with the machine's load, so an estimate made from them is a guide, not a
    promise.

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model.
    case : dict
        A completed case with its step (:func:`toolkit.studies.cases.complete_case`).

    Returns
    -------
    (fixed, per_step) : (float, float)
        Seconds.
    """
    import time

    def timed(steps: int) -> float:
        probe = dict(case, duration=steps * case["dt"], t0=0.0, t1=steps * case["dt"])
        t = time.perf_counter()
        run_case(model, case=probe)
        return time.perf_counter() - t

    timed(16)
    n1, t1 = 64, timed(64)
    n2 = 64 + 4096
    t2 = timed(n2)
    while t2 < PROBE_SECONDS and n2 < 4_000_000:
        n2 *= 8
        t2 = timed(n2)
    per_step = max(t2 - t1, 0.0) / (n2 - n1)
    fixed = max(t1 - per_step * n1, 0.0)
    return fixed, per_step


@keywords
def window_statistics(res, *, t0: float, t1: float) -> dict:
    """The :data:`~toolkit.studies.cases.STATISTICS` of a tracking run over the window
    ``t0 <= t < t1``.

    Parameters
    ----------
    res : toolkit.simulation.simulator.SimulationResult or WindowSummary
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
        ``max_stuck_time`` (s), as floats, in the order of
        :data:`~toolkit.studies.cases.STATISTICS`.

    See Also
    --------
    longest_stuck_time, run_case
    """
    if isinstance(res, WindowSummary):
        w = window_steps(res.n_steps, res.dt, t0, t1)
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
        "max_stuck_time": longest_stuck_time(res, t0=t0, t1=t1),
    }


@keywords
def longest_stuck_time(res, *, t0: float, t1: float) -> float:
    """The longest run of consecutive stuck steps in the window ``t0 <= t < t1``, s (of a
    decimated trace, at its samples' spacing).

    Under dither the wheel velocity passes through zero twice per dither period and the
    law holds it for a step or so at each crossing; stick-slip instead holds it for a
    large part of the limit cycle. The longest stuck run tells the two apart where the
    stuck fraction cannot.

    Parameters
    ----------
    res : toolkit.simulation.simulator.SimulationResult
        A trace with ``t``, ``dt``, ``decimate`` and ``stuck``.
    t0, t1 : float
        Window, s.

    See Also
    --------
    window_statistics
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


@keywords
def with_friction(model, *, friction):
    """A shallow copy of a (non-dataclass) ``model`` with its ``friction`` replaced.

    The instance dictionary is copied directly rather than through the copy protocol, so a
    class's ``__reduce__`` (how it pickles) plays no part; objects without one fall back
    to ``copy.copy``.

    Parameters
    ----------
    model : object
        The model.
    friction : toolkit.friction.karnopp.Karnopp
        The law of the copy.
    """
    if hasattr(model, "__dict__"):
        cls = type(model)
        new = cls.__new__(cls)
        new.__dict__.update(model.__dict__)
    else:
        new = copy.copy(model)
    new.friction = friction
    return new


@keywords
def run_chunk(parcel, cases: list[dict]) -> list[dict]:
    """The statistics of ``cases`` on the parcel's model (:func:`run_case` of each): the
    task of a worker in the sweep's runs (an executor's task: both arguments are
    passed positionally, as ``Executor.submit`` passes them).

    Parameters
    ----------
    parcel : tuple
        The model, as :func:`pack_model` makes it.
    cases : list of dict
        Completed cases with their steps.
    """
    model = unpack_model(parcel)
    return [run_case(model, case=case) for case in cases]


_WORKER_MODELS: dict[str, object] = {}


@keywords
def pack_model(model, *, fingerprint: str):
    """The model as it travels to the workers (see the module).

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model.
    fingerprint : str
        Its :func:`~toolkit.studies.cases.model_fingerprint`.

    Raises
    ------
    toolkit.errors.ParameterTypeError
        A model that neither pickles nor is rebuilt from its params.

    See Also
    --------
    unpack_model
    """
    # a telescope model's servo parameters travel with the others
    params = getattr(model, "all_params", getattr(model, "params", None))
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


@keywords
def unpack_model(parcel):
    """The model of a parcel of :func:`pack_model`, rebuilt once per process and checked
    against its fingerprint.

    Parameters
    ----------
    parcel : tuple
        As :func:`pack_model` makes it.

    Raises
    ------
    RuntimeError
        The model rebuilt has another fingerprint than the caller's.
    """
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


@keywords
def dithered_step(model, *, case: dict) -> float:
    """The step that resolves a dithered case's dither, s
    (:func:`toolkit.simulation.steps.resolving_step` at its rate and friction).

    Parameters
    ----------
    model : TelescopeModel
        The sweep's model.
    case : dict
        A completed case with a dither.
    """
    law = friction_for(model, mu=case["mu"], a=case["a"], vc=case["vc"])
    return resolving_step(model.plant, law, inputs={"rate": case["rate"],
                                                    "dither": case_dither(case)})[0]
