"""The Monte Carlo study on an axis with random sources: case i runs with the noise and
wind of seed SEED + i (both of its runs), the same seed writes the same table byte for
byte, another seed another; without random sources nothing changes."""

from __future__ import annotations

import numpy as np
import pytest

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_34M
from toolkit.core.units import DEG
from toolkit.friction.dither import Dither
from toolkit.models.telescope import from_toml
from toolkit.studies import sweeps as sw
from toolkit.studies.executors import InlineExecutor

NOISY = 'controller = "sampled"\nwind_torque_rms = "300 N m"\n' \
        'rate_noise_density = "5e-3 deg/s/sqrt(Hz)"\n'
RUN = {"duration": 2.0, "dt": 1e-3, "window": (1.0, 2.0)}

pytestmark = pytest.mark.filterwarnings("ignore::toolkit.simulation.steps.StepWarning")


def test_cases_take_seed_plus_their_index(tmp_path):
    """Each case's runs use the noise of seed SEED + i: the case's statistics are those
    of the model's own run with that seed (with and without the dither)."""
    path = tmp_path / "a34.toml"
    path.write_text(AXIS_34M + NOISY)
    model = from_toml(path)
    dither = Dither(0.2 * DEG, 25.0)
    r = sw.robustness(model, design_or_dither=dither, n=2, seed=7,
                      executor=InlineExecutor(), **RUN)
    assert list(r.table["seed"]) == [7, 8]
    for i, row in enumerate(r.table.rows):
        # (the case's model is rebuilt from its friction: the same to rounding, 1e-15)
        m = model.with_values(mu=row["mu"], a=row["a"], vc=row["vc"])

        def xel(seed, d=dither, m=m, row=row):
            run = m.track(row["rate"], dither=d, duration=2.0, dt=1e-3, seed=seed)
            return run.max_abs("cross_elevation_error", 1.0, 2.0)

        assert row["max_xel"] == pytest.approx(xel(7 + i), rel=1e-12)
        assert row["max_xel"] != pytest.approx(xel(8 - i), rel=1e-6)
        assert row["max_xel_off"] == pytest.approx(xel(7 + i, None), rel=1e-12)
    assert r.table.rows[0]["max_xel"] != r.table.rows[1]["max_xel"]


def test_no_seed_column_without_random_sources(tmp_path):
    """An axis without noise or wind keeps the study as it was: no seed column."""
    path = tmp_path / "a34.toml"
    path.write_text(AXIS_34M)
    r = sw.robustness(from_toml(path), design_or_dither=Dither(0.2 * DEG, 25.0), n=1,
                      executor=InlineExecutor(), **RUN)
    assert "seed" not in r.table.columns


def test_monte_carlo_csv_byte_identical_per_seed(tmp_path, capsys):
    """``dither sweep --monte-carlo`` on a noisy axis: the same --seed writes the same
    CSV byte for byte, another seed another."""
    path = tmp_path / "a34.toml"
    path.write_text(AXIS_34M + NOISY)
    files = []
    for k, seed in enumerate(("3", "3", "4")):
        out = tmp_path / f"mc{k}.csv"
        status, _, err = run_main(
            ["sweep", "--config", str(path), "--monte-carlo", "2", "--amplitude",
             "0.2deg/s", "--frequency", "25Hz", "--duration", "2s", "--dt", "1ms",
             "--window", "1s", "2s", "--seed", seed, "--workers", "1", "--out", str(out)],
            capsys)
        assert status == 0, err
        files.append(out.read_bytes())
    assert files[0] == files[1] and files[0] != files[2]
    assert np.all(np.isfinite([len(f) for f in files]))
