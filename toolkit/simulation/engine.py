"""The machinery every simulator run shares, whatever its law: the loop's arrays, the
run of the Karnopp loop, the checks of a run's options and memory, the error of a
diverged run, the result built from the loop's arrays and the threads of a batch.

:mod:`toolkit.simulation.simulator` (the Karnopp law) and
:mod:`toolkit.simulation.simulate_laws` (the Stribeck and LuGre laws) both stand on it.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np

from toolkit.core import checks as check
from toolkit.core.resources import check_memory
from toolkit.core.signature import keywords
from toolkit.core.units import counted
from toolkit.errors import DivergenceError
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, Stribeck
from toolkit.linear.plant import VELOCITY
from toolkit.simulation.discrete import DiscretePlant, kept_samples, run_memory
from toolkit.simulation.inputs import InputProgram
from toolkit.simulation.results import SimulationResult

__all__ = ["RunOutput", "run_arrays", "run_karnopp", "raise_divergence",
           "check_run_memory", "check_flags", "check_bound", "build_result", "karnopp_params",
           "is_other_law", "run_threaded", "BREAKAWAY"]

#: friction over a step that leaves zero velocity: Tc, or Ts (eq. 1a read literally)
BREAKAWAY = ("coulomb", "stiction")


class RunOutput(NamedTuple):
    """The arrays one run of a compiled loop fills (:func:`run_arrays`).

    Parameters
    ----------
    outputs, velocity, friction, applied, stuck, states, inputs, stats, info, bristle
        The attributes of the same names.

    Attributes
    ----------
    outputs : ndarray
        (p, N) plant outputs.
    velocity : ndarray
        (N,) the law's exact velocity (a row of ``outputs``).
    friction, applied : ndarray
        (N,) friction held over each step and the applied torque of eq. 7.
    stuck : ndarray of bool
        (N,) stick branch taken.
    states : ndarray
        (N, n) states (one row of scratch space unless stored).
    inputs : ndarray
        (m, N) exogenous input samples.
    stats : ndarray
        (p + 2, 2) window minima and maxima.
    info : ndarray of int64
        The loop's status and counters (:mod:`toolkit.simulation.kernel`).
    bristle : ndarray or None
        (N,) LuGre bristle deflection (the Stribeck and LuGre loop only).
    """

    outputs: np.ndarray
    velocity: np.ndarray
    friction: np.ndarray
    applied: np.ndarray
    stuck: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    stats: np.ndarray
    info: np.ndarray
    bristle: np.ndarray | None = None


@keywords
def run_arrays(N: int, *, p: int, n: int, store: int, m: int, iv: int, extra: int = 0):
    """The loop's output arrays for one run of ``N`` kept samples.

    Each run allocates its own, on the thread that runs it, as separate runs would, so
    that a batch's memory behaves as that of its runs one by one. One block for a whole
    batch is large enough for numpy to ask for transparent huge pages, whose first
    touch can make the kernel compact memory on a busy machine: 64 runs of 40 s at 1 ms
    of a 15-state plant (a 205 MB block) took a median 988 ms of thread CPU that way,
    against 662 ms with one allocation per run (and 671 ms run one by one).

    Parameters
    ----------
    N : int
        Kept samples.
    p, n : int
        Outputs and states of the plant.
    store : int
        0: nothing stored (one sample of scratch space each, the loop writes none);
        1: the trace; 2: the trace and the states.
    m : int
        Exogenous inputs of the plant.
    iv : int
        Row of the velocity among the outputs (the loop writes the exact one there).
    extra : int
        Rows for a law's own signals (one array).

    Returns
    -------
    tuple
        Outputs Y (p, N), the velocity (its row of Y), friction, applied torque, the
        ``extra`` rows, the stuck flags, the states and the exogenous inputs.
    """
    N = N if store else 1
    F = np.empty((p + 2 + extra, N))
    Y = F[:p]
    X = np.empty((N, n)) if store > 1 else np.empty((1, n))
    return (Y, Y[iv], F[p], F[p + 1], F[p + 2:], np.empty(N, dtype=np.bool_), X,
            np.empty((m, N)))


@keywords
def run_karnopp(dplant: DiscretePlant, prog: InputProgram, *, n: int, x0: np.ndarray,
                law: np.ndarray, bound: float, store: int, every: int = 1, lo: int = 0,
                hi: int = 0, events: bool = True) -> RunOutput:
    """One run of the Karnopp loop: :func:`toolkit.simulation.kernel_events.run_events`
    (events located inside the steps), or :func:`toolkit.simulation.kernel.run_case`
    (events at the step boundaries) with ``events=False`` or for a plant without the
    series of :mod:`toolkit.simulation.substep`.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant.
    prog : InputProgram
        Its exogenous inputs.
    n : int
        Steps.
    x0 : ndarray
        Initial state.
    law : ndarray
        Tc, Ts, vc, Tb (:func:`karnopp_params`).
    bound : float
        Divergence bound on the states.
    store : int
        As for :func:`run_arrays`.
    every : int
        Steps per kept sample.
    lo, hi : int
        Steps of the statistics window (``store=0``).
    events : bool
        Locate the stick, slip and reversal events inside their steps (default).

    Returns
    -------
    RunOutput
    """
    from toolkit.simulation import kernel as _kernel  # numba: loaded once a run is made

    MT, NT, bdf, dv, dyf, iv = dplant.kernel_arrays
    nx, p, m = dplant.nstates, len(dplant.output_labels), len(dplant.exo_labels)
    v_start = float(dplant.C[iv] @ x0 + dv @ prog.samples(0, 1)[:, 0])
    params = np.concatenate([law, [dplant.g, v_start]])
    Y, V, T, TD, _, S, X, UO = run_arrays(kept_samples(n, every), p=p, n=nx, store=store,
                                          m=m, iv=iv)
    stats = np.empty((p + 2, 2))
    info = np.zeros(_kernel.NINFO, dtype=np.int64)
    ser = dplant.substep if events else None
    if ser is None:
        _kernel.run_case(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U, prog.G,
                         prog.dt, n, x0, params, bound, Y, V, T, TD, S, X, UO, store, every,
                         lo, hi, stats, info)
    else:
        from toolkit.simulation import kernel_events as _events

        _events.run_events(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U, prog.G,
                           prog.dt, n, x0, params, bound, Y, V, T, TD, S, X, UO, store,
                           every, lo, hi, stats, info, ser.vx, ser.vu, ser.w, ser.g, ser.gd,
                           ser.dvx, ser.dvu, ser.dg)
    return RunOutput(Y, V, T, TD, S, X, UO, stats, info)


@keywords
def raise_divergence(dplant: DiscretePlant, info, *, bound: float, where: str = "",
                     prog: InputProgram | None = None, stable: bool = False) -> None:
    """Raise the :class:`~toolkit.errors.DivergenceError` of a diverged run.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant the loop ran (its step and state labels).
    info : ndarray
        The loop's status: the step and the state that left the bound.
    bound : float
        The bound.
    where : str
        Prefix of the message (``"cases[3]: "``).
    prog : InputProgram, optional
        The run's inputs (their largest magnitude is named for a stable loop).
    stable : bool
        The loop passed :func:`~toolkit.simulation.discrete.check_loop`: the inputs,
        not the loop, drove it beyond the bound.

    Raises
    ------
    DivergenceError
    """
    i, k = int(info[1]), int(info[2])
    if stable:  # the loop passed check_loop: large inputs, not an unstable loop
        largest = None if prog is None else prog.peak()
        peak = "" if largest is None else (
            f"; the largest input is {largest:.4g} in magnitude")
        why = (f"the linear loop is stable, so the inputs drove it beyond the bound{peak}; "
               f"check their size and units")
    else:
        why = "the plant or its closed loop is unstable"
    raise DivergenceError(
        f"{where}simulation diverged: state {k} ({dplant.state_labels[k]!r}) exceeded "
        f"{bound:g} in magnitude or became NaN at t = {(i + 1) * dplant.dt:.9g} s "
        f"(step {i + 1}); {why}")


@keywords
def check_run_memory(dplant: DiscretePlant, *, n: int, states: bool, cases: int,
                     max_memory: float | None, duration: float, stored: bool = True,
                     decimate: int = 1, array_inputs: int | None = None) -> None:
    """Refuse runs whose arrays (:func:`~toolkit.simulation.discrete.run_memory`) exceed
    the memory allowed, before anything is allocated.

    Parameters
    ----------
    dplant : DiscretePlant
        The discretised plant.
    n : int
        Steps of each run.
    states, cases
        As for :func:`~toolkit.simulation.discrete.run_memory`.
    max_memory : float or None
        Bytes allowed (None: half of the memory available).
    duration : float
        The run's length, s, for the message.
    stored, decimate, array_inputs
        As for :func:`~toolkit.simulation.discrete.run_memory`.

    Raises
    ------
    ResourceLimitError
        ``parameter="duration"``.
    """
    needed = run_memory(dplant, n, states=states, cases=cases, decimate=decimate,
                        stored=stored, array_inputs=array_inputs)
    what = (f"a run of duration {duration!r} s at dt={dplant.dt!r} s ({counted(n, 'step')}"
            f"{f', {cases} cases' if cases > 1 else ''})")
    check_memory(needed, max_memory=max_memory, what=what, parameter="duration")


@keywords
def check_flags(*, allow_unstable, check_step, events=True) -> None:
    """Refuse ``allow_unstable``, ``check_step`` or ``events`` other than True or False.

    Parameters
    ----------
    allow_unstable, check_step, events : bool
        As for :func:`toolkit.simulation.simulator.simulate`.
    """
    for name, value in (("allow_unstable", allow_unstable), ("check_step", check_step),
                        ("events", events)):
        if not isinstance(value, bool | np.bool_):
            raise check.ParameterTypeError(name, f"{name} must be True or False, got "
                                                 f"{value!r}")


@keywords
def check_bound(bound) -> float:
    """The divergence bound, checked positive.

    Parameters
    ----------
    bound : float
        As for :func:`toolkit.simulation.simulator.simulate`.

    Returns
    -------
    float
    """
    return check.positive("bound", bound)


@keywords
def build_result(dplant: DiscretePlant, run: RunOutput, *, n: int, law, states: bool,
                 every: int = 1, cls=SimulationResult, **extra) -> SimulationResult:
    """The result of a run from the loop's arrays.

    Parameters
    ----------
    dplant : DiscretePlant
        The plant at the reporting step (labels, step).
    run : RunOutput
        The loop's arrays.
    n : int
        Reported steps.
    law : Karnopp, Stribeck or LuGre
        The friction law.
    states : bool
        Keep the states.
    every : int
        Steps per kept sample.
    cls : type
        :class:`~toolkit.simulation.results.SimulationResult` or a subclass.
    **extra
        The fields of the subclass.

    Returns
    -------
    SimulationResult
    """
    t = (np.arange(kept_samples(n, every)) * every) * dplant.dt
    outputs = {nm: run.outputs[k] for k, nm in enumerate(dplant.output_labels)}
    outputs[VELOCITY] = run.velocity
    ins = {nm: run.inputs[j] for j, nm in enumerate(dplant.exo_labels)}
    return cls(t=t, outputs=outputs, velocity=run.velocity, friction=run.friction,
               applied=run.applied, stuck=run.stuck, states=run.states if states else None,
               dt=dplant.dt, inputs=ins, law=law, state_labels=dplant.state_labels,
               input_labels=dplant.input_labels, name=dplant.name, decimate=every, **extra)


@keywords
def is_other_law(friction) -> bool:
    """Whether ``friction`` is a Stribeck or LuGre law (run by
    :mod:`toolkit.simulation.simulate_laws`).

    Parameters
    ----------
    friction : object
        A friction law.

    Returns
    -------
    bool
    """
    return isinstance(friction, Stribeck | LuGre)


@keywords
def karnopp_params(friction, breakaway: str) -> np.ndarray:
    """The Karnopp loop's law parameters: Tc, Ts, vc and the breakaway friction Tb.

    Parameters
    ----------
    friction : Karnopp
        The law.
    breakaway : {"coulomb", "stiction"}
        ``Tb = Tc`` or ``Tb = Ts`` (:data:`BREAKAWAY`).

    Returns
    -------
    ndarray
    """
    if not isinstance(friction, Karnopp):
        raise check.ParameterTypeError(
            "friction", f"friction must be a toolkit.friction.karnopp.Karnopp law (or, in simulate "
                        f"and in simulate_batch with summary=, a toolkit.friction.laws.Stribeck or "
                        f"LuGre law), got {type(friction).__name__}")
    check.choice("breakaway", breakaway, BREAKAWAY)
    Tb = friction.Tc if breakaway == "coulomb" else friction.Ts
    return np.array([friction.Tc, friction.Ts, friction.vc, Tb])


@keywords
def run_threaded(work, *, cases: int, workers: int, compiled: bool) -> None:
    """Run ``work(indices)`` over the cases numbered 0 to ``cases - 1`` on up to
    ``workers`` threads (the compiled kernels release the GIL).

    Thread j takes the cases j, j + workers, and so on. When the kernel is not
    ``compiled`` yet, the first case runs alone first, so that it compiles once, before
    the threads start.

    Parameters
    ----------
    work : callable
        ``work(list of int)``: runs those cases.
    cases : int
        Number of cases.
    workers : int
        Threads, >= 1.
    compiled : bool
        The kernel is compiled already.
    """
    todo = list(range(cases))
    if not compiled and todo:
        work(todo[:1])
        todo = todo[1:]
    chunks = [todo[k::workers] for k in range(min(workers, len(todo)))]
    if len(chunks) == 1:
        work(chunks[0])
    elif chunks:
        with ThreadPoolExecutor(max_workers=len(chunks)) as pool:
            for f in [pool.submit(work, ch) for ch in chunks]:
                f.result()
