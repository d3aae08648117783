"""The simulator's sampled servo: convergence to the continuous loop, the held drive
and its delay, the quantised encoder the controller reads, and seeded noise."""

from __future__ import annotations

import numpy as np
import pytest

from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.core.units import ARCSEC, MDEG
from toolkit.models.telescope import from_toml, gbt
from toolkit.simulation.servo import ServoResult, ou_samples

RATE = 0.3 * MDEG


@pytest.fixture(scope="module")
def axes(tmp_path_factory):
    d = tmp_path_factory.mktemp("axes")
    (d / "a70.toml").write_text(AXIS_70M)
    (d / "a34.toml").write_text(AXIS_34M)
    return {"gbt": gbt, "70m": lambda **kw: from_toml(d / "a70.toml", **kw),
            "34m": lambda **kw: from_toml(d / "a34.toml", **kw)}


@pytest.mark.slow
@pytest.mark.parametrize("axis", ["gbt", "70m"])
def test_sampled_loop_converges_to_continuous(axes, axis):
    """At a fixed step of 10 us, the sampled loop at 1, 10 and 100 kHz approaches the
    continuous one: the friction's mean difference falls about tenfold per decade of
    sample rate (the hold's error is first order in Ts), and at 100 kHz the pointing
    error is that of the continuous loop to 1e-4 of its peak-to-peak."""
    make = axes[axis]
    dt = 1e-5
    cont = make().track(RATE, duration=6.0, dt=dt)
    xel = cont["cross_elevation_error"]
    diffs, err = [], None
    for fs in (1e3, 1e4, 1e5):
        run = make(controller="sampled", sample_rate=fs).track(RATE, duration=6.0, dt=dt)
        assert isinstance(run, ServoResult)
        assert run.steps_per_sample == round(1.0 / (fs * dt))
        diffs.append(float(np.mean(np.abs(run.friction - cont.friction))))
        err = float(np.abs(run["cross_elevation_error"] - xel).max())
    assert diffs[1] < 0.2 * diffs[0] and diffs[2] < 0.2 * diffs[1]
    assert err < 1e-4 * np.ptp(xel)


@pytest.mark.parametrize("axis", ["gbt", "34m"])
def test_drive_is_held_and_delayed(axes, axis):
    """The drive torque changes only at the controller's samples; a delay of d samples
    holds the initial drive (0 from rest) over the first d samples."""
    model = axes[axis](controller="sampled", sample_rate=250.0, computation_delay=2 / 250)
    run = model.track(RATE, duration=0.5, dt=1e-4)
    M = run.steps_per_sample
    assert M == 40 and run.delay == 2
    drive = run.drive
    changes = np.nonzero(np.diff(drive) != 0.0)[0] + 1
    assert changes.size > 10 and np.all(changes % M == 0)
    assert np.all(drive[:2 * M] == 0.0) and drive[2 * M] != 0.0
    # the command computed at sample 0 (from rest, e = 0, w = 0) is the feedforward
    assert drive[2 * M] == pytest.approx(model.gains["rate_p"] * model.wheel_ratio * RATE,
                                         rel=1e-12)
    from toolkit.simulation.kernel_servo import NO_COUNT  # numba: when the test runs

    assert np.all(run.encoder_count == NO_COUNT)  # no quantisation: no count


@pytest.mark.parametrize("axis,controller", [("gbt", "sampled"), ("70m", "sampled"),
                                             ("34m", "continuous")])
def test_encoder_reading_is_quantised(axes, axis, controller):
    """With ``encoder_resolution`` set, the controller reads an integer number of counts
    of the absolute angle, within half a count of the true encoder angle; the pointing
    errors stay those of the true angles."""
    res = 0.05 * ARCSEC
    rate = 10 * RATE  # 3 mdeg/s: the axes move from the start
    model = axes[axis](controller=controller, encoder_resolution=res)
    run = model.track(rate, duration=3.0, dt=1e-4)
    M = run.steps_per_sample
    theta = rate * run.dt * np.arange(run.t.size)  # the commanded angle at t_i
    count = run.encoder_count
    # 3 s at 3 mdeg/s: 648 counts
    assert count.dtype == np.int64 and np.all(count >= 0) and count[-1] > 300
    k = np.arange(0, run.t.size, M)  # the sampling instants (the reading is held between)
    absolute = run.encoder_reading[k] + theta[k]
    # the reading is count x resolution (up to the rounding of reading = c res - theta)
    np.testing.assert_allclose(absolute, count[k] * res, rtol=0, atol=1e-9 * res)
    assert np.all(np.abs(run.encoder_reading[k] - run["encoder_error"][k]) <= res / 2 * (1 + 1e-9))
    xel = run["cross_elevation_error"]
    assert np.unique(np.round(xel / res, 6) % 1.0).size > 100  # not quantised


