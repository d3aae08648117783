"""Make the example logs of docs/guide/identify.md (run from the repository's root:
``python docs/examples/logs/make_logs.py``).

The reference simulator runs the axis of ``axis-45m.toml`` with the friction below at a
0.25 ms step, four times finer than the identification's; the logs keep every 20th
sample (200 Hz, as a servo logger might) and add white sensor noise: 0.05 arcsec on the
encoder, 5 N m on the pinion torque. Two logs: a slow track at 0.05 mdeg/s (stick-slip)
and a breakaway test (the command ramps from zero at 0.02 mdeg/s per second to
0.08 mdeg/s, then holds).

A third, ``steps-lugre.csv``, is made with a LuGre law (the guide's LuGre example): rate
steps of 0.2, 0.4, 0.8 and 1.6 mdeg/s, 5 s each, from rest; its friction is
``LUGRE`` below, with the same levels as the Karnopp logs'.

A fourth, ``steps-servo.csv`` (the guide's servo example), is 20 s of rate steps of
0.4, 1.0, 0.6 and 1.4 mdeg/s, 5 s each, from steady sliding at the first, all above
the axis's stick-slip rate, made with the Karnopp law of the first two on the axis with
the position loop of ``SERVO`` below instead of the file's.
"""

from pathlib import Path

import numpy as np

from toolkit.core.units import ARCSEC, MDEG
from toolkit.friction.karnopp import Karnopp
from toolkit.friction.laws import LuGre, lugre_gbt_like
from toolkit.models.telescope import from_toml
from toolkit.simulation.simulator import simulate

HERE = Path(__file__).resolve().parent
#: the friction of the logs (the guide does not say it until the end)
MU, A = 0.00172, 1.33
STEP, KEEP = 0.25e-3, 20
#: the LuGre law of steps-lugre.csv, as factors on the assumed preset
#: (toolkit.friction.laws.lugre_gbt_like) and a Stribeck speed in rad/s of the wheels
LUGRE = {"sigma0": 1.5, "sigma1": 0.8, "vs": 3e-4}
#: the servo of steps-servo.csv (the axis file says 0.18 Hz), and its rate steps, mdeg/s
SERVO = {"position_bandwidth": 0.215}
SERVO_STEPS = (0.4, 1.0, 0.6, 1.4)


def karnopp(model) -> Karnopp:
    return Karnopp.from_rolling(MU, model.value("wheel_radius"), model.normal_force, a=A,
                                vc=model.friction.vc)


def lugre(model) -> LuGre:
    k, g = karnopp(model), lugre_gbt_like(model)
    return LuGre(sigma0=LUGRE["sigma0"] * g.sigma0, sigma1=LUGRE["sigma1"] * g.sigma1,
                 sigma2=0.0, Tc=k.Tc, Ts=k.Ts, vs=LUGRE["vs"])


def log(model, command, duration: float, seed: int, law=None, x0=None) -> str:
    n = int(round(duration / STEP))
    t = np.arange(n + 1) * STEP
    cmd = command(t)
    law = karnopp(model) if law is None else law
    # steps-lugre.csv was made with the LuGre law's first-order step (events=False),
    # before the second-order step became the default
    res = simulate(model.plant, law, duration, dt=STEP, inputs={"rate": cmd}, x0=x0,
                   events=not isinstance(law, LuGre))
    rng = np.random.default_rng(seed)
    ts = np.asarray(res.t)[::KEEP]
    enc = np.asarray(res["encoder_error"])[::KEEP] + 0.05 * ARCSEC * rng.standard_normal(ts.size)
    tq = np.asarray(res["pinion_torque"])[::KEEP] + 5.0 * rng.standard_normal(ts.size)
    lines = ["t [s],rate_command [mdeg/s],encoder_error [arcsec],pinion_torque [N m]"]
    lines += [f"{a:.3f},{b:.6g},{c:.4f},{d:.2f}"
              for a, b, c, d in zip(ts, cmd[:n][::KEEP] / MDEG, enc / ARCSEC, tq, strict=True)]
    return "\n".join(lines) + "\n"


def servo_log(model) -> str:
    """``steps-servo.csv``: rate steps the axis follows sliding, from steady sliding at
    the first, on the axis with the servo of ``SERVO`` (not the file's)."""
    truth = model.with_values(**SERVO)
    law, pm = karnopp(truth), truth.plant_matrices
    x0 = np.linalg.solve(pm.A, -pm.B @ np.array([-law.Tc, SERVO_STEPS[0] * MDEG, 0.0]))
    return log(truth, lambda t: MDEG * np.select([t < 5, t < 10, t < 15], SERVO_STEPS[:3],
                                                 SERVO_STEPS[3]), 20.0, seed=14, x0=x0)


def main() -> None:
    model = from_toml(HERE / "axis-45m.toml")
    (HERE / "track.csv").write_text(log(model, lambda t: np.full_like(t, 0.05 * MDEG),
                                        30.0, seed=11))
    (HERE / "breakaway.csv").write_text(
        log(model, lambda t: np.minimum(t * 0.02 * MDEG, 0.08 * MDEG), 10.0, seed=12))
    steps = [0.2, 0.4, 0.8]
    (HERE / "steps-lugre.csv").write_text(
        log(model, lambda t: MDEG * np.select([t < 5, t < 10, t < 15], steps, 1.6), 20.0,
            seed=13, law=lugre(model)))
    (HERE / "steps-servo.csv").write_text(servo_log(model))


if __name__ == "__main__":
    main()
