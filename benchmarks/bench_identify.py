"""Identification of the friction from a 60 s log at 1 kHz (60000 samples of a slow
track with stick-slip on a 45-m class axis, made by the reference simulator at a 0.25 ms
step with 0.05 arcsec of encoder noise and 5 N m of torque noise), the whole fit as
``dither identify`` runs it: the growing-horizon search, the repeat at half the step,
the Jacobian, the likelihood-ratio bounds and the bootstrap.

Target (an absolute bound, the one of the identification's specification, on these
shared 2-core machines): under 30 s. The accuracy figures are recorded beside it, and,
as a yardstick of the machine's load measured in the same run, the time of one replay
of the whole log at the fit's half step (one simulation of 120000 steps on one thread)
and the identification's time in such replays (``identify_in_replays``: about the
simulations' work over the two threads, whatever the load).

Recorded beside it, without a target: the servo fit
(:func:`toolkit.identification.servo_fit.identify_servo`) of the position loop's
bandwidth from a 20 s log at 1 kHz of rate steps, and the LuGre law's identification
(:func:`toolkit.identification.laws_fit.identify_law`) from a 60 s log at 1 kHz of rate
steps (0.2 to 1.6 mdeg/s, 15 s each) made with a LuGre law, its Karnopp start included.
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

#: an absolute bound, s (not a ratio): the identification of a 60 s log at 1 kHz
TARGETS = {"identify_60s_log_s": ("<", 30.0)}

#: the axis (as tests/identification/log_helpers.py: its own drive chain and servo
#: corners, with which a 0.05 mdeg/s track sticks and slips throughout) and the friction
#: of the log
AXIS = """name = "45-m azimuth"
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
MU, A = 0.0019, 1.4


def _log(model, duration: float, seed: int):
    """The columns of a 1 kHz log of a 0.05 mdeg/s track, made at 0.25 ms."""
    from toolkit.core.units import ARCSEC, MDEG
    from toolkit.friction.karnopp import Karnopp
    from toolkit.identification.logs import log_from_columns
    from toolkit.simulation.simulator import simulate

    law = Karnopp.from_rolling(MU, model.value("wheel_radius"), model.normal_force, a=A,
                               vc=model.friction.vc)
    res = simulate(model.plant, law, duration, dt=0.25e-3, inputs={"rate": 0.05 * MDEG})
    rng = np.random.default_rng(seed)
    t = np.asarray(res.t)[::4]
    enc = np.asarray(res["encoder_error"])[::4] + 0.05 * ARCSEC * rng.standard_normal(t.size)
    tq = np.asarray(res["pinion_torque"])[::4] + 5.0 * rng.standard_normal(t.size)
    return log_from_columns({"t [s]": t, "rate_command [mdeg/s]": np.full(t.size, 0.05),
                             "encoder_error [arcsec]": enc / ARCSEC,
                             "pinion_torque [N m]": tq}, name=f"track-{duration:g}s.csv")


def _lugre_log(model, seed: int):
    """The columns of a 1 kHz log of rate steps with a LuGre law, made at 0.25 ms."""
    from toolkit.core.units import ARCSEC, MDEG
    from toolkit.friction.karnopp import Karnopp
    from toolkit.friction.laws import LuGre, lugre_gbt_like
    from toolkit.identification.logs import log_from_columns
    from toolkit.simulation.simulator import simulate

    k = Karnopp.from_rolling(MU, model.value("wheel_radius"), model.normal_force, a=A,
                             vc=model.friction.vc)
    g = lugre_gbt_like(model)
    law = LuGre(sigma0=2 * g.sigma0, sigma1=g.sigma1, sigma2=0.0, Tc=k.Tc, Ts=k.Ts,
                vs=2e-4)
    t = np.arange(240001) * 0.25e-3
    cmd = MDEG * np.select([t < 15, t < 30, t < 45], [0.2, 0.4, 0.8], 1.6)
    res = simulate(model.plant, law, 60.0, dt=0.25e-3, inputs={"rate": cmd})
    rng = np.random.default_rng(seed)
    ts = np.asarray(res.t)[::4]
    enc = np.asarray(res["encoder_error"])[::4] + 0.05 * ARCSEC * rng.standard_normal(ts.size)
    tq = np.asarray(res["pinion_torque"])[::4] + 5.0 * rng.standard_normal(ts.size)
    return log_from_columns({"t [s]": ts, "rate_command [mdeg/s]": cmd[:-1][::4] / MDEG,
                             "encoder_error [arcsec]": enc / ARCSEC,
                             "pinion_torque [N m]": tq}, name="steps-60s.csv"), law