def test_quantisation_changes_the_run(axes):
    """A fine encoder leaves the 34-m axis's steady sliding as the ideal one does, a
    coarse one (1 arcsec) changes it by more than a percent of its error."""
    make = axes["34m"]
    kw = {"duration": 5.0, "dt": 1e-4}
    fine = make(encoder_resolution=1e-12).track(RATE, **kw)
    cont = make().track(RATE, **kw)
    coarse = make(encoder_resolution=1 * ARCSEC).track(RATE, **kw)
    a = cont["cross_elevation_error"]
    assert np.abs(fine["cross_elevation_error"] - a).max() < 1e-3 * np.ptp(a)
    assert np.abs(coarse["cross_elevation_error"] - a).max() > 1e-2 * np.ptp(a)


@pytest.mark.parametrize("axis", ["gbt", "70m"])
def test_same_seed_same_bytes(axes, axis):
    """Rate noise and wind are seeded: the same seed gives the same run byte for byte,
    another seed another run."""
    model = axes[axis](controller="sampled", rate_noise_density=2e-3 * np.pi / 180,
                       wind_torque_rms=2e4, encoder_resolution=0.01 * ARCSEC)
    runs = [model.track(RATE, duration=1.0, dt=1e-4, seed=s) for s in (7, 7, 8)]
    a, b, c = (r["cross_elevation_error"].tobytes() + r.friction.tobytes() for r in runs)
    assert a == b and a != c


def test_ou_samples_statistics():
    """The first-order process has the rms and the lag-one correlation it is drawn with
    (200000 samples: the rms to 1 %, 4 standard errors)."""
    x = ou_samples(200_000, rms=2.0, corner=5.0, dt=1e-3, seed=3)
    assert np.std(x) == pytest.approx(2.0, rel=0.01 * 4)
    rho = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert rho == pytest.approx(np.exp(-2 * np.pi * 5.0 * 1e-3), abs=4 / np.sqrt(200_000))
    assert np.array_equal(x, ou_samples(200_000, rms=2.0, corner=5.0, dt=1e-3, seed=3))


def test_sweep_varies_the_servo_seed(axes):
    """A sweep's seed axis seeds the servo's rate noise and wind: two seeds, two
    results; the same seed, the same numbers as the model's own run."""
    from toolkit.studies import sweeps as sw
    from toolkit.studies.executors import InlineExecutor

    model = axes["70m"](controller="sampled", rate_noise_density=2e-3 * np.pi / 180,
                        wind_torque_rms=2e4)
    run = {"duration": 2.0, "dt": 1e-3, "window": (1.0, 2.0)}
    table = sw.sweep(model, grid={"seed": [1, 2]}, executor=InlineExecutor(), **run)
    xel = [float(x) for x in table["max_xel"]]
    assert xel[0] != xel[1]
    own = model.track(RATE, duration=2.0, dt=1e-3, seed=1)
    assert xel[0] == own.max_abs("cross_elevation_error", 1.0, 2.0)
    # the servo is part of what a sweep's cache keys on
    from toolkit.studies.cases import model_fingerprint

    assert model_fingerprint(model) != model_fingerprint(axes["70m"]())


def test_simulate_command_output_byte_identical_per_seed(tmp_path, capsys):
    """``dither simulate --seed`` on an axis with rate noise and wind: the same seed
    writes the same file byte for byte, another seed another file."""
    from tests.cli_helpers import run_main

    axis = tmp_path / "a34.toml"
    axis.write_text(AXIS_34M + 'controller = "sampled"\nwind_torque_rms = "300 N m"\n'
                    'rate_noise_density = "5e-3 deg/s/sqrt(Hz)"\n')
    files = []
    for k, seed in enumerate(("5", "5", "6")):
        out = tmp_path / f"run{k}.csv"
        status, _, err = run_main(["simulate", "--config", str(axis), "--rate", "0.3mdeg/s",
                                   "--duration", "3s", "--window", "1s", "3s", "--seed", seed,
                                   "--out", str(out)], capsys)
        assert status == 0, err
        files.append(out.read_bytes())
    assert files[0] == files[1] and files[0] != files[2]
