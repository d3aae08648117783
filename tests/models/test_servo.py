"""The sampled servo in the linear analyses: axis-file keys, and margins that agree with
the same loop built independently with python-control's discrete-time systems."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_34M, AXIS_70M
from tests.lazy import ct
from toolkit.core.units import DEG
from toolkit.errors import ParameterError
from toolkit.models import servo
from toolkit.models.telescope import from_toml, gbt

SAMPLED = 'controller = "sampled"\n'


def _axis(tmp_path, text: str, name: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def _independent_margins(model):
    """Phase margins (deg) of the rate and position loops of ``model``'s sampled
    servo, built here from the continuous mechanics with python-control alone: the
    plant and the PI controllers by ``ct.sample_system(..., method="zoh")``, the delay
    as ``z^-k``, the position loop around the closed rate loop; the gain crossover
    located by Brent's method on python-control's own evaluation of each loop.

    (``ct.stability_margins`` is not used on these loops: its polynomial method goes
    through a transfer function of order 20 in z with poles crowding z = 1, whose
    coefficients are too badly conditioned to evaluate, 27 % off in |L| at 20 Hz on the
    built-in model; its frequency-response method samples a coarse default grid.)
    """
    mech = servo.mechanics(model)
    Ts = 1.0 / model.sample_rate
    k = round(model.value("computation_delay") * model.sample_rate)
    G = ct.ss(mech.A, mech.B[:, 1:2], mech.S, np.zeros((2, 1)))
    Gd = ct.sample_system(G, Ts, method="zoh")
    g = model.gains
    Cr = ct.ss(ct.sample_system(ct.tf([g["rate_p"], g["rate_i"]], [1, 0]), Ts, method="zoh"))
    Cp = ct.ss(ct.sample_system(ct.tf([g["position_p"], g["position_i"]], [1, 0]), Ts,
                                method="zoh"))
    delay = ct.ss(ct.tf([1], [1] + [0] * k, Ts)) if k else ct.ss([], [], [], [[1.0]], Ts)
    L_rate = Cr * delay * Gd[1, 0]
    T = Cr * delay * Gd[0, 0] * ct.feedback(ct.ss([], [], [], [[1.0]], Ts), L_rate)
    L_pos = Cp * model.wheel_ratio * T

    def pm(L):
        def at(x):
            return complex(L(np.exp(1j * 2 * math.pi * math.exp(x) * Ts)))

        f = np.logspace(-3, math.log10(min(300.0, 0.4999 * model.sample_rate)), 3000)
        # the grid in one call of python-control's evaluation (the crossings refined
        # point by point below)
        mag = np.abs(np.asarray(L(np.exp(1j * 2 * math.pi * f * Ts))).ravel())
        idx = np.nonzero((mag[:-1] >= 1.0) != (mag[1:] >= 1.0))[0]
        out = []
        for i in idx:
            x = brentq(lambda y: abs(at(y)) - 1.0, math.log(f[i]), math.log(f[i + 1]),
                       xtol=1e-14, rtol=1e-14)
            out.append(180.0 - abs(math.degrees(np.angle(at(x)))))
        return min(out) if out else math.nan

    return pm(L_rate), pm(L_pos), L_rate


@pytest.mark.slow
def test_delay_destabilises_a_fast_rate_loop(tmp_path):
    """The 34-m axis's rate loop, stable continuous and sampled at 100 Hz without delay,
    goes unstable with one sample of delay (its 12 Hz gear mode): the verdict names the
    rate loop, as python-control's closure of the same sampled loop does."""
    path = _axis(tmp_path, AXIS_34M + SAMPLED, "a34")
    assert from_toml(path).margins().stable
    model = from_toml(path, computation_delay=0.01)
    m = model.margins()
    assert not m.stable and m.unstable_loop == "rate"
    assert m.rate_phase_margin is None and m.position_phase_margin is None
    *_, L_rate = _independent_margins(model)
    assert np.abs(ct.feedback(L_rate, 1).poles()).max() > 1.0


