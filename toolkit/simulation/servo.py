"""The reference simulator with a sampled controller, quantised and noisy sensors and
stochastic disturbances around a continuous mechanics.

:func:`simulate_servo` runs a plant that holds the mechanics only (every state but the
controller's), with one exogenous input, ``drive``, that a discrete controller writes
every ``steps_per_sample`` steps (:class:`SampledController`; the loop is
:func:`toolkit.simulation.kernel_servo.run_servo`). Between the controller's samples
the mechanics is integrated exactly, a zero-order hold at the step ``dt`` (paper eq. 4)
with the friction law of eq. 5-7, as in :func:`toolkit.simulation.simulator.simulate`;
the friction law still acts at every step.

:func:`ou_samples` draws the first-order (Ornstein-Uhlenbeck) processes of the sensor
noise and the wind, exactly at their sampling step and seeded: the same seed gives the
same samples, bit for bit (numpy's PCG64 generator).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.simulation.discrete import (
    check_loop,
    check_stick_events,
    discretize,
    kept_samples,
    n_steps_for,
)
from toolkit.simulation.engine import (
    BREAKAWAY,
    RunOutput,
    build_result,
    check_bound,
    check_run_memory,
    karnopp_params,
    raise_divergence,
    run_arrays,
)
from toolkit.simulation.inputs import (
    count_array_inputs,
    initial_state,
    input_program,
    with_rate,
)
from toolkit.simulation.results import (
    EXTRA_SIGNALS,
    SimulationResult,
    batch_summary,
    check_record,
    window_steps,
)

__all__ = ["SampledController", "ServoResult", "simulate_servo", "ou_samples", "ou_variance"]


@keywords
@dataclass(frozen=True)
class SampledController:
    """A discrete controller closed around a plant's ``drive`` input by
    :func:`simulate_servo` (the loop of :mod:`toolkit.simulation.kernel_servo`).

    Parameters
    ----------
    S, Ac, Bc, Cc, Dc, steps_per_sample, delay, encoder_resolution, noise, xc0, drive0
        The attributes of the same names.
    rate_input, dither_input
        The attributes of the same names.

    Attributes
    ----------
    S : numpy.ndarray
        (2, n): the encoder error (relative to the command, the unit of the plant's
        angles) and the rate sensor's reading on the plant's states.
    Ac, Bc, Cc, Dc : numpy.ndarray
        The controller, ``xc+ = Ac xc + Bc q``, ``drive = Cc xc + Dc q`` on ``q =
        [encoder error read, rate read, rate command, dither]``; shapes (nc, nc),
        (nc, 4), (nc,), (4,).
    steps_per_sample : int
        Simulation steps per controller sample (>= 1).
    delay : int
        Computation delay, samples (>= 0): the drive computed at sample k is applied
        from sample k + delay on.
    encoder_resolution : float
        Quantisation step of the absolute encoder angle (0: none).
    noise : numpy.ndarray
        Rate-sensor noise added to the rate reading, one value per controller sample
        (empty: none).
    xc0 : numpy.ndarray
        The controller's initial state (nc,).
    drive0 : float
        The drive torque held before the first command reaches the plant (the delay
        line's initial content).
    rate_input, dither_input : str
        The plant inputs the controller reads as its rate command and dither.
    """

    S: np.ndarray
    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    steps_per_sample: int
    delay: int = 0
    encoder_resolution: float = 0.0
    noise: np.ndarray = field(default_factory=lambda: np.zeros(0))
    xc0: np.ndarray | None = None
    drive0: float = 0.0
    rate_input: str = "rate"
    dither_input: str = "dither"


@keywords
@dataclass(repr=False)
class ServoResult(SimulationResult):
    """A run of :func:`simulate_servo`: a :class:`SimulationResult` with the
    controller's readings and command.

    Parameters
    ----------
    t, outputs, velocity, friction, applied, stuck, states, dt, inputs, law, state_labels
        As for :class:`~toolkit.simulation.simulator.SimulationResult`.
    input_labels, name, decimate
        As for :class:`~toolkit.simulation.simulator.SimulationResult`.
    encoder_reading, encoder_count, drive, steps_per_sample, delay, encoder_resolution
        The attributes of the same names.

    Attributes
    ----------
    encoder_reading : numpy.ndarray
        The encoder error the controller last read at each kept sample (relative to
        the command; quantised when ``encoder_resolution > 0``).
    encoder_count : numpy.ndarray of int64
        The absolute reading in counts (reading = count x resolution); without
        quantisation :data:`toolkit.simulation.kernel_servo.NO_COUNT` (-2^63).
    drive : numpy.ndarray
        The drive torque held over each step.
    steps_per_sample, delay : int
        The controller's period in steps, and its delay in samples.
    encoder_resolution : float
        The quantisation step (0: none).
    """

    encoder_reading: np.ndarray | None = None
    encoder_count: np.ndarray | None = None
    drive: np.ndarray | None = None
    steps_per_sample: int = 1
    delay: int = 0
    encoder_resolution: float = 0.0


@keywords
def ou_variance(*, density: float, corner: float) -> float:
    """Variance of white noise of one-sided density ``density`` through a first-order
    low-pass of corner ``corner`` (Hz): ``density^2 pi corner / 2``.

    Parameters
    ----------
    density : float
        One-sided amplitude density, unit / sqrt(Hz).
    corner : float
        Corner frequency, Hz.
    """
    return density**2 * math.pi * corner / 2.0


@keywords
def ou_samples(n: int, *, rms: float, corner: float, dt: float, seed) -> np.ndarray:
    """``n`` samples, ``dt`` apart, of a stationary first-order (Ornstein-Uhlenbeck)
    process of standard deviation ``rms`` and corner ``corner`` (Hz).

    Exact at the sampling instants: ``x_(k+1) = a x_k + rms sqrt(1 - a^2) w_k``, ``a =
    exp(-2 pi corner dt)``, ``w`` standard normal, ``x_0`` drawn from the stationary
    law. Its one-sided spectrum is ``2 rms^2 / (pi corner (1 + (f / corner)^2))``.

    Parameters
    ----------
    n : int
        Samples.
    rms : float
        Standard deviation, >= 0 (0: zeros).
    corner : float
        Corner frequency, Hz, > 0.
    dt : float
        Sampling step, s, > 0.
    seed : int or numpy.random.SeedSequence
        Seed of the generator (numpy's PCG64): the same seed, the same samples.

    Returns
    -------
    numpy.ndarray
    """
    rms = check.nonnegative("rms", rms)
    corner = check.positive("corner", corner)
    dt = check.positive("dt", dt)
    if rms == 0.0:
        return np.zeros(n)
    w = np.random.default_rng(seed).standard_normal(n)
    a = math.exp(-2.0 * math.pi * corner * dt)
    b = rms * math.sqrt(-math.expm1(-4.0 * math.pi * corner * dt))
    from scipy.signal import lfilter

    x = np.empty(n)
    x[0] = rms * w[0]
    if n > 1:
        x[1:] = lfilter([b], [1.0, -a], w[1:], zi=[a * x[0]])[0]
    return x


@keywords
def simulate_servo(plant, friction, duration: float, *, dt: float,
                   controller: SampledController,
                   inputs: Mapping | None = None, rate=None, x0=None, states: bool = False,
                   breakaway: str = "coulomb", bound: float = 1e30, check_step: bool = True,
                   max_memory: float | None = None, decimate: int = 1,
                   record: str = "trace", window: tuple | None = None,
                   events: bool = True):
    """Simulate ``plant`` with the Karnopp law and a sampled controller on its ``drive``.

    Parameters
    ----------
    plant : control.StateSpace
        The continuous mechanics: inputs ``friction``, ``drive`` and the exogenous ones
        (the controller's ``rate_input`` and ``dither_input`` among them), output
        ``velocity`` (docs/conventions.md). Open loop: it need not be stable alone.
    friction : toolkit.friction.karnopp.Karnopp or None
        The law; None: no friction (the linear loop; ``result.friction`` is zero).
    duration : float
        Length of the run, s.
    dt : float
        Simulation step, s (the controller's period is ``steps_per_sample dt``).
    controller : SampledController
        The controller.
    inputs : dict, optional
        The exogenous inputs as for :func:`toolkit.simulation.simulator.simulate`
        (``drive`` is written by the controller and must not be given).
    rate : float, array, callable or Dither, optional
        The tracking rate, rad/s: the plant's ``"rate"`` input, as ``inputs["rate"]``.
    x0 : array_like, optional
        Initial state of the plant.
    states, breakaway, bound, check_step, max_memory, decimate, record, window, events
        As for :func:`toolkit.simulation.simulator.simulate`.

    Returns
    -------
    ServoResult or WindowSummary
        The trace, or with ``record="window"`` its window statistics.

    Raises
    ------
    ParameterError
        Bad arguments, naming them.
    DivergenceError
        A state overflowed.
    """
    from toolkit.simulation import kernel as _kernel  # numba: loaded once a run is made
    from toolkit.simulation import kernel_servo as _ks

    inputs = with_rate(inputs, rate=rate)
    dplant, n, every, win, law = _prepare(plant, friction, duration, dt=dt,
                                          controller=controller, inputs=inputs,
                                          breakaway=breakaway, check_step=check_step,
                                          max_memory=max_memory, decimate=decimate,
                                          record=record, window=window, states=states)
    summary = record == "window"
    # the drive is the controller's, added by the loop from its own column; the
    # controller's references (rate and dither) are generated at its samples
    plant_view, ctrl_view, j_drive = _views(dplant, controller, inputs)
    prog = input_program(plant_view, _only(inputs, plant_view.exo_labels), n)
    cprog = input_program(ctrl_view, _reference(inputs, controller), n)
    x = initial_state(dplant, x0)
    bound = check_bound(bound)
    iset, xc0, buf0 = _settings(plant_view, controller)
    if summary:
        w = window_steps(n, dplant.dt, *win)
        lo, hi, store = w.start, w.stop, 0
    else:
        lo = hi = 0
        store = 2 if states else 1
    MT, NT_all, bdf, dv_all, dyf, iv = dplant.kernel_arrays
    keep = [j for j in range(NT_all.shape[0]) if dplant.exo_labels[j] in plant_view.exo_labels]
    NT, dv = np.ascontiguousarray(NT_all[keep]), np.ascontiguousarray(dv_all[keep])
    drv = np.ascontiguousarray(NT_all[j_drive, :dplant.nstates + 1])
    nx, p, m = dplant.nstates, len(dplant.output_labels), len(keep)
    v_start = float(dplant.C[iv] @ x + dv @ prog.samples(0, 1)[:, 0])
    params = np.concatenate([law, [dplant.g, v_start]])
    kept = kept_samples(n, every)
    Y, V, T, TD, _, ST, X, UO = run_arrays(kept, p=p, n=nx, store=store, m=m, iv=iv)
    size = Y.shape[1]
    READ, CNT, DRIVE = np.empty(size), np.empty(size, dtype=np.int64), np.empty(size)
    stats = np.empty((p + 2, 2))
    info = np.zeros(_kernel.NINFO, dtype=np.int64)
    _ks.run_servo(MT, NT, bdf, dv, dyf, iv, prog.kinds, prog.par, prog.U, prog.G, prog.dt,
                  n, x, params, bound, Y, V, T, TD, ST, X, UO, store, every, lo, hi, stats,
                  info, np.ascontiguousarray(controller.S, dtype=float),
                  np.ascontiguousarray(controller.Ac, dtype=float),
                  np.ascontiguousarray(controller.Bc, dtype=float),
                  np.ascontiguousarray(controller.Cc, dtype=float),
                  np.ascontiguousarray(controller.Dc, dtype=float), xc0, buf0, iset,
                  float(controller.encoder_resolution),
                  np.ascontiguousarray(controller.noise, dtype=float), drv, cprog.kinds,
                  cprog.par, cprog.U, cprog.G, READ, CNT, DRIVE,
                  *_servo_series(dplant, keep, j_drive, events))
    if info[0] != 0:
        raise_divergence(dplant, info, bound=bound, prog=prog, stable=False)
    if check_step:
        check_stick_events(dplant, flips=int(info[5]), n=n)
    if summary:
        names = (*dplant.output_labels, *EXTRA_SIGNALS)
        return batch_summary(names, stats=[stats], infos=[info], window=w,
                             dt=dplant.dt).case(0, dplant.dt, n)
    run = RunOutput(Y, V, T, TD, ST, X, UO, stats, info)
    return build_result(plant_view, run, n=n, law=friction, states=states, every=every,
                        cls=ServoResult, encoder_reading=READ, encoder_count=CNT,
                        drive=DRIVE, steps_per_sample=int(iset[0]), delay=int(iset[1]),
                        encoder_resolution=float(controller.encoder_resolution))



def _servo_series(dplant, keep, j_drive, events):
    """The sub-step series of the servo loop's inputs (``keep``) and of its drive, and
    whether the events are located (:func:`toolkit.simulation.kernel_servo.run_servo`)."""
    ser = dplant.substep
    if not isinstance(events, bool | np.bool_):
        raise check.ParameterTypeError("events", f"events must be True or False, got "
                                                 f"{events!r}")
    if ser is None:  # no series: the events at the step boundaries need none of it
        nx = dplant.nstates
        z1, zm = np.zeros((1, nx)), np.zeros((1, len(keep)))
        return (z1, zm, z1, np.zeros(1), np.zeros(1), np.zeros(nx), np.zeros(len(keep)),
                0.0, np.zeros(1), 0.0, False)
    c = np.ascontiguousarray
    return (ser.vx, c(ser.vu[:, keep]), ser.w, ser.g, ser.gd, ser.dvx, c(ser.dvu[keep]),
            ser.dg, c(ser.vu[:, j_drive]), float(ser.dvu[j_drive]), bool(events))


def _prepare(plant, friction, duration, *, dt, controller, inputs, breakaway, check_step,
             max_memory, decimate, record, window, states):
    """The checks of :func:`simulate_servo` and the discretised plant, the steps, the
    decimation, the window and the law's parameters."""
    if not isinstance(controller, SampledController):
        raise check.ParameterTypeError(
            "controller", f"controller must be a SampledController, got "
                          f"{type(controller).__name__}")
    check.positive("duration", duration)
    check.choice("breakaway", breakaway, BREAKAWAY)
    if inputs is not None and "drive" in inputs:
        raise check.ParameterError("inputs", "inputs['drive'] is the controller's output; "
                                             "it cannot be given")
    dplant = discretize(plant, dt)
    check_loop(dplant, allow_unstable=True, check_step=bool(check_step))
    n = n_steps_for(duration, dplant.dt)
    every, win = check_record(record, decimate=decimate, window=window, states=states)
    check_run_memory(dplant, n=n, states=bool(states), cases=1, max_memory=max_memory,
                     duration=duration, stored=record != "window", decimate=every,
                     array_inputs=count_array_inputs(inputs))
    # no friction: Tc = Ts = Tb = 0, so that every branch of the law gives T = 0 (a stuck
    # step has Td = 0, whose v_next = 0 is then the free velocity itself)
    law = (np.array([0.0, 0.0, 1.0, 0.0]) if friction is None
           else karnopp_params(friction, breakaway))
    return dplant, n, every, win, law


def _views(dplant, controller: SampledController, inputs):
    """The plant as the loop sees it (its inputs without the drive and, unless the plant
    itself takes it, without the controller's dither), the controller's references as
    an input program's plant, and the drive's column among the plant's inputs."""
    import dataclasses

    labels = dplant.exo_labels
    for name in ("drive", controller.rate_input, controller.dither_input):
        if name not in labels:
            raise check.ParameterError("plant", f"plant must have an input named {name!r} "
                                                f"(the sampled controller's)")
    for name in inputs or {}:
        if name not in labels:
            raise check.ParameterError(
                "inputs", f"inputs has an unknown input name {name!r}; allowed: "
                          f"{[k for k in labels if k != 'drive']!r}")
    j_drive = labels.index("drive")
    Bde = dplant.Bde
    skip = {"drive"}
    jd = labels.index(controller.dither_input)
    if not np.any(Bde[:, jd]) and not np.any(dplant.De[:, jd]):
        skip.add(controller.dither_input)  # read by the controller only
    plant_view = dataclasses.replace(dplant, exo_labels=tuple(k for k in labels
                                                              if k not in skip))
    ctrl_view = dataclasses.replace(dplant, exo_labels=(controller.rate_input,
                                                        controller.dither_input))
    return plant_view, ctrl_view, j_drive


def _only(inputs, labels) -> dict:
    return {k: v for k, v in (inputs or {}).items() if k in labels}


def _reference(inputs, controller: SampledController) -> dict:
    return {k: v for k, v in (inputs or {}).items()
            if k in (controller.rate_input, controller.dither_input)}


def _settings(plant_view, controller: SampledController):
    """The loop's integer settings, the controller's initial state and the delay line."""
    M = int(controller.steps_per_sample)
    d = int(controller.delay)
    if M < 1 or d < 0:
        raise check.ParameterError("controller", f"controller: steps_per_sample must be >= 1 "
                                                 f"and delay >= 0, got {M} and {d}")
    iset = np.array([M, d, plant_view.exo_labels.index(controller.rate_input)],
                    dtype=np.int64)
    nc = controller.Ac.shape[0]
    xc0 = np.zeros(nc) if controller.xc0 is None else np.asarray(controller.xc0, float)
    return iset, xc0, np.full(d, float(controller.drive0))
