"""Logs of a non-GBT axis made by an independent simulation: the reference simulator at a
finer step than the identification's (0.25 ms against its 1 ms and 0.5 ms), sampled at
1 kHz, with white sensor noise added."""

from __future__ import annotations

import numpy as np

from toolkit.core.units import ARCSEC, MDEG
from toolkit.friction.karnopp import Karnopp
from toolkit.simulation.simulator import simulate

#: a 45-m class axis on the built-in base: lighter, smaller track, softer gears, a
#: faster rate loop, its own compliant drive chain and servo corners (those of
#: docs/examples/logs/axis-45m.toml); its file gives mu = 0.0015 and a = 1.25 (the base's)
AXIS_45M = """name = "45-m azimuth"
base = "gbt"
[parameters]
moving_mass = "1.2e6 kg"
track_radius = "12.5 m"
gear_stiffness = "5e4 kN m/rad"
rate_bandwidth = "1.2 Hz"
truck_stiffness = "5e8 N m/rad"
rate_integral = "0.08 Hz"
position_bandwidth = "0.18 Hz"
mode_elevation_gain = [1.882, 3.1367, -1.882, 0.6273]
"""

#: the friction the logs are made with (the fit is not told)
TRUE_MU, TRUE_A = 0.0019, 1.4
#: sensor noise: encoder (rms) and pinion torque (rms)
ENCODER_NOISE, TORQUE_NOISE = 0.05 * ARCSEC, 5.0


def true_law(model, mu=TRUE_MU, a=TRUE_A):
    return Karnopp.from_rolling(mu, model.value("wheel_radius"), model.normal_force, a=a,
                                vc=model.friction.vc)


def make_log(model, command, *, duration, seed, mu=TRUE_MU, a=TRUE_A, fine=4, x0=None,
             rate_unit="mdeg/s", law=None, events=None):
    """Columns (``name [unit]`` headers) of a 1 kHz log of ``command`` (a callable of t,
    rad/s), simulated at 1 ms / ``fine`` with ``law`` (default the Karnopp law of
    ``mu`` and ``a``); ``events`` as for ``simulate`` (None: the law's default)."""
    dt = 1e-3 / fine
    n = int(round(duration / dt))
    t = np.arange(n + 1) * dt
    cmd = np.asarray(command(t), dtype=float)
    res = simulate(model.plant, true_law(model, mu, a) if law is None else law, duration,
                   dt=dt, inputs={"rate": cmd}, x0=x0, events=events)
    rng = np.random.default_rng(seed)
    ts = np.asarray(res.t)[::fine]
    enc = np.asarray(res["encoder_error"])[::fine]
    tq = np.asarray(res["pinion_torque"])[::fine]
    # the command a logger records at a sample is the one held over the next millisecond
    cmd_log = cmd[:n][::fine]
    enc = enc + ENCODER_NOISE * rng.standard_normal(enc.size)
    tq = tq + TORQUE_NOISE * rng.standard_normal(tq.size)
    return {"t [s]": ts, f"rate_command [{rate_unit}]": cmd_log / MDEG,
            "encoder_error [arcsec]": enc / ARCSEC, "pinion_torque [N m]": tq}


def slow_track(rate=0.05 * MDEG):
    return lambda t: np.full_like(t, rate)


def breakaway(ramp=0.02 * MDEG, hold=0.08 * MDEG):
    """A breakaway test: the command ramps up from zero over 4 s, then holds."""
    return lambda t: np.minimum(t * ramp, hold)


def write_csv(path, columns):
    heads = list(columns)
    data = np.column_stack([columns[h] for h in heads])
    np.savetxt(path, data, fmt="%.10g", delimiter=",", header=",".join(heads), comments="")
    return path


def make_angle_current_log(model, command, *, duration, seed, mu, a, torque_constant,
                           keep=8, offset=2.153):
    """Columns of a 500 Hz log (``keep`` fine steps a sample) that gives the absolute
    encoder angle (deg, ``offset`` rad at the start) and the motor current (A, at
    ``torque_constant`` N m of pinion torque per ampere), the clock in ms and the
    command in arcsec/s; noise 0.05 arcsec and 8 N m."""
    dt = 0.25e-3
    n = int(round(duration / dt))
    t = np.arange(n + 1) * dt
    cmd = np.asarray(command(t), dtype=float)
    res = simulate(model.plant, true_law(model, mu, a), duration, dt=dt, inputs={"rate": cmd})
    rng = np.random.default_rng(seed)
    ts = np.asarray(res.t)[::keep]
    commanded = np.concatenate([[0.0], np.cumsum(cmd[:n]) * dt])[:n][::keep]
    angle = np.asarray(res["encoder_error"])[::keep] + commanded + offset
    torque = np.asarray(res["pinion_torque"])[::keep]
    deg = np.pi / 180.0
    return {"t [ms]": ts * 1e3, "rate_command [arcsec/s]": cmd[:n][::keep] / ARCSEC,
            "encoder_angle [deg]": (angle + ENCODER_NOISE * rng.standard_normal(ts.size)) / deg,
            "motor_current [A]": (torque + 8.0 * rng.standard_normal(ts.size)) / torque_constant}
