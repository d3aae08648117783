"""The error budget's linear predictions against simulation, on axes that are not the
built-in model.

Figures (each the simulated rms over the linear prediction of the same part of the
cross-elevation error; 1 is exact, above 1 the prediction is low):

- ``{axis}_{source}_sim_over_pred`` for the 34-m and 70-m example axes sampled at their
  own rates (the 70-m with a sample of delay), tracking at 0.3 mdeg/s with their designed dither,
  a 0.01 arcsec encoder, rate noise and wind, over 35-40 s of 40-s runs
  (:func:`toolkit.models.budget.error_budget`): ``dither`` (the waveform through the
  sampled loop), ``quantisation`` (the white model, :func:`toolkit.models.
  servo_predict.quantisation_rms`: an estimate on the safe side, so below 1),
  ``sensor_noise`` and ``wind`` (their spectra through the loop; over a 5-s window
  their simulated rms scatters by tens of percent about the prediction);
- ``sliding_wind_sim_over_pred``, ``sliding_noise_sim_over_pred``: the same for the
  wind and the noise alone over 1000 s of a sliding 34-m class axis (the statistics
  the prediction is for; :func:`benchmarks.bench_simulate._budget_ratios`);
- ``budget_s``: the wall time of one budget (its five runs);
- the encoder's quantisation where the budget predicts it and where it does not
  (:func:`toolkit.models.servo_predict.quantisation_verdict`), over 48 cases: the
  built-in model (sampled at its 1 kHz) and the 34-m and 70-m axes above, each with a
  sampled and a continuous controller, a 0.01 and a 0.05 arcsec encoder, at 0.3 and
  3 mdeg/s, with a 0.3 deg/s, 40 Hz sine dither and without, 20-s runs from rest
  measured over 15-20 s: ``quantisation_predicted_cases`` (the input moves a count or
  more per reading and the wheels do not stick and slip) with
  ``quantisation_predicted_sim_over_pred_min`` / ``_max`` and
  ``quantisation_predicted_factor`` (the largest of pred / sim and sim / pred: the
  target, :data:`toolkit.models.servo_predict.WHITE_FACTOR`), and for the other cases,
  ``quantisation_unpredicted_cases`` and the white model's ``..._sim_over_white_min``
  / ``_max`` there (why it is not the prediction).

The target is the quantisation's stated factor; the other figures record how far the
linear theory holds, not a speed.
"""

from __future__ import annotations

import time

from benchmarks.bench_simulate import _budget_ratios

#: the stated factor of the budget's quantisation prediction (servo_predict.WHITE_FACTOR)
TARGETS = {"quantisation_predicted_factor": ("<=", 10.0)}

#: the axes (the example files' values, in SI) and their delays, samples (the 34-m
#: axis's rate loop goes unstable at 100 Hz with one: tests/models/test_servo.py)
AXES = {
    "34m": (dict(moving_mass=3.0e5, track_radius=7.6, gear_stiffness=2e7,
                 sample_rate=100.0), 0),
    "70m": (dict(moving_mass=2.7e6, track_radius=19.8, gear_stiffness=8e7,
                 sample_rate=200.0), 1),
}


def run() -> dict:
    from toolkit.core.units import ARCSEC, DEG, MDEG
    from toolkit.design.selection import select_dither
    from toolkit.models import servo_predict
    from toolkit.models.budget import error_budget
    from toolkit.models.telescope import gbt

    rate = 0.3 * MDEG
    figures = {}
    for name, (axis, delay) in AXES.items():
        model = gbt(**axis, controller="sampled", computation_delay=delay / axis["sample_rate"],
                    encoder_resolution=0.01 * ARCSEC, rate_noise_density=2e-3 * DEG,
                    wind_torque_rms=2e3, wind_corner_frequency=0.5)
        design = select_dither(model, model.friction, rate=rate)
        t0 = time.perf_counter()
        b = error_budget(model, rate=rate, dither=design.dither() if design.feasible else None,
                         seed=3)
        figures[f"{name}_budget_s"] = round(time.perf_counter() - t0, 2)
        figures[f"{name}_dither_hz"] = round(design.frequency, 3) if design.feasible else None
        for src, part in b.parts.items():
            if part.included and part.rms_predicted:
                figures[f"{name}_{src}_sim_over_pred"] = round(
                    part.rms_simulated / part.rms_predicted, 4)
        figures[f"{name}_total_rms_udeg"] = round(b.total_rms / (1e-3 * MDEG), 4)
    figures.update(quantisation_cases())
    ratios = _budget_ratios(servo_predict)
    figures["sliding_wind_sim_over_pred"] = ratios["budget_wind_rms_ratio"]
    figures["sliding_noise_sim_over_pred"] = ratios["budget_noise_rms_ratio"]
    for k, v in figures.items():
        print(f"  {k}: {v}")
    return figures


def quantisation_cases(*, duration: float = 20.0, window=(15.0, 20.0)) -> dict:
    """The quantisation's part against the budget's verdict over the 48 cases of the
    module docstring (each the budget's two runs with and without the rounding)."""
    from toolkit.core.units import ARCSEC, DEG, MDEG
    from toolkit.friction.dither import Dither
    from toolkit.models import servo_predict
    from toolkit.models.budget import error_budget
    from toolkit.models.telescope import gbt

    axes = {"gbt": {}, **{k: v[0] for k, v in AXES.items()}}
    dither = Dither(0.3 * DEG, 40.0, "sine")
    pred, unpred = [], []
    for axis in axes.values():
        for controller in ("sampled", "continuous"):
            for res in (0.01, 0.05):
                for rate in (0.3 * MDEG, 3.0 * MDEG):
                    for d in (dither, None):
                        model = gbt(**axis, controller=controller,
                                    encoder_resolution=res * ARCSEC)
                        b = error_budget(model, rate=rate, dither=d, duration=duration,
                                         window=window)
                        q = b.parts["quantisation"]
                        if q.rms_predicted is not None:
                            pred.append(q.rms_simulated / q.rms_predicted)
                        else:
                            white = servo_predict.quantisation_rms(
                                model, rate=rate, dt=b_step(model, rate, d))
                            unpred.append(q.rms_simulated / white["cross_elevation_error"])
    out = {"quantisation_predicted_cases": len(pred),
           "quantisation_unpredicted_cases": len(unpred)}
    if pred:
        out["quantisation_predicted_sim_over_pred_min"] = round(min(pred), 4)
        out["quantisation_predicted_sim_over_pred_max"] = round(max(pred), 4)
        out["quantisation_predicted_factor"] = round(max(max(pred), 1 / min(pred)), 3)
    if unpred:
        out["quantisation_unpredicted_sim_over_white_min"] = round(min(unpred), 4)
        out["quantisation_unpredicted_sim_over_white_max"] = round(max(unpred), 4)
    return out


def b_step(model, rate, dither):
    """The step the budget runs at (:func:`toolkit.models.servo_track.servo_step`)."""
    from toolkit.models import servo_track

    inputs = {"rate": rate} if dither is None else {"rate": rate, "dither": dither}
    return servo_track.servo_step(model, inputs=inputs, dt=None)[0]
