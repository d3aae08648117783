"""``dither simulate --out``: the file's size is said before a large one is written, and
``--decimate`` writes every N-th step without changing the statistics; on a 34-m class
axis."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.cli_helpers import run_main
from tests.example_axes import AXIS_34M
from toolkit.cli import simulate
from toolkit.cli.output import output_bytes, size_text

RUN = ["simulate", "--rate", "0.02mdeg/s", "--amplitude", "0.1deg/s", "--duration", "4s",
       "--window", "3s", "4s"]


@pytest.fixture()
def axis(tmp_path):
    path = tmp_path / "axis34.toml"
    path.write_text(AXIS_34M)
    return str(path)


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_the_size_is_estimated_before_writing(axis, tmp_path, capsys, monkeypatch, suffix):
    """Above LARGE_OUTPUT a note on stderr gives the rows, the columns and the size (the
    estimate within 2 % of the file written) and the --decimate that makes it small."""
    out = tmp_path / f"run{suffix}"
    monkeypatch.setattr(simulate, "LARGE_OUTPUT", 1e5)
    monkeypatch.setattr(simulate, "SMALL_OUTPUT", 2e4)
    status, text, err = run_main([*RUN, "--config", axis, "--out", str(out)], capsys)
    assert status == 0, err
    size = out.stat().st_size
    note, = err.strip().splitlines()
    assert note.startswith(f"dither simulate: note: writing {out}: ")
    assert "--decimate" in note and "the statistics still use every step" in note
    status, js, _ = run_main([*RUN, "--config", axis, "--out", str(out), "--json"], capsys)
    data = json.loads(js)
    assert data["out_bytes"] == pytest.approx(size, rel=0.02)
    assert data["units"]["out_bytes"] == "B" and data["units"]["decimate"] == "1"
    assert f"({data['samples']} samples, {size_text(data['out_bytes'])})" in text
    # below the threshold: nothing on stderr
    monkeypatch.setattr(simulate, "LARGE_OUTPUT", 10 * size)
    status, _, err = run_main([*RUN, "--config", axis, "--out", str(out)], capsys)
    assert status == 0 and err == ""


@pytest.mark.slow
def test_decimate_keeps_every_nth_step_and_the_statistics(axis, tmp_path, capsys):
    full, thin = tmp_path / "full.npz", tmp_path / "thin.npz"
    status, a, err = run_main([*RUN, "--config", axis, "--out", str(full), "--json"], capsys)
    assert status == 0, err
    status, b, err = run_main([*RUN, "--config", axis, "--out", str(thin), "--json",
                               "--decimate", "7"], capsys)
    assert status == 0, err
    a, b = json.loads(a), json.loads(b)
    for key in ("max_xel", "max_el", "pp_xel", "stuck_fraction", "max_stuck_time"):
        assert a[key] == b[key], key  # computed on every step, bitwise the same
    with np.load(full) as f, np.load(thin) as g:
        assert set(f.files) == set(g.files)
        for k in f.files:
            np.testing.assert_array_equal(g[k], f[k][::7])
    assert b["samples"] == -(-a["samples"] // 7) and b["samples_run"] == a["samples"]
    status, text, _ = run_main([*RUN, "--config", axis, "--out", str(thin),
                                "--decimate", "7"], capsys)
    assert f"every 7th step of {a['samples']}" in text
    status, text, _ = run_main([*RUN, "--config", axis, "--out", str(thin),
                                "--decimate", "2"], capsys)
    assert f"every 2nd step of {a['samples']}" in text
    status, _, err = run_main([*RUN, "--config", axis, "--decimate", "0"], capsys)
    assert status == 2 and "--decimate" in err
    status, _, err = run_main([*RUN, "--config", axis, "--decimate", "3"], capsys)
    assert status == 2 and "--decimate" in err and "--out" in err


def test_the_estimate_of_a_csv_is_close_on_uneven_columns(tmp_path):
    """Rows whose lengths vary along the run (a growing time, a signal that changes its
    number of digits): the estimate from 1000 spread rows stays within 2 %."""
    from toolkit.cli.output import atomic_save_csv

    n = 50_000
    t = np.arange(n) * 1e-4
    cols = {"t": t, "velocity": np.where(t < 2.0, 0.0, np.sin(t) * 1e-5),
            "stuck": (t < 2.0).astype(float)}
    path = tmp_path / "x.csv"
    atomic_save_csv(path, cols)
    assert output_bytes(path, cols) == pytest.approx(path.stat().st_size, rel=0.02)
