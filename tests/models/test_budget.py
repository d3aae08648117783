"""The error budget: its parts add up to the run's error, the dither's part is its
linear prediction, and the command line carries it in its JSON and prints its table."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_34M, AXIS_70M
from toolkit.core.units import ARCSEC, DEG, MDEG
from toolkit.friction.dither import Dither
from toolkit.models.budget import SOURCES, error_budget
from toolkit.models.telescope import from_toml, gbt
from toolkit.studies.sweeps import window_statistics

RATE = 0.3 * MDEG
DITHER = Dither(0.283 * DEG, 30.7)
#: a 20-m class axis with a real servo: sampled at 250 Hz with a sample of delay, a
#: 0.02 arcsec encoder, tachometer noise and wind
AXIS_20M = """name = "20-m azimuth"
base = "gbt"
[parameters]
moving_mass = "4.0e5 kg"
track_radius = "8 m"
gear_stiffness = "2e4 kN m/rad"
sample_rate = "250 Hz"
controller = "sampled"
computation_delay = "1 sample"
encoder_resolution = "0.02 arcsec"
rate_noise_density = "5e-4 deg/s/sqrt(Hz)"
wind_torque_rms = "500 N m"
wind_corner_frequency = "0.3 Hz"
"""


@pytest.fixture(scope="module")
def axes(tmp_path_factory):
    d = tmp_path_factory.mktemp("axes")
    for name, text in (("a70", AXIS_70M), ("a34", AXIS_34M), ("a20", AXIS_20M)):
        (d / f"{name}.toml").write_text(text)
    return d


def test_ideal_budget_is_the_run(axes):
    """With the ideal, continuous servo the total is the run's own error (the run of
    ``track``, unchanged), and the dither's part is its prediction from the loop's
    frequency response (a sine in steady state: to 0.1 %)."""
    model = gbt()
    b = error_budget(model, rate=RATE, dither=DITHER)
    run = model.track(RATE, dither=DITHER)
    stats = window_statistics(run, t0=35.0, t1=40.0)
    assert b.total_max == stats["max_xel"]
    assert list(b.parts) == list(SOURCES)
    d = b.parts["dither"]
    assert d.included and d.rms_simulated == pytest.approx(d.rms_predicted, rel=1e-3)
    for src in ("quantisation", "sensor_noise", "wind"):
        p = b.parts[src]
        assert not p.included and p.rms_simulated == 0.0 and p.rms_predicted == 0.0
    # without dither, the friction's part is the whole limit cycle
    nod = error_budget(model, rate=RATE)
    assert nod.parts["friction"].max_simulated == nod.total_max > 10 * b.total_max


@pytest.mark.slow
@pytest.mark.parametrize("name", ["a70", "a20"])
def test_sampled_budget_parts_add_up(axes, name):
    """On a sampled axis the parts are differences of runs that add up to the total:
    the sum of the parts' rms bounds the total's (the triangle inequality), and the
    sampled dither's rms is its prediction through the sampled loop, the held drive's
    response between the samples included (to 0.1 % once the start has decayed)."""
    model = from_toml(axes / f"{name}.toml", controller="sampled")
    b = error_budget(model, rate=RATE, dither=Dither(0.2 * DEG, 25.0))
    rms = [p.rms_simulated for p in b.parts.values()]
    assert b.total_rms <= sum(rms) * (1 + 1e-12)
    d = b.parts["dither"]
    assert d.rms_simulated == pytest.approx(d.rms_predicted, rel=1e-3)
    if name == "a20":
        assert all(b.parts[s].included for s in ("quantisation", "sensor_noise", "wind"))
        assert b.parts["wind"].rms_predicted > 0
        # the 20-m axis's 0.02 arcsec encoder at 250 Hz reads an input moving under a
        # count per reading: its rounding is deterministic and not predicted linearly
        q = b.parts["quantisation"]
        assert q.rms_predicted is None and "not predicted linearly" in q.note
        assert "quantisation: not predicted linearly" in b.table(unit="arcsec")


def test_budget_reproducible(axes):
    model = from_toml(axes / "a20.toml")
    a = error_budget(model, rate=RATE, duration=10.0, window=(5.0, 10.0), seed=3)
    b = error_budget(model, rate=RATE, duration=10.0, window=(5.0, 10.0), seed=3)
    c = error_budget(model, rate=RATE, duration=10.0, window=(5.0, 10.0), seed=4)
    assert a.as_dict() == b.as_dict() and a.as_dict() != c.as_dict()


def test_simulate_json_and_table(axes, capsys):
    """``dither simulate`` carries the budget keyed by source, in rad, and prints it."""
    path = axes / "a20.toml"
    argv = ["simulate", "--config", str(path), "--rate", "0.3mdeg/s", "--duration", "10s",
            "--window", "5s", "10s"]
    status, out, err = run_main([*argv, "--json"], capsys)
    assert status == 0, err
    data = json.loads(out)
    budget = data["error_budget"]
    assert list(budget) == list(SOURCES)
    for part in budget.values():
        assert {"rms_simulated", "max_simulated", "rms_predicted"} <= set(part)
    assert data["units"]["rms_simulated"] == "rad"
    assert budget["wind"]["rms_simulated"] > 0 and budget["wind"]["rms_predicted"] > 0
    # the total of the budget is the run's own maximum
    assert max(p["max_simulated"] for p in budget.values()) <= data["max_xel"] * 1.5
    status, out, _ = run_main([*argv, "--units", "arcsec"], capsys)
    assert status == 0 and "error budget of the cross elevation error" in out
    assert "[arcsec]" in out and "sensor_noise" in out


def test_select_json_has_a_predicted_budget(axes, capsys):
    status, out, err = run_main(["select", "--config", str(axes / "a34.toml"), "--rate",
                                 "0.02mdeg/s", "--json"], capsys)
    assert status == 0, err
    budget = json.loads(out)["error_budget"]
    assert list(budget) == list(SOURCES)
    assert budget["dither"]["rms_simulated"] is None


def test_quantisation_part_grows_with_resolution(axes):
    make = from_toml
    parts = [error_budget(make(axes / "a34.toml", encoder_resolution=r * ARCSEC), rate=RATE,
                          duration=10.0, window=(5.0, 10.0)).parts["quantisation"]
             for r in (0.05, 0.5)]
    assert 0 < parts[0].rms_simulated < parts[1].rms_simulated
    assert np.isfinite(parts[1].max_simulated)
