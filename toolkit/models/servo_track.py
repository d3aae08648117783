"""Runs of an axis with its real servo (:mod:`toolkit.models.servo`): the step, the
wind's samples and the simulation of the mechanics with the sampled controller, the
quantised encoder, the rate noise and the wind
(:func:`toolkit.simulation.servo.simulate_servo`).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.core import checks as check
from toolkit.core.signature import keywords
from toolkit.models.servo import (
    MECHANICS_INPUTS,
    controller_matrices,
    davenport_wind,
    first_order_wind,
    has_wind,
    mechanics,
)

__all__ = ["servo_step", "wind_samples", "track_servo"]


@keywords
def servo_step(model, *, inputs: dict | None = None, rate=None,
               dt: float | None, events: bool | None = True) -> tuple[float, int]:
    """The step of a servo run and the controller's period in steps.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    inputs : dict, optional
        The run's ``rate`` and ``dither`` (the step resolves the dither).
    rate : float, optional
        The tracking rate, rad/s, as ``inputs["rate"]``.
    dt : float or None
        The step given, s; None: the step of the continuous loop
        (:func:`toolkit.simulation.steps.step_for`), shortened for a sampled controller
        to a whole fraction of its period.
    events : bool or None
        Whether the run locates the friction's events inside its steps (as for
        :func:`toolkit.simulation.steps.resolving_step`; None: located).

    Returns
    -------
    dt : float
        The step, s.
    steps_per_sample : int
        ``round(1 / (sample_rate dt))`` for a sampled controller (at least 1), 1 for a
        continuous one (run at the step).
    """
    from toolkit.simulation.inputs import with_rate
    from toolkit.simulation.steps import step_for

    inputs = with_rate(inputs, rate=rate)
    sampled = model.controller == "sampled"
    Ts = 1.0 / model.sample_rate
    if dt is None:
        need = step_for(model.plant, model.friction, dt=None, inputs=inputs, events=events)
        dt = Ts / math.ceil(Ts / need - 1e-9) if sampled else need
    dt = check.positive("dt", dt)
    return dt, (max(1, round(Ts / dt)) if sampled else 1)


@keywords
def wind_samples(model, n: int, *, dt: float, seed) -> np.ndarray:
    """The wind torque about the azimuth axis at ``n`` steps of ``dt`` (N m): the
    first-order process, or Davenport's gusts, plus a measured series
    (:mod:`toolkit.models.disturbance`), each from its own stream of ``seed``.

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    n : int
        Steps.
    dt : float
        Step, s.
    seed : int or numpy.random.SeedSequence
        Seed of the random parts.

    Returns
    -------
    numpy.ndarray
    """
    from toolkit.models import disturbance as dist
    from toolkit.simulation.servo import ou_samples

    v = {k: p.value for k, p in model.all_params.items()}
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    first, gust = ss.spawn(2)
    w = np.zeros(n)
    if first_order_wind(v):
        w += ou_samples(n, rms=v["wind_torque_rms"], corner=v["wind_corner_frequency"],
                        dt=dt, seed=first)
    if davenport_wind(v):
        w += dist.spectral_samples(n, dt=dt, psd=dist.gust_psd_of(v), seed=gust)
    if v.get("wind_series", ""):
        w += dist.series_on_steps(v["wind_series"], n, dt=dt)
    return w


@keywords
def track_servo(model, rate: float, *, inputs: dict, duration: float, dt: float | None,
                x0: np.ndarray, steady: bool, seed=0, friction_free: bool = False, **kw):
    """A run of :meth:`toolkit.models.telescope.TelescopeModel.track` with the model's
    servo (:func:`uses_servo`): the mechanics, its controller sampled (or at the step,
    for a continuous one), the sensors and the wind (module docstring).

    Parameters
    ----------
    model : toolkit.models.telescope.TelescopeModel
        The axis.
    rate : float
        The azimuth rate command, rad/s.
    inputs : dict
        ``rate`` and optionally ``dither``, as the model's plant takes them.
    duration : float
        Simulated time, s.
    dt : float or None
        The step, s; None: the step the continuous loop would take, shortened to a
        whole fraction of the sample period. A sampled controller runs every
        ``round(1 / (sample_rate dt))`` steps.
    x0 : numpy.ndarray
        Initial state of the model's closed loop (its state order).
    steady : bool
        The run starts from steady sliding: the delay line holds the steady drive.
    seed : int
        Seed of the rate noise and of the wind (independent streams spawned from it).
    friction_free : bool
        Run without friction (the linear loop), e.g. for the dither's own response.
    **kw
        Passed to :func:`toolkit.simulation.servo.simulate_servo`.

    Returns
    -------
    toolkit.simulation.servo.ServoResult or WindowSummary
    """
    from toolkit.linear.plant import plant_matrices
    from toolkit.models.schema import OUTPUTS
    from toolkit.simulation.discrete import n_steps_for
    from toolkit.simulation.servo import (
        SampledController,
        ou_samples,
        ou_variance,
        simulate_servo,
    )

    mech = mechanics(model)
    v = {k: p.value for k, p in model.all_params.items()}
    sampled = model.controller == "sampled"
    dt, M = servo_step(model, inputs=inputs, dt=dt, events=kw.get("events"))
    Ac, Bc, Cc, Dc = controller_matrices(mech, M * dt)
    n = n_steps_for(duration, dt)
    streams = np.random.SeedSequence(_seed(seed)).spawn(2)
    noise = np.zeros(0)
    if v["rate_noise_density"] > 0.0:
        dens = v["rate_noise_density"] / v["gear_ratio"]  # motor shaft -> wheel coordinate
        sigma = math.sqrt(ou_variance(density=dens, corner=v["rate_noise_bandwidth"]))
        noise = ou_samples(n // M + 2, rms=sigma, corner=v["rate_noise_bandwidth"],
                           dt=M * dt, seed=streams[0])
    run_inputs = dict(inputs)
    if has_wind(v):
        run_inputs["wind"] = wind_samples(model, n + 1, dt=dt, seed=streams[1])
    drive0 = 0.0
    if steady:
        drive0 = float(model._idx["motor_torque_row"] @ x0 + model.gains["rate_p"]
                       * mech.wheel_ratio * rate)
    ctrl = SampledController(S=mech.S, Ac=Ac, Bc=Bc, Cc=Cc, Dc=Dc, steps_per_sample=M,
                             delay=mech.delay if sampled else 0,
                             encoder_resolution=v["encoder_resolution"], noise=noise,
                             xc0=x0[:2], drive0=drive0)
    plant = plant_matrices(mech.A, mech.B, mech.C, np.zeros((mech.C.shape[0], mech.B.shape[1])),
                           MECHANICS_INPUTS, OUTPUTS, mech.states,
                           name="gbt_azimuth_mechanics").statespace()
    x_mech = np.asarray(x0, float)[list(mech.closed_index)]
    law = None if friction_free else model.friction
    return simulate_servo(plant, law, duration, dt=dt, controller=ctrl,
                          inputs=run_inputs, x0=x_mech, **kw)


def _seed(seed) -> int:
    """The seed of the servo's random sources, checked (a non-negative integer)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise check.ParameterError("seed", f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)