def _replay_seconds(model, log) -> float:
    """The time of one replay of ``log`` at the fit's half step (0.5 ms), s: the median
    of three, measured beside the identification as the load's yardstick."""
    from toolkit.friction.karnopp import Karnopp
    from toolkit.simulation.batch import simulate_batch

    law = Karnopp.from_rolling(MU, model.value("wheel_radius"), model.normal_force, a=A,
                               vc=model.friction.vc)
    cmd = np.repeat(log.rate_command, 2)
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        simulate_batch(model.plant, [{"friction": law, "inputs": {"rate": cmd}}],
                       cmd.size * 0.5e-3, dt=0.5e-3, workers=1)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def run() -> dict:
    from toolkit.errors import IdentificationWarning
    from toolkit.identification.fit import identify
    from toolkit.models.telescope import from_toml

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "axis-45m.toml"
        path.write_text(AXIS)
        model = from_toml(path)
    log = _log(model, 60.0, seed=7)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentificationWarning)
        identify(model, [_log(model, 3.0, seed=8)], step_check=False, bootstrap=20)  # warm
        replay = _replay_seconds(model, log)
        t0 = time.perf_counter()
        res = identify(model, [log])
    elapsed = time.perf_counter() - t0
    out = {"identify_60s_log_s": round(elapsed, 3), "samples": int(log.t.size),
           "simulations": res.runs, "replay_60s_half_step_s": round(replay, 4),
           "identify_in_replays": round(elapsed / replay, 1)}
    for k, truth in (("mu", MU), ("a", A)):
        v, iv = res.values[k], res.intervals[k]
        out[f"{k}_error_percent"] = None if v is None else round(100 * (v / truth - 1), 4)
        out[f"{k}_in_interval"] = None if iv is None else bool(iv[0] <= truth <= iv[1])
    print(f"identify, 60 s log at 1 kHz: {elapsed:.2f} s ({out['identify_in_replays']} "
          f"replays of the whole log at the half step, {replay:.3f} s each), {res.runs} "
          f"simulations; mu off by {out['mu_error_percent']} %, a by "
          f"{out['a_error_percent']} %")
    from toolkit.identification.laws_fit import identify_law

    lugre_log, truth = _lugre_log(model, seed=9)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentificationWarning)
        t0 = time.perf_counter()
        lres = identify_law(model, [lugre_log], law="lugre")
    lugre_s = time.perf_counter() - t0
    out["identify_lugre_60s_log_s"] = round(lugre_s, 3)
    out["lugre_simulations"] = lres.runs
    for key in ("Ts", "Tc", "vs", "sigma0"):
        v = lres.values[key]
        out[f"lugre_{key}_error_percent"] = (None if v is None else
                                             round(100 * (v / getattr(truth, key) - 1), 4))
    print(f"identify the LuGre law, 60 s log at 1 kHz: {lugre_s:.2f} s, {lres.runs} "
          f"simulations")
    out.update(_servo(model))
    return out


def _servo(model) -> dict:
    """The servo fit of a 20 s log at 1 kHz of rate steps (0.4 to 1.4 mdeg/s, sliding)
    made on the axis with a position loop of 0.22 Hz (the file's 0.18 Hz)."""
    from toolkit.core.units import ARCSEC, MDEG
    from toolkit.friction.karnopp import Karnopp
    from toolkit.identification.logs import log_from_columns
    from toolkit.identification.servo_fit import identify_servo
    from toolkit.simulation.simulator import simulate

    truth = model.with_values(position_bandwidth=0.22)
    law = Karnopp.from_rolling(MU, model.value("wheel_radius"), model.normal_force, a=A,
                               vc=model.friction.vc)
    pm = truth.plant_matrices
    x0 = np.linalg.solve(pm.A, -pm.B @ np.array([-law.Tc, 0.4 * MDEG, 0.0]))
    t = np.arange(80001) * 0.25e-3
    cmd = MDEG * np.select([t < 5, t < 10, t < 15], [0.4, 1.0, 0.6], 1.4)
    res = simulate(truth.plant, law, 20.0, dt=0.25e-3, inputs={"rate": cmd}, x0=x0)
    rng = np.random.default_rng(10)
    ts = np.asarray(res.t)[::4]
    enc = np.asarray(res["encoder_error"])[::4] + 0.05 * ARCSEC * rng.standard_normal(ts.size)
    tq = np.asarray(res["pinion_torque"])[::4] + 5.0 * rng.standard_normal(ts.size)
    log = log_from_columns({"t [s]": ts, "rate_command [mdeg/s]": cmd[:-1][::4] / MDEG,
                            "encoder_error [arcsec]": enc / ARCSEC,
                            "pinion_torque [N m]": tq}, name="steps-20s.csv")
    t0 = time.perf_counter()
    fit = identify_servo(model, [log], parameters=["position_bandwidth"], start="steady")
    elapsed = time.perf_counter() - t0
    v, (lo, hi) = fit.values["position_bandwidth"], fit.intervals["position_bandwidth"]
    print(f"identify the servo's position_bandwidth, 20 s log at 1 kHz: {elapsed:.2f} s, "
          f"{fit.runs} simulations; off by {100 * (v / 0.22 - 1):.3g} %")
    return {"identify_servo_20s_log_s": round(elapsed, 3), "servo_simulations": fit.runs,
            "position_bandwidth_error_percent": round(100 * (v / 0.22 - 1), 4),
            "position_bandwidth_in_interval": bool(lo <= 0.22 <= hi)}
