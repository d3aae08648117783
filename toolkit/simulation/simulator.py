"""Reference nonlinear simulator: any continuous plant with the raw friction law.

The simulator integrates the paper's dry-friction law (eq. 1a-1b) exactly as a
discrete law held over each step, on a plant discretised exactly with a zero-order hold
(eq. 4), with the stick computation of eq. 5-7. It never uses a smooth image or a
describing function, so it can validate them.

The plant
---------
A continuous ``control.StateSpace`` with named signals (docs/conventions.md): one input
named ``friction`` (the torque or force T the law produces), one output named
``velocity`` (the rate v the law reads), any other inputs exogenous (rate command,
dither, set-point, ...) and any other outputs reported. Feedthrough from exogenous inputs
to ``velocity`` is allowed (dither added at the law's input); feedthrough from
``friction`` to ``velocity`` is rejected, and the friction must reach the velocity
within one step, in the sense of positive velocity (``g = Cv Bdf > 0``), or the stick
torque of eq. 6 does not exist. With relative degree one (the friction acts on the
inertia whose rate is read, the physical case) g is about dt / J; with a higher
relative degree r it is O(dt^r), the stick torque O(1 / dt^(r-1)), and the law sticks
only where the velocity's derivatives vanish too (the relay test uses r = 3). With feedthrough,
``velocity`` is what the law reads (for the paper's eq. 11, the wheel rate plus the
dither), and a stuck step holds that sum at zero.

The step
--------
With x_i the state at t_i = i dt, u_i the exogenous inputs and T_i the friction held
over [t_i, t_i + dt)::

    x_{i+1} = Ad x_i + Bde u_i + Bdf T_i                       (eq. 4a, zero-order hold)
    v_i     = Cv x_i + Dve u_i                                 (eq. 4b with feedthrough)
    v0      = Cv (Ad x_i + Bde u_i) + Dve u_{i+1}   velocity at t_{i+1} if T_i = 0
    g       = Cv Bdf                                 velocity at t_{i+1} per unit T_i
    Td_i    = v0 / g                                 applied torque (eq. 7)

and v_{i+1} = v0 + g T_i (eq. 5). The law then decides T_i:

1. Sliding: ``|v_i| > vc`` and Coulomb friction ``-Tc sgn(v_i)`` held over the step
   leaves the velocity with the same sign: ``T_i = -Tc sgn(v_i)``.
2. Otherwise the velocity is at zero: it is in the band ``|v_i| <= vc`` (the paper's
   numerical zero), or the sliding motion would reach or cross zero within the step
   (it has passed through the band and is never allowed to jump over it). Then
   (eq. 1a, 6-7):

   - stuck if ``|Td_i| <= Ts``: ``T_i = -Td_i``, and v_{i+1} is set to exactly 0;
   - otherwise breakaway: ``T_i = -Tb sgn(Td_i)``, where ``Tb = Tc`` by default
     (``breakaway="coulomb"``) or ``Tb = Ts`` (``breakaway="stiction"``, eq. 1a read
     literally: ``-min(|Td|, Ts) sgn(Td)`` in the band).

This is the same test whether the motion starts from rest (breakaway) or arrives at
zero while sliding and the applied torque exceeds the stiction (reversal: the motion
turns round within the step and the friction already opposes the new direction).

Why ``Tb = Tc`` by default: eq. 1a keeps the friction at Ts for as long as the velocity
stays inside the band after breakaway, so the impulse lost to the band, and with it the
result, grows like the square root of vc (the time a slowly loaded axis needs to
accelerate through the band). In continuous time the band has zero width and the
friction falls to Tc the instant motion starts; with ``Tb = Tc`` the results do not
depend on vc once it is below the velocity reached in one step (tests/simulation/test_simulate.py
shows it to 1e-12). With ``Tc = Ts`` the two choices coincide.

Consequences that the tests check: ``|T_i| <= Ts``; a stuck step gives v_{i+1} = 0
exactly; ``T_i v_{i+1} <= 0`` at every step (the friction impulse opposes the motion it
leaves, as in an implicit time-stepping scheme); ``T_i v_i <= 0`` at every step with
``|v_i| > vc`` and no zero crossing in it; the friction does no net positive work.

Events
------
By default (``events=True``) each event is placed at its instant inside the step
(:mod:`toolkit.simulation.kernel_events`): the arrival at zero of a sliding step where
the sliding velocity is zero, the breakaway of a stuck step where the applied torque
reaches Ts, each found as the root of the exact zero-order-hold propagation over the
partial step (:mod:`toolkit.simulation.substep`); the friction switches there, the
law above decides the rest of the step, and the state at t_{i+1} is exact for the
friction so switched. ``T_i`` is then the friction at the step's end, so that the
properties above hold as stated. What is left of the step's error is the stuck phase's
friction held constant over each step: second order (the PID-positioned mass of
tests/simulation/test_simulate_validation.py converges as dt^2.00, against dt^1 with
``events=False``, which switches only at the step boundaries and resolves each event to
one step); a relay's period at 1 ms is within 1e-4 step of the exact orbit where the
boundary law is 1.75 to 3.75 steps short.

Arrays and lengths
------------------
``n_steps = duration / dt`` (rounded when within 1e-9 of an integer, otherwise rounded
down). The result holds samples at t_0 .. t_{n_steps - 1}; T_i is the friction held over
[t_i, t_{i+1}). An input array may have length ``n_steps`` (its last value is held for
the one-step look-ahead of the stick prediction) or ``n_steps + 1`` (values at t_0 ..
t_{n_steps}).

Modules
-------
This module is the public face of the simulator; its pieces are
:mod:`~toolkit.simulation.discrete` (the discretised plant and the checks of a loop),
:mod:`~toolkit.simulation.inputs` (the input program), :mod:`~toolkit.simulation.results`
(traces and window statistics), :mod:`~toolkit.simulation.engine` (what every run
shares), :mod:`~toolkit.simulation.batch` (the batch runner) and
:mod:`~toolkit.simulation.simulate_laws` (the Stribeck and LuGre laws).

Batch runs
----------
:func:`simulate_batch` runs many cases (each a dict with optional keys ``"friction"``,
``"inputs"`` and ``"x0"``) on one plant, discretised once, on ``workers`` threads (the
compiled loop releases the GIL). It returns a list of :class:`SimulationResult`, or,
with ``summary=(t_start, t_end)``, a compact :class:`BatchSummary` of window statistics
computed inside the loop without storing any time series.

References
----------
.. [1] W. Gawronski and B. Parvin, "Radiotelescope low rate tracking using dither",
   JPL / AIAA 1997: eq. 1a-1b (law), eq. 4 (discrete plant), eq. 5-7 (stick torque).
.. [2] D. Karnopp, "Computer simulation of stick-slip friction in mechanical dynamic
   systems", ASME J. Dyn. Syst. Meas. Control 107, 1985 (the zero-velocity band).

Notes
-----
Paper errata applied: the band test of eq. 5-7, printed ``|v(i+1)| <= v``, is
``<= vc``; eq. 6 divides by the scalar ``Cd Bdf``. The paper's eq. 5-7 have no
exogenous feedthrough; here the look-ahead uses ``u_{i+1}`` in the feedthrough term, so
that a dither added at the law's input is seen at the instant the velocity is tested.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.errors import DivergenceError
from toolkit.friction.dither import Dither
from toolkit.friction.karnopp import Karnopp
from toolkit.linear.plant import check_plant
from toolkit.simulation.batch import simulate_batch
from toolkit.simulation.discrete import (
    MAX_STICK_TRANSITIONS_PER_STEP,
    MIN_STEPS_PER_MODE_PERIOD,
    DiscretePlant,
    check_loop,
    check_stick_events,
    discretize,
    n_steps_for,
    refuse_unstable,
    run_memory,
    unstable_mode,
)
from toolkit.simulation.engine import (
    BREAKAWAY,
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
    MIN_STEPS_PER_DITHER_PERIOD,
    InputProgram,
    count_array_inputs,
    initial_state,
    input_program,
    input_samples,
    with_rate,
)
from toolkit.simulation.relays import is_relay, simulate_relay
from toolkit.simulation.results import (
    EXTRA_SIGNALS,
    RECORDS,
    BatchSummary,
    SimulationResult,
    WindowSummary,
    batch_summary,
    check_record,
    window_steps,
)
from toolkit.simulation.simulate_laws import simulate_law
from toolkit.simulation.steps import step_for

__all__ = ["simulate", "simulate_batch", "SimulationResult", "WindowSummary", "BatchSummary",
           "batch_summary", "DiscretePlant", "discretize", "check_loop", "unstable_mode",
           "run_memory", "n_steps_for", "InputProgram", "input_program", "input_samples",
           "run_threaded", "window_steps", "DivergenceError", "BREAKAWAY", "RECORDS",
           "MIN_STEPS_PER_DITHER_PERIOD", "MIN_STEPS_PER_MODE_PERIOD",
           "MAX_STICK_TRANSITIONS_PER_STEP"]


@keywords
def simulate(plant, friction: Karnopp, duration: float, *, dt: float | None = None,
             inputs: Mapping[str, float | np.ndarray | Callable | Dither] | None = None,
             rate=None, x0=None, states: bool = False, breakaway: str = "coulomb",
             bound: float = 1e30, allow_unstable: bool = False,
             check_step: bool = True, max_memory: float | None = None,
             decimate: int = 1, record: str = "trace",
             window: tuple | None = None,
             events: bool | None = None) -> SimulationResult | WindowSummary:
    """Simulate ``plant`` with the raw friction law (paper eq. 1, 4-7).

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant with input ``friction`` and output ``velocity`` (module
        docstring). Units are the plant's; SI (rad, rad/s, N m) throughout the toolkit.
    friction : Karnopp, Stribeck, LuGre, RelayHysteresis or DeadZoneRelay
        The law: Coulomb torque Tc, stiction Ts, band vc, in the coordinate of the
        plant's ``friction`` input and ``velocity`` output. A relay element
        (:class:`toolkit.friction.RelayHysteresis`, :class:`toolkit.friction.DeadZoneRelay`)
        is run by :func:`toolkit.simulation.relays.simulate_relay` (a full trace). A
        :class:`~toolkit.friction.laws.Stribeck` or :class:`~toolkit.friction.laws.LuGre` law
        is run by
        :func:`toolkit.simulation.simulate_laws.simulate_law` (``breakaway`` then does not apply).
    duration : float
        Length of the run, s, >= dt. The run has ``n_steps = duration / dt`` samples.
    dt : float, optional
        Step, s, > 0: the zero-order-hold discretisation step and the law's sampling.
        Default: :func:`toolkit.simulation.steps.resolving_step`, 1 ms without a dither and a step
        that resolves every dither among ``inputs`` otherwise; a longer step given with
        a dither gets a :class:`toolkit.errors.StepWarning` naming the step needed. The
        step used is ``result.dt``.
    inputs : dict, optional
        Exogenous input name -> constant, array of length n_steps or n_steps + 1,
        vectorised callable of t (s), or :class:`~toolkit.friction.dither.Dither` (at least 8
        steps per period). Inputs not given are 0.
    rate : float, array, callable or Dither, optional
        The tracking rate, rad/s: the plant's ``"rate"`` input, as ``inputs["rate"]``
        (giving both is a :class:`~toolkit.errors.ParameterError`).
    x0 : array_like, optional
        Initial state (n_states,); default zeros.
    states : bool
        Keep the state trajectory in ``result.states``.
    breakaway : {"coulomb", "stiction"}
        Friction over a step that leaves zero velocity: ``Tc`` (default) or ``Ts`` (eq.
        1a literally). See the module docstring.
    bound : float
        A state beyond ``bound`` in magnitude (or NaN) stops the run with
        :class:`DivergenceError`.
    allow_unstable, check_step : bool
        See :func:`check_loop`: by default an unstable linear loop and a step that
        cannot resolve the plant's fastest mode are refused before the run.
    max_memory : float, optional
        Bytes the run's arrays may take (:func:`run_memory`); default half of the
        memory available (:func:`toolkit.core.resources.memory_limit`). A longer run is
        refused before anything is allocated.
    decimate : int
        Keep every ``decimate``-th step of the trace (steps 0, decimate, 2 decimate,
        ...; default 1, every step). The simulation itself runs at ``dt`` and the kept
        samples are bitwise those of the full trace; ``result.dt`` is the step and
        ``result.decimate`` the decimation. Memory falls by the same factor.
    record : {"trace", "window"}
        ``"trace"`` (default): return the time series. ``"window"``: return only the
        statistics over ``window`` (:class:`WindowSummary`: extremes of every output,
        the friction and the applied torque, stuck fraction, longest stuck stretch),
        computed inside the compiled loop; no time series is stored, so memory does
        not grow with the run (constants and dithers are generated inside the loop;
        only array and callable inputs are sampled up front).
    window : (t_start, t_end), optional
        With ``record="window"``: the samples ``t_start <= t < t_end`` (s; either end
        may be None; default the whole run).
    events : bool, optional
        Locate each stick, slip and reversal of the law, and each switch of a relay
        element, at its instant inside the step (module docstring, "Events"). ``False``
        takes them at the step boundaries, as eq. 5-7 do (first-order in the step).
        Default (None): located, for the Karnopp, Stribeck and LuGre laws and the
        relays (the Stribeck law's located step and LuGre's second-order step, its
        velocity reversals, where the bristle's relaxation rate has a kink in
        ``|v|``, located: :func:`toolkit.simulation.simulate_laws.simulate_law`).

    Returns
    -------
    SimulationResult or WindowSummary
        The trace, or with ``record="window"`` its window statistics.

    Raises
    ------
    ValueError
        Bad plant, law, times or inputs, before anything is computed
        (:class:`~toolkit.errors.ParameterError`, naming the parameter); an unstable
        loop or too long a step (:func:`check_loop`); a run whose stuck flag chatters,
        changing at most steps (the step does not resolve the stick events).
    DivergenceError
        A state overflowed: the message gives the time and the state.

    See Also
    --------
    simulate_batch : many cases on one plant, on threads.
    toolkit.simulation.simulate_laws.simulate_law : the Stribeck and LuGre laws.
    toolkit.simulation.steps.resolving_step : the default step.

    Examples
    --------
    A 2 kg mass sliding at 1 m/s against 4 N of Coulomb friction stops after
    ``m v0 / Tc = 0.5`` s and stays stuck (stiction 5 N, nothing pushes it):

    >>> import control as ct
    >>> from toolkit.friction.karnopp import Karnopp
    >>> from toolkit.simulation.simulator import simulate
    >>> mass = ct.ss([[0.0]], [[0.5]], [[1.0]], 0.0, inputs=["friction"], outputs=["velocity"])
    >>> run = simulate(mass, Karnopp(Tc=4.0, Ts=5.0, vc=1e-9), 1.0, dt=1e-3, x0=[1.0])
    >>> i = int(run.stuck.argmax())   # the first stuck step: v reaches zero within it
    >>> round(float(run.t[i]) + 1e-3, 12)   # ... and it ends at m v0 / Tc, s
    0.5
    >>> run.stuck_fraction(0.6, 1.0), float(abs(run.velocity[-1]))
    (1.0, 0.0)
    """
    inputs = with_rate(inputs, rate=rate)
    events = True if events is None else events
    dt = step_for(plant, friction, dt=dt, inputs=inputs, events=events, stacklevel=4)
    check.positive("duration", duration)  # before any work on the plant
    if is_relay(friction):  # a relay element: toolkit.simulation.relays
        check.choice("breakaway", breakaway, BREAKAWAY)
        if record != "trace" or decimate != 1:
            raise check.ParameterError(
                "record", f"a relay element ({type(friction).__name__}) is simulated as a "
                          f"full trace: record='trace' and decimate=1 only, got "
                          f"record={record!r}, decimate={decimate!r}")
        return simulate_relay(plant, friction, duration, dt=dt, inputs=inputs, x0=x0,
                              states=states, bound=bound, allow_unstable=allow_unstable,
                              check_step=check_step, max_memory=max_memory, events=events)
    if is_other_law(friction):  # Stribeck or LuGre: toolkit.simulation.simulate_laws
        check.choice("breakaway", breakaway, BREAKAWAY)
        check_flags(allow_unstable=allow_unstable, check_step=check_step, events=events)
        if not allow_unstable:  # the step of these laws is sub-divided: stability only
            refuse_unstable(np.linalg.eigvals(check_plant(plant, name="plant").A))
        return simulate_law(plant, friction, duration, dt=dt, inputs=inputs, x0=x0,
                            states=states, bound=bound, decimate=decimate, record=record,
                            window=window, events=events)
    dplant = discretize(plant, dt)
    check_flags(allow_unstable=allow_unstable, check_step=check_step, events=events)
    check_loop(dplant, allow_unstable=allow_unstable, check_step=check_step)
    n = n_steps_for(duration, dplant.dt)
    if not isinstance(states, bool | np.bool_):
        raise check.ParameterTypeError("states", f"states must be True or False, got {states!r}")
    every, win = check_record(record, decimate=decimate, window=window, states=states)
    summary = record == "window"
    check_run_memory(dplant, n=n, states=bool(states), cases=1, max_memory=max_memory,
                     duration=duration, stored=not summary, decimate=every,
                     array_inputs=count_array_inputs(inputs))
    law = karnopp_params(friction, breakaway)
    prog = input_program(dplant, inputs, n)
    x = initial_state(dplant, x0)
    bound = check_bound(bound)
    if summary:
        w = window_steps(n, dplant.dt, *win)
        lo, hi, store = w.start, w.stop, 0
    else:
        lo = hi = 0
        store = 2 if states else 1
    run = run_karnopp(dplant, prog, n=n, x0=x, law=law, bound=bound, store=store,
                      every=every, lo=lo, hi=hi, events=events)
    if run.info[0] != 0:
        raise_divergence(dplant, run.info, bound=bound, prog=prog, stable=not allow_unstable)
    if check_step:
        check_stick_events(dplant, flips=int(run.info[5]), n=n)
    if summary:
        names = (*dplant.output_labels, *EXTRA_SIGNALS)
        return batch_summary(names, stats=[run.stats], infos=[run.info], window=w,
                             dt=dplant.dt).case(0, dplant.dt, n)
    return build_result(dplant, run, n=n, law=friction, states=states, every=every)