@pytest.mark.parametrize("axis,extra", [
    ("gbt", 'sample_rate = "250 Hz"\ncomputation_delay = "1 sample"\n'),
    ("gbt", 'computation_delay = "2 ms"\n'),
    ("70m", 'computation_delay = "1 sample"\n'),
    ("34m", 'computation_delay = "2 samples"\n'),
])
def test_config_check_margins_match_python_control(tmp_path, capsys, axis, extra):
    """``dither config check --json`` gives the sampled loops' phase margins as
    python-control does on the same loop, to 1e-6 deg."""
    if axis == "gbt":
        text = 'name = "GBT-like azimuth, sampled"\nbase = "gbt"\n[parameters]\n'
    else:
        # the 34-m axis at 500 Hz: at its own 100 Hz, a delay makes its rate loop
        # unstable (test_delay_destabilises_a_fast_rate_loop)
        text = {"70m": AXIS_70M, "34m": AXIS_34M.replace('"100 Hz"', '"500 Hz"')}[axis]
    path = _axis(tmp_path, text + SAMPLED + extra, axis)
    status, out, _ = run_main(["config", "check", str(path), "--json"], capsys)
    assert status == 0
    margins = json.loads(out)["margins"]
    model = from_toml(path)
    assert model.controller == "sampled" and model.delay_samples >= 1
    pm_rate, pm_pos, _ = _independent_margins(model)
    assert margins["rate_phase_margin"] == pytest.approx(pm_rate, abs=1e-6)
    assert margins["position_phase_margin"] == pytest.approx(pm_pos, abs=1e-6)
    # and the sampled loop is a different loop from the continuous one
    cont = from_toml(path, controller="continuous", computation_delay=0.0).margins()
    assert abs(cont.position_phase_margin - pm_pos) > 1e-3


def test_sampled_margins_approach_continuous():
    """As the sample rate grows without delay, the sampled loop's margins approach the
    continuous loop's (the phase lost to the hold is pi f_c Ts)."""
    model = gbt()
    # the continuous position loop's phase margin, its crossover refined (the margins
    # of the continuous loop are read on a 0.2 % grid)
    L = lambda x: complex(model.loop_responses(np.array([math.exp(x)]))[1][0])  # noqa: E731
    fc = model.margins().position_crossover
    x = brentq(lambda y: abs(L(y)) - 1.0, math.log(fc * 0.99), math.log(fc * 1.01),
               xtol=1e-14)
    pm_cont = 180.0 - abs(math.degrees(np.angle(L(x))))
    errs = []
    for fs in (1e3, 1e4, 1e5):
        m = gbt(controller="sampled", sample_rate=fs).margins()
        errs.append(abs(m.position_phase_margin - pm_cont))
        # the hold's lag at the crossover, 180 f_c Ts deg (and the sampled PI's lead)
        lag = 180.0 * math.exp(x) / fs
        assert errs[-1] < 3 * lag
    assert errs[2] < errs[1] < errs[0]


def test_sampled_closed_loop_poles_match_python_control():
    """The sampled loop's poles are those of python-control's interconnection of the
    sampled mechanics, the controller and the delay."""
    model = gbt(controller="sampled", sample_rate=250.0, computation_delay=2 / 250)
    parts = servo.sampled_systems(model)
    mech, c = parts["mechanics"], parts["controller"]
    Ts = mech.dt
    ctrl = ct.ss(c.A, c.B, c.C, c.D, Ts, inputs=c.input_labels, outputs=["command"],
                 name="controller")
    d = ct.ss(ct.tf([1], [1, 0, 0], Ts))
    delay = ct.ss(d.A, d.B, d.C, d.D, Ts, inputs=["command"], outputs=["drive"],
                  name="delay")
    loop = ct.interconnect(
        [mech, ctrl, delay], inplist=["mechanics.rate"], outlist=["mechanics.velocity"],
        connections=[["controller.encoder", "mechanics.encoder"],
                     ["controller.motor_rate", "mechanics.motor_rate"],
                     ["delay.command", "controller.command"],
                     ["mechanics.drive", "delay.drive"]], check_unused=False)
    A, _ = servo.sampled_closed_loop(model)
    z = np.sort_complex(np.linalg.eigvals(A))
    z_ct = np.sort_complex(np.linalg.eigvals(loop.A))
    assert len(z) == len(z_ct) == A.shape[0]
    assert np.max(np.abs(z - z_ct)) < 1e-9
    assert model.margins().stable and np.all(np.abs(z) < 1.0)


