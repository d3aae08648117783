"""Many runs on one plant, discretised once, on threads (:func:`simulate_batch`).

Each case is a dict with optional keys ``"friction"``, ``"inputs"`` and ``"x0"``; the
compiled loop releases the GIL, so ``workers`` threads use as many cores. The result is
a list of :class:`~toolkit.simulation.results.SimulationResult`, each bitwise that of
the :func:`toolkit.simulation.simulator.simulate` call of its case, or, with
``summary=(t_start, t_end)``, a compact
:class:`~toolkit.simulation.results.BatchSummary` of window statistics computed inside
the loop without storing any time series.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.plant import check_plant
from toolkit.simulation.discrete import (
    check_loop,
    check_stick_events,
    discretize,
    n_steps_for,
    refuse_unstable,
)
from toolkit.simulation.engine import (
    build_result,
    check_bound,
    check_flags,
    check_run_memory,
    is_other_law,
    karnopp_params,
    raise_divergence,
    run_karnopp,
    run_threaded,
)
from toolkit.simulation.inputs import (
    cases_with_rate,
    count_array_inputs,
    initial_state,
    input_program,
)
from toolkit.simulation.results import EXTRA_SIGNALS, BatchSummary, batch_summary, window_steps
from toolkit.simulation.simulate_laws import simulate_law_batch
from toolkit.simulation.steps import resolving_step, step_for

__all__ = ["simulate_batch", "CASE_KEYS"]

#: the keys a case of a batch may have
CASE_KEYS = ("friction", "inputs", "x0")


def _case_step(plant, case: Mapping, friction, events: bool) -> float:
    """The step one case of a batch needs, s (:func:`toolkit.simulation.steps.resolving_step`)."""
    return resolving_step(plant, case.get("friction", friction), inputs=case.get("inputs"),
                          events=events)[0]


def _batch_step(plant, cases, dt, friction, needs: Sequence[float] | None = None, *,
                events: bool = True):
    """The step of a batch: ``dt``, or the shortest step resolving every case's dither;
    one warning for the case that needs the shortest when ``dt`` is longer. ``needs``:
    the steps the cases need (:func:`_case_step`), computed here when not given."""
    if isinstance(cases, Mapping) or not isinstance(cases, Sequence) or len(cases) == 0 \
            or not all(isinstance(case, Mapping) for case in cases):
        return step_for(dt=dt)  # the case checks give the error
    if needs is None:
        needs = [_case_step(plant, case, friction, events) for case in cases]
    c = int(np.argmin(needs))
    if dt is None:
        return float(needs[c])
    law = cases[c].get("friction", friction)
    return step_for(plant, law, dt=dt, inputs=cases[c].get("inputs"), events=events,
                    stacklevel=5)


def _is_case_list(cases) -> bool:
    return not isinstance(cases, Mapping) and isinstance(cases, Sequence) and len(cases) > 0


def _check_cases(cases, friction) -> None:
    """Refuse a case that is not a dict, has an unknown key, or has no law."""
    for c, case in enumerate(cases):
        if not isinstance(case, Mapping):
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] must be a dict, got {type(case).__name__}")
        unknown = set(case) - set(CASE_KEYS)
        if unknown:
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] has unknown keys {sorted(unknown)!r}; allowed: "
                               f"{list(CASE_KEYS)!r}")
        if case.get("friction", friction) is None:
            raise check.ParameterError(
                f"cases[{c}]", f"cases[{c}] has no 'friction' and no default friction= was given")


def _prepare_cases(dplant, cases, n, *, friction, x0, breakaway, workers) -> list:
    """Each case's law object, law parameters, input program and initial state, checked
    (on the workers: input sampling in numpy releases the GIL); the first error found
    is raised, naming its case, before any case is simulated."""
    def prepare(c):
        case = cases[c]
        law_obj = case.get("friction", friction)
        try:
            law = karnopp_params(law_obj, breakaway)
            U = input_program(dplant, case.get("inputs"), n)
            x = initial_state(dplant, case.get("x0", x0))
        except check.ParameterError as exc:
            return type(exc)(exc.parameter, f"cases[{c}]: {exc}")
        except (ValueError, TypeError) as exc:
            return type(exc)(f"cases[{c}]: {exc}")
        return (law_obj, law, U, x)

    if workers > 1 and len(cases) > 1:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            prepared = list(pool.map(prepare, range(len(cases))))
    else:
        prepared = [prepare(c) for c in range(len(cases))]
    for item in prepared:
        if isinstance(item, Exception):
            raise item
    return prepared


def _recording(summary, n: int, dt: float, states: bool):
    """``(lo, hi, store, window)`` of the loop: the statistics window's steps and what
    is stored (``window`` None for full results)."""
    if summary is None:
        return 0, 0, 2 if states else 1, None
    if not isinstance(summary, tuple | list) or len(summary) != 2:
        raise check.ParameterError(
            "summary", f"summary must be None or a (t_start, t_end) pair, got {summary!r}")
    w = window_steps(n, dt, summary[0], summary[1])
    return w.start, w.stop, 0, w


def _other_laws(cases, friction, summary) -> bool:
    """Whether a window batch has Stribeck or LuGre laws (run by
    :func:`toolkit.simulation.simulate_laws.simulate_law_batch`)."""
    return summary is not None and isinstance(cases, Sequence) \
        and not isinstance(cases, Mapping) \
        and any(isinstance(c, Mapping) and is_other_law(c.get("friction", friction))
                for c in cases)


@keywords
def simulate_batch(plant, cases: Sequence[Mapping], duration: float, *,
                   dt: float | None = None, x0=None, workers: int = 2,
                   friction: Karnopp | None = None, rate=None,
                   summary: tuple | None = None, states: bool = False,
                   breakaway: str = "coulomb", bound: float = 1e30,
                   allow_unstable: bool = False, check_step: bool = True,
                   max_memory: float | None = None, events: bool | None = None):
    """Run many parameter sets on one plant, on ``workers`` threads.

    Parameters
    ----------
    plant : control.StateSpace
        As for :func:`toolkit.simulation.simulator.simulate`; discretised once.
    cases : sequence of dict
        One dict per case with optional keys ``"friction"`` (a Karnopp; default the
        ``friction`` argument), ``"inputs"`` (as for
        :func:`toolkit.simulation.simulator.simulate`) and ``"x0"`` (default the ``x0``
        argument).
    duration : float
        Length of each run, s.
    dt : float, optional
        Step, s; the default step resolves the dither of every case (the shortest of
        their :func:`toolkit.simulation.steps.resolving_step`), and a longer step given
        gets one :class:`toolkit.errors.StepWarning`.
    x0 : array_like, optional
        Initial state for cases without their own.
    workers : int
        Threads, >= 1. The compiled loop releases the GIL, so 2 threads use 2 cores.
    friction : Karnopp, optional
        Law for cases without their own.
    rate : float, optional
        Tracking rate, rad/s: the ``"rate"`` input of every case (a case with an
        ``inputs["rate"]`` of its own is then a ParameterError).
    summary : (t_start, t_end) or None
        ``None``: return full results. A window (either end may be None): return a
        :class:`~toolkit.simulation.results.BatchSummary` of per-case window
        statistics, storing no time series.
    states : bool
        Keep each run's states (only without ``summary``).
    breakaway : {"coulomb", "stiction"}
        As for :func:`toolkit.simulation.simulator.simulate`.
    bound : float
        Divergence bound on the states.
    allow_unstable, check_step : bool
        As for :func:`toolkit.simulation.simulator.simulate` (the stuck-flag chatter
        test of ``check_step`` only on full results).
    max_memory : float, optional
        Bytes the arrays of all cases together may take.
    events : bool, optional
        As for :func:`toolkit.simulation.simulator.simulate`: locate the friction's
        events inside their steps (default None: located).

    Returns
    -------
    list of SimulationResult, or BatchSummary
        Each result is bitwise identical to the
        :func:`toolkit.simulation.simulator.simulate` call of the same case, and holds
        its own arrays, allocated by the thread that ran it. With ``summary``, window
        batches of Stribeck or LuGre laws are run by
        :func:`toolkit.simulation.simulate_laws.simulate_law_batch`.

    See Also
    --------
    toolkit.simulation.simulator.simulate : one run.
    toolkit.simulation.simulate_laws.simulate_law_batch : the Stribeck and LuGre laws.
    """
    cases = cases_with_rate(cases, rate=rate)
    events = True if events is None else events
    other_laws = _other_laws(cases, friction, summary)
    # A given step is checked against the dithers on the threads, beside the runs (the
    # check costs about a quarter of a short run, and it only warns)
    given = dt if dt is not None and not other_laws else None
    dt = check.positive("dt", dt) if given is not None else _batch_step(
        plant, cases, dt, friction, events=bool(events))
    if other_laws:  # Stribeck or LuGre laws: toolkit.simulation.simulate_laws
        check_flags(allow_unstable=allow_unstable, check_step=check_step, events=events)
        if not allow_unstable:
            refuse_unstable(np.linalg.eigvals(check_plant(plant, name="plant").A))
        return simulate_law_batch(plant, cases, duration, dt=dt, x0=x0, workers=workers,
                                  friction=friction, summary=summary, bound=bound,
                                  events=events)
    dplant = discretize(plant, dt)
    check_flags(allow_unstable=allow_unstable, check_step=check_step, events=events)
    check_loop(dplant, allow_unstable=allow_unstable, check_step=check_step)
    n = n_steps_for(duration, dplant.dt)
    workers = check.integer("workers", workers, minimum=1)
    bound = check_bound(bound)
    if not _is_case_list(cases):
        raise check.ParameterError(
            "cases", f"cases must be a non-empty sequence of dicts, got {cases!r:.80}")
    check_run_memory(dplant, n=n, states=bool(states) and summary is None, cases=len(cases),
                     max_memory=max_memory, duration=duration, stored=summary is None,
                     array_inputs=max((count_array_inputs(c.get("inputs")) for c in cases
                                       if isinstance(c, Mapping)), default=0))
    _check_cases(cases, friction)
    prepared = _prepare_cases(dplant, cases, n, friction=friction, x0=x0,
                              breakaway=breakaway, workers=workers)
    lo, hi, store, w = _recording(summary, n, dplant.dt, states)
    out: list = [None] * len(prepared)
    needs = [math.inf] * len(prepared)

    def work(indices):
        for c in indices:
            if given is not None:
                needs[c] = _case_step(plant, cases[c], friction, bool(events))
            _, law, U, x = prepared[c]
            out[c] = run_karnopp(dplant, U, n=n, x0=x, law=law, bound=bound, store=store,
                                 every=1, lo=lo, hi=hi, events=events)

    if events and dplant.substep is not None:  # numba: loaded once a run is made
        from toolkit.simulation import kernel_events as _kernel
        compiled = bool(_kernel.events_loop.signatures)
    else:
        from toolkit.simulation import kernel as _kernel
        compiled = bool(_kernel.case_loop.signatures)
    run_threaded(work, cases=len(prepared), workers=workers, compiled=compiled)
    if given is not None:
        _batch_step(plant, cases, given, friction, needs, events=bool(events))
    return _finish(dplant, out, prepared, n=n, bound=bound, window=w, states=states,
                   stable=not allow_unstable, check_step=check_step)


def _finish(dplant, out, prepared, *, n, bound, window, states, stable, check_step
            ) -> list | BatchSummary:
    """The batch's results or summary, after the divergence and chatter checks."""
    for c, res in enumerate(out):
        if res.info[0] != 0:
            raise_divergence(dplant, res.info, bound=bound, where=f"cases[{c}]: ",
                             prog=prepared[c][2], stable=stable)
        if check_step and window is None:
            check_stick_events(dplant, flips=int(res.info[5]), n=n, where=f"cases[{c}]: ")
    if window is None:
        return [build_result(dplant, res, n=n, law=prepared[c][0], states=states)
                for c, res in enumerate(out)]
    names = (*dplant.output_labels, *EXTRA_SIGNALS)
    return batch_summary(names, stats=[res.stats for res in out],
                         infos=[res.info for res in out], window=window, dt=dplant.dt)
