"""The reference simulator's law for the relay elements: a relay with hysteresis and a
dead-zone relay (:class:`toolkit.friction.RelayHysteresis`,
:class:`toolkit.friction.DeadZoneRelay`) in place of the friction.

The plant's ``friction`` input receives ``-F(v)`` (negative feedback, as for the
friction laws), ``F`` the element's output on the velocity it reads: ``b r`` with the
relay's branch r. With hysteresis r turns to +1 once v rises above ``c`` and to -1
once it falls below ``-c`` (keeping its branch in between; the branch at t_0 is that
of ``v(t_0)`` beyond the thresholds, else the element's, -1 unless it has been run);
with a dead zone r = ``sgn v`` beyond ``d`` and 0 within. The plant is the exact
zero-order-hold discretisation of :mod:`toolkit.simulation.simulator`; each switch is
placed at the instant the velocity inside its step reaches the threshold
(:func:`toolkit.simulation.kernel_events.run_relay`), or with ``events=False`` at the end
of the step in which it does.
"""

from __future__ import annotations

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.simulation.discrete import check_loop, discretize, n_steps_for
from toolkit.simulation.engine import (
    RunOutput,
    build_result,
    check_bound,
    check_flags,
    check_run_memory,
    raise_divergence,
    run_arrays,
)
from toolkit.simulation.inputs import count_array_inputs, initial_state, input_program, with_rate
from toolkit.simulation.results import SimulationResult

__all__ = ["is_relay", "relay_params", "simulate_relay"]

_RELAYS = ("RelayHysteresis", "DeadZoneRelay")


@keywords
def is_relay(friction) -> bool:
    """Whether ``friction`` is one of the relay elements.

    Parameters
    ----------
    friction : object
        A friction law or element.

    Returns
    -------
    bool
    """
    if type(friction).__name__ not in _RELAYS:
        return False
    from toolkit.friction.elements import DeadZoneRelay, RelayHysteresis

    return isinstance(friction, RelayHysteresis | DeadZoneRelay)


@keywords
def relay_params(element, v_start: float, g: float) -> np.ndarray:
    """The relay loop's parameters: kind, b, threshold, g, v at t_0 and the branch at t_0.

    Parameters
    ----------
    element : RelayHysteresis or DeadZoneRelay
        The element.
    v_start : float
        The velocity at t_0.
    g : float
        ``Cv Bdf`` of the discretised plant.

    Returns
    -------
    ndarray
    """
    from toolkit.friction.elements import RelayHysteresis
    from toolkit.simulation import kernel_events as ke

    if isinstance(element, RelayHysteresis):
        kind, c = ke.RELAY_HYSTERESIS, float(element.c)
        br = 1.0 if v_start > c else -1.0 if v_start < -c else float(element.branch)
    else:
        kind, c = ke.RELAY_DEAD_ZONE, float(element.d)
        br = float(np.sign(v_start)) if abs(v_start) > c else 0.0
    return np.array([kind, float(element.b), c, g, v_start, br])


@keywords
def simulate_relay(plant, element, duration: float, *, dt: float, inputs=None, rate=None,
                   x0=None,
                   states: bool = False, bound: float = 1e30, allow_unstable: bool = False,
                   check_step: bool = True, max_memory: float | None = None,
                   events: bool = True) -> SimulationResult:
    """Simulate ``plant`` with a relay element in place of the friction.

    Parameters
    ----------
    plant : control.StateSpace
        As for :func:`toolkit.simulation.simulator.simulate`.
    element : RelayHysteresis or DeadZoneRelay
        The relay (module docstring).
    duration : float
        Length of the run, s.
    dt : float
        Step, s.
    inputs : dict, optional
        Exogenous inputs, as for :func:`toolkit.simulation.simulator.simulate`.
    rate : float, array, callable or Dither, optional
        The plant's ``"rate"`` input, rad/s, as ``inputs["rate"]`` (not both).
    x0 : array_like, optional
        Initial state.
    states : bool
        Keep the states.
    bound : float
        Divergence bound on the states.
    allow_unstable, check_step : bool
        As for :func:`toolkit.simulation.simulator.simulate`.
    max_memory : float, optional
        Bytes the run's arrays may take.
    events : bool
        Place each switch at its instant inside the step (default).

    Returns
    -------
    SimulationResult
        ``friction`` is the relay's torque at the end of each step (``-F``), ``stuck``
        is all False, ``applied`` the torque of eq. 7.
    """
    from toolkit.simulation import kernel_events as ke
    from toolkit.simulation.kernel import NINFO

    inputs = with_rate(inputs, rate=rate)
    dplant = discretize(plant, dt)
    check_flags(allow_unstable=allow_unstable, check_step=check_step, events=events)
    check_loop(dplant, allow_unstable=allow_unstable, check_step=check_step)
    n = n_steps_for(duration, dplant.dt)
    if not isinstance(states, bool | np.bool_):
        raise check.ParameterTypeError("states", f"states must be True or False, got {states!r}")
    check_run_memory(dplant, n=n, states=bool(states), cases=1, max_memory=max_memory,
                     duration=duration, array_inputs=count_array_inputs(inputs))
    prog = input_program(dplant, inputs, n)
    x = initial_state(dplant, x0)
    bound = check_bound(bound)
    MT, NT, bdf, dv, dyf, iv = dplant.kernel_arrays
    v_start = float(dplant.C[iv] @ x + dv @ prog.samples(0, 1)[:, 0])
    params = relay_params(element, v_start, dplant.g)
    nx, p, m = dplant.nstates, len(dplant.output_labels), len(dplant.exo_labels)
    store = 2 if states else 1
    Y, V, T, TD, _, S, X, UO = run_arrays(n, p=p, n=nx, store=store, m=m, iv=iv)
    stats = np.empty((p + 2, 2))
    info = np.zeros(NINFO, dtype=np.int64)
    ser = dplant.substep
    located = bool(events) and ser is not None
    if ser is None:  # no series: switches at the step ends need none of it
        z1 = np.zeros((1, nx))
        vx, vu, wc, gs = z1, np.zeros((1, m)), z1, np.zeros(1)
    else:
        vx, vu, wc, gs = ser.vx, ser.vu, ser.w, ser.g
    ke.run_relay(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U, prog.G, prog.dt, n,
                 x, params, bound, Y, V, T, TD, S, X, UO, store, 1, 0, 0, stats, info,
                 vx, vu, wc, gs, located)
    if info[0] != 0:
        raise_divergence(dplant, info, bound=bound, prog=prog, stable=not allow_unstable)
    run = RunOutput(Y, V, T, TD, S, X, UO, stats, info)
    return build_result(dplant, run, n=n, law=element, states=states)