def test_axis_file_keys(tmp_path):
    """The servo keys read from a file with their units; the defaults keep the ideal,
    continuous servo."""
    base = gbt()
    assert base.controller == "continuous" and base.delay_samples == 0
    assert not servo.uses_servo(base)
    text = AXIS_70M + SAMPLED + (
        'computation_delay = "1 sample"\nencoder_resolution = "0.01 arcsec"\n'
        'rate_noise_density = "2e-4 deg/s/sqrt(Hz)"\nrate_noise_bandwidth = "50 Hz"\n'
        'wind_torque_rms = { value = "30 kN m", provenance = "measured", '
        'source = "strain gauges" }\nwind_corner_frequency = "0.05 Hz"\n')
    model = from_toml(_axis(tmp_path, text, "all"))
    assert model.controller == "sampled" and model.delay_samples == 1
    assert model.value("computation_delay") == pytest.approx(1 / 200.0, rel=1e-15)
    assert model.value("encoder_resolution") == pytest.approx(0.01 / 3600 * DEG, rel=1e-12)
    assert model.value("rate_noise_density") == pytest.approx(2e-4 * DEG, rel=1e-12)
    assert model.value("wind_torque_rms") == pytest.approx(3e4, rel=1e-12)
    assert model.servo_params["wind_torque_rms"].provenance == "measured"
    assert model.servo_params["computation_delay"].given == "1 sample"
    # the servo's keys apart: what the analyses, the report and the calibration read
    # is the parameters they read before
    assert "controller" not in model.params and len(model.params) == 28
    assert servo.uses_servo(model)


@pytest.mark.parametrize("line,key", [
    ('controller = "digital"\n', "controller"),
    ('computation_delay = "1.5 ms"\n' + SAMPLED, "computation_delay"),
    ('computation_delay = "1 sample"\n', "computation_delay"),  # continuous controller
    ('encoder_resolution = "-1 arcsec"\n', "encoder_resolution"),
    ('rate_noise_density = "2e-4 deg/s"\n', "rate_noise_density"),
    ('wind_torque_rms = "3 kg"\n', "wind_torque_rms"),
])
def test_axis_file_bad_servo_keys(tmp_path, line, key):
    path = _axis(tmp_path, AXIS_34M + line, "bad")
    with pytest.raises(ParameterError) as err:
        from_toml(path)
    assert key in str(err.value)


def test_config_check_and_template_show_the_servo_keys(tmp_path, capsys):
    """``dither config check`` lists the servo's keys with their units, provenance and
    what was written; ``dither config template`` documents each, and uncommented at the
    base's values they load as the base."""
    from toolkit.models.schema import SERVO_SCHEMA
    from toolkit.models.starter import template

    text = AXIS_34M.replace('"100 Hz"', '"500 Hz"') + SAMPLED + (
        'computation_delay = { value = "1 sample", provenance = "measured", '
        'source = "ACU timing" }\nencoder_resolution = "0.02 arcsec"\n'
        'rate_noise_density = "5e-4 deg/s/sqrt(Hz)"\n')
    path = _axis(tmp_path, text, "a34")
    status, out, _ = run_main(["config", "check", str(path)], capsys)
    assert status == 0
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln.strip()}
    assert "sampled" in lines["controller"]
    assert "0.002 s" in lines["computation_delay"] and "measured" in lines["computation_delay"]
    assert "1 sample" in lines["computation_delay"]
    assert "deg/s/sqrt(Hz)" in lines["rate_noise_density"]
    assert "0.02 arcsec" in lines["encoder_resolution"]
    assert "computation delay 1 sample" in out
    tpl = template()
    for key in SERVO_SCHEMA:
        assert f"# {key} = " in tpl
    body = [ln[2:] if ln.startswith("# ") and ln[2:].split(" ")[0] in SERVO_SCHEMA else ln
            for ln in tpl.splitlines()]
    m = from_toml(_axis(tmp_path, "\n".join(body) + "\n", "tpl"))
    for key in SERVO_SCHEMA:
        assert m.servo_params[key].value == gbt().servo_params[key].value
        assert m.servo_params[key].origin == "tpl.toml"
